// LosScene: Embree heightfield mesh with Earth curvature, single and batched LOS queries.
//
// Frame. Local tangent frame centred on the vertex (cols/2, rows/2), the cell centre nearest
// the grid centre: x = e - e0, y = n - n0, z = z_m - r^2/(2kR), r = hypot(x, y). With
// integer (or dyadic) cell sizes every vertex's x/y is exactly representable in float32,
// and so is the horizontal part of every ray between two cell centres.
//
// Surface. Vertices at cell centres; quad (c,r),(c+1,r),(c,r+1),(c+1,r+1) is split along
// its NW-SE diagonal (c,r)-(c+1,r+1), the surface TerrainStack::surface_elevation_m
// documents. The mesh covers the hull of the cell centres only: a segment, or the part of
// it, outside that hull meets no terrain.
//
// Rays. Unnormalised: org = a, dir = b - a, t in [eps/|ab|, 1 - eps/|ab|] (raster rays
// run from the receiver to the transmitter). Occluded iff Embree sets tfar to -inf.
// Every traversal runs with flush-to-zero and denormals-are-zero set (FpModeGuard), in
// the calling thread and in each TBB task.
#include "raycast/los_scene.h"

#include <embree3/rtcore.h>
#include <pmmintrin.h>
#include <xmmintrin.h>

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/partitioner.h>
#include <oneapi/tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "core/error.h"
#include "core/parallel.h"
#include "raycast/embree_check.h"
#include "raycast/horizon_sweep.h"

namespace skyrelay {
namespace {

using raycast_detail::EmbreeErrorCheck;
using raycast_detail::rtc_error_name;

/// Rays handed to one rtcOccluded1M call.
constexpr unsigned kRayBlock = 256;
/// Receiver tile edge (cells) for the LOS raster.
constexpr int kTile = 4;
/// Receiver tiles per raster work chunk: one full rtcOccluded1M block.
constexpr int kTilesPerChunk = static_cast<int>(kRayBlock) / (kTile * kTile);
static_assert(kTilesPerChunk * kTile * kTile == static_cast<int>(kRayBlock));

/// Sets flush-to-zero and denormals-are-zero for the current thread and restores the
/// caller's MXCSR on exit (so a calling thread that joins a TBB loop keeps its mode).
class FpModeGuard {
 public:
  FpModeGuard() : saved_(_mm_getcsr()) {
    _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
    _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
  }
  ~FpModeGuard() { _mm_setcsr(saved_); }
  FpModeGuard(const FpModeGuard&) = delete;
  FpModeGuard& operator=(const FpModeGuard&) = delete;

