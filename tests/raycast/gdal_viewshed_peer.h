#pragma once
// gdal_viewshed (GDALViewshedGenerate) on a MEM copy of a stack's elevation band, with
// the observer and target heights and the curvature of a LosScene, for comparisons.
#include <cstdint>
#include <vector>

#include "terrain/terrain_stack.h"

namespace skyrelay::test {

/// Semi-major axis of GRS80 (EPSG:2157's ellipsoid), m: GDAL scales curvature by it.
inline constexpr double kGrs80SemiMajor_m = 6'378'137.0;

/// GDAL's curvature coefficient for effective-radius factor k: GDAL lowers each cell by
/// cc * d^2 / (2a), a = the CRS's semi-major axis, and skyrelay by d^2 / (2kR); so
/// cc = a / (k R) (0 for k = inf). gdal_viewshed's refraction default 0.85714 is the
/// k = 7/6 case (about 1/k; it is not 1 - 1/k).
double gdal_curvature_coeff(double k_factor, double earth_radius_m);

/// A MEM dataset holding the stack's elevation (Float32) with its geotransform and
/// EPSG:2157 (or the stack's EPSG) CRS. Owns the GDAL handle.
class MemDem {
 public:
  explicit MemDem(const TerrainStack& t);
  ~MemDem();
  MemDem(const MemDem&) = delete;
  MemDem& operator=(const MemDem&) = delete;
  /// Runs GDALViewshedGenerate from the centre of cell (col, row), observer `obs_agl_m`
  /// above that cell, targets `tgt_agl_m` above theirs, within radius_m, in GDAL's cell
  /// mode `gdal_mode` (GDALViewshedMode: 1 diagonal, 2 edge = gdal_viewshed's default,
  /// 3 max, 4 min). Returns a
  /// full-grid raster: 1 visible, 0 invisible, 255 out of range / outside the window.
  [[nodiscard]] std::vector<std::uint8_t> viewshed(int col, int row, double obs_agl_m, double tgt_agl_m,
                                                   double radius_m, double curv_coeff,
                                                   int gdal_mode = 2 /* GVM_Edge */) const;

 private:
  const TerrainStack& t_;
  void* ds_ = nullptr;
};

}  // namespace skyrelay::test
