// Discrete CQL: the Q-network, the loss (one function, cql_impl.h) and the algorithm.
#include <torch/torch.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <string>

#include <Eigen/Core>

#include "core/error.h"
#include "encoders/encoder.h"
#include "rl/cql_impl.h"
#include "rl/lanes.h"

namespace skyrelay::rl {

namespace {
/// "<name> <value>: expected <what>" as InputError, the value in the shortest form that
/// reads back as the same number.
[[noreturn]] void bad_value(const char* name, double value, const char* what) {
  std::array<char, 32> buf{};
  const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), value);
  throw InputError(std::string(name) + ' ' + std::string(buf.data(), r.ptr) + ": expected " + what);
}
}  // namespace

void validate_cql_config(const CqlConfig& c) {
  // Each is named by the train command's flag where it has one, and by its config.toml
  // key (a resumed run reads them from there).
  if (c.batch_size <= 0) bad_value("--batch (cql.batch_size)", c.batch_size, "a minibatch size > 0");
  if (!(c.gamma >= 0 && c.gamma <= 1)) bad_value("cql.gamma", c.gamma, "a number in [0, 1]");
  if (!(std::isfinite(c.learning_rate) && c.learning_rate > 0))
    bad_value("--lr (cql.learning_rate)", c.learning_rate, "a finite number > 0");
  if (!(std::isfinite(c.alpha) && c.alpha >= 0)) bad_value("--alpha (cql.alpha)", c.alpha, "a finite number >= 0");
  if (!(c.tau > 0 && c.tau <= 1)) bad_value("cql.tau", c.tau, "a number in (0, 1]");
  if (c.hidden_units <= 0 || c.hidden_units > encoders::kMaxHiddenUnits)
    bad_value("cql.hidden_units", c.hidden_units, ("a width 1.." + std::to_string(encoders::kMaxHiddenUnits)).c_str());
  if (c.hidden_layers < 0) bad_value("cql.hidden_layers", c.hidden_layers, "a number of layers >= 0");
  if (c.td_loss != "huber" && c.td_loss != "mse") throw InputError("--td-loss (cql.td_loss) '" + c.td_loss + "': expected huber or mse");
  if (!(std::isfinite(c.grad_clip_norm) && c.grad_clip_norm >= 0))
    bad_value("cql.grad_clip_norm", c.grad_clip_norm, "a finite number >= 0 (0: no clipping)");
}

QNetworkImpl::QNetworkImpl(std::int64_t state_dim, int hidden_units, int hidden_layers) {
  std::int64_t w = state_dim;
  for (int k = 0; k < hidden_layers; ++k) {
    hidden.push_back(register_module("hidden" + std::to_string(k), torch::nn::Linear(w, hidden_units)));
    w = hidden_units;
  }
  out = register_module("out", torch::nn::Linear(w, kActionCount));
}

torch::Tensor QNetworkImpl::forward(const torch::Tensor& states, std::vector<torch::Tensor>* hidden_out) {
  torch::Tensor h = states;
  for (auto& layer : hidden) {
    h = torch::relu(layer->forward(h));
    if (hidden_out) hidden_out->push_back(h);
  }
  return out->forward(h);
}

