// Training throughput of the learning module (docs/learning.md, "Measured figures"):
//   BM_CqlStep/<dim>/<lanes> discrete CQL steps/s (batch 128, Q-network 256-256, Adam,
//                          Polyak), states gathered from a float16 table of 4096 rows and
//                          converted per batch, as in training; dim 5136 (raw) and 64
//                          (latent); lanes 2: training's set-up (rl::cql_lanes: two lanes,
//                          BLAS at 1 thread), lanes 1: one lane on every BLAS thread
//                          configure_compute set (the peer: what the BLAS's own threads give)
//   BM_CqlStepProducts/<dim> the step's matrix products alone on training's two lanes: a
//                          bound on BM_CqlStep's rate, GFLOP/s of the BLAS at these shapes
//   BM_CqlGradient/<dim>/<autograd> the step's gradient alone: hand-derived (training's, on
//                          training's lanes) and libtorch autograd of the loss, same network
//                          and batch
//   BM_EncoderEpoch/<kind> one AE / VAE epoch over 2048 observations of 5136 values
//                          (batch 256); docs extrapolate to 320k rows
//   BM_Encode/<kind>       encoding throughput, rows/s
// Rates are wall-clock: the BLAS threads do part of the work, outside this thread's CPU time.
// The same CQL loop in PyTorch: benchmarks/cql_vs_pytorch.py (run both: cql_vs_pytorch.sh).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

#include "encoders/encoder.h"
#include "encoders/random.h"
#include "rl/compute.h"
#include "rl/cql.h"
#include "rl/cql_impl.h"
#include "rl/lanes.h"

namespace {
using namespace skyrelay;

encoders::HalfMatrix random_table(std::size_t rows, std::size_t dim, std::uint64_t seed) {
  encoders::Rng rng(seed);
  std::vector<float> x(rows * dim);
  for (auto& v : x) v = static_cast<float>(rng.normal());
  encoders::HalfMatrix m{rows, dim, std::vector<std::uint16_t>(x.size())};
  encoders::floats_to_halves(x.data(), x.size(), m.bits.data());
  return m;
}

/// OpenBLAS threads configure_compute set (main), the BLAS's own parallelism for the peers.
int g_blas_threads = 1;

/// Batches of B = 128 transitions drawn as training draws them: random rows of a float16
/// table of 4096, each with its next row, converted per batch; random actions and rewards.
struct BenchBatches {
  static constexpr std::size_t B = 128;
  explicit BenchBatches(std::size_t dim) : table(random_table(4096, dim, 1)), s(B * dim), s2(B * dim) {}
  void draw() {
    for (std::size_t k = 0; k < B; ++k) {
      i1[k] = rng.below(4095);
      i2[k] = i1[k] + 1;
      a[k] = static_cast<std::int64_t>(rng.below(27));
      r[k] = static_cast<float>(rng.uniform());
    }
    table.gather(i1.data(), B, s.data());
    table.gather(i2.data(), B, s2.data());
  }
  [[nodiscard]] rl::HostBatch host() const { return {s.data(), a.data(), r.data(), s2.data(), m.data(), B}; }

