#include "rl/learned_policy.h"

#include <algorithm>

#include "core/error.h"
#include "core/hash.h"
#include "dataset/float16.h"
#include "encoders/offline_data.h"
#include "rl/train.h"

namespace skyrelay::rl {

LearnedPolicy::LearnedPolicy(const std::filesystem::path& run_dir) {
  const auto enc_path = run_dir / "encoder.ckpt", cql_path = run_dir / "cql.ckpt";
  encoder_path_ = enc_path;
  encoder_ = encoders::load_encoder(enc_path);
  const encoders::Checkpoint c = encoders::Checkpoint::read(cql_path, "cql", kCqlFormatVersion);
  if (c.meta("encoder_key") != sha256_file_hex(enc_path))
    throw InputError(cql_path.string() + ": written with another encoder than " + enc_path.string());
  TrainConfig tc;
  config::parse_toml(tc, c.meta("config_toml"), cql_path.string() + " (config_toml)");
  cql_ = std::make_unique<DiscreteCql>(tc.cql, encoder_->latent_dim(), 0);
  cql_->load_state(c);
  trained_steps_ = std::stoll(c.meta("steps"));
  planned_steps_ = tc.steps;
  latent_.resize(encoder_->latent_dim());
  halves_.resize(encoder_->latent_dim());
  name_ = std::string("cql-") + encoders::encoder_kind_name(encoder_->kind());
}

LearnedPolicy::~LearnedPolicy() = default;

void LearnedPolicy::check_dataset(const dataset::DatasetInfo& info) const {
  encoders::check_encoder_layout(*encoder_, encoder_path_.string(), info);
}

int LearnedPolicy::act(std::span<const float> observation, const dataset::PolicyState&) { return act(observation); }

int LearnedPolicy::act(std::span<const float> observation) {
  encode(observation);
  int action = 0;
  cql_->greedy(latent_.data(), 1, &action);
  return action;
}

std::array<float, kActionCount> LearnedPolicy::q_values(std::span<const float> observation) {
  encode(observation);
  std::array<float, kActionCount> q{};
  cql_->q_values(latent_.data(), 1, q.data());
  return q;
}

void LearnedPolicy::encode(std::span<const float> observation) {
  if (observation.size() != encoder_->input_dim())
    throw InputError("observation of " + std::to_string(observation.size()) + " values, the policy's encoder expects " +
                     std::to_string(encoder_->input_dim()));
  encoder_->encode(observation.data(), 1, latent_.data());
  if (encoder_->kind() == encoders::EncoderKind::kRaw) {
    // Training keeps standardised raw states in float16 (train.cpp): act on the same values.
    // A value the training data never reached may lie beyond float16's range: it saturates
    // at the largest finite half instead of becoming infinite (and the Q-values NaN).
    for (float& z : latent_) z = std::clamp(z, -dataset::kHalfMax, dataset::kHalfMax);
    encoders::floats_to_halves(latent_.data(), latent_.size(), halves_.data());
    encoders::halves_to_floats(halves_.data(), halves_.size(), latent_.data());
  }
}

}  // namespace skyrelay::rl