 private:
  unsigned saved_;
};

struct DeviceDeleter {
  void operator()(RTCDevice d) const { rtcReleaseDevice(d); }
};
struct SceneDeleter {
  void operator()(RTCScene s) const { rtcReleaseScene(s); }
};
struct GeometryDeleter {
  void operator()(RTCGeometry g) const { rtcReleaseGeometry(g); }
};
using DevicePtr = std::unique_ptr<std::remove_pointer_t<RTCDevice>, DeviceDeleter>;
using ScenePtr = std::unique_ptr<std::remove_pointer_t<RTCScene>, SceneDeleter>;
using GeometryPtr = std::unique_ptr<std::remove_pointer_t<RTCGeometry>, GeometryDeleter>;

/// Z-order key of the grid cell holding a point (clamped to a 2^20 x 2^20 window).
std::uint64_t morton_key(const GridSpec& g, const Point3& p) {
  auto cell = [](double f) {
    return static_cast<std::uint64_t>(std::clamp(std::floor(f) + 262144.0, 0.0, 1048575.0));
  };
  auto spread = [](std::uint64_t x) {  // 20 bits -> every other bit
    x &= 0xFFFFF;
    x = (x | (x << 16)) & 0x0000FFFF0000FFFFull;
    x = (x | (x << 8)) & 0x00FF00FF00FF00FFull;
    x = (x | (x << 4)) & 0x0F0F0F0F0F0F0F0Full;
    x = (x | (x << 2)) & 0x3333333333333333ull;
    x = (x | (x << 1)) & 0x5555555555555555ull;
    return x;
  };
  return spread(cell(g.col_f(p.e_m))) | (spread(cell(g.row_f(p.n_m))) << 1);
}

bool finite3(const Point3& p) {
  return std::isfinite(p.e_m) && std::isfinite(p.n_m) && std::isfinite(p.z_m);
}

std::string point_str(const Point3& p) {
  std::ostringstream s;
  s.precision(12);
  s << "(" << p.e_m << ", " << p.n_m << ", " << p.z_m << ")";
  return s.str();
}

void check_raster_args(const GridSpec& g, const Point3& tx, double rx_agl_m, double radius_m,
                       std::span<const std::uint8_t> out) {
  if (!finite3(tx))
    throw InputError("visible_raster: non-finite transmitter " + point_str(tx));
  if (!std::isfinite(rx_agl_m))
    throw InputError("visible_raster: non-finite receiver height " + std::to_string(rx_agl_m));
  if (!(radius_m >= 0.0) || std::isnan(radius_m))
    throw InputError("visible_raster: radius must be >= 0 m (may be +inf), got " +
                     std::to_string(radius_m));
  if (out.size() != g.size())
    throw InputError("visible_raster: output has " + std::to_string(out.size()) +
                     " cells, grid has " + std::to_string(g.size()));
}

}  // namespace

struct LosScene::Impl {
  const TerrainStack* terrain = nullptr;
  LosOptions options;
  double e0_m = 0.0;  ///< frame centre easting (a cell centre near the grid centre)
  double n0_m = 0.0;  ///< frame centre northing
  double inv_2kr = 0.0;  ///< 1 / (2kR), 0 for a flat Earth
  double build_s = 0.0;
  EmbreeErrorCheck errors;  ///< per-thread, per-call Embree error state
  DevicePtr device;
  ScenePtr scene;
  mutable std::optional<tbb::task_arena> arena;  ///< only when options.threads > 0
  std::vector<float> vertex_z;  ///< the mesh's curved vertex heights (float32, as Embree has them), m
  double max_step_m = 0.0;      ///< largest height difference along a mesh edge, m
  double max_abs_z_m = 0.0;     ///< largest |vertex height|, m

  /// Curved surface height of the mesh at vertex coordinates (u, v) inside the hull.
  double surface_z(double u, double v) const {
    const GridSpec& g = terrain->grid;
    const int c = std::clamp(static_cast<int>(std::floor(u)), 0, g.cols - 2);
    const int r = std::clamp(static_cast<int>(std::floor(v)), 0, g.rows - 2);
    const double fu = u - c, fv = v - r;
    const double z00 = vertex_z[g.index(c, r)], z10 = vertex_z[g.index(c + 1, r)];
    const double z01 = vertex_z[g.index(c, r + 1)], z11 = vertex_z[g.index(c + 1, r + 1)];
    if (fu >= fv) return z00 + fu * (z10 - z00) + fv * (z11 - z10);
    return z00 + fv * (z01 - z00) + fu * (z11 - z01);
  }

  /// The raster ray from the receiver `rx_agl_m` above cell i's vertex towards the
  /// transmitter (local ax, ay, az). False if the segment is too short to test (visible).
  bool raster_ray(std::size_t i, double ax, double ay, double az, double rx_agl_m, RTCRay& ray) const {
    const TerrainStack& t = *terrain;
    const GridSpec& g = t.grid;
    const auto c = static_cast<int>(i % static_cast<std::size_t>(g.cols));
    const auto r = static_cast<int>(i / static_cast<std::size_t>(g.cols));
    const Point2 p = g.itm_from_cell(c, r);
    const double bx = p.e_m - e0_m, by = p.n_m - n0_m;
    const double bz = t.elevation_m[i] + rx_agl_m - (bx * bx + by * by) * inv_2kr;
    const double dx = bx - ax, dy = by - ay, dz = bz - az;
    const double len = std::sqrt(dx * dx + dy * dy + dz * dz);
    const double eps = options.end_epsilon_m;
    if (len <= 2.0 * eps) return false;
    // Traced from the receiver towards the transmitter: a blocked receiver is most
    // often blocked close to itself, so any-hit traversal stops sooner (about 15 %
    // faster than tx -> rx here). The segment, and so the answer, is the same.
    ray.org_x = static_cast<float>(bx);
    ray.org_y = static_cast<float>(by);
    ray.org_z = static_cast<float>(bz);
    ray.dir_x = static_cast<float>(-dx);
    ray.dir_y = static_cast<float>(-dy);
    ray.dir_z = static_cast<float>(-dz);
    ray.tnear = static_cast<float>(eps / len);
    ray.tfar = static_cast<float>(1.0 - eps / len);
    ray.time = 0.0f;
    ray.mask = 0xFFFFFFFFu;
    ray.id = 0;
    ray.flags = 0;
    return true;
  }

