#pragma once
// The tensor maths of discrete CQL (libtorch). Included by learning/rl's .cpp files, the
// tests and the PyTorch comparison tool only; cql.h carries no torch types.
#include <torch/torch.h>

#include "rl/cql.h"

namespace skyrelay::rl {

/// Q-network: state -> hidden_layers x (Linear, ReLU) of hidden_units -> Linear to 27
/// Q-values. Parameters are named "hidden<k>.weight", "hidden<k>.bias", "out.weight",
/// "out.bias" (nn.Linear layout: weight is out x in).
struct QNetworkImpl : torch::nn::Module {
  QNetworkImpl(std::int64_t state_dim, int hidden_units, int hidden_layers);
  torch::Tensor forward(const torch::Tensor& states);
  std::vector<torch::nn::Linear> hidden;
  torch::nn::Linear out{nullptr};
};
TORCH_MODULE(QNetwork);

/// One minibatch as tensors: states (B, dim), actions (B) int64, rewards (B),
/// next_states (B, dim), bootstrap (B): 1 bootstraps from s', 0 at a terminal.
struct CqlBatch {
  torch::Tensor states, actions, rewards, next_states, bootstrap;
};

/// The terms of the loss; `loss` carries the graph to the online network.
struct CqlLoss {
  torch::Tensor loss, td_loss, cql_gap, q_data, target;
};

/// Discrete CQL(H) loss (Kumar et al. 2020, "Conservative Q-Learning for Offline
/// Reinforcement Learning", Eq. 4 with the R = H(mu) regulariser, whose inner maximum is
/// logsumexp over the actions; the discrete form of their Appendix F):
///
///   y      = r + gamma * m * Q_target(s', argmax_a' Q_online(s', a'))   (Double DQN; no gradient)
///   td     = mean_B  huber_1(Q_online(s, a) - y)   or   mean_B (Q_online(s, a) - y)^2
///   gap    = mean_B [ logsumexp_a Q_online(s, a) - Q_online(s, a) ]
///   loss   = td + alpha * gap
///
/// gap >= 0 always (logsumexp is at least the maximum), ln 27 for equal Q-values.
CqlLoss discrete_cql_loss(QNetwork& online, QNetwork& target, const CqlBatch& b, const CqlConfig& c);

/// Moves all of `net`'s parameters into one contiguous buffer, which it returns: each
/// parameter keeps its autograd identity and becomes a view of its slice. The values are
/// unchanged. Given `grad_buffer`, each parameter's gradient is also made a view of one
/// zeroed buffer, stored there, which backward accumulates into in place.
torch::Tensor flatten_parameters(QNetwork& net, torch::Tensor* grad_buffer = nullptr);

/// A training step's per-parameter bookkeeping runs on whole buffers: Adam, gradient
/// clipping and the Polyak update each cost a few tensor operations per step instead of a
/// few per parameter (six parameter tensors at 256-256). The maths is the same element for
/// element; only the total gradient norm sums in another order.
struct DiscreteCql::Impl {
  CqlConfig config;
  std::size_t state_dim = 0;
  QNetwork online{nullptr}, target{nullptr};
  torch::Tensor online_buffer;  ///< every online parameter; the network's parameters are views of it
  torch::Tensor target_buffer;  ///< the same for the target network
  torch::Tensor grad_buffer;    ///< the online parameters' gradients, views of it
  torch::Tensor adam_param;     ///< a leaf on online_buffer's storage whose gradient is grad_buffer: what Adam steps
  std::unique_ptr<torch::optim::Adam> optimizer;
  std::int64_t steps = 0;
};

}  // namespace skyrelay::rl
