// LOS throughput of the Embree scene: random pairs (<= 30 km), coverage-style LOS
// rasters, on 1 and 2 threads, and the BVH build. BM_RasterVsBareEmbree times the raster
// against its floor, measured in the same process: bare rtcOccluded1M over the same
// rays, prepared in advance in a mesh built here directly with Embree, and prints the
// ratio (raster time / bare time). Uses the real Ireland stack when its
// data folder is found (prepared through the terrain module, cached in the temp
// directory), else a synthetic 950 x 1200 grid; the choice is printed.
#include <benchmark/benchmark.h>
#include <embree3/rtcore.h>
#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/partitioner.h>
#include <oneapi/tbb/task_arena.h>
#include <pmmintrin.h>
#include <xmmintrin.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstring>
#include <limits>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <random>
#include <vector>

#include "raycast/los_scene.h"
#include "terrain/prepare.h"
#include "terrain/synthetic.h"
#include "bench_terrain.h"

namespace {

using namespace skyrelay;

/// Lough Derg, the default scenario centre (ITM), used as the raster transmitter.
constexpr Point2 kTxSite{583'200.0, 688'800.0};

using bench::bench_terrain;

/// One scene per thread count (the count is a scene option), built once.
const LosScene& scene(int threads) {
  static std::map<int, std::unique_ptr<LosScene>> scenes;
  auto& s = scenes[threads];
  if (!s) {
    LosOptions o;
    o.threads = threads;
    s = std::make_unique<LosScene>(bench_terrain(), o);
  }
  return *s;
}

/// Random terminal pairs up to 30 km apart, 1.5-120 m above the surface, in the grid.
const std::vector<Segment>& random_pairs() {
  static const std::vector<Segment> segs = [] {
    const TerrainStack& t = bench_terrain();
    const GridSpec& g = t.grid;
    std::mt19937_64 rng(42);
    std::uniform_real_distribution<double> ue(g.west_m, g.east_m()), un(g.south_m(), g.north_m);
    std::uniform_real_distribution<double> ud(0.0, 30'000.0), ua(0.0, 2 * kPi), uh(1.5, 120.0);
    std::vector<Segment> out;
    while (out.size() < (1u << 18)) {
      const double e = ue(rng), n = un(rng), d = ud(rng), a = ua(rng);
      const double e2 = e + d * std::cos(a), n2 = n + d * std::sin(a);
      if (e2 < g.west_m || e2 > g.east_m() || n2 < g.south_m() || n2 > g.north_m) continue;
      out.push_back({{e, n, t.surface_elevation_m(e, n) + uh(rng)}, {e2, n2, t.surface_elevation_m(e2, n2) + 1.5}});
    }
    return out;
  }();
  return segs;
}

/// The same pairs sorted by the Morton code of their first terminal's cell, the order a
/// caller with spatially grouped queries would hand over.
const std::vector<Segment>& sorted_pairs() {
  static const std::vector<Segment> segs = [] {
    const GridSpec& g = bench_terrain().grid;
    auto morton = [&](const Point3& p) {
      const auto c = static_cast<std::uint32_t>(std::clamp(g.col_f(p.e_m), 0.0, 65535.0));
      const auto r = static_cast<std::uint32_t>(std::clamp(g.row_f(p.n_m), 0.0, 65535.0));
      std::uint64_t m = 0;
      for (int b = 0; b < 16; ++b) m |= (std::uint64_t((c >> b) & 1) << (2 * b)) | (std::uint64_t((r >> b) & 1) << (2 * b + 1));
      return m;
    };
    std::vector<Segment> out = random_pairs();
    std::sort(out.begin(), out.end(), [&](const Segment& x, const Segment& y) { return morton(x.a) < morton(y.a); });
    return out;
  }();
  return segs;
}

void BM_RandomPairs(benchmark::State& state) {
  const LosScene& s = scene(static_cast<int>(state.range(0)));
  const auto& segs = state.range(1) ? sorted_pairs() : random_pairs();
  std::vector<std::uint8_t> out(segs.size());
  for (auto _ : state) {
    s.visible_batch(segs, out);
    benchmark::DoNotOptimize(out.data());
  }
  long vis = 0;
  for (auto v : out) vis += v;
  state.counters["visible_frac"] = static_cast<double>(vis) / out.size();
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(segs.size()));
}
BENCHMARK(BM_RandomPairs)
    ->ArgNames({"threads", "sorted"})
    ->ArgsProduct({{1, 2}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

/// Coverage-style LOS raster: UAV 120 m above Lough Derg, receivers 1.5 m above every
/// cell within the radius, k = 4/3. items = rays (cells within the radius).
void BM_RasterFill(benchmark::State& state) {
  const LosScene& s = scene(static_cast<int>(state.range(0)));
  const double radius_m = static_cast<double>(state.range(1));
  const TerrainStack& t = bench_terrain();
  const Point3 tx{kTxSite.e_m, kTxSite.n_m, t.surface_elevation_m(kTxSite.e_m, kTxSite.n_m) + 120.0};
  std::vector<std::uint8_t> out(t.grid.size());
  for (auto _ : state) {
    s.visible_raster(tx, 1.5, radius_m, out);
    benchmark::DoNotOptimize(out.data());
  }
  long rays = 0, vis = 0;
  for (auto v : out) {
    rays += v != 255;
    vis += v == 1;
  }
  state.counters["rays"] = static_cast<double>(rays);
  state.counters["visible_frac"] = static_cast<double>(vis) / rays;
  state.SetItemsProcessed(state.iterations() * rays);
}
BENCHMARK(BM_RasterFill)
    ->ArgNames({"threads", "radius_m"})
    ->ArgsProduct({{1, 2}, {30'000, 60'000}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

/// Bare Embree: the raster's mesh (same local frame, curvature, triangulation) and the
/// raster's rays (receiver -> transmitter, same tnear/tfar), prepared once, in the same
/// 4 x 4-tile order and blocks of <= 256 as LosScene::visible_raster.
class BareRaster {
 public:
  BareRaster(const TerrainStack& t, const Point3& tx, double rx_agl_m, double radius_m) {
    const GridSpec& g = t.grid;
    const double inv_2kr = 1.0 / (2.0 * kStandardK * kEarthRadius_m);
    const Point2 c0 = g.itm_from_cell(g.cols / 2, g.rows / 2);
    auto local_z = [&](double x, double y, double z) { return z - (x * x + y * y) * inv_2kr; };
    device_ = rtcNewDevice(nullptr);
    scene_ = rtcNewScene(device_);
    rtcSetSceneFlags(scene_, RTC_SCENE_FLAG_ROBUST);
    RTCGeometry geom = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                          3 * sizeof(float), g.size()));
    const std::size_t n_tri = 2 * static_cast<std::size_t>(g.cols - 1) * (g.rows - 1);
    auto* idx = static_cast<unsigned*>(
        rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), n_tri));
    for (int r = 0; r < g.rows; ++r)
      for (int c = 0; c < g.cols; ++c) {
        const Point2 p = g.itm_from_cell(c, r);
        const double x = p.e_m - c0.e_m, y = p.n_m - c0.n_m;
        float* q = v + 3 * g.index(c, r);
        q[0] = static_cast<float>(x);
        q[1] = static_cast<float>(y);
        q[2] = static_cast<float>(local_z(x, y, t.elevation_at(c, r)));
        if (c + 1 < g.cols && r + 1 < g.rows) {
          unsigned* k = idx + 6 * (static_cast<std::size_t>(r) * (g.cols - 1) + c);
          const auto v00 = static_cast<unsigned>(g.index(c, r)), v10 = static_cast<unsigned>(g.index(c + 1, r));
          const auto v01 = static_cast<unsigned>(g.index(c, r + 1)), v11 = static_cast<unsigned>(g.index(c + 1, r + 1));
          k[0] = v00; k[1] = v10; k[2] = v11;
          k[3] = v00; k[4] = v11; k[5] = v01;
        }
      }
    rtcCommitGeometry(geom);
    rtcAttachGeometry(scene_, geom);
    rtcReleaseGeometry(geom);
    rtcCommitScene(scene_);

    // The raster's rays, tile by tile, 16 tiles (<= 256 rays) per block.
    const double ax = tx.e_m - c0.e_m, ay = tx.n_m - c0.n_m, az = local_z(ax, ay, tx.z_m);
    const double cf = g.col_f(tx.e_m) - 0.5, rf = g.row_f(tx.n_m) - 0.5, rad = radius_m / g.cell_m;
    const int c_lo = static_cast<int>(std::clamp(std::floor(cf - rad), 0.0, g.cols - 1.0));
    const int c_hi = static_cast<int>(std::clamp(std::ceil(cf + rad), 0.0, g.cols - 1.0));
    const int r_lo = static_cast<int>(std::clamp(std::floor(rf - rad), 0.0, g.rows - 1.0));
    const int r_hi = static_cast<int>(std::clamp(std::ceil(rf + rad), 0.0, g.rows - 1.0));
    const int tiles_x = (c_hi - c_lo) / 4 + 1, n_tiles = tiles_x * ((r_hi - r_lo) / 4 + 1);
    const double eps = LosOptions{}.end_epsilon_m;
    for (int tile = 0; tile < n_tiles; ++tile) {
      if (tile % 16 == 0) starts_.push_back(rays_.size());
      const int tc0 = c_lo + (tile % tiles_x) * 4, tr0 = r_lo + (tile / tiles_x) * 4;
      for (int r = tr0; r <= std::min(tr0 + 3, r_hi); ++r)
        for (int c = tc0; c <= std::min(tc0 + 3, c_hi); ++c) {
          const Point2 p = g.itm_from_cell(c, r);
          const double de = p.e_m - tx.e_m, dn = p.n_m - tx.n_m;
          if (de * de + dn * dn > radius_m * radius_m) continue;
          const double bx = p.e_m - c0.e_m, by = p.n_m - c0.n_m;
          const double bz = local_z(bx, by, t.elevation_at(c, r) + rx_agl_m);
          const double dx = ax - bx, dy = ay - by, dz = az - bz;
          const double len = std::sqrt(dx * dx + dy * dy + dz * dz);
          RTCRay ray{};
          ray.org_x = static_cast<float>(bx);
          ray.org_y = static_cast<float>(by);
          ray.org_z = static_cast<float>(bz);
          ray.dir_x = static_cast<float>(dx);
          ray.dir_y = static_cast<float>(dy);
          ray.dir_z = static_cast<float>(dz);
          ray.tnear = static_cast<float>(eps / len);
          ray.tfar = static_cast<float>(1.0 - eps / len);
          ray.mask = 0xFFFFFFFFu;
          rays_.push_back(ray);
          cells_.push_back(g.index(c, r));
        }
    }
    starts_.push_back(rays_.size());
  }
  ~BareRaster() {
    rtcReleaseScene(scene_);
    rtcReleaseDevice(device_);
  }
  BareRaster(const BareRaster&) = delete;
  BareRaster& operator=(const BareRaster&) = delete;

  [[nodiscard]] std::size_t rays() const { return rays_.size(); }

  /// Traces every block (copy of the prepared rays, rtcOccluded1M, one byte out per
  /// ray) on `arena`'s threads, FTZ/DAZ set per task; out[cell] = 1 visible, 0 blocked.
  void trace(tbb::task_arena& arena, std::vector<std::uint8_t>& out) const {
    const auto n_blocks = static_cast<int>(starts_.size() - 1);
    arena.execute([&] {
      tbb::parallel_for(
          tbb::blocked_range<int>(0, n_blocks, 1),
          [&](const tbb::blocked_range<int>& blocks) {
            const unsigned saved = _mm_getcsr();
            _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
            _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
            alignas(64) std::array<RTCRay, 256> buf;
            for (int b = blocks.begin(); b != blocks.end(); ++b) {
              const std::size_t i0 = starts_[b];
              const auto m = static_cast<unsigned>(starts_[b + 1] - i0);
              std::memcpy(buf.data(), rays_.data() + i0, m * sizeof(RTCRay));
              RTCIntersectContext ctx;
              rtcInitIntersectContext(&ctx);
              rtcOccluded1M(scene_, &ctx, buf.data(), m, sizeof(RTCRay));
              for (unsigned j = 0; j < m; ++j)
                out[cells_[i0 + j]] = buf[j].tfar == -std::numeric_limits<float>::infinity() ? 0 : 1;
            }
            _mm_setcsr(saved);
          },
          tbb::simple_partitioner());
    });
  }

 private:
  RTCDevice device_ = nullptr;
  RTCScene scene_ = nullptr;
  std::vector<RTCRay> rays_;
  std::vector<std::size_t> cells_;
  std::vector<std::size_t> starts_;
};

/// LosScene::visible_raster against bare rtcOccluded1M of the same rays, alternated in
/// each iteration; the reported time is the raster's. Counters: raster and bare M rays/s
/// and raster_over_bare = raster time / bare time (1 = no overhead over Embree);
/// mismatch = cells where the two answers differ (expected 0).
void BM_RasterVsBareEmbree(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(0));
  const double radius_m = static_cast<double>(state.range(1));
  const LosScene& s = scene(threads);
  const TerrainStack& t = bench_terrain();
  const Point3 tx{kTxSite.e_m, kTxSite.n_m, t.surface_elevation_m(kTxSite.e_m, kTxSite.n_m) + 120.0};
  const BareRaster bare(t, tx, 1.5, radius_m);
  tbb::task_arena arena(threads);
  std::vector<std::uint8_t> ours(t.grid.size()), theirs(t.grid.size(), 255);
  using clock = std::chrono::steady_clock;
  double raster_s = 0.0, bare_s = 0.0;
  for (auto _ : state) {
    const auto t0 = clock::now();
    s.visible_raster(tx, 1.5, radius_m, ours);
    const auto t1 = clock::now();
    bare.trace(arena, theirs);
    const auto t2 = clock::now();
    const double r = std::chrono::duration<double>(t1 - t0).count();
    raster_s += r;
    bare_s += std::chrono::duration<double>(t2 - t1).count();
    state.SetIterationTime(r);
  }
  long mismatch = 0;
  for (std::size_t i = 0; i < ours.size(); ++i) mismatch += ours[i] != theirs[i];
  const double rays = static_cast<double>(bare.rays()) * state.iterations();
  state.counters["rays"] = static_cast<double>(bare.rays());
  state.counters["raster_Mrays_s"] = rays / raster_s / 1e6;
  state.counters["bare_Mrays_s"] = rays / bare_s / 1e6;
  state.counters["raster_over_bare"] = raster_s / bare_s;
  state.counters["mismatch"] = static_cast<double>(mismatch);
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(bare.rays()));
}
BENCHMARK(BM_RasterVsBareEmbree)
    ->ArgNames({"threads", "radius_m"})
    ->ArgsProduct({{1, 2}, {60'000}})
    ->Unit(benchmark::kMillisecond)
    ->UseManualTime();

void BM_BuildBvh(benchmark::State& state) {
  const TerrainStack& t = bench_terrain();
  double build_s = 0.0;
  for (auto _ : state) {
    LosScene s(t);
    build_s = s.build_seconds();
    benchmark::DoNotOptimize(&s);
  }
  state.counters["build_s"] = build_s;
  state.counters["triangles"] = 2.0 * (t.grid.cols - 1) * (t.grid.rows - 1);
}
BENCHMARK(BM_BuildBvh)->Unit(benchmark::kMillisecond)->Iterations(3)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
