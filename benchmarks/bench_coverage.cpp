// Coverage raster timing: LOS only (LosScene::visible_raster) and the full RSSI raster
// (compute_coverage) per obstruction model, on the seeded synthetic terrain or, when
// $SKYRELAY_BENCH_TERRAIN names a terrain stack GeoTIFF, on that stack.
// Args: radius in km. Reported time is per raster (ms); "cells" is the receivers per raster.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <memory>

#include "coverage/coverage.h"
#include "raycast/los_scene.h"
#include "terrain/synthetic.h"
#include "terrain/terrain_stack.h"

namespace skyrelay {
namespace {

const TerrainStack& bench_terrain() {
  static const TerrainStack t = [] {
    if (const char* p = std::getenv("SKYRELAY_BENCH_TERRAIN")) return load_terrain_stack(p);
    SyntheticTerrainOptions o;
    o.cols = 700;
    o.rows = 700;
    return make_synthetic_terrain(o);
  }();
  return t;
}

const LosScene& bench_scene() {
  static const LosScene scene(bench_terrain(), LosOptions{});
  return scene;
}

CoverageOptions bench_options(double radius_km) {
  CoverageOptions o;
  o.tx_itm = bench_terrain().grid.centre();
  o.tx_agl_m = 120.0;
  o.radius_m = radius_km * 1000.0;
  return o;
}

void BM_CoverageLosOnly(benchmark::State& state) {
  const LosScene& scene = bench_scene();
  const CoverageOptions o = bench_options(static_cast<double>(state.range(0)));
  const TerrainStack& t = bench_terrain();
  const Point3 tx{o.tx_itm.e_m, o.tx_itm.n_m, t.surface_elevation_m(o.tx_itm.e_m, o.tx_itm.n_m) + o.tx_agl_m};
  std::vector<std::uint8_t> los(t.grid.size());
  std::size_t cells = 0;
  for (auto _ : state) {
    scene.visible_raster(tx, o.rx_agl_m, o.radius_m, los);
    benchmark::DoNotOptimize(los.data());
  }
  for (auto v : los) cells += v != 255;
  state.counters["cells"] = static_cast<double>(cells);
  state.counters["rays/s"] = benchmark::Counter(static_cast<double>(cells), benchmark::Counter::kIsIterationInvariantRate);
}

void BM_CoverageRssi(benchmark::State& state, ObstructionModel model, bool diffraction_on_los) {
  const LinkEvaluator links(bench_scene(), LinkModel{.model = model, .diffraction_on_los = diffraction_on_los});
  const CoverageOptions o = bench_options(static_cast<double>(state.range(0)));
  std::size_t cells = 0, blocked = 0;
  for (auto _ : state) {
    CoverageRaster cov = compute_coverage(links, o);
    benchmark::DoNotOptimize(cov.rssi_dbm.data());
    if (cells == 0)
      for (auto v : cov.los) cells += v != 255, blocked += v == 0;
  }
  state.counters["cells"] = static_cast<double>(cells);
  state.counters["nlos_share"] = cells ? static_cast<double>(blocked) / static_cast<double>(cells) : 0.0;
}

BENCHMARK(BM_CoverageLosOnly)->Arg(30)->Arg(60)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_CoverageRssi, knife_edge, ObstructionModel::kKnifeEdge, true)
    ->Arg(30)->Arg(60)->Unit(benchmark::kMillisecond)->UseRealTime();
// The exact profile alone: LOS paths get no J(nu), so only NLOS cells need a profile.
BENCHMARK_CAPTURE(BM_CoverageRssi, knife_edge_los_paths_0db, ObstructionModel::kKnifeEdge, false)
    ->Arg(30)->Arg(60)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_CoverageRssi, deygout, ObstructionModel::kDeygout, true)
    ->Arg(30)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_CoverageRssi, constant, ObstructionModel::kConstant, true)
    ->Arg(30)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace skyrelay

BENCHMARK_MAIN();
