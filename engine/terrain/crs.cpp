#include "terrain/crs.h"

#include <ogr_spatialref.h>

#include <cmath>
#include <sstream>

#include "core/error.h"
#include "terrain/gdal_env.h"
#include "terrain/gdal_raii.h"

namespace skyrelay {

struct Wgs84Transform::Impl {
  OGRSpatialReference wgs84, target;
  std::unique_ptr<OGRCoordinateTransformation> fwd, inv;

  void init(const std::string& what) {
    wgs84.importFromEPSG(4326);
    wgs84.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
    target.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
    fwd.reset(OGRCreateCoordinateTransformation(&wgs84, &target));
    inv.reset(OGRCreateCoordinateTransformation(&target, &wgs84));
    if (!fwd || !inv)
      throw InputError("cannot transform WGS 84 to " + what + " (" + gdal::last_error_line() + ")");
  }
};

void require_metric_projected_crs(const std::string& crs_definition, const std::string& what) {
  ensure_gdal_ready();
  OGRSpatialReference srs;
  if (crs_definition.empty() || srs.SetFromUserInput(crs_definition.c_str()) != OGRERR_NONE)
    throw InputError(what + ": cannot parse its CRS");
  const char* name = srs.GetName();
  const std::string named = name ? std::string(" (") + name + ")" : std::string();
  if (!srs.IsProjected())
    throw InputError(what + ": CRS" + named + " is " + (srs.IsGeographic() ? "geographic (degrees)" : "not projected") +
                     "; a terrain stack needs a projected CRS in metres, such as EPSG:2157 (ITM) or a UTM zone");
  const double metres_per_unit = srs.GetLinearUnits(nullptr);
  if (std::abs(metres_per_unit - 1.0) > 1e-9) {
    std::ostringstream os;
    os << what << ": CRS" << named << " has axes of " << metres_per_unit
       << " m; a terrain stack needs a projected CRS in metres";
    throw InputError(os.str());
  }
}

Wgs84Transform::Wgs84Transform(int epsg) : impl_(std::make_unique<Impl>()) {
  ensure_gdal_ready();
  if (impl_->target.importFromEPSG(epsg) != OGRERR_NONE)
    throw InputError("unknown CRS EPSG:" + std::to_string(epsg));
  impl_->init("EPSG:" + std::to_string(epsg));
}

Wgs84Transform::Wgs84Transform(const std::string& crs_definition) : impl_(std::make_unique<Impl>()) {
  ensure_gdal_ready();
  if (crs_definition.empty() || impl_->target.SetFromUserInput(crs_definition.c_str()) != OGRERR_NONE)
    throw InputError("cannot parse CRS definition '" + crs_definition.substr(0, 60) + "'");
  impl_->init("the terrain CRS");
}

Wgs84Transform Wgs84Transform::for_stack(const TerrainStack& stack) {
  if (!stack.crs_wkt.empty()) return Wgs84Transform(stack.crs_wkt);
  if (stack.epsg > 0) return Wgs84Transform(stack.epsg);
  throw InputError("terrain stack has no CRS: cannot place a WGS 84 point on it");
}

Wgs84Transform::~Wgs84Transform() = default;
Wgs84Transform::Wgs84Transform(Wgs84Transform&&) noexcept = default;
Wgs84Transform& Wgs84Transform::operator=(Wgs84Transform&&) noexcept = default;

Point2 Wgs84Transform::forward(double lon_deg, double lat_deg) const {
  if (!std::isfinite(lon_deg) || !std::isfinite(lat_deg) || std::abs(lat_deg) > 90.0) {
    std::ostringstream os;
    os << "WGS 84 point (" << lon_deg << ", " << lat_deg
       << "): expected a finite lon and a finite lat in [-90, 90] degrees";
    throw InputError(os.str());
  }
  double x = lon_deg, y = lat_deg;
  if (!impl_->fwd->Transform(1, &x, &y) || !std::isfinite(x) || !std::isfinite(y)) {
    std::ostringstream os;
    os << "WGS 84 point (" << lon_deg << ", " << lat_deg << ") cannot be transformed to the terrain CRS";
    throw InputError(os.str());
  }
  return {x, y};
}

Point2 Wgs84Transform::inverse(double e_m, double n_m) const {
  double x = e_m, y = n_m;
  if (!std::isfinite(x) || !std::isfinite(y) || !impl_->inv->Transform(1, &x, &y)) {
    std::ostringstream os;
    os << "point (" << e_m << ", " << n_m << ") cannot be transformed to WGS 84";
    throw InputError(os.str());
  }
  return {x, y};
}

Point2 itm_from_wgs84(double lon_deg, double lat_deg) {
  thread_local Wgs84Transform t(2157);
  return t.forward(lon_deg, lat_deg);
}

Wgs84Transform wgs84_transform_for(const TerrainStack& stack) { return Wgs84Transform::for_stack(stack); }

Point2 stack_from_wgs84(const TerrainStack& stack, double lon_deg, double lat_deg) {
  return Wgs84Transform::for_stack(stack).forward(lon_deg, lat_deg);
}

}  // namespace skyrelay
