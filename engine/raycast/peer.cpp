#include "raycast/peer.h"

#include <embree3/rtcore.h>
#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/partitioner.h>
#include <oneapi/tbb/task_arena.h>
#include <pmmintrin.h>
#include <xmmintrin.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/parallel.h"

namespace skyrelay {

struct BareEmbreeRaster::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  std::vector<RTCRay> rays;
  std::vector<std::size_t> cells;
  std::vector<std::size_t> starts;
  std::size_t grid_size = 0;
  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

BareEmbreeRaster::BareEmbreeRaster(const TerrainStack& t, const Point3& tx, double rx_agl_m, double radius_m,
                                   const LosOptions& options)
    : impl_(std::make_unique<Impl>()) {
  const GridSpec& g = t.grid;
  Impl& im = *impl_;
  im.grid_size = g.size();
  const double inv_2kr = std::isinf(options.k_factor) ? 0.0 : 1.0 / (2.0 * options.k_factor * options.earth_radius_m);
  const Point2 c0 = g.itm_from_cell(g.cols / 2, g.rows / 2);
  auto local_z = [&](double x, double y, double z) { return z - (x * x + y * y) * inv_2kr; };
  im.device = rtcNewDevice(nullptr);
  if (!im.device) throw RunError("Embree: rtcNewDevice failed (bare peer)");
  im.scene = rtcNewScene(im.device);
  rtcSetSceneFlags(im.scene, RTC_SCENE_FLAG_ROBUST);
  RTCGeometry geom = rtcNewGeometry(im.device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(
      rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), g.size()));
  const std::size_t n_tri = 2 * static_cast<std::size_t>(g.cols - 1) * (g.rows - 1);
  auto* idx = static_cast<unsigned*>(
      rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), n_tri));
  if (!v || !idx) throw RunError("Embree: cannot allocate the bare peer's mesh");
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
  rtcAttachGeometry(im.scene, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(im.scene);
  if (rtcGetDeviceError(im.device) != RTC_ERROR_NONE) throw RunError("Embree: the bare peer's BVH build failed");

  // The raster's rays, tile by tile, 16 tiles (<= 256 rays) per block.
  const double ax = tx.e_m - c0.e_m, ay = tx.n_m - c0.n_m, az = local_z(ax, ay, tx.z_m);
  const double cf = g.col_f(tx.e_m) - 0.5, rf = g.row_f(tx.n_m) - 0.5, rad = radius_m / g.cell_m;
  const int c_lo = static_cast<int>(std::clamp(std::floor(cf - rad), 0.0, g.cols - 1.0));
  const int c_hi = static_cast<int>(std::clamp(std::ceil(cf + rad), 0.0, g.cols - 1.0));
  const int r_lo = static_cast<int>(std::clamp(std::floor(rf - rad), 0.0, g.rows - 1.0));
  const int r_hi = static_cast<int>(std::clamp(std::ceil(rf + rad), 0.0, g.rows - 1.0));
  const int tiles_x = (c_hi - c_lo) / 4 + 1, n_tiles = tiles_x * ((r_hi - r_lo) / 4 + 1);
  const double eps = options.end_epsilon_m;
  for (int tile = 0; tile < n_tiles; ++tile) {
    if (tile % 16 == 0) im.starts.push_back(im.rays.size());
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
        im.rays.push_back(ray);
        im.cells.push_back(g.index(c, r));
      }
  }
  im.starts.push_back(im.rays.size());
}

BareEmbreeRaster::~BareEmbreeRaster() = default;

std::size_t BareEmbreeRaster::rays() const { return impl_->rays.size(); }

void BareEmbreeRaster::trace(int threads, std::span<std::uint8_t> out) const {
  const Impl& im = *impl_;
  if (out.size() != im.grid_size)
    throw InputError("bare Embree raster: output holds " + std::to_string(out.size()) + " cells, the grid " +
                     std::to_string(im.grid_size));
  const auto n_blocks = static_cast<int>(im.starts.size() - 1);
  tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
  parallel::in_arena(arena, [&] {
    parallel::for_range(
        tbb::blocked_range<int>(0, n_blocks, 1),
        [&](const tbb::blocked_range<int>& blocks) {
          const unsigned saved = _mm_getcsr();
          _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
          _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
          alignas(64) std::array<RTCRay, 256> buf;
          for (int b = blocks.begin(); b != blocks.end(); ++b) {
            const std::size_t i0 = im.starts[b];
            const auto m = static_cast<unsigned>(im.starts[b + 1] - i0);
            std::memcpy(buf.data(), im.rays.data() + i0, m * sizeof(RTCRay));
            RTCIntersectContext ctx;
            rtcInitIntersectContext(&ctx);
            rtcOccluded1M(im.scene, &ctx, buf.data(), m, sizeof(RTCRay));
            for (unsigned j = 0; j < m; ++j)
              out[im.cells[i0 + j]] = buf[j].tfar == -std::numeric_limits<float>::infinity() ? 0 : 1;
          }
          _mm_setcsr(saved);
        },
        tbb::simple_partitioner());
  });
}

}  // namespace skyrelay
