#pragma once
// Basic geometry types. Coordinates are in a named frame: unless stated otherwise,
// `e_m`/`n_m` are Irish Transverse Mercator (EPSG:2157) easting/northing or the
// projected CRS of the terrain stack, and `z_m` is height above mean sea level.
#include <cmath>

namespace skyrelay {

/// A point in the terrain's projected CRS; z_m is metres AMSL.
struct Point3 {
  double e_m = 0.0;
  double n_m = 0.0;
  double z_m = 0.0;
};

/// A 2-D point in the terrain's projected CRS.
struct Point2 {
  double e_m = 0.0;
  double n_m = 0.0;
};

inline double horizontal_distance_m(const Point3& a, const Point3& b) {
  return std::hypot(a.e_m - b.e_m, a.n_m - b.n_m);
}
inline double distance_3d_m(const Point3& a, const Point3& b) {
  return std::sqrt((a.e_m - b.e_m) * (a.e_m - b.e_m) + (a.n_m - b.n_m) * (a.n_m - b.n_m) +
                   (a.z_m - b.z_m) * (a.z_m - b.z_m));
}

/// Integer cell index on a raster: column (x, eastwards) and row (y, southwards).
struct CellIndex {
  int col = 0;
  int row = 0;
  friend bool operator==(const CellIndex&, const CellIndex&) = default;
};

}  // namespace skyrelay
