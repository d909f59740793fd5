#pragma once
// The tensor maths of discrete CQL (libtorch). Included by learning/rl's .cpp files, the
// tests and the PyTorch comparison tool only; cql.h carries no torch types.
#include <torch/torch.h>

#include "rl/cql.h"
#include "rl/lanes.h"

namespace skyrelay::rl {

/// Q-network: state -> hidden_layers x (Linear, ReLU) of hidden_units -> Linear to 27
/// Q-values. Parameters are named "hidden<k>.weight", "hidden<k>.bias", "out.weight",
/// "out.bias" (nn.Linear layout: weight is out x in).
struct QNetworkImpl : torch::nn::Module {
  QNetworkImpl(std::int64_t state_dim, int hidden_units, int hidden_layers);
  /// Q-values (rows x 27); `hidden`, if given, receives each hidden layer's ReLU output.
  torch::Tensor forward(const torch::Tensor& states, std::vector<torch::Tensor>* hidden = nullptr);
  std::vector<torch::nn::Linear> hidden;
  torch::nn::Linear out{nullptr};
};
TORCH_MODULE(QNetwork);

/// One minibatch as tensors: states (B, dim), actions (B) int64, rewards (B),
/// next_states (B, dim), bootstrap (B): 1 bootstraps from s', 0 at a terminal.
struct CqlBatch {
  torch::Tensor states, actions, rewards, next_states, bootstrap;
};

/// The tensors over a host batch's buffers (no copy), states and next states state_dim wide.
CqlBatch batch_tensors(const HostBatch& h, std::size_t state_dim);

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

/// The gradient of discrete_cql_loss with respect to every online parameter, derived by
/// hand and written (not accumulated) into each parameter's gradient tensor, which must be
/// allocated (flatten_parameters' buffer); returns the batch's loss terms. No autograd:
/// forward passes as data (the online network on s, keeping its activations, and on s'; the
/// target on s'; the passes on s and s' may run on two lanes of threads) and one backward
/// pass of explicit products,
/// without the gradient of the input. With q = Q_online(s), p = softmax_a q,
/// d_i = q_i,a_i - y_i and g = dTD/dd (Huber: clamp(d, -1, 1); squared error: 2d):
///
///   dL/dq_ij = (g_i [j = a_i] + alpha (p_ij - [j = a_i])) / B,
///
/// then for each Linear layer (z = h W^T + b, h' = relu z): dW = dz^T h, db = sum_B dz,
/// dh = dz W, dz_prev = dh * [h > 0]. Tested against autograd of discrete_cql_loss and
/// against PyTorch's (tests/learning). Given parallel `lanes`, the passes and products are
/// shared between them, each product a call of its own (the caller runs the BLAS at one
/// thread); the result is the same bits as without.
UpdateStats discrete_cql_gradient(QNetwork& online, QNetwork& target, const CqlBatch& b, const CqlConfig& c,
                                  Lanes* lanes = nullptr);

/// Moves all of `net`'s parameters into one contiguous buffer, which it returns: each
/// parameter keeps its autograd identity and becomes a view of its slice. The values are
/// unchanged. Given `grad_buffer`, each parameter's gradient is also made a view of one
/// zeroed buffer, stored there, which discrete_cql_gradient (or backward) writes in place.
torch::Tensor flatten_parameters(QNetwork& net, torch::Tensor* grad_buffer = nullptr);

/// Adam's moments over one parameter buffer (Kingma & Ba 2015, Algorithm 1, as
/// torch::optim::Adam computes it: no weight decay, no AMSGrad).
struct AdamState {
  torch::Tensor exp_avg, exp_avg_sq;  ///< first and second moments, one per parameter
  std::int64_t step = 0;              ///< steps taken
};

/// Hyperparameters of the step after the gradient (CqlConfig's, plus Adam's constants).
struct OptimizerStep {
  double learning_rate = 3e-5, grad_clip_norm = 0, tau = 0.005;
  double beta1 = 0.9, beta2 = 0.999, eps = 1e-8;  ///< torch::optim::Adam's defaults
};

/// What follows the gradient, in one pass over the parameter buffers instead of about
/// fifteen tensor operations (each a pass over every parameter; at raw input, 1.4 M
/// parameters, they cost about as much as the gradient itself):
///   clip:   g' = g min(1, clip / (|g|_2 + 1e-6))        (torch::nn::utils::clip_grad_norm_;
///           grad itself is left unscaled)
///   Adam:   m = b1 m + (1 - b1) g,  v = b2 v + (1 - b2) g^2,
///           p -= lr / (1 - b1^t) * m / (sqrt(v) / sqrt(1 - b2^t) + eps)   (torch::optim::Adam)
///   Polyak: target = (1 - tau) target + tau p
/// The same formulas as those libtorch operations, rounded in another order; tested against
/// them run one after the other (test_cql.cpp). The five buffers must be distinct. Each
/// pass covers the buffers in two halves, one per lane; the same bits on one lane or two.
void clip_adam_polyak(torch::Tensor& grad, torch::Tensor& params, torch::Tensor& target, AdamState& adam,
                      const OptimizerStep& o, Lanes* lanes = nullptr);

/// A training step's per-parameter bookkeeping runs on whole buffers: the online and
/// target networks' parameters, the gradients and Adam's moments are each one buffer, in
/// the same layout, so the step after the gradient is clip_adam_polyak's one pass.
struct DiscreteCql::Impl {
  CqlConfig config;
  std::size_t state_dim = 0;
  QNetwork online{nullptr}, target{nullptr};
  torch::Tensor online_buffer;  ///< every online parameter; the network's parameters are views of it
  torch::Tensor target_buffer;  ///< the same for the target network
  torch::Tensor grad_buffer;    ///< the online parameters' gradients, views of it
  AdamState adam;               ///< over online_buffer; its step count is the algorithm's
  std::unique_ptr<Lanes> lanes; ///< the step's two lanes (sequential unless constructed with 2)
};

}  // namespace skyrelay::rl