  encoders::HalfMatrix table;
  encoders::Rng rng{2};
  std::vector<std::size_t> i1 = std::vector<std::size_t>(B), i2 = std::vector<std::size_t>(B);
  std::vector<float> s, s2, r = std::vector<float>(B), m = std::vector<float>(B, 1.f);
  std::vector<std::int64_t> a = std::vector<std::int64_t>(B);
};

void BM_CqlStep(benchmark::State& state) {
  const auto dim = static_cast<std::size_t>(state.range(0));
  const int lanes = static_cast<int>(state.range(1));
  BenchBatches batches(dim);
  // Process-wide: both lanes' products run on one BLAS thread each.
  const int blas_threads = lanes >= 2 ? 1 : g_blas_threads;
  const rl::BlasThreadsScope blas(blas_threads);
  rl::DiscreteCql cql(rl::CqlConfig{}, dim, 1, lanes);
  for (auto _ : state) {
    batches.draw();
    benchmark::DoNotOptimize(cql.update(batches.host()));
  }
  state.SetItemsProcessed(state.iterations());
  state.SetLabel(std::to_string(lanes) + " lane(s), BLAS threads " + std::to_string(blas_threads));
}
BENCHMARK(BM_CqlStep)
    ->ArgsProduct({{5136, 64}, {2, 1}})
    ->ArgNames({"dim", "lanes"})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(5.0)
    ->UseRealTime();

// The step's matrix products alone: the shapes and the lane split of
// discrete_cql_gradient (forward: the online network on s on one lane and on s' on the
// other, the target on half of s' on each; backward: dz W beside dW = dz^T h at each layer,
// the first layer's dW split by rows), each a one-thread BLAS call into buffers allocated
// once, with nothing else of the step (float16 conversion, ReLU, softmax, Adam, Polyak).
// Its rate bounds BM_CqlStep's on training's set-up; the step's time over this one's is
// the share of the step that the products take.
void BM_CqlStepProducts(benchmark::State& state) {
  const auto dim = static_cast<std::int64_t>(state.range(0));
  constexpr std::int64_t B = BenchBatches::B;
  const rl::CqlConfig c;
  const rl::BlasThreadsScope blas(1);
  rl::Lanes lanes(true);
  std::vector<std::int64_t> width{dim};
  for (int k = 0; k < c.hidden_layers; ++k) width.push_back(c.hidden_units);
  width.push_back(rl::kActionCount);
  const std::size_t L = width.size() - 1;  // Linear layers
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> w, wt, bias, grad, h(L), h2(L), ht(L), dz(L + 1);
  for (std::size_t k = 0; k < L; ++k) {
    w.push_back(torch::randn({width[k + 1], width[k]}) * 0.01);
    wt.push_back(torch::randn({width[k + 1], width[k]}) * 0.01);
    bias.push_back(torch::zeros({width[k + 1]}));
    grad.push_back(torch::empty({width[k + 1], width[k]}));
    h[k] = torch::empty({B, width[k + 1]});
    h2[k] = torch::empty({B, width[k + 1]});
    ht[k] = torch::empty({B, width[k + 1]});
    dz[k + 1] = torch::randn({B, width[k + 1]});
  }
  const torch::Tensor s = torch::randn({B, dim}), s2 = torch::randn({B, dim});
  auto forward = [&](const std::vector<torch::Tensor>& ws, const torch::Tensor& x, std::vector<torch::Tensor>& out,
                     std::int64_t from, std::int64_t rows) {
    torch::Tensor in = x.narrow(0, from, rows);
    for (std::size_t k = 0; k < L; ++k) {
      torch::Tensor o = out[k].narrow(0, from, rows);
      torch::addmm_out(o, bias[k], in, ws[k].t());
      in = o;
    }
  };
  const std::int64_t half = B / 2, top = width[1] / 2;
  for (auto _ : state) {
    rl::run_on(
        &lanes, [&] {
          forward(w, s, h, 0, B);
          forward(wt, s2, ht, 0, half);
        },
        [&] {
          forward(w, s2, h2, 0, B);
          forward(wt, s2, ht, half, B - half);
        });
    for (std::size_t k = L; k-- > 1;)
      rl::run_on(
          &lanes, [&] { torch::mm_out(dz[k], dz[k + 1], w[k]); },
          [&] { torch::mm_out(grad[k], dz[k + 1].t(), h[k - 1]); });
    auto weight_rows = [&](std::int64_t from, std::int64_t rows) {
      torch::Tensor g = grad[0].narrow(0, from, rows);
      torch::mm_out(g, dz[1].narrow(1, from, rows).t(), s);
    };
    rl::run_on(&lanes, [&] { weight_rows(0, top); }, [&] { weight_rows(top, width[1] - top); });
    benchmark::DoNotOptimize(grad[0].data_ptr<float>());
  }
  double madds = 0;  // multiply-adds of one step: 3 forward passes, then dz W and dz^T h
  for (std::size_t k = 0; k < L; ++k)
    madds += (3.0 + (k > 0 ? 2.0 : 1.0)) * static_cast<double>(B * width[k] * width[k + 1]);
  state.SetItemsProcessed(state.iterations());
  state.counters["GFLOP/s"] = benchmark::Counter(2.0 * madds * static_cast<double>(state.iterations()) / 1e9,
                                                 benchmark::Counter::kIsRate);
  state.SetLabel("products only, 2 lanes, BLAS threads 1");
}
BENCHMARK(BM_CqlStepProducts)
    ->Arg(5136)
    ->Arg(64)
    ->ArgName("dim")
    ->Unit(benchmark::kMillisecond)
    ->MinTime(5.0)
    ->UseRealTime();

// The step's gradient alone, computed the two ways on the same network and batch: the
// hand-derived one training uses, and libtorch's autograd of the loss's definition.
void BM_CqlGradient(benchmark::State& state) {
  const auto dim = static_cast<std::size_t>(state.range(0));
  const bool autograd = state.range(1) != 0;
  BenchBatches batches(dim);
  batches.draw();
  // Each at its best: the hand-derived gradient on training's lanes, autograd on every
  // BLAS thread.
  const int lanes = autograd ? 1 : rl::cql_lanes();
  const int blas_threads = autograd ? g_blas_threads : 1;
  const rl::BlasThreadsScope blas(blas_threads);
  rl::DiscreteCql cql(rl::CqlConfig{}, dim, 1, lanes);
  rl::DiscreteCql::Impl& m = cql.impl();
  const rl::CqlBatch batch = rl::batch_tensors(batches.host(), dim);
  for (auto _ : state) {
    if (autograd) {
      m.grad_buffer.zero_();
      const rl::CqlLoss l = rl::discrete_cql_loss(m.online, m.target, batch, m.config);
      l.loss.backward();
      benchmark::DoNotOptimize(l.loss.item<double>());
    } else {
      benchmark::DoNotOptimize(rl::discrete_cql_gradient(m.online, m.target, batch, m.config, m.lanes.get()));
    }
  }
  state.SetItemsProcessed(state.iterations());
  state.SetLabel(std::string(autograd ? "autograd, " : "hand-derived, ") + std::to_string(lanes) +
                 " lane(s), BLAS threads " + std::to_string(blas_threads));
}
BENCHMARK(BM_CqlGradient)
    ->ArgsProduct({{5136, 64}, {0, 1}})
    ->ArgNames({"dim", "autograd"})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(3.0)
    ->UseRealTime();

void BM_EncoderEpoch(benchmark::State& state) {
  const encoders::HalfMatrix table = random_table(2048, 5136, 3);
  encoders::EncoderConfig c;
  c.repr = state.range(0) ? "vae" : "ae";
  c.epochs = 1;
  for (auto _ : state) {
    auto e = encoders::make_encoder(c, 5136, 1);
    benchmark::DoNotOptimize(e->fit(table));
  }
  state.SetItemsProcessed(state.iterations() * 2048);
  state.SetLabel(c.repr + ", 2048 rows per epoch");
}
BENCHMARK(BM_EncoderEpoch)->Arg(0)->Arg(1)->Unit(benchmark::kSecond)->MinTime(1.0)->UseRealTime();

void BM_Encode(benchmark::State& state) {
  const encoders::HalfMatrix table = random_table(2048, 5136, 4);
  const char* kinds[] = {"raw", "pca", "ae", "vae"};
  encoders::EncoderConfig c;
  c.repr = kinds[state.range(0)];
  c.epochs = 1;
  c.pca_sample_rows = 2048;
  auto e = encoders::make_encoder(c, 5136, 1);
  e->fit(table);
  for (auto _ : state) benchmark::DoNotOptimize(encoders::encode_all(*e, table));
  state.SetItemsProcessed(state.iterations() * 2048);
  state.SetLabel(c.repr);
}
BENCHMARK(BM_Encode)->DenseRange(0, 3)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

// Besides Google Benchmark's flags: --threads=N, as the CLI's --threads (default 0, automatic).
int main(int argc, char** argv) {
  rl::tune_malloc();
  benchmark::Initialize(&argc, argv);
  int threads = 0;
  for (int i = 1; i < argc; ++i)
    if (std::string_view(argv[i]).starts_with("--threads=")) threads = std::atoi(argv[i] + 10);
  const rl::ComputeSetup setup = rl::configure_compute(threads);
  g_blas_threads = std::max(1, setup.blas_threads);
  benchmark::AddCustomContext("compute", rl::describe(setup));
  for (const auto& w : setup.warnings) benchmark::AddCustomContext("warning", w);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
