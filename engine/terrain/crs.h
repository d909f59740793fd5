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
  ~Wgs84Transform();
  Wgs84Transform(const Wgs84Transform&) = delete;
  Wgs84Transform& operator=(const Wgs84Transform&) = delete;

  /// Easting/northing (m) of a WGS 84 point. Throws InputError for non-finite input,
  /// latitude outside [-90, 90], or a point PROJ cannot transform.
  [[nodiscard]] Point2 forward(double lon_deg, double lat_deg) const;
  /// WGS 84 longitude (e_m slot) and latitude (n_m slot) in degrees of a CRS point.
  [[nodiscard]] Point2 inverse(double e_m, double n_m) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Irish Transverse Mercator (EPSG:2157) easting/northing of a WGS 84 point.
Point2 itm_from_wgs84(double lon_deg, double lat_deg);

/// A WGS 84 point in the CRS of `stack` (its WKT, or its EPSG code when the WKT is
/// empty). Builds a transform per call: use Wgs84Transform for many points.
Point2 stack_from_wgs84(const TerrainStack& stack, double lon_deg, double lat_deg);

}  // namespace skyrelay
