#pragma once
// Coordinate transforms between WGS 84 longitude/latitude and a terrain stack's CRS,
// through GDAL/PROJ (OGRCoordinateTransformation, traditional GIS axis order:
// longitude first). GDAL stays out of this header.
#include <memory>
#include <string>

#include "core/geometry.h"
#include "terrain/terrain_stack.h"

namespace skyrelay {

/// A reusable transform from WGS 84 (EPSG:4326) longitude/latitude in degrees to a
/// projected CRS. Thread-compatible: use one instance per thread.
class Wgs84Transform {
 public:
  /// Target CRS from an EPSG code. Throws InputError if PROJ does not know it.
  explicit Wgs84Transform(int epsg);
  /// Target CRS from WKT (or any string OGRSpatialReference::SetFromUserInput accepts).
  explicit Wgs84Transform(const std::string& crs_definition);
  /// Target CRS of a terrain stack: its WKT, or its EPSG code when the WKT is empty.
  /// Throws InputError if the stack has neither or PROJ cannot use it.
  [[nodiscard]] static Wgs84Transform for_stack(const TerrainStack& stack);
  ~Wgs84Transform();
  Wgs84Transform(const Wgs84Transform&) = delete;
  Wgs84Transform& operator=(const Wgs84Transform&) = delete;
  /// Movable (a moved-from transform may only be assigned to or destroyed).
  Wgs84Transform(Wgs84Transform&&) noexcept;
  Wgs84Transform& operator=(Wgs84Transform&&) noexcept;

  /// Easting/northing (m) of a WGS 84 point. Throws InputError for non-finite input,
  /// latitude outside [-90, 90], or a point PROJ cannot transform.
  [[nodiscard]] Point2 forward(double lon_deg, double lat_deg) const;
  /// WGS 84 longitude (e_m slot) and latitude (n_m slot) in degrees of a CRS point.
  [[nodiscard]] Point2 inverse(double e_m, double n_m) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Throws InputError "<what>: ..." unless `crs_definition` (WKT, "EPSG:<code>", or anything
/// OGRSpatialReference::SetFromUserInput takes) is a projected CRS whose axes are in metres:
/// a terrain stack's cells, distances, radii and heights are all metres, so a geographic
/// CRS (degrees) or a projection in feet would be read as metres without a word.
void require_metric_projected_crs(const std::string& crs_definition, const std::string& what);

/// Largest departure from true scale that a terrain stack's CRS may have over its extent.
/// skyrelay measures ground distance in grid metres (path loss, Earth curvature, radii),
/// so a CRS that stretches distance by a factor s raises free-space loss by 20 log10 s dB
/// (1 %: 0.09 dB) and moves the radio horizon with it. ITM over Ireland, and a UTM zone
/// inside its 6 degree band, stay within 0.1 %; Web Mercator at 53 N stretches by 66 %.
inline constexpr double kMaxCrsScaleError = 0.01;

/// The point scale of a projected CRS that lies farthest from true over a grid's extent.
struct CrsScale {
  double factor = 1.0;  ///< grid distance over ground distance, in the worst direction
  double lon_deg = 0.0, lat_deg = 0.0;  ///< where (WGS 84)
};

/// The scale factor farthest from 1, in any direction, of the projected CRS
/// `crs_definition` (as require_metric_projected_crs takes it) over a 5 x 5 lattice of
/// points spanning `grid`'s extent, corners included: PROJ's proj_factors (the semi-axes
/// of Tissot's indicatrix) of the CRS's map projection on its own ellipsoid or sphere
/// (Web Mercator is spherical Mercator of WGS 84 coordinates: its scale is sec(lat), and
/// the under 0.7 % between that sphere and the ellipsoid is not counted). Points PROJ
/// cannot evaluate are skipped (factor 1 if none can).
/// Throws InputError "<what>: ..." if PROJ cannot read the CRS.
CrsScale worst_crs_scale(const std::string& crs_definition, const GridSpec& grid, const std::string& what);

/// Throws InputError "<what>: ..." when worst_crs_scale departs from 1 by more than
/// kMaxCrsScaleError.
void require_true_scale_crs(const std::string& crs_definition, const GridSpec& grid, const std::string& what);

/// Irish Transverse Mercator (EPSG:2157) easting/northing of a WGS 84 point.
Point2 itm_from_wgs84(double lon_deg, double lat_deg);

/// The transform from WGS 84 to the CRS of `stack` (same as Wgs84Transform::for_stack).
[[nodiscard]] Wgs84Transform wgs84_transform_for(const TerrainStack& stack);

/// A WGS 84 point in the CRS of `stack` (its WKT, or its EPSG code when the WKT is
/// empty). Builds a transform per call: use Wgs84Transform for many points.
Point2 stack_from_wgs84(const TerrainStack& stack, double lon_deg, double lat_deg);

/// Whether the pair given as (lon, lat) lands on `grid` when read the other way round,
/// as (lat, lon): a point outside the terrain gets a "lon and lat swapped?" hint only then.
[[nodiscard]] bool lands_on_grid_swapped(const Wgs84Transform& to_grid, const GridSpec& grid, double lon_deg,
                                         double lat_deg);

}  // namespace skyrelay
