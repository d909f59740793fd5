#include "terrain/crs.h"

#include <ogr_spatialref.h>
#include <proj.h>

#include <cmath>
#include <iomanip>
#include <memory>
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

CrsScale worst_crs_scale(const std::string& crs_definition, const GridSpec& grid, const std::string& what) {
  using PjPtr = std::unique_ptr<PJ, decltype(&proj_destroy)>;
  const std::unique_ptr<PJ_CONTEXT, decltype(&proj_context_destroy)> ctx(proj_context_create(), proj_context_destroy);
  proj_log_level(ctx.get(), PJ_LOG_NONE);
  const PjPtr crs(proj_create(ctx.get(), crs_definition.c_str()), proj_destroy);
  // The projection alone, as a PROJ string: geographic longitude and latitude (radians) on
  // the CRS's own ellipsoid to easting and northing in metres. proj_factors on the CRS
  // object itself would search PROJ's database for that operation at every point.
  // The CRS's string ends in "+type=crs", which makes it a CRS again; without it, it is the
  // operation.
  const char* crs_string = crs ? proj_as_proj_string(ctx.get(), crs.get(), PJ_PROJ_5, nullptr) : nullptr;
  std::string proj_string = crs_string ? crs_string : "";
  if (const auto at = proj_string.find(" +type=crs"); at != std::string::npos) proj_string.erase(at, 10);
  const PjPtr projection(proj_string.empty() ? nullptr : proj_create(ctx.get(), proj_string.c_str()), proj_destroy);
  if (!projection) throw InputError(what + ": PROJ cannot read its CRS as a map projection");
  CrsScale worst;
  constexpr int kSteps = 4;  // 5 x 5 points
  for (int i = 0; i <= kSteps; ++i) {
    for (int j = 0; j <= kSteps; ++j) {
      PJ_COORD en = proj_coord(grid.west_m + grid.cols * grid.cell_m * i / kSteps,
                               grid.north_m - grid.rows * grid.cell_m * j / kSteps, 0, 0);
      const PJ_COORD lp = proj_trans(projection.get(), PJ_INV, en);
      const PJ_FACTORS f = proj_factors(projection.get(), lp);
      if (proj_errno(projection.get()) != 0 || !std::isfinite(lp.lp.lam) || !std::isfinite(lp.lp.phi)) {
        proj_errno_reset(projection.get());
        continue;
      }
      for (const double k : {f.tissot_semimajor, f.tissot_semiminor})
        if (std::isfinite(k) && k > 0.0 && std::abs(k - 1.0) > std::abs(worst.factor - 1.0))
          worst = {k, proj_todeg(lp.lp.lam), proj_todeg(lp.lp.phi)};
    }
  }
  return worst;
}

void require_true_scale_crs(const std::string& crs_definition, const GridSpec& grid, const std::string& what) {
  const CrsScale worst = worst_crs_scale(crs_definition, grid, what);
  if (std::abs(worst.factor - 1.0) <= kMaxCrsScaleError) return;
  OGRSpatialReference srs;
  srs.SetFromUserInput(crs_definition.c_str());
  const char* name = srs.GetName();
  std::ostringstream os;
  os << what << ": CRS" << (name ? std::string(" (") + name + ")" : std::string()) << " scales distance by "
     << std::setprecision(4) << worst.factor << " at lon " << std::fixed << std::setprecision(3) << worst.lon_deg
     << ", lat " << worst.lat_deg << ", more than " << std::defaultfloat << kMaxCrsScaleError * 100
     << " % from true; skyrelay measures ground distance in grid metres, so it needs a CRS true to scale there, "
        "such as EPSG:2157 (ITM) or the local UTM zone";
  throw InputError(os.str());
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

bool lands_on_grid_swapped(const Wgs84Transform& to_grid, const GridSpec& grid, double lon_deg, double lat_deg) {
  if (!(std::abs(lon_deg) <= 90 && std::abs(lat_deg) <= 180)) return false;
  const Point2 p = to_grid.forward(lat_deg, lon_deg);
  return grid.cell_from_itm(p.e_m, p.n_m).has_value();
}

}  // namespace skyrelay