  /// A terminal (CRS, z AMSL) in the local curved frame, in double.
  void local(const Point3& p, double& x, double& y, double& z) const {
    x = p.e_m - e0_m;
    y = p.n_m - n0_m;
    z = p.z_m - (x * x + y * y) * inv_2kr;
  }

  /// Fills one Embree ray for segment a-b. A segment too short to test (length <= 2 eps:
  /// visible by definition) gets an empty interval (tnear > tfar), which Embree skips.
  void make_ray(const Point3& a, const Point3& b, RTCRay& ray) const {
    double ax, ay, az, bx, by, bz;
    local(a, ax, ay, az);
    local(b, bx, by, bz);
    const double dx = bx - ax, dy = by - ay, dz = bz - az;
    const double len = std::sqrt(dx * dx + dy * dy + dz * dz);
    const double eps = options.end_epsilon_m;
    ray.org_x = static_cast<float>(ax);
    ray.org_y = static_cast<float>(ay);
    ray.org_z = static_cast<float>(az);
    ray.dir_x = static_cast<float>(dx);
    ray.dir_y = static_cast<float>(dy);
    ray.dir_z = static_cast<float>(dz);
    ray.time = 0.0f;
    ray.mask = 0xFFFFFFFFu;
    ray.id = 0;
    ray.flags = 0;
    if (len <= 2.0 * eps || len == 0.0) {
      // Nothing left after shrinking: visible. tnear > tfar makes Embree skip the ray.
      ray.tnear = 1.0f;
      ray.tfar = 0.0f;
      return;
    }
    ray.tnear = static_cast<float>(eps / len);
    ray.tfar = static_cast<float>(1.0 - eps / len);
  }

  template <class F>
  void run_parallel(F&& f) const {
    if (arena)
      parallel::in_arena(*arena, f);
    else
      f();
  }

