#pragma once
// A trained run as a Policy (learning/dataset/policy.h): encode the observation with the
// run's frozen encoder, then the greedy action of its Q-network.
#include <array>
#include <filesystem>
#include <memory>

#include "dataset/policy.h"
#include "encoders/encoder.h"
#include "rl/cql.h"

namespace skyrelay::rl {

class LearnedPolicy final : public dataset::Policy {
 public:
  /// Loads `<run_dir>/encoder.ckpt` and `<run_dir>/cql.ckpt` (InputError when missing,
  /// truncated, of another format version, or not matching each other).
  explicit LearnedPolicy(const std::filesystem::path& run_dir);
  ~LearnedPolicy() override;
  const char* name() const override { return name_.c_str(); }
  void reset(std::uint64_t) override {}
  /// InputError when the observation's length differs from the encoder's input.
  int act(std::span<const float> observation, const dataset::PolicyState& state) override;
  /// The same, without a simulator state.
  int act(std::span<const float> observation);
  /// The Q-values of the 27 actions for an observation (what act() takes the argmax of).
  std::array<float, kActionCount> q_values(std::span<const float> observation);

  [[nodiscard]] const encoders::Encoder& encoder() const { return *encoder_; }
  /// CQL steps the checkpoint holds, and the steps its run was configured for (fewer
  /// trained than planned: a run stopped or killed before its end).
  [[nodiscard]] long long trained_steps() const { return trained_steps_; }
  [[nodiscard]] long long planned_steps() const { return planned_steps_; }
  /// InputError unless the dataset `info` describes has the observation dimension and
  /// layout the encoder was fitted on (the check training makes), e.g. before evaluating.
  void check_dataset(const dataset::DatasetInfo& info) const;

 private:
  /// The observation's state as the Q-network saw it in training, into latent_.
  void encode(std::span<const float> observation);
  std::string name_;
  std::filesystem::path encoder_path_;
  std::unique_ptr<encoders::Encoder> encoder_;
  std::unique_ptr<DiscreteCql> cql_;
  std::vector<float> latent_;
  long long trained_steps_ = 0, planned_steps_ = 0;
  std::vector<std::uint16_t> halves_;  ///< raw runs: latent_ rounded to float16 as in training
};

}  // namespace skyrelay::rl
