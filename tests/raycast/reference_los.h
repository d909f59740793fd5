#pragma once
// Independent exact LOS reference for the raycast tests: walks the 2-D segment across
// the triangulated heightfield (vertices at cell centres, quads split along the NW-SE
// diagonal) and compares the segment's height with the surface at every crossing of a
// triangle edge (grid lines u = const, v = const and diagonals u - v = const), in double.
// Between two consecutive crossings both the segment and the surface are linear, so the
// minimum clearance over the segment is attained at a crossing or at an end point.
// Curvature: every vertex and both terminals are lowered by r^2/(2kR), r measured from
// the exact grid centre (the result does not depend on the frame centre).
#include <cmath>
#include <limits>
#include <vector>

#include "core/geometry.h"
#include "terrain/terrain_stack.h"

namespace skyrelay::test {

class ReferenceLos {
 public:
  ReferenceLos(const TerrainStack& terrain, double k_factor, double earth_radius_m,
               double end_epsilon_m);

  /// Minimum over the shrunk segment a-b of (segment height - surface height), m, in the
  /// curved frame; +inf where no part of the segment lies over the mesh (outside the
  /// hull of cell centres) or the segment is shorter than 2 eps.
  [[nodiscard]] double clearance_m(const Point3& a, const Point3& b) const;
  /// Visible iff the clearance is > 0.
  [[nodiscard]] bool visible(const Point3& a, const Point3& b) const { return clearance_m(a, b) > 0.0; }
  /// Curved-frame height of a terrain vertex.
  [[nodiscard]] double vertex_z(int col, int row) const { return zv_[static_cast<std::size_t>(row) * cols_ + col]; }
  /// Curvature drop of a CRS point, m.
  [[nodiscard]] double drop_m(double e_m, double n_m) const;
  /// Curved surface height at vertex coordinates (u, v) = (col_f - 0.5, row_f - 0.5).
  [[nodiscard]] double surface_z(double u, double v) const;

 private:
  const TerrainStack& t_;
  int cols_, rows_;
  double inv_2kr_, eps_, e0_, n0_;
  std::vector<double> zv_;
};

}  // namespace skyrelay::test