  void occlude(RTCRay* rays, unsigned n) const {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    rtcOccluded1M(scene.get(), &ctx, rays, n, sizeof(RTCRay));
    errors.check("rtcOccluded1M");  // on the tracing thread: Embree's error code is per thread
  }
};

LosScene::LosScene(const TerrainStack& terrain, const LosOptions& options)
    : impl_(std::make_unique<Impl>()) {
  Impl& im = *impl_;
  im.terrain = &terrain;
  im.options = options;
  const GridSpec& g = terrain.grid;

  if (!(options.k_factor >= kMinKFactor))
    throw InputError("LosOptions.k_factor must be >= " + std::to_string(kMinKFactor) +
                     " (or +inf for a flat Earth), got " + std::to_string(options.k_factor));
  if (!(options.earth_radius_m > 0.0) || !std::isfinite(options.earth_radius_m))
    throw InputError("LosOptions.earth_radius_m must be finite and > 0, got " +
                     std::to_string(options.earth_radius_m));
  if (!(options.end_epsilon_m >= 0.0) || !std::isfinite(options.end_epsilon_m))
    throw InputError("LosOptions.end_epsilon_m must be finite and >= 0, got " +
                     std::to_string(options.end_epsilon_m));
  if (options.threads < 0)
    throw InputError("LosOptions.threads must be >= 0, got " + std::to_string(options.threads));
  if (g.cols < 2 || g.rows < 2)
    throw InputError("LOS scene needs a terrain grid of at least 2x2 cells, got " +
                     std::to_string(g.cols) + "x" + std::to_string(g.rows));
  if (!(g.cell_m > 0.0) || !std::isfinite(g.cell_m) || !std::isfinite(g.west_m) ||
      !std::isfinite(g.north_m))
    throw InputError("LOS scene: terrain grid has a non-finite origin or a cell size <= 0");
  if (terrain.elevation_m.size() != g.size())
    throw InputError("LOS scene: terrain elevation has " +
                     std::to_string(terrain.elevation_m.size()) + " values, grid needs " +
                     std::to_string(g.size()));

  im.inv_2kr = std::isinf(options.k_factor)
                   ? 0.0
                   : 1.0 / (2.0 * options.k_factor * options.earth_radius_m);
  const Point2 c0 = g.itm_from_cell(g.cols / 2, g.rows / 2);
  im.e0_m = c0.e_m;
  im.n0_m = c0.n_m;
  if (options.threads > 0) im.arena.emplace(options.threads);

  const auto t0 = std::chrono::steady_clock::now();
  im.device.reset(rtcNewDevice(nullptr));
  if (!im.device)
    throw RunError(std::string("Embree: rtcNewDevice failed: ") +
                   rtc_error_name(rtcGetDeviceError(nullptr)));
  im.errors.install(im.device.get());

  im.scene.reset(rtcNewScene(im.device.get()));
  im.errors.check("rtcNewScene");
  rtcSetSceneFlags(im.scene.get(), RTC_SCENE_FLAG_ROBUST);

  GeometryPtr geom(rtcNewGeometry(im.device.get(), RTC_GEOMETRY_TYPE_TRIANGLE));
  im.errors.check("rtcNewGeometry");
  const std::size_t n_vert = g.size();
  const std::size_t n_tri = 2 * static_cast<std::size_t>(g.cols - 1) * (g.rows - 1);
  auto* vert = static_cast<float*>(rtcSetNewGeometryBuffer(
      geom.get(), RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), n_vert));
  auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
      geom.get(), RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), n_tri));
  im.errors.check("rtcSetNewGeometryBuffer");
  if (!vert || !idx) throw RunError("Embree: could not allocate the terrain mesh buffers");

  im.vertex_z.resize(n_vert);
  {
    FpModeGuard fp;
    parallel::for_each_index(0, g.rows, [&](int r) {
      for (int c = 0; c < g.cols; ++c) {
        const float h = terrain.elevation_at(c, r);
        if (!std::isfinite(h))
          throw InputError("LOS scene: terrain elevation is not finite at cell (" +
                           std::to_string(c) + ", " + std::to_string(r) + ")");
        const Point2 p = g.itm_from_cell(c, r);
        double x, y, z;
        im.local({p.e_m, p.n_m, h}, x, y, z);
        float* v = vert + 3 * g.index(c, r);
        v[0] = static_cast<float>(x);
        v[1] = static_cast<float>(y);
        v[2] = static_cast<float>(z);
        im.vertex_z[g.index(c, r)] = v[2];
      }
      if (r + 1 == g.rows) return;
      unsigned* t = idx + 6 * static_cast<std::size_t>(r) * (g.cols - 1);
      for (int c = 0; c + 1 < g.cols; ++c, t += 6) {
        const auto v00 = static_cast<unsigned>(g.index(c, r));
        const auto v10 = static_cast<unsigned>(g.index(c + 1, r));
        const auto v01 = static_cast<unsigned>(g.index(c, r + 1));
        const auto v11 = static_cast<unsigned>(g.index(c + 1, r + 1));
        // Split along the NW-SE diagonal v00-v11.
        t[0] = v00; t[1] = v10; t[2] = v11;
        t[3] = v00; t[4] = v11; t[5] = v01;
      }
    });
  }
  // Largest edge step and height, for the sweep's margin (serial: a max is cheap).
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.cols; ++c) {
      const float z = im.vertex_z[g.index(c, r)];
      im.max_abs_z_m = std::max(im.max_abs_z_m, static_cast<double>(std::abs(z)));
      if (c + 1 < g.cols)
        im.max_step_m = std::max(im.max_step_m, static_cast<double>(std::abs(im.vertex_z[g.index(c + 1, r)] - z)));
      if (r + 1 < g.rows)
        im.max_step_m = std::max(im.max_step_m, static_cast<double>(std::abs(im.vertex_z[g.index(c, r + 1)] - z)));
      if (c + 1 < g.cols && r + 1 < g.rows)
        im.max_step_m = std::max(im.max_step_m, static_cast<double>(std::abs(im.vertex_z[g.index(c + 1, r + 1)] - z)));
    }
  rtcCommitGeometry(geom.get());
  rtcAttachGeometry(im.scene.get(), geom.get());
  geom.reset();  // the scene holds its own reference
  im.errors.check("geometry commit");
  {
    FpModeGuard fp;
    rtcCommitScene(im.scene.get());
  }
  im.errors.check("rtcCommitScene (BVH build)");
  im.build_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

