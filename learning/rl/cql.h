#pragma once
// Discrete Conservative Q-Learning over the 27 UAV actions (Kumar et al. 2020, CQL(H)),
// split d3rlpy-style: CqlConfig (hyperparameters, the paper's Table I defaults), DiscreteCql
// (the algorithm: networks, optimizer, target updates, checkpoint state) and the tensor
// maths in cql_impl.h (the loss, one function). No libtorch types in this header.
#include <cstdint>
#include <memory>
#include <string>

#include "core/config.h"
#include "encoders/checkpoint.h"

namespace skyrelay::rl {

/// Actions of the UAV (DESIGN.md section 3): {-1, 0, 1}^3.
inline constexpr int kActionCount = 27;

/// Hyperparameters of discrete CQL. Loss, per batch of B transitions (s, a, r, s', m):
///   y = r + gamma m Q_target(s', argmax_a' Q(s', a'))              (Double DQN target)
///   L = TD(Q(s, a), y) + alpha mean_B[logsumexp_a Q(s, a) - Q(s, a)]   (CQL(H), Eq. 4)
/// with m = 0 on terminal rows, TD the Huber (delta 1) or squared error averaged over B.
struct CqlConfig {
  /// Minibatch size B (paper: 128).
  int batch_size = 128;
  /// Discount factor gamma (paper: 0.99).
  double gamma = 0.99;
  /// Adam learning rate of the Q-network (paper: 3e-5).
  double learning_rate = 3e-5;
  /// Weight alpha of the conservative term (paper: 0.5); 0 gives plain Double DQN.
  double alpha = 0.5;
  /// Polyak rate tau of the target network, applied every step (paper: 0.005).
  double tau = 0.005;
  /// Width of each hidden layer of the Q-network MLP (ReLU), the same for every representation.
  int hidden_units = 256;
  /// Number of hidden layers of the Q-network MLP.
  int hidden_layers = 2;
  /// TD loss: "huber" (smooth L1, delta 1: bounded gradients for large early errors) or "mse".
  std::string td_loss = "huber";
  /// Clip the global gradient norm to this value before each Adam step (0: no clipping).
  double grad_clip_norm = 10.0;
};

template <class C, class V>
void cql_fields(C& c, V& v) {
  v.field("batch_size", c.batch_size, config::kKeyed);
  v.field("gamma", c.gamma, config::kKeyed);
  v.field("learning_rate", c.learning_rate, config::kKeyed);
  v.field("alpha", c.alpha, config::kKeyed);
  v.field("tau", c.tau, config::kKeyed);
  v.field("hidden_units", c.hidden_units, config::kKeyed);
  v.field("hidden_layers", c.hidden_layers, config::kKeyed);
  v.field("td_loss", c.td_loss, config::kKeyed);
  v.field("grad_clip_norm", c.grad_clip_norm, config::kKeyed);
}

/// Throws InputError unless the config is usable (B > 0, gamma in [0, 1], lr > 0,
/// alpha >= 0, tau in (0, 1], widths > 0, td_loss huber or mse, clip >= 0).
void validate_cql_config(const CqlConfig& c);

/// Means over one update's batch.
struct UpdateStats {
  double loss = 0;          ///< td_loss + alpha * cql_gap
  double td_loss = 0;       ///< Huber or squared TD error
  double cql_gap = 0;       ///< logsumexp_a Q(s, a) - Q(s, a_data): the conservative term
  double mean_q = 0;        ///< Q(s, a_data)
  double td_error = 0;      ///< |Q(s, a_data) - y|
};

/// One minibatch, row-major host buffers: states (B x dim), actions (B), rewards (B),
/// next states (B x dim), bootstrap mask (B: 1 bootstraps from s', 0 on a terminal).
struct HostBatch {
  const float* states = nullptr;
  const std::int64_t* actions = nullptr;
  const float* rewards = nullptr;
  const float* next_states = nullptr;
  const float* bootstrap = nullptr;
  std::size_t size = 0;
};

/// The algorithm: online and target Q-networks, Adam, one update per call.
class DiscreteCql {
 public:
  /// Networks initialised from torch's generator seeded with `seed`; target = online.
  /// `lanes` >= 2 runs each update's products on two threads (rl/lanes.h: the caller and a
  /// worker this object owns); the caller sets the BLAS to one thread for them
  /// (BlasThreadsScope, as train.cpp does), else each lane's products spread over the BLAS's
  /// threads too. The updates are bit for bit those of one lane.
  DiscreteCql(const CqlConfig& c, std::size_t state_dim, std::uint64_t seed, int lanes = 1);
  ~DiscreteCql();
  DiscreteCql(const DiscreteCql&) = delete;
  DiscreteCql& operator=(const DiscreteCql&) = delete;

  /// One gradient step on the CQL loss, then a Polyak update of the target network.
  UpdateStats update(const HostBatch& batch);
  /// Greedy actions argmax_a Q(s, a) of `rows` states (ties: the lowest index).
  void greedy(const float* states, std::size_t rows, int* actions) const;
  /// Q-values (rows x 27) of the online network.
  void q_values(const float* states, std::size_t rows, float* out) const;

  [[nodiscard]] std::size_t state_dim() const;
  [[nodiscard]] const CqlConfig& config() const;
  /// Gradient steps taken (restored by load_state).
  [[nodiscard]] std::int64_t steps() const;

  /// Adds weights of both networks and Adam's moments to `c` (sections "online/...",
  /// "target/...", "adam/exp_avg", "adam/exp_avg_sq") and the step count.
  void save_state(encoders::Checkpoint& c) const;
  /// Restores what save_state wrote; InputError on a shape mismatch.
  void load_state(const encoders::Checkpoint& c);

  struct Impl;
  /// The tensors, for cql_impl.h users (tests, the PyTorch comparison tool).
  Impl& impl() { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace skyrelay::rl
