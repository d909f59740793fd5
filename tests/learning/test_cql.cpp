// Discrete CQL (learning/rl): the conservative term, the loss on a tiny chain MDP with
// full and partial action coverage, and determinism. The one test file that uses tensors.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <mutex>
#include <vector>

#if defined(__x86_64__)
#include <xmmintrin.h>
#endif

#include "core/error.h"
#include "encoders/random.h"
#include "rl/compute.h"
#include "rl/cql_impl.h"
#include "rl/lanes.h"

namespace skyrelay::rl {
namespace {

CqlBatch random_batch(std::int64_t b, std::int64_t dim, std::uint64_t seed) {
  torch::manual_seed(seed);
  return {torch::randn({b, dim}), torch::randint(0, kActionCount, {b}, torch::kInt64), torch::rand({b}),
          torch::randn({b, dim}), torch::ones({b})};
}

/// Host batches of B random transitions (normal states, uniform rewards, random actions,
/// no terminals), redrawn by each next().
struct RandomHostBatches {
  RandomHostBatches(std::size_t b, std::size_t dim, std::uint64_t seed)
      : B(b), rng(seed), s(b * dim), s2(b * dim), r(b), m(b, 1.f), a(b) {}
  /// `scale` multiplies the states (tiny ones give denormal products).
  HostBatch next(double scale = 1.0) {
    for (auto& v : s) v = static_cast<float>(scale * rng.normal());
    for (auto& v : s2) v = static_cast<float>(scale * rng.normal());
    for (auto& v : r) v = static_cast<float>(rng.uniform());
    for (auto& v : a) v = static_cast<std::int64_t>(rng.below(kActionCount));
    return {s.data(), a.data(), r.data(), s2.data(), m.data(), B};
  }
  std::size_t B;
  encoders::Rng rng;
  std::vector<float> s, s2, r, m;
  std::vector<std::int64_t> a;
};

TEST(CqlLoss, ConservativeTermIsLn27ForEqualQValues) {
  CqlConfig c;
  QNetwork online(8, 16, 2), target(8, 16, 2);
  torch::NoGradGuard no_grad;
  for (auto& p : online->parameters()) p.zero_();
  online->out->bias.fill_(3.25);  // every Q-value 3.25
  const CqlLoss l = discrete_cql_loss(online, target, random_batch(32, 8, 1), c);
  EXPECT_NEAR(l.cql_gap.item<double>(), std::log(27.0), 1e-6);
  EXPECT_NEAR(std::log(27.0), 3.295836866, 1e-9);
}

TEST(CqlLoss, ConservativeTermIsNeverNegative) {
  CqlConfig c;
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    torch::manual_seed(seed);
    QNetwork online(8, 16, 2), target(8, 16, 2);
    {
      torch::NoGradGuard no_grad;
      for (auto& p : online->parameters()) p.mul_(static_cast<double>(seed + 1));  // ever larger Q spreads
    }
    const CqlBatch b = random_batch(64, 8, seed + 100);
    const CqlLoss l = discrete_cql_loss(online, target, b, c);
    const torch::Tensor q = online->forward(b.states);
    const torch::Tensor per_row = torch::logsumexp(q, 1) - q.gather(1, b.actions.unsqueeze(1)).squeeze(1);
    EXPECT_GE(per_row.min().item<double>(), 0.0) << "seed " << seed;
    EXPECT_GE(l.cql_gap.item<double>(), 0.0);
  }
}

TEST(CqlLoss, TerminalRowsDoNotBootstrap) {
  CqlConfig c;
  c.alpha = 0;
  c.td_loss = "mse";
  QNetwork online(4, 8, 1), target(4, 8, 1);
  CqlBatch b = random_batch(16, 4, 2);
  b.bootstrap = torch::zeros({16});
  const CqlLoss l = discrete_cql_loss(online, target, b, c);
  EXPECT_TRUE(torch::allclose(l.target, b.rewards));
}

// The hand-derived gradient training steps on against autograd of the loss's definition,
// over depths (0-3 hidden layers), both TD losses, alpha 0 and 0.5, terminal rows, a target
// network whose argmax differs from the online one's, and Q-values spread wide enough that
// many TD errors fall outside the Huber band. And a batch of one row, and a bad action.
std::string what_of(const char* td, int layers) { return std::string(td) + ", " + std::to_string(layers) + " hidden"; }

TEST(CqlGradient, EqualsAutogradOfTheLoss) {
  for (const char* td : {"huber", "mse"})
    for (int layers = 0; layers <= 3; ++layers)
      for (double alpha : {0.0, 0.5}) {
        CqlConfig c;
        c.td_loss = td;
        c.alpha = alpha;
        c.hidden_units = 24;
        c.hidden_layers = layers;
        DiscreteCql cql(c, 11, 3 + static_cast<std::uint64_t>(layers));
        auto& m = cql.impl();
        {
          torch::NoGradGuard no_grad;
          m.online_buffer.mul_(3.0);  // wider Q spreads: TD errors on both sides of the Huber band
          m.target_buffer.add_(torch::randn_like(m.target_buffer));  // a target unlike the online net
        }
        CqlBatch b = random_batch(40, 11, 50 + static_cast<std::uint64_t>(layers));
        b.bootstrap = (torch::rand({40}) > 0.3).to(torch::kFloat);
        {  // Double DQN: the online net's choice at s' differs from the target's on some rows
          torch::NoGradGuard no_grad;
          const torch::Tensor chosen = m.online->forward(b.next_states).argmax(1);
          ASSERT_GT((chosen != m.target->forward(b.next_states).argmax(1)).sum().item<int>(), 0) << what_of(td, layers);
        }
        const std::string what = what_of(td, layers) + ", alpha " + std::to_string(alpha);

        const UpdateStats hand = discrete_cql_gradient(m.online, m.target, b, c);
        const torch::Tensor hand_grad = m.grad_buffer.clone();
        m.grad_buffer.zero_();
        const CqlLoss l = discrete_cql_loss(m.online, m.target, b, c);
        l.loss.backward();
        const torch::Tensor auto_grad = m.grad_buffer.clone();

        EXPECT_NEAR(hand.loss, l.loss.item<double>(), 1e-5 * std::max(1.0, std::abs(hand.loss))) << what;
        EXPECT_NEAR(hand.td_loss, l.td_loss.item<double>(), 1e-5 * std::max(1.0, std::abs(hand.td_loss))) << what;
        EXPECT_NEAR(hand.cql_gap, l.cql_gap.item<double>(), 1e-5) << what;
        EXPECT_NEAR(hand.mean_q, l.q_data.mean().item<double>(), 1e-5 * std::max(1.0, std::abs(hand.mean_q))) << what;
        const double td_error = (l.q_data - l.target).abs().mean().item<double>();
        EXPECT_NEAR(hand.td_error, td_error, 1e-5 * std::max(1.0, td_error)) << what;
        const double scale = std::max(1.0, auto_grad.abs().max().item<double>());
        EXPECT_LE((hand_grad - auto_grad).abs().max().item<double>(), 1e-5 * scale) << what;
        EXPECT_GT(auto_grad.abs().max().item<double>(), 1e-3) << what;  // a gradient to compare
        if (std::string(td) == "huber") {
          const torch::Tensor d = (l.q_data - l.target).abs();
          EXPECT_GT((d > 1).sum().item<int>(), 0) << what;  // both branches of the Huber loss
          EXPECT_GT((d < 1).sum().item<int>(), 0) << what;
        }
      }
}

TEST(CqlGradient, OneRowBatchAndABadAction) {
  CqlConfig c;
  c.hidden_units = 8;
  DiscreteCql cql(c, 5, 2);
  auto& m = cql.impl();
  CqlBatch b = random_batch(1, 5, 9);
  discrete_cql_gradient(m.online, m.target, b, c);
  const torch::Tensor hand = m.grad_buffer.clone();
  m.grad_buffer.zero_();
  discrete_cql_loss(m.online, m.target, b, c).loss.backward();
  EXPECT_LE((hand - m.grad_buffer).abs().max().item<double>(), 1e-6);
  b.actions.fill_(27);
  EXPECT_THROW(discrete_cql_gradient(m.online, m.target, b, c), InputError);
}

// The one-pass optimizer step against libtorch's clip_grad_norm_, Adam and the Polyak
// update run one after the other: 30 steps whose gradients fall on both sides of the
// clipping norm, then 10 of gradients near 1e-8, where Adam's eps is as large as sqrt(v)
// (a misplaced eps moves a step by about lr); and the same without clipping.
TEST(CqlOptimizer, OnePassEqualsLibtorchClipAdamAndPolyak) {
  for (const double clip : {60.0, 0.0}) {
    torch::manual_seed(11);
    const std::int64_t n = 5000;
    OptimizerStep o;
    o.learning_rate = 1e-2;
    o.grad_clip_norm = clip;
    o.tau = 0.05;
    torch::Tensor p = torch::randn({n}), t = torch::randn({n}), g = torch::zeros({n});
    const torch::Tensor p0 = p.clone(), t0 = t.clone();
    AdamState adam{torch::zeros({n}), torch::zeros({n}), 0};
    torch::Tensor ref_p = p.clone().set_requires_grad(true), ref_t = t.clone();
    torch::optim::Adam ref_adam(std::vector<torch::Tensor>{ref_p}, torch::optim::AdamOptions(o.learning_rate));
    int clipped = 0;
    for (int step = 0; step < 40; ++step) {
      const double size = step >= 30 ? 1e-8 : step % 2 ? 0.5 : 2.0;  // norms about 1e-6, 35 and 141
      const torch::Tensor grad = torch::randn({n}) * size;
      clipped += clip > 0 && grad.norm().item<double>() > clip;
      g.copy_(grad);
      clip_adam_polyak(g, p, t, adam, o);
      ref_p.mutable_grad() = grad.clone();
      if (clip > 0) torch::nn::utils::clip_grad_norm_(ref_p, clip);
      ref_adam.step();
      {
        torch::NoGradGuard no_grad;
        ref_t.mul_(1.0 - o.tau).add_(ref_p, o.tau);
      }
      ASSERT_LE((p - ref_p.detach()).abs().max().item<double>(), 1e-6) << "clip " << clip << ", step " << step;
      ASSERT_LE((t - ref_t).abs().max().item<double>(), 1e-6) << "clip " << clip << ", step " << step;
    }
    EXPECT_EQ(adam.step, 40);
    EXPECT_EQ(clipped, clip > 0 ? 15 : 0);
    EXPECT_GT((p - p0).abs().max().item<double>(), 0.1);  // the steps moved the parameters
    EXPECT_GT((t - t0).abs().max().item<double>(), 0.05);
  }
}

// ---- a chain MDP ------------------------------------------------------------------------
// States 0..4 (one-hot), 4 terminal; action 26 moves right, action 0 left, all others
// stay. Reward 1 on entering state 4, else 0. gamma 0.9: Q*(s, right) = 0.9^(3 - s).
constexpr int kStates = 5, kRight = 26, kLeft = 0, kUnseen = 13;

struct Chain {
  std::vector<float> s, s2, r, m;
  std::vector<std::int64_t> a;
  std::size_t size() const { return a.size(); }
};

Chain chain_dataset(bool skip_unseen) {
  Chain d;
  for (int rep = 0; rep < 4; ++rep)
    for (int st = 0; st < kStates - 1; ++st)
      for (int act = 0; act < kActionCount; ++act) {
        if (skip_unseen && act == kUnseen) continue;
        const int nx = act == kRight ? st + 1 : act == kLeft ? std::max(0, st - 1) : st;
        for (int k = 0; k < kStates; ++k) {
          d.s.push_back(k == st ? 1.f : 0.f);
          d.s2.push_back(k == nx ? 1.f : 0.f);
        }
        d.a.push_back(act);
        d.r.push_back(nx == kStates - 1 ? 1.f : 0.f);
        d.m.push_back(nx == kStates - 1 ? 0.f : 1.f);
      }
  return d;
}

/// Trains on uniform minibatches of `d`; returns the Q-values of states 0..3 (4 x 27).
std::vector<float> train_chain(const Chain& d, double alpha, int steps, bool optimistic_unseen) {
  CqlConfig c;
  c.alpha = alpha;
  c.gamma = 0.9;
  c.learning_rate = 1e-3;
  c.hidden_units = 32;
  c.batch_size = 64;
  c.tau = 0.05;
  DiscreteCql cql(c, kStates, 7);
  if (optimistic_unseen) {  // an untrained action that starts high, as an unlucky init would
    torch::NoGradGuard no_grad;
    cql.impl().online->out->bias[kUnseen].fill_(5.0);
    cql.impl().target->out->bias[kUnseen].fill_(5.0);
  }
  encoders::Rng rng(3);
  const std::size_t B = 64;
  std::vector<float> s(B * kStates), s2(B * kStates), r(B), m(B);
  std::vector<std::int64_t> a(B);
  for (int step = 0; step < steps; ++step) {
    for (std::size_t k = 0; k < B; ++k) {
      const std::size_t i = rng.below(d.size());
      std::copy_n(d.s.data() + i * kStates, kStates, s.data() + k * kStates);
      std::copy_n(d.s2.data() + i * kStates, kStates, s2.data() + k * kStates);
      a[k] = d.a[i];
      r[k] = d.r[i];
      m[k] = d.m[i];
    }
    cql.update({s.data(), a.data(), r.data(), s2.data(), m.data(), B});
  }
  std::vector<float> states(4 * kStates, 0.f), q(4 * kActionCount);
  for (int st = 0; st < 4; ++st) states[st * kStates + st] = 1.f;
  cql.q_values(states.data(), 4, q.data());
  return q;
}

TEST(CqlChain, FullCoverageGivesTheOptimalGreedyPolicy) {
  const auto q = train_chain(chain_dataset(false), 0.5, 3000, false);
  for (int st = 0; st < 4; ++st) {
    const float* row = q.data() + st * kActionCount;
    const int best = static_cast<int>(std::max_element(row, row + kActionCount) - row);
    EXPECT_EQ(best, kRight) << "state " << st;
  }
}

TEST(CqlChain, UnseenActionStaysBelowSeenWhilePlainDqnOverestimatesIt) {
  const Chain d = chain_dataset(true);
  const auto cql = train_chain(d, 0.5, 3000, true);
  const auto dqn = train_chain(d, 0.0, 3000, true);
  for (int st = 0; st < 4; ++st) {
    const float* c = cql.data() + st * kActionCount;
    const float* p = dqn.data() + st * kActionCount;
    float min_seen = 1e30f;
    for (int a = 0; a < kActionCount; ++a)
      if (a != kUnseen) min_seen = std::min(min_seen, c[a]);
    EXPECT_LT(c[kUnseen], min_seen) << "CQL, state " << st;
    // No return exceeds 1 here: plain DQN's value of the action it never saw does.
    EXPECT_GT(p[kUnseen], 1.5f) << "DQN, state " << st;
    EXPECT_LT(c[kUnseen], 1.0f) << "CQL, state " << st;
  }
}

TEST(CqlDeterminism, SameSeedGivesIdenticalLossesForOneHundredSteps) {
  at::set_num_threads(1);
  auto run = [] {
    CqlConfig c;
    c.hidden_units = 64;
    DiscreteCql cql(c, 12, 42);
    std::vector<double> losses;
    RandomHostBatches batches(128, 12, 9);
    for (int step = 0; step < 100; ++step) losses.push_back(cql.update(batches.next()).loss);
    return losses;
  };
  const auto x = run(), y = run();
  ASSERT_EQ(x.size(), 100u);
  for (std::size_t i = 0; i < x.size(); ++i) EXPECT_EQ(x[i], y[i]) << "step " << i;
  EXPECT_NE(x.front(), x.back());
}

TEST(Lanes, RunBothJobsAndPassOnTheirExceptions) {
  for (const bool parallel : {false, true}) {
    Lanes lanes(parallel);
    EXPECT_EQ(lanes.parallel(), parallel);
    std::vector<int> order;
    int a = 0, b = 0;
    for (int i = 0; i < 2000; ++i) lanes.run([&] { ++a; }, [&] { ++b; });
    EXPECT_EQ(a, 2000);
    EXPECT_EQ(b, 2000);
    if (!parallel) {
      lanes.run([&] { order.push_back(1); }, [&] { order.push_back(2); });
      EXPECT_EQ(order, (std::vector<int>{1, 2}));
    }
    // b's exception when only b throws; a's when both do; a later run works again.
    EXPECT_THROW(lanes.run([] {}, [] { throw InputError("b"); }), InputError);
    try {
      lanes.run([] { throw RunError("a"); }, [] { throw InputError("b"); });
      ADD_FAILURE() << "no exception";
    } catch (const RunError& e) {
      EXPECT_STREQ(e.what(), "a");
    }
    lanes.run([&] { ++a; }, [&] { ++b; });
    EXPECT_EQ(a + b, 4002);
    // A run() from inside a job runs its two jobs there, in order, instead of waiting on
    // the lane it is already using.
    std::vector<int> nested;
    std::mutex mu;
    auto push = [&](int v) {
      const std::lock_guard<std::mutex> lock(mu);
      nested.push_back(v);
    };
    lanes.run([&] { lanes.run([&] { push(1); }, [&] { push(2); }); },
              [&] { lanes.run([&] { push(3); }, [&] { push(4); }); });
    std::sort(nested.begin(), nested.end());
    EXPECT_EQ(nested, (std::vector<int>{1, 2, 3, 4}));
  }
}

TEST(Lanes, TheWorkerRunsUnderTheCallersAutogradAndFloatingPointModes) {
  Lanes lanes(true);
  for (const bool grad : {false, true}) {
    const c10::AutoGradMode mode(grad);
    bool seen = !grad;
    lanes.run([] {}, [&] { seen = c10::GradMode::is_enabled(); });
    EXPECT_EQ(seen, grad);
  }
#if defined(__x86_64__)
  const unsigned saved = _mm_getcsr();
  for (const unsigned mode : {saved | 0x8040u, saved & ~0x8040u}) {  // FTZ and DAZ on, off
    _mm_setcsr(mode);
    unsigned seen = 0;
    lanes.run([] {}, [&] { seen = _mm_getcsr(); });
    EXPECT_EQ(seen & 0xffc0u, mode & 0xffc0u);  // control bits (the low six are flags)
  }
  _mm_setcsr(saved);
#endif
}

// Two lanes share each step's products, every product a one-thread BLAS call of the same
// shape as on one lane: the networks and Adam's moments stay bit for bit those of one lane.
TEST(CqlLanes, TwoLanesGiveTheBitsOfOne) {
  at::set_num_threads(1);
  const BlasThreadsScope blas(1);
#if defined(__x86_64__)
  const unsigned csr = _mm_getcsr();
#endif
  for (const int layers : {0, 2, 1}) {
    // The last case sets flush-to-zero and denormals-are-zero on the caller after the
    // worker started and feeds states small enough (1e-38) for denormal products: the
    // worker must take the caller's mode at each hand-off.
    const bool flush = layers == 1;
#if !defined(__x86_64__)
    if (flush) continue;
#endif
    const double scale = flush ? 1e-38 : 1.0;
    for (const std::size_t B : {std::size_t{128}, std::size_t{7}}) {
      CqlConfig c;
      c.hidden_units = layers == 2 ? 256 : 64;
      c.hidden_layers = layers;
      c.grad_clip_norm = B == 7 ? 0.01 : 10.0;  // clipping at every step, and (mostly) not
      c.batch_size = static_cast<int>(B);
      const std::size_t dim = 300;
      DiscreteCql one(c, dim, 5, 1), two(c, dim, 5, 2);
      ASSERT_FALSE(one.impl().lanes->parallel());
      ASSERT_TRUE(two.impl().lanes->parallel());
      RandomHostBatches batches(B, dim, 11);
#if defined(__x86_64__)
      if (flush) _mm_setcsr(csr | 0x8040u);
#endif
      for (int step = 0; step < 30; ++step) {
        const HostBatch h = batches.next(scale);
        const UpdateStats x = one.update(h), y = two.update(h);
        ASSERT_EQ(x.loss, y.loss) << "layers " << layers << ", B " << B << ", step " << step;
        ASSERT_EQ(x.td_error, y.td_error);
      }
#if defined(__x86_64__)
      _mm_setcsr(csr);
#endif
      // Bytes, not values: under denormals-are-zero a comparison would call denormals 0.
      auto same_bits = [](const torch::Tensor& x, const torch::Tensor& y) {
        return x.numel() == y.numel() && std::memcmp(x.data_ptr<float>(), y.data_ptr<float>(), x.numel() * sizeof(float)) == 0;
      };
      const DiscreteCql::Impl &p = one.impl(), &q = two.impl();
      EXPECT_TRUE(same_bits(p.online_buffer, q.online_buffer)) << "layers " << layers << ", B " << B;
      EXPECT_TRUE(same_bits(p.target_buffer, q.target_buffer));
      EXPECT_TRUE(same_bits(p.grad_buffer, q.grad_buffer));
      EXPECT_TRUE(same_bits(p.adam.exp_avg, q.adam.exp_avg));
      EXPECT_TRUE(same_bits(p.adam.exp_avg_sq, q.adam.exp_avg_sq));
      EXPECT_FALSE(same_bits(p.online_buffer, p.target_buffer));  // the networks did train
    }
  }
}

TEST(CqlCheckpoint, SaveAndLoadContinueIdentically) {
  CqlConfig c;
  c.hidden_units = 16;
  DiscreteCql a(c, 6, 1), b(c, 6, 2);
  RandomHostBatches batches(128, 6, 4);
  for (int i = 0; i < 5; ++i) a.update(batches.next());
  encoders::Checkpoint ck("cql", 1);
  a.save_state(ck);
  b.load_state(ck);
  EXPECT_EQ(b.steps(), 5);
  const HostBatch h = batches.next();
  const double la = a.update(h).loss;
  const double lb = b.update(h).loss;
  EXPECT_EQ(la, lb);
}

}  // namespace
}  // namespace skyrelay::rl