LosScene::~LosScene() = default;
LosScene::LosScene(LosScene&&) noexcept = default;
LosScene& LosScene::operator=(LosScene&&) noexcept = default;

bool LosScene::visible(const Point3& a, const Point3& b) const {
  if (!finite3(a) || !finite3(b))
    throw InputError("LOS query with a non-finite terminal: a = " + point_str(a) +
                     ", b = " + point_str(b));
  FpModeGuard fp;
  RTCRay ray;
  impl_->make_ray(a, b, ray);
  if (!(ray.tnear <= ray.tfar)) return true;
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  rtcOccluded1(impl_->scene.get(), &ctx, &ray);
  impl_->errors.check("rtcOccluded1");
  return ray.tfar != -std::numeric_limits<float>::infinity();
}

void LosScene::visible_batch(std::span<const Segment> segs, std::span<std::uint8_t> out) const {
  if (segs.size() != out.size())
    throw InputError("visible_batch: " + std::to_string(segs.size()) + " segments but " +
                     std::to_string(out.size()) + " output slots");
  for (std::size_t i = 0; i < segs.size(); ++i)
    if (!finite3(segs[i].a) || !finite3(segs[i].b))
      throw InputError("visible_batch: segment " + std::to_string(i) +
                       " has a non-finite terminal: a = " + point_str(segs[i].a) +
                       ", b = " + point_str(segs[i].b));
  const Impl& im = *impl_;
  const std::size_t n = segs.size();
  if (n > std::numeric_limits<std::uint32_t>::max())
    throw InputError("visible_batch: at most 2^32 - 1 segments per call, got " + std::to_string(n));
  // Trace in the Morton order of the first terminal's cell: nearby rays share BVH nodes
  // and cache lines (2.5-3x faster than random order for random pairs here). Batches
  // of one block are traced as given.
  std::vector<std::uint32_t> order;
  if (n > 2 * kRayBlock) {
    const GridSpec& g = im.terrain->grid;
    std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed(n);
    im.run_parallel([&] {
      parallel::for_each_index(std::size_t{0}, n, [&](std::size_t i) {
        keyed[i] = {morton_key(g, segs[i].a), static_cast<std::uint32_t>(i)};
      });
      parallel::sort(keyed.begin(), keyed.end());
    });
    order.resize(n);
    for (std::size_t i = 0; i < n; ++i) order[i] = keyed[i].second;
  }
  auto seg_index = [&](std::size_t i) -> std::size_t { return order.empty() ? i : order[i]; };
  const std::size_t n_blocks = (n + kRayBlock - 1) / kRayBlock;
  auto body = [&](const tbb::blocked_range<std::size_t>& range) {
    FpModeGuard fp;
    alignas(64) std::array<RTCRay, kRayBlock> rays;
    for (std::size_t blk = range.begin(); blk != range.end(); ++blk) {
      const std::size_t i0 = blk * kRayBlock;
      const auto m = static_cast<unsigned>(std::min<std::size_t>(kRayBlock, n - i0));
      for (unsigned j = 0; j < m; ++j) {
        const Segment& sg = segs[seg_index(i0 + j)];
        im.make_ray(sg.a, sg.b, rays[j]);
      }
      im.occlude(rays.data(), m);
      for (unsigned j = 0; j < m; ++j)
        out[seg_index(i0 + j)] = rays[j].tfar == -std::numeric_limits<float>::infinity() ? 0 : 1;
    }
  };
  if (n_blocks <= 1) {
    body(tbb::blocked_range<std::size_t>(0, n_blocks));
  } else {
    im.run_parallel([&] { parallel::for_range(tbb::blocked_range<std::size_t>(0, n_blocks), body); });
  }
}

