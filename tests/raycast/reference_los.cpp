#include "reference_los.h"

#include <algorithm>

namespace skyrelay::test {

ReferenceLos::ReferenceLos(const TerrainStack& terrain, double k_factor, double earth_radius_m,
                           double end_epsilon_m)
    : t_(terrain),
      cols_(terrain.grid.cols),
      rows_(terrain.grid.rows),
      inv_2kr_(std::isinf(k_factor) ? 0.0 : 1.0 / (2.0 * k_factor * earth_radius_m)),
      eps_(end_epsilon_m),
      e0_(terrain.grid.centre().e_m),
      n0_(terrain.grid.centre().n_m) {
  zv_.resize(terrain.grid.size());
  for (int r = 0; r < rows_; ++r)
    for (int c = 0; c < cols_; ++c) {
      const Point2 p = terrain.grid.itm_from_cell(c, r);
      zv_[static_cast<std::size_t>(r) * cols_ + c] =
          static_cast<double>(terrain.elevation_at(c, r)) - drop_m(p.e_m, p.n_m);
    }
}

double ReferenceLos::drop_m(double e_m, double n_m) const {
  const double x = e_m - e0_, y = n_m - n0_;
  return (x * x + y * y) * inv_2kr_;
}

double ReferenceLos::surface_z(double u, double v) const {
  const int c = std::clamp(static_cast<int>(std::floor(u)), 0, cols_ - 2);
  const int r = std::clamp(static_cast<int>(std::floor(v)), 0, rows_ - 2);
  const double fu = u - c, fv = v - r;
  const double z00 = vertex_z(c, r), z10 = vertex_z(c + 1, r);
  const double z01 = vertex_z(c, r + 1), z11 = vertex_z(c + 1, r + 1);
  if (fu >= fv)  // upper-right triangle (c,r),(c+1,r),(c+1,r+1)
    return z00 + fu * (z10 - z00) + fv * (z11 - z10);
  return z00 + fv * (z01 - z00) + fu * (z11 - z01);  // (c,r),(c,r+1),(c+1,r+1)
}

double ReferenceLos::clearance_m(const Point3& a, const Point3& b) const {
  const GridSpec& g = t_.grid;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  // End points in vertex coordinates and curved heights.
  double u0 = g.col_f(a.e_m) - 0.5, v0 = g.row_f(a.n_m) - 0.5;
  double u1 = g.col_f(b.e_m) - 0.5, v1 = g.row_f(b.n_m) - 0.5;
  double z0 = a.z_m - drop_m(a.e_m, a.n_m), z1 = b.z_m - drop_m(b.e_m, b.n_m);
  const double dx = b.e_m - a.e_m, dy = b.n_m - a.n_m, dz = z1 - z0;
  const double len = std::sqrt(dx * dx + dy * dy + dz * dz);
  if (len <= 2.0 * eps_) return kInf;
  // Shrink by eps at both ends.
  const double s = eps_ / len;
  auto lerp = [](double p, double q, double f) { return p + (q - p) * f; };
  const double su0 = lerp(u0, u1, s), sv0 = lerp(v0, v1, s), sz0 = lerp(z0, z1, s);
  const double su1 = lerp(u0, u1, 1 - s), sv1 = lerp(v0, v1, 1 - s), sz1 = lerp(z0, z1, 1 - s);
  u0 = su0; v0 = sv0; z0 = sz0; u1 = su1; v1 = sv1; z1 = sz1;
  const double du = u1 - u0, dv = v1 - v0;

  // Clip t in [0, 1] to the hull 0 <= u <= cols-1, 0 <= v <= rows-1.
  double t_lo = 0.0, t_hi = 1.0;
  auto clip = [&](double p0, double dp, double hi) {
    if (dp == 0.0) {
      if (p0 < 0.0 || p0 > hi) t_hi = -1.0;
      return;
    }
    double ta = (0.0 - p0) / dp, tb = (hi - p0) / dp;
    if (ta > tb) std::swap(ta, tb);
    t_lo = std::max(t_lo, ta);
    t_hi = std::min(t_hi, tb);
  };
  clip(u0, du, cols_ - 1.0);
  clip(v0, dv, rows_ - 1.0);
  if (t_lo > t_hi) return kInf;

  double best = kInf;
  auto at = [&](double t) {
    // A crossing computed with a tiny dp (a segment almost parallel to a family of
    // lines) can land outside the clipped interval by rounding: keep it inside.
    t = std::clamp(t, t_lo, t_hi);
    const double u = std::clamp(u0 + t * du, 0.0, cols_ - 1.0);
    const double v = std::clamp(v0 + t * dv, 0.0, rows_ - 1.0);
    best = std::min(best, z0 + t * (z1 - z0) - surface_z(u, v));
  };
  at(t_lo);
  at(t_hi);
  // Every crossing of p0 + t dp with an integer, for t in (t_lo, t_hi).
  auto crossings = [&](double p0, double dp) {
    if (dp == 0.0) return;
    const double pa = p0 + t_lo * dp, pb = p0 + t_hi * dp;
    const double lo = std::min(pa, pb), hi = std::max(pa, pb);
    for (double k = std::ceil(lo); k <= hi; k += 1.0) at((k - p0) / dp);
  };
  crossings(u0, du);
  crossings(v0, dv);
  crossings(u0 - v0, du - dv);
  return best;
}

}  // namespace skyrelay::test
