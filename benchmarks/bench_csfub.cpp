// CS-FUB speed: precompute of the default scenario's grid (10,800 candidates), the cached
// per-step bound, and the exact (fresh rays) per-step bound. Uses the real terrain when
// the Ireland data is found, else a synthetic stack of the same size.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <filesystem>
#include <memory>

#include "relay/csfub.h"
#include "relay/mobility.h"
#include "relay/scenario.h"
#include "relay/simulator.h"
#include "terrain/synthetic.h"

namespace {
using namespace skyrelay;

struct Setup {
  std::unique_ptr<RelayWorld> world;
  std::unique_ptr<CsfubCache> cache;
  UserTrajectories users;
  std::string terrain_kind;
};

Setup& setup() {
  static Setup s = [] {
    Setup out;
    Scenario sc;
    try {
      sc = load_scenario(find_scenario_file(kDefaultScenarioName));
      TerrainStack t = resolve_scenario_terrain(sc);
      out.world = std::make_unique<RelayWorld>(sc, std::move(t));
      out.terrain_kind = "real";
    } catch (const std::exception& e) {
      std::fprintf(stderr, "real terrain unavailable (%s): using a synthetic stack\n", e.what());
      SyntheticTerrainOptions o;
      o.cols = 70;
      o.rows = 70;
      TerrainStack t = make_synthetic_terrain(o);
      sc = Scenario{};
      sc.region.centre_e_m = t.grid.centre().e_m;
      sc.region.centre_n_m = t.grid.centre().n_m;
      sc.bs.e_m = sc.region.centre_e_m + 100;
      sc.bs.n_m = sc.region.centre_n_m + 100;
      out.world = std::make_unique<RelayWorld>(sc, std::move(t));
      out.terrain_kind = "synthetic";
    }
    out.cache = std::make_unique<CsfubCache>(CsfubCache::compute(*out.world));
    out.users = generate_user_trajectories(out.world->scenario(), out.world->terrain(), 1);
    return out;
  }();
  return s;
}

void BM_Precompute(benchmark::State& state) {
  Setup& s = setup();
  for (auto _ : state) {
    CsfubCache c = CsfubCache::compute(*s.world);
    benchmark::DoNotOptimize(c.backhaul_bits());
  }
  state.counters["candidates"] = static_cast<double>(s.cache->grid().size());
  state.SetLabel(s.terrain_kind + " terrain");
}
BENCHMARK(BM_Precompute)->Unit(benchmark::kMillisecond)->Iterations(3)->UseRealTime();

void BM_CachedStep(benchmark::State& state) {
  Setup& s = setup();
  const CachedCsfub cached(*s.world, *s.cache);
  int t = 0;
  for (auto _ : state) {
    const std::span<const Point3> u(s.users.positions.data() + static_cast<std::size_t>(t) * s.users.users,
                                    static_cast<std::size_t>(s.users.users));
    benchmark::DoNotOptimize(cached.evaluate(u));
    t = (t + 1) % s.users.steps;
  }
  state.SetLabel(s.terrain_kind + " terrain");
}
BENCHMARK(BM_CachedStep)->Unit(benchmark::kNanosecond);

void BM_ExactStep(benchmark::State& state) {
  Setup& s = setup();
  static const ExactCsfub exact(*s.world);
  int t = 0;
  for (auto _ : state) {
    const std::span<const Point3> u(s.users.positions.data() + static_cast<std::size_t>(t) * s.users.users,
                                    static_cast<std::size_t>(s.users.users));
    benchmark::DoNotOptimize(exact.evaluate(u));
    t = (t + 7) % s.users.steps;
  }
  state.SetLabel(s.terrain_kind + " terrain");
}
BENCHMARK(BM_ExactStep)->Unit(benchmark::kMicrosecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