void LosScene::visible_raster_raycast(const Point3& tx, double rx_agl_m, double radius_m,
                                      std::span<std::uint8_t> out) const {
  const Impl& im = *impl_;
  const TerrainStack& t = *im.terrain;
  const GridSpec& g = t.grid;
  check_raster_args(g, tx, rx_agl_m, radius_m, out);

  std::fill(out.begin(), out.end(), std::uint8_t{255});
  // Bounding box of the disc, in cells, clamped to the grid.
  const double cf = g.col_f(tx.e_m) - 0.5, rf = g.row_f(tx.n_m) - 0.5;  // vertex coords
  const double rad_cells = radius_m / g.cell_m;
  const int c_lo = static_cast<int>(std::clamp(std::floor(cf - rad_cells), 0.0, g.cols - 1.0));
  const int c_hi = static_cast<int>(std::clamp(std::ceil(cf + rad_cells), 0.0, g.cols - 1.0));
  const int r_lo = static_cast<int>(std::clamp(std::floor(rf - rad_cells), 0.0, g.rows - 1.0));
  const int r_hi = static_cast<int>(std::clamp(std::ceil(rf + rad_cells), 0.0, g.rows - 1.0));
  if (cf - rad_cells > g.cols - 1.0 || cf + rad_cells < 0.0 || rf - rad_cells > g.rows - 1.0 ||
      rf + rad_cells < 0.0)
    return;
  const int tiles_x = (c_hi - c_lo) / kTile + 1;
  const int tiles_y = (r_hi - r_lo) / kTile + 1;
  const double radius2 = radius_m * radius_m;

  // Transmitter in the local frame, once.
  double ax, ay, az;
  im.local(tx, ax, ay, az);

  // Work is split into fixed chunks of kTilesPerChunk consecutive tiles (one
  // rtcOccluded1M call each), so which rays are traced together depends only on the
  // disc, never on the thread count or on work stealing.
  const int n_tiles = tiles_x * tiles_y;
  const int n_chunks = (n_tiles + kTilesPerChunk - 1) / kTilesPerChunk;
  auto body = [&](const tbb::blocked_range<int>& chunks) {
    FpModeGuard fp;
    alignas(64) std::array<RTCRay, kRayBlock> rays;
    std::array<std::size_t, kRayBlock> where;
    unsigned n = 0;
    auto flush = [&] {
      im.occlude(rays.data(), n);
      for (unsigned j = 0; j < n; ++j)
        out[where[j]] = rays[j].tfar == -std::numeric_limits<float>::infinity() ? 0 : 1;
      n = 0;
    };
    for (int chunk = chunks.begin(); chunk != chunks.end(); ++chunk) {
      const int tile_end = std::min(n_tiles, (chunk + 1) * kTilesPerChunk);
      for (int tile = chunk * kTilesPerChunk; tile != tile_end; ++tile) {
        const int tc0 = c_lo + (tile % tiles_x) * kTile;
        const int tr0 = r_lo + (tile / tiles_x) * kTile;
        const int tc1 = std::min(tc0 + kTile - 1, c_hi), tr1 = std::min(tr0 + kTile - 1, r_hi);
        if (n + kTile * kTile > kRayBlock) flush();
        for (int r = tr0; r <= tr1; ++r) {
          for (int c = tc0; c <= tc1; ++c) {
            const Point2 p = g.itm_from_cell(c, r);
            const double de = p.e_m - tx.e_m, dn = p.n_m - tx.n_m;
            if (de * de + dn * dn > radius2) continue;
            const std::size_t i = g.index(c, r);
            if (!im.raster_ray(i, ax, ay, az, rx_agl_m, rays[n])) {
              out[i] = 1;
              continue;
            }
            where[n++] = i;
          }
        }
      }
      if (n) flush();
    }
  };
  im.run_parallel([&] {
    parallel::for_range(tbb::blocked_range<int>(0, n_chunks, 1), body, tbb::simple_partitioner());
  });
}

