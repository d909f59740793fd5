#pragma once
// User mobility: seeded random-waypoint walks over the land cells of the region,
// pre-generated for a whole episode and independent of the UAV (docs/csfub.md).
#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

#include "core/geometry.h"
#include "core/grid.h"
#include "relay/scenario.h"
#include "terrain/terrain_stack.h"

namespace skyrelay {

/// Positions of every user at t = 0..steps (steps + 1 samples, dt_s apart).
/// z_m = terrain surface + user height, m AMSL.
struct UserTrajectories {
  int users = 0;
  int steps = 0;     ///< number of steps T; there are T + 1 samples
  double dt_s = 1.0;
  std::uint64_t seed = 0;
  std::vector<Point3> positions;  ///< sample-major: positions[t * users + u]

  [[nodiscard]] const Point3& at(int t, int u) const {
    return positions[static_cast<std::size_t>(t) * users + u];
  }
  /// Every user's position at sample t (0..steps), in user order.
  [[nodiscard]] std::span<const Point3> step(int t) const {
    return {positions.data() + static_cast<std::size_t>(t) * users, static_cast<std::size_t>(users)};
  }
};

/// Land mask of the region grid (1 = land, 0 = water), row-major on `region`.
std::vector<std::uint8_t> region_land_mask(const TerrainStack& terrain, const GridSpec& region);

/// Random waypoint over land: each user starts on a random land cell (or its fixed
/// start), picks a uniformly random land cell of its connected land area as the next
/// waypoint (a uniform point inside that cell), and walks there at speed_mps along the
/// shortest 8-connected land path (diagonals only where both side cells are land),
/// shortcut wherever the straight line stays on land. Every position, at every instant,
/// lies in a land cell. Deterministic for a given seed (own SplitMix64 generator, no
/// std:: distributions). Throws InputError if the region holds no land.
UserTrajectories generate_user_trajectories(const Scenario& s, const TerrainStack& terrain,
                                            std::uint64_t seed, int steps = -1);

/// CSV: t,time_s,user,e_m,n_m,z_m,lon_deg,lat_deg (one row per user per sample). Atomic.
void write_users_csv(const UserTrajectories& traj, const TerrainStack& terrain,
                     const std::filesystem::path& path);
/// GeoJSON (RFC 7946, WGS 84 lon/lat): one LineString per user. Atomic.
void write_users_geojson(const UserTrajectories& traj, const TerrainStack& terrain,
                         const std::filesystem::path& path);

/// Cells crossed by the segment a-b on `grid` (exact grid traversal, Amanatides-Woo;
/// both cells are reported where the segment passes through a cell corner). Points
/// outside the grid are skipped.
std::vector<CellIndex> cells_on_segment(const GridSpec& grid, const Point2& a, const Point2& b);

}  // namespace skyrelay
