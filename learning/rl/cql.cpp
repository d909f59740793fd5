// Discrete CQL: the Q-network, the loss (one function, cql_impl.h) and the algorithm.
#include <torch/torch.h>

#include <cmath>
#include <sstream>

#include "core/error.h"
#include "rl/cql_impl.h"

namespace skyrelay::rl {

void validate_cql_config(const CqlConfig& c) {
  if (c.batch_size <= 0) throw InputError("cql batch_size " + std::to_string(c.batch_size) + ": expected > 0");
  if (!(c.gamma >= 0 && c.gamma <= 1)) throw InputError("cql gamma: expected a number in [0, 1]");
  if (!(std::isfinite(c.learning_rate) && c.learning_rate > 0)) throw InputError("cql learning_rate: expected a finite number > 0");
  if (!(std::isfinite(c.alpha) && c.alpha >= 0)) throw InputError("cql alpha: expected a finite number >= 0");
  if (!(c.tau > 0 && c.tau <= 1)) throw InputError("cql tau: expected a number in (0, 1]");
  if (c.hidden_units <= 0 || c.hidden_layers < 0) throw InputError("cql hidden_units > 0 and hidden_layers >= 0 expected");
  if (c.td_loss != "huber" && c.td_loss != "mse") throw InputError("cql td_loss '" + c.td_loss + "': expected huber or mse");
  if (!(std::isfinite(c.grad_clip_norm) && c.grad_clip_norm >= 0)) throw InputError("cql grad_clip_norm: expected a finite number >= 0");
}

QNetworkImpl::QNetworkImpl(std::int64_t state_dim, int hidden_units, int hidden_layers) {
  std::int64_t w = state_dim;
  for (int k = 0; k < hidden_layers; ++k) {
    hidden.push_back(register_module("hidden" + std::to_string(k), torch::nn::Linear(w, hidden_units)));
    w = hidden_units;
  }
  out = register_module("out", torch::nn::Linear(w, kActionCount));
}

torch::Tensor QNetworkImpl::forward(const torch::Tensor& states) {
  torch::Tensor h = states;
  for (auto& layer : hidden) h = torch::relu(layer->forward(h));
  return out->forward(h);
}

CqlLoss discrete_cql_loss(QNetwork& online, QNetwork& target, const CqlBatch& b, const CqlConfig& c) {
  CqlLoss r;
  const torch::Tensor q = online->forward(b.states);                     // (B, 27)
  r.q_data = q.gather(1, b.actions.unsqueeze(1)).squeeze(1);             // Q(s, a_data)
  {
    torch::NoGradGuard no_grad;
    const torch::Tensor next_action = online->forward(b.next_states).argmax(1, true);
    const torch::Tensor next_q = target->forward(b.next_states).gather(1, next_action).squeeze(1);
    r.target = b.rewards + c.gamma * b.bootstrap * next_q;
  }
  r.td_loss = c.td_loss == "mse" ? (r.q_data - r.target).pow(2).mean()
                                 : torch::huber_loss(r.q_data, r.target, at::Reduction::Mean, 1.0);
  r.cql_gap = (torch::logsumexp(q, 1) - r.q_data).mean();
  r.loss = r.td_loss + c.alpha * r.cql_gap;
  return r;
}

torch::Tensor flatten_parameters(QNetwork& net, torch::Tensor* grad_buffer) {
  torch::NoGradGuard no_grad;
  auto params = net->parameters();
  std::int64_t n = 0;
  for (const auto& p : params) n += p.numel();
  torch::Tensor buffer = torch::empty({n});
  if (grad_buffer) *grad_buffer = torch::zeros({n});
  std::int64_t offset = 0;
  for (auto& p : params) {
    torch::Tensor slice = buffer.narrow(0, offset, p.numel()).view(p.sizes());
    slice.copy_(p);
    p.set_data(slice);
    if (grad_buffer) p.mutable_grad() = grad_buffer->narrow(0, offset, p.numel()).view(p.sizes());
    offset += p.numel();
  }
  return buffer;
}

DiscreteCql::DiscreteCql(const CqlConfig& c, std::size_t state_dim, std::uint64_t seed) : impl_(std::make_unique<Impl>()) {
  validate_cql_config(c);
  if (state_dim == 0) throw InputError("CQL state dimension must be > 0");
  impl_->config = c;
  impl_->state_dim = state_dim;
  torch::manual_seed(seed);
  const auto dim = static_cast<std::int64_t>(state_dim);
  impl_->online = QNetwork(dim, c.hidden_units, c.hidden_layers);
  impl_->target = QNetwork(dim, c.hidden_units, c.hidden_layers);
  for (auto& p : impl_->target->parameters()) p.set_requires_grad(false);
  impl_->online_buffer = flatten_parameters(impl_->online, &impl_->grad_buffer);
  impl_->target_buffer = flatten_parameters(impl_->target);
  impl_->target_buffer.copy_(impl_->online_buffer);  // target = online (same layout, parameter for parameter)
  impl_->adam_param = impl_->online_buffer.detach().set_requires_grad(true);
  impl_->adam_param.mutable_grad() = impl_->grad_buffer;
  impl_->optimizer = std::make_unique<torch::optim::Adam>(std::vector<torch::Tensor>{impl_->adam_param},
                                                          torch::optim::AdamOptions(c.learning_rate));
}

DiscreteCql::~DiscreteCql() = default;

std::size_t DiscreteCql::state_dim() const { return impl_->state_dim; }
const CqlConfig& DiscreteCql::config() const { return impl_->config; }
std::int64_t DiscreteCql::steps() const { return impl_->steps; }

UpdateStats DiscreteCql::update(const HostBatch& h) {
  Impl& m = *impl_;
  const auto bsz = static_cast<std::int64_t>(h.size), dim = static_cast<std::int64_t>(m.state_dim);
  const CqlBatch b{torch::from_blob(const_cast<float*>(h.states), {bsz, dim}),
                   torch::from_blob(const_cast<std::int64_t*>(h.actions), {bsz}, torch::kInt64),
                   torch::from_blob(const_cast<float*>(h.rewards), {bsz}),
                   torch::from_blob(const_cast<float*>(h.next_states), {bsz, dim}),
                   torch::from_blob(const_cast<float*>(h.bootstrap), {bsz})};
  const CqlLoss l = discrete_cql_loss(m.online, m.target, b, m.config);
  m.grad_buffer.zero_();
  l.loss.backward();
  if (m.config.grad_clip_norm > 0) torch::nn::utils::clip_grad_norm_(m.adam_param, m.config.grad_clip_norm);
  m.optimizer->step();
  {
    torch::NoGradGuard no_grad;
    m.target_buffer.mul_(1.0 - m.config.tau).add_(m.online_buffer, m.config.tau);
  }
  ++m.steps;
  UpdateStats s;
  s.loss = l.loss.item<double>();
  s.td_loss = l.td_loss.item<double>();
  s.cql_gap = l.cql_gap.item<double>();
  s.mean_q = l.q_data.detach().mean().item<double>();
  s.td_error = (l.q_data.detach() - l.target).abs().mean().item<double>();
  return s;
}

void DiscreteCql::q_values(const float* states, std::size_t rows, float* out) const {
  torch::NoGradGuard no_grad;
  const torch::Tensor x = torch::from_blob(const_cast<float*>(states),
                                           {static_cast<std::int64_t>(rows), static_cast<std::int64_t>(impl_->state_dim)});
  const torch::Tensor q = impl_->online->forward(x).contiguous();
  std::copy_n(q.data_ptr<float>(), rows * kActionCount, out);
}

void DiscreteCql::greedy(const float* states, std::size_t rows, int* actions) const {
  std::vector<float> q(rows * kActionCount);
  q_values(states, rows, q.data());
  for (std::size_t r = 0; r < rows; ++r) {
    int best = 0;
    for (int a = 1; a < kActionCount; ++a)
      if (q[r * kActionCount + a] > q[r * kActionCount + best]) best = a;
    actions[r] = best;
  }
}

void DiscreteCql::save_state(encoders::Checkpoint& c) const {
  for (const auto& [prefix, net] : {std::pair{"online/", impl_->online}, std::pair{"target/", impl_->target}})
    for (const auto& p : net->named_parameters()) {
      const torch::Tensor t = p.value().detach().contiguous();
      c.put_floats(prefix + p.key(), t.sizes().vec(), t.data_ptr<float>());
    }
  std::ostringstream os;
  torch::save(*impl_->optimizer, os);
  c.put_bytes("optimizer", os.str());
  c.set_meta("steps", std::to_string(impl_->steps));
}

void DiscreteCql::load_state(const encoders::Checkpoint& c) {
  {
    torch::NoGradGuard no_grad;
    for (const auto& [prefix, net] : {std::pair{"online/", impl_->online}, std::pair{"target/", impl_->target}})
      for (auto& p : net->named_parameters()) {
        const auto v = c.floats(prefix + p.key(), p.value().sizes().vec());
        p.value().copy_(torch::from_blob(const_cast<float*>(v.data()), p.value().sizes()));
      }
  }
  std::istringstream is(c.bytes("optimizer"));
  try {
    torch::load(*impl_->optimizer, is);
  } catch (const c10::Error& e) {
    const std::string what = e.what();
    throw InputError(c.origin() + ": optimizer state does not load (" + what.substr(0, what.find('\n')) + ")");
  }
  impl_->steps = std::stoll(c.meta("steps"));
}

}  // namespace skyrelay::rl