void LosScene::visible_raster(const Point3& tx, double rx_agl_m, double radius_m,
                              std::span<std::uint8_t> out, RasterStats* stats) const {
  const Impl& im = *impl_;
  const TerrainStack& t = *im.terrain;
  const GridSpec& g = t.grid;
  check_raster_args(g, tx, rx_agl_m, radius_m, out);

  raycast_detail::SweepInput in;
  in.terrain = &t;
  in.vertex_z = im.vertex_z;
  in.tx = tx;
  in.tx_u = g.col_f(tx.e_m) - 0.5;
  in.tx_v = g.row_f(tx.n_m) - 0.5;
  double ax, ay, az;
  im.local(tx, ax, ay, az);
  in.tx_z_m = az;
  in.rx_agl_m = rx_agl_m;
  in.radius_m = radius_m;
  in.e0_m = im.e0_m;
  in.n0_m = im.n0_m;
  in.inv_2kr = im.inv_2kr;
  // Clearance margin (docs/los.md): 2 cm, plus 2^-20 (16 float32 ulps) of the local
  // coordinates' size times the terrain's steepness, and of the heights involved.
  const double extent_m = std::hypot(ax, ay) + std::min(radius_m, std::hypot(g.cols, g.rows) * g.cell_m);
  const double gradient = 2.0 * im.max_step_m / g.cell_m;
  in.margin_m = 0.02 + 0x1.0p-20 * (extent_m * (2.0 + gradient) + im.max_abs_z_m + std::abs(az));

  const bool inside = in.tx_u >= 0.0 && in.tx_u <= g.cols - 1.0 && in.tx_v >= 0.0 && in.tx_v <= g.rows - 1.0;
  const double eps = im.options.end_epsilon_m;
  const bool sweep_ok = inside && az - im.surface_z(in.tx_u, in.tx_v) > in.margin_m &&
                        rx_agl_m > in.margin_m + eps * (1.0 + gradient);
  if (!sweep_ok) {
    visible_raster_raycast(tx, rx_agl_m, radius_m, out);
    if (stats) {
      stats->cells = std::count_if(out.begin(), out.end(), [](std::uint8_t v) { return v != 255; });
      stats->rays = stats->cells;
    }
    return;
  }

  std::fill(out.begin(), out.end(), std::uint8_t{255});
  std::vector<std::uint32_t> todo;
  long cells = 0;
  im.run_parallel([&] {
    FpModeGuard fp;
    cells = raycast_detail::horizon_sweep(in, out, todo);
  });

  // The undecided cells, in the sweep's fixed order, traced in fixed blocks.
  const std::size_t n = todo.size();
  const std::size_t n_blocks = (n + kRayBlock - 1) / kRayBlock;
  auto body = [&](const tbb::blocked_range<std::size_t>& range) {
    FpModeGuard fp;
    alignas(64) std::array<RTCRay, kRayBlock> rays;
    std::array<std::size_t, kRayBlock> where;
    for (std::size_t blk = range.begin(); blk != range.end(); ++blk) {
      const std::size_t i0 = blk * kRayBlock, i1 = std::min(n, i0 + kRayBlock);
      unsigned m = 0;
      for (std::size_t k = i0; k < i1; ++k) {
        if (im.raster_ray(todo[k], ax, ay, az, rx_agl_m, rays[m])) where[m++] = todo[k];
        else out[todo[k]] = 1;
      }
      if (m == 0) continue;
      im.occlude(rays.data(), m);
      for (unsigned j = 0; j < m; ++j)
        out[where[j]] = rays[j].tfar == -std::numeric_limits<float>::infinity() ? 0 : 1;
    }
  };
  if (n_blocks <= 1) {
    body(tbb::blocked_range<std::size_t>(0, n_blocks));
  } else {
    im.run_parallel([&] {
      parallel::for_range(tbb::blocked_range<std::size_t>(0, n_blocks, 1), body, tbb::simple_partitioner());
    });
  }
  if (stats) {
    stats->cells = cells;
    stats->rays = static_cast<long>(n);
  }
}

double LosScene::curved_z_m(const Point3& p) const {
  double x, y, z;
  impl_->local(p, x, y, z);
  return z;
}

const LosOptions& LosScene::options() const { return impl_->options; }
const TerrainStack& LosScene::terrain() const { return *impl_->terrain; }
double LosScene::build_seconds() const { return impl_->build_s; }

}  // namespace skyrelay
