#pragma once
// Line-of-sight queries over the terrain heightfield, with Earth curvature.
// This is the only skyrelay header family backed by Embree; Embree types never
// appear in it (pimpl), so no other module includes Embree.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>

#include "core/geometry.h"
#include "core/units.h"
#include "terrain/terrain_stack.h"

namespace skyrelay {

/// Smallest effective Earth-radius factor k accepted. Strong sub-refraction brings k to
/// about 0.5; far below that the Earth's bulge (r^2 / 2kR) swamps the terrain, and at
/// k = 1e-300 every cell's RSSI was -inf.
inline constexpr double kMinKFactor = 0.1;

/// Options of the LOS scene. Defaults are the project's defaults (docs/propagation.md).
struct LosOptions {
  /// Effective Earth-radius factor k. 4/3 is the standard atmosphere;
  /// +infinity means a flat Earth (no curvature).
  double k_factor = kStandardK;
  /// Earth radius R, m. The curvature drop at distance r from the frame centre is r^2/(2kR).
  double earth_radius_m = kEarthRadius_m;
  /// Each segment is shrunk by this much at both ends before testing, m, so that a
  /// terminal standing on the surface does not hit its own ground triangle.
  double end_epsilon_m = 0.01;
  /// Worker threads for batched queries; 0 = TBB's default (all cores).
  int threads = 0;
};

/// What one LOS raster cost: how many cells it decided and how many needed an Embree ray.
struct RasterStats {
  long cells = 0;  ///< cells within the radius
  long rays = 0;   ///< cells traced with a ray (the rest were decided by the horizon sweep)
};

/// One LOS query between two terminals, in the terrain CRS, z in m AMSL (no curvature:
/// the scene applies it).
struct Segment {
  Point3 a;
  Point3 b;
};

/// Embree scene of the terrain: vertices at cell centres, two triangles per quad, built
/// with RTC_SCENE_FLAG_ROBUST, in a local tangent frame centred on the grid centre.
/// Every vertex and every terminal is lowered by r^2/(2kR), r = distance to the frame
/// centre, which gives the exact standard bulge s(1-s)d^2/(2kR) for every chord.
/// Thread-safe for concurrent queries once constructed.
///
/// The frame centre is the cell centre (cols/2, rows/2), so with whole-metre cell sizes
/// every vertex, and the horizontal part of every ray between cell centres, is exact in
/// float32. The mesh is a sheet over the hull of the cell centres: points outside the
/// grid are allowed, and a segment meets terrain only where it passes over that hull
/// (a segment that stays below the sheet without crossing it is not blocked either, so
/// place terminals on or above the surface). The grid's outermost half-cell lies off the
/// sheet, so the commands refuse transmitters, sites and scenario regions there
/// (GridSpec::within_centres).
class LosScene {
 public:
  /// Builds the mesh and its BVH (about 0.2-0.4 s for the 1200 x 950 Ireland grid).
  /// The scene keeps a reference to `terrain`, which must outlive it. Throws InputError
  /// for a grid smaller than 2 x 2, an elevation array of the wrong size, a non-finite
  /// elevation, or options out of range (k <= 0 or NaN, R <= 0, eps < 0, threads < 0);
  /// RunError if Embree fails.
  explicit LosScene(const TerrainStack& terrain, const LosOptions& options = {});
  /// A scene over a temporary stack would dangle.
  LosScene(TerrainStack&&, const LosOptions& = {}) = delete;
  ~LosScene();
  LosScene(const LosScene&) = delete;
  LosScene& operator=(const LosScene&) = delete;
  LosScene(LosScene&&) noexcept;
  LosScene& operator=(LosScene&&) noexcept;

  /// True if the segment a-b (shrunk by end_epsilon_m at each end) misses the terrain.
  /// A segment no longer than 2 * end_epsilon_m (a zero-length one included) is visible.
  /// Throws InputError if a coordinate is not finite; points outside the grid are fine.
  [[nodiscard]] bool visible(const Point3& a, const Point3& b) const;

  /// Batched LOS: out[i] = 1 if segs[i] is clear, else 0. Parallel (TBB), using
  /// rtcOccluded1M over blocks of 256 segments, traced in the Z-order of their `a`
  /// terminals (batches of more than 512 are reordered internally; out keeps the
  /// caller's order). Throws InputError if out.size() != segs.size()
  /// or a coordinate is not finite.
  void visible_batch(std::span<const Segment> segs, std::span<std::uint8_t> out) const;

  /// LOS raster: from `tx` to a receiver `rx_agl_m` above the surface at the centre of
  /// every cell of the terrain grid within horizontal `radius_m` of tx.
  /// out[grid.index(c, r)] = 1 visible, 0 blocked, 255 outside the radius.
  /// The answer is visible_raster_raycast's, cell for cell, computed faster: a horizon
  /// sweep from tx keeps conservative upper and lower bounds of the horizon along every
  /// cell's exact track (with a clearance margin covering float32 rounding) and decides
  /// the cells clearly above or below it; only the rest are ray-cast, in fixed blocks
  /// (docs/los.md). When the sweep cannot apply (tx outside the hull of the cell centres
  /// or within the margin of the surface, or rx_agl_m too small for the margin) every
  /// cell is ray-cast. The result does not depend on the thread count. `stats`, if
  /// given, receives the number of cells and of rays. Throws as visible_raster_raycast.
  void visible_raster(const Point3& tx, double rx_agl_m, double radius_m,
                      std::span<std::uint8_t> out, RasterStats* stats = nullptr) const;

  /// The same raster with one Embree ray per cell (the reference for visible_raster).
  /// Receivers are traversed in 4x4 tiles for coherence, traced in fixed blocks of 16
  /// tiles (one rtcOccluded1M call each), so the grouping of rays, like the result, does
  /// not depend on the thread count or on scheduling. A receiver is exactly
  /// rx_agl_m above its mesh vertex (terrain.elevation_at). Throws InputError if tx or
  /// rx_agl_m is not finite, radius_m is negative or NaN (+inf is allowed), or
  /// out.size() != grid.size(). A tx outside the grid is allowed.
  void visible_raster_raycast(const Point3& tx, double rx_agl_m, double radius_m,
                              std::span<std::uint8_t> out) const;

  /// Height (m) of a point after the curvature drop, in the scene's local frame
  /// (z_local = z_m - r^2/(2kR)). Exposed for tests and reference implementations.
  [[nodiscard]] double curved_z_m(const Point3& p) const;

  [[nodiscard]] const LosOptions& options() const;
  [[nodiscard]] const TerrainStack& terrain() const;
  /// Wall time spent building the BVH, s.
  [[nodiscard]] double build_seconds() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace skyrelay