CqlBatch batch_tensors(const HostBatch& h, std::size_t state_dim) {
  const auto bsz = static_cast<std::int64_t>(h.size), dim = static_cast<std::int64_t>(state_dim);
  return {torch::from_blob(const_cast<float*>(h.states), {bsz, dim}),
          torch::from_blob(const_cast<std::int64_t*>(h.actions), {bsz}, torch::kInt64),
          torch::from_blob(const_cast<float*>(h.rewards), {bsz}),
          torch::from_blob(const_cast<float*>(h.next_states), {bsz, dim}),
          torch::from_blob(const_cast<float*>(h.bootstrap), {bsz})};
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

UpdateStats discrete_cql_gradient(QNetwork& online, QNetwork& target, const CqlBatch& b, const CqlConfig& c,
                                  Lanes* lanes) {
  torch::NoGradGuard no_grad;
  const torch::Tensor s = b.states.contiguous(), s_next = b.next_states.contiguous(), actions = b.actions.contiguous(),
                      rewards = b.rewards.contiguous(), bootstrap = b.bootstrap.contiguous();
  const std::int64_t B = s.size(0);
  constexpr int A = kActionCount;
  // Three passes of B rows, shared between the lanes: the online network on s (keeping its
  // ReLU outputs) and on s', and the target on s', half of its rows on each lane.
  std::vector<torch::Tensor> hidden;
  torch::Tensor q, q_next;
  const torch::Tensor q_target = torch::empty({B, A});
  auto target_rows = [&](std::int64_t from, std::int64_t rows) {
    if (rows > 0) q_target.narrow(0, from, rows).copy_(target->forward(s_next.narrow(0, from, rows)));
  };
  const std::int64_t half = B / 2;
  run_on(
      lanes,
      [&] {
        q = online->forward(s, &hidden).contiguous();
        target_rows(0, half);
      },
      [&] {
        q_next = online->forward(s_next).contiguous();
        target_rows(half, B - half);
      });

  // dL/dq, row by row (27 values each), and the loss terms.
  torch::Tensor dq = torch::empty({B, A});
  const float* pq = q.data_ptr<float>();
  const float* pn = q_next.data_ptr<float>();
  const float* pt = q_target.data_ptr<float>();
  const std::int64_t* pa = actions.data_ptr<std::int64_t>();
  const float* pr = rewards.data_ptr<float>();
  const float* pm = bootstrap.data_ptr<float>();
  float* pd = dq.data_ptr<float>();
  const float gamma = static_cast<float>(c.gamma);
  const bool huber = c.td_loss != "mse";
  const double inv_b = 1.0 / static_cast<double>(B), alpha = c.alpha;
  double td_sum = 0, gap_sum = 0, q_sum = 0, err_sum = 0;
  for (std::int64_t i = 0; i < B; ++i) {
    const float* qi = pq + i * A;
    const float* ni = pn + i * A;
    const std::int64_t a = pa[i];
    if (a < 0 || a >= A) throw InputError("CQL batch: action " + std::to_string(a) + " outside 0..26");
    int next = 0;  // argmax_a' Q_online(s', a'), the first of ties
    for (int j = 1; j < A; ++j)
      if (ni[j] > ni[next]) next = j;
    const float top = *std::max_element(qi, qi + A);
    float e[A];  // exp(q - max): softmax numerators
    double sum = 0;
    for (int j = 0; j < A; ++j) sum += e[j] = std::exp(qi[j] - top);
    const double lse = top + std::log(sum);
    const float y = pr[i] + gamma * pm[i] * pt[i * A + next];
    const double qd = qi[a], d = qd - y;
    double g;
    if (huber) {
      const double ad = std::abs(d);
      td_sum += ad < 1.0 ? 0.5 * d * d : ad - 0.5;
      g = std::clamp(d, -1.0, 1.0);
    } else {
      td_sum += d * d;
      g = 2.0 * d;
    }
    gap_sum += lse - qd;
    q_sum += qd;
    err_sum += std::abs(d);
    float* di = pd + i * A;
    const double w = alpha * inv_b / sum;
    for (int j = 0; j < A; ++j) di[j] = static_cast<float>(w * e[j]);
    di[a] += static_cast<float>((g - alpha) * inv_b);
  }

  // Backward through the Linear layers, last first; no gradient of the input. At each
  // layer one lane takes dz W (the next dz) and the other dW = dz^T h, equal in size; the
  // first layer has no next dz, so its dW is split by rows between the lanes.
  std::vector<torch::nn::Linear> layers(online->hidden.begin(), online->hidden.end());
  layers.push_back(online->out);
  torch::Tensor dz = dq;
  for (std::size_t k = layers.size(); k-- > 1;) {
    torch::nn::Linear& layer = layers[k];
    torch::Tensor dz_prev;
    run_on(
        lanes, [&] { dz_prev = torch::threshold_backward(torch::mm(dz, layer->weight), hidden[k - 1], 0); },
        [&] {
          torch::mm_out(layer->weight.mutable_grad(), dz.t(), hidden[k - 1]);
          torch::sum_out(layer->bias.mutable_grad(), dz, {0});
        });
    dz = dz_prev;
  }
  torch::nn::Linear& first = layers.front();
  const std::int64_t units = first->weight.size(0), top = units / 2;
  auto weight_rows = [&](std::int64_t from, std::int64_t rows) {
    if (rows == 0) return;
    torch::Tensor g = first->weight.mutable_grad().narrow(0, from, rows);
    torch::mm_out(g, dz.narrow(1, from, rows).t(), s);
  };
  run_on(
      lanes,
      [&] {
        weight_rows(0, top);
        torch::sum_out(first->bias.mutable_grad(), dz, {0});
      },
      [&] { weight_rows(top, units - top); });

  UpdateStats st;
  st.td_loss = td_sum * inv_b;
  st.cql_gap = gap_sum * inv_b;
  st.loss = st.td_loss + alpha * st.cql_gap;
  st.mean_q = q_sum * inv_b;
  st.td_error = err_sum * inv_b;
  return st;
}

namespace {

/// Per-step constants of the pass: beta1, 1 - beta1, beta2, 1 - beta2, lr / (1 - beta1^t),
/// sqrt(1 - beta2^t), eps, 1 - tau, tau.
struct AdamPolyakConstants {
  float b1, c1, b2, c2, step_size, sqrt_bc2, eps, keep, tau;
};

/// clip_adam_polyak's element-wise part: one loop over the parameters that the compiler
/// vectorises (rl builds with -fno-math-errno, so sqrt vectorises too), on x86-64 compiled
/// for AVX-512, AVX2 and the baseline, the loader picking the CPU's best: the loop is bound
/// by sqrt and division, so the vector width sets its speed. rl also builds with
/// -ffp-contract=off, so every version rounds alike (AVX-512 alone would fuse FMAs).
#if defined(__x86_64__) && defined(__GNUC__)
#define SKYRELAY_VECTOR_CLONES [[gnu::target_clones("avx512f", "avx2", "default")]]
#else
#define SKYRELAY_VECTOR_CLONES
#endif
SKYRELAY_VECTOR_CLONES void adam_polyak_pass(
    std::int64_t n, float scale, const float* __restrict__ g, float* __restrict__ p, float* __restrict__ t,
    float* __restrict__ m, float* __restrict__ v, AdamPolyakConstants k) {
  for (std::int64_t i = 0; i < n; ++i) {
    const float gi = g[i] * scale;
    const float mi = k.b1 * m[i] + k.c1 * gi;
    const float vi = k.b2 * v[i] + k.c2 * (gi * gi);
    const float pi = p[i] - k.step_size * (mi / (std::sqrt(vi) / k.sqrt_bc2 + k.eps));
    m[i] = mi;
    v[i] = vi;
    p[i] = pi;
    t[i] = k.keep * t[i] + k.tau * pi;
  }
}

}  // namespace

void clip_adam_polyak(torch::Tensor& grad, torch::Tensor& params, torch::Tensor& target, AdamState& adam,
                      const OptimizerStep& o, Lanes* lanes) {
  const std::int64_t n = params.numel();
  for (const torch::Tensor* t : {&grad, &params, &target, &adam.exp_avg, &adam.exp_avg_sq})
    SKYRELAY_CHECK(t->is_contiguous() && t->scalar_type() == torch::kFloat && t->numel() == n,
                   "optimizer buffers: contiguous float32, one value per parameter");
  const std::array<const void*, 5> ptrs{grad.data_ptr(), params.data_ptr(), target.data_ptr(), adam.exp_avg.data_ptr(),
                                       adam.exp_avg_sq.data_ptr()};
  for (std::size_t i = 0; i < ptrs.size(); ++i)
    for (std::size_t j = i + 1; j < ptrs.size(); ++j)
      SKYRELAY_CHECK(ptrs[i] != ptrs[j], "optimizer buffers: five distinct buffers");
  float* g = grad.data_ptr<float>();
  float* p = params.data_ptr<float>();
  float* t = target.data_ptr<float>();
  float* m = adam.exp_avg.data_ptr<float>();
  float* v = adam.exp_avg_sq.data_ptr<float>();
  // Both passes split the buffers at the same index on either lane count.
  const std::int64_t mid = n / 2;
  float scale = 1.0f;
  if (o.grad_clip_norm > 0) {
    double sq[2];
    run_on(
        lanes, [&] { sq[0] = Eigen::Map<const Eigen::VectorXf>(g, mid).squaredNorm(); },
        [&] { sq[1] = Eigen::Map<const Eigen::VectorXf>(g + mid, n - mid).squaredNorm(); });
    const double norm = std::sqrt(sq[0] + sq[1]);
    const double coef = o.grad_clip_norm / (norm + 1e-6);
    if (coef < 1.0) scale = static_cast<float>(coef);
  }
  ++adam.step;
  const auto step = static_cast<double>(adam.step);
  const AdamPolyakConstants k{static_cast<float>(o.beta1),
                              static_cast<float>(1.0 - o.beta1),
                              static_cast<float>(o.beta2),
                              static_cast<float>(1.0 - o.beta2),
                              static_cast<float>(o.learning_rate / (1.0 - std::pow(o.beta1, step))),
                              static_cast<float>(std::sqrt(1.0 - std::pow(o.beta2, step))),
                              static_cast<float>(o.eps),
                              static_cast<float>(1.0 - o.tau),
                              static_cast<float>(o.tau)};
  run_on(
      lanes, [&] { adam_polyak_pass(mid, scale, g, p, t, m, v, k); },
      [&] { adam_polyak_pass(n - mid, scale, g + mid, p + mid, t + mid, m + mid, v + mid, k); });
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

DiscreteCql::DiscreteCql(const CqlConfig& c, std::size_t state_dim, std::uint64_t seed, int lanes)
    : impl_(std::make_unique<Impl>()) {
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
  impl_->adam.exp_avg = torch::zeros_like(impl_->online_buffer);
  impl_->adam.exp_avg_sq = torch::zeros_like(impl_->online_buffer);
  impl_->lanes = std::make_unique<Lanes>(lanes >= 2);
}

DiscreteCql::~DiscreteCql() = default;

std::size_t DiscreteCql::state_dim() const { return impl_->state_dim; }
const CqlConfig& DiscreteCql::config() const { return impl_->config; }
std::int64_t DiscreteCql::steps() const { return impl_->adam.step; }

UpdateStats DiscreteCql::update(const HostBatch& h) {
  Impl& m = *impl_;
  const UpdateStats s = discrete_cql_gradient(m.online, m.target, batch_tensors(h, m.state_dim), m.config, m.lanes.get());
  OptimizerStep o;
  o.learning_rate = m.config.learning_rate;
  o.grad_clip_norm = m.config.grad_clip_norm;
  o.tau = m.config.tau;
  clip_adam_polyak(m.grad_buffer, m.online_buffer, m.target_buffer, m.adam, o, m.lanes.get());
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
  const std::vector<std::int64_t> shape{impl_->online_buffer.numel()};
  c.put_floats("adam/exp_avg", shape, impl_->adam.exp_avg.data_ptr<float>());
  c.put_floats("adam/exp_avg_sq", shape, impl_->adam.exp_avg_sq.data_ptr<float>());
  c.set_meta("steps", std::to_string(impl_->adam.step));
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
  const std::vector<std::int64_t> shape{impl_->online_buffer.numel()};
  for (const auto& [name, t] : {std::pair{"adam/exp_avg", impl_->adam.exp_avg}, std::pair{"adam/exp_avg_sq", impl_->adam.exp_avg_sq}}) {
    const auto v = c.floats(name, shape);
    std::copy(v.begin(), v.end(), t.data_ptr<float>());
  }
  impl_->adam.step = std::stoll(c.meta("steps"));
}

}  // namespace skyrelay::rl
