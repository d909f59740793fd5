#include "terrain/terrain_stack.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <system_error>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/hash.h"
#include "terrain/crs.h"
#include "terrain/gdal_env.h"
#include "terrain/gdal_raii.h"

namespace skyrelay {
namespace fs = std::filesystem;

namespace {
constexpr const char* kBandNames[3] = {"elevation_m", "landcover_class", "dem_source"};
constexpr const char* kSourceKeyPrefix = "SKYRELAY_DEM_SOURCE_";
constexpr const char* kMetadataPrefix = "SKYRELAY_";
}  // namespace

double TerrainStack::surface_elevation_m(double e_m, double n_m) const {
  SKYRELAY_CHECK(grid.cols > 0 && grid.rows > 0 && elevation_m.size() == grid.size(),
                 "terrain stack is empty or inconsistent");
  // Continuous vertex coordinates: vertex (i, j) is the centre of cell (i, j).
  double u = grid.col_f(e_m) - 0.5;
  double v = grid.row_f(n_m) - 0.5;
  if (!std::isfinite(u) || !std::isfinite(v)) return std::nan("");
  u = std::clamp(u, 0.0, static_cast<double>(grid.cols - 1));
  v = std::clamp(v, 0.0, static_cast<double>(grid.rows - 1));
  const int i = std::min(static_cast<int>(std::floor(u)), std::max(grid.cols - 2, 0));
  const int j = std::min(static_cast<int>(std::floor(v)), std::max(grid.rows - 2, 0));
  const double fu = u - i, fv = v - j;  // fv grows southwards
  const int i1 = std::min(i + 1, grid.cols - 1), j1 = std::min(j + 1, grid.rows - 1);
  const double z_nw = elevation_at(i, j), z_ne = elevation_at(i1, j);
  const double z_sw = elevation_at(i, j1), z_se = elevation_at(i1, j1);
  // The NW-SE diagonal splits the quad into a NE triangle (fu >= fv) and a SW one.
  if (fu >= fv) return z_nw + fu * (z_ne - z_nw) + fv * (z_se - z_ne);
  return z_nw + fv * (z_sw - z_nw) + fu * (z_se - z_sw);
}

std::string TerrainStack::content_hash() const {
  Sha256 h;
  char head[256];
  std::snprintf(head, sizeof head, "skyrelay-terrain-content-1 %.17g %.17g %.17g %d %d epsg=%d", grid.west_m,
                grid.north_m, grid.cell_m, grid.cols, grid.rows, epsg);
  h.update(std::string_view(head));
  h.update(elevation_m.data(), elevation_m.size() * sizeof(float));
  h.update(landcover.data(), landcover.size());
  h.update(source.data(), source.size());
  return h.hex();
}

std::string landcover_band_values() {
  std::string out;
  for (int c = 0; c < kLandClassCount; ++c)
    out += (c ? ", " : "") + std::to_string(c) + " " + land_class_name(static_cast<LandClass>(c));
  return out;
}

void write_terrain_stack(const TerrainStack& stack, const fs::path& path) {
  const std::size_t n = stack.grid.size();
  SKYRELAY_CHECK(n > 0, "cannot write an empty terrain stack");
  SKYRELAY_CHECK(stack.elevation_m.size() == n && stack.landcover.size() == n && stack.source.size() == n,
                 "terrain stack arrays do not match its grid");
  ensure_gdal_ready();
  AtomicOutput out(path);
  GDALDriver* drv = GetGDALDriverManager()->GetDriverByName("GTiff");
  if (!drv) throw RunError("GDAL GTiff driver is not available");
  gdal::StringList co;
  co.add("TILED=YES").add("BLOCKXSIZE=256").add("BLOCKYSIZE=256").add("COMPRESS=DEFLATE")
      .add("PREDICTOR=3").add("BIGTIFF=IF_SAFER");
  {
    gdal::DatasetPtr ds(drv->Create(out.temp_path().c_str(), stack.grid.cols, stack.grid.rows, 3, GDT_Float32,
                                    co.get()));
    if (!ds) throw RunError(path.string() + ": cannot create GeoTIFF (" + gdal::last_error_line() + ")");
    double gt[6];
    stack.grid.geotransform(gt);
    ds->SetGeoTransform(gt);
    if (!stack.crs_wkt.empty()) {
      ds->SetProjection(stack.crs_wkt.c_str());
    } else if (stack.epsg > 0) {
      OGRSpatialReference srs;
      srs.importFromEPSG(stack.epsg);
      ds->SetSpatialRef(&srs);
    }
    for (const auto& [key, value] : stack.metadata)
      if (key.rfind(kSourceKeyPrefix, 0) != 0) ds->SetMetadataItem(key.c_str(), value.c_str());
    for (std::size_t i = 0; i < stack.source_names.size(); ++i)
      ds->SetMetadataItem((kSourceKeyPrefix + std::to_string(i)).c_str(), stack.source_names[i].c_str());

    std::vector<float> buf(n);
    for (int b = 0; b < 3; ++b) {
      GDALRasterBand* band = ds->GetRasterBand(b + 1);
      band->SetDescription(kBandNames[b]);
      if (b == 0) {
        std::copy(stack.elevation_m.begin(), stack.elevation_m.end(), buf.begin());
        band->SetUnitType("m");
      } else {
        const auto& src = b == 1 ? stack.landcover : stack.source;
        std::transform(src.begin(), src.end(), buf.begin(), [](std::uint8_t x) { return static_cast<float>(x); });
      }
      if (b == 1)
        for (int c = 0; c < kLandClassCount; ++c)
          band->SetMetadataItem(("CLASS_" + std::to_string(c)).c_str(), land_class_name(static_cast<LandClass>(c)));
      if (band->RasterIO(GF_Write, 0, 0, stack.grid.cols, stack.grid.rows, buf.data(), stack.grid.cols,
                         stack.grid.rows, GDT_Float32, 0, 0, nullptr) != CE_None)
        throw RunError(path.string() + ": write failed (" + gdal::last_error_line() + ")");
    }
    CPLErrorReset();
    ds.reset();  // flushes and closes the file
    if (CPLGetLastErrorType() == CE_Failure || CPLGetLastErrorType() == CE_Fatal)
      throw RunError(path.string() + ": write failed (" + gdal::last_error_line() + ")");
  }
  out.commit();
}

void validate_elevation_range(const TerrainStack& s, const std::string& name) {
  for (std::size_t i = 0; i < s.elevation_m.size(); ++i) {
    const double z = s.elevation_m[i];
    if (z < kMinElevationM || z > kMaxElevationM) {
      std::ostringstream os;
      os << name << ": elevation " << z << " m at col " << i % s.grid.cols << ", row " << i / s.grid.cols
         << " is outside " << kMinElevationM << ".." << kMaxElevationM
         << " m (a DEM in another unit, or a nodata value without its tag?)";
      throw InputError(os.str());
    }
  }
}

TerrainStack load_terrain_stack(const fs::path& path) {
  const std::string name = path.string();
  gdal::DatasetPtr ds = gdal::open_raster(path, /*require_georef=*/true);
  const std::string driver = ds->GetDriver() ? ds->GetDriver()->GetDescription() : "";
  if (driver != "GTiff") throw InputError(name + ": not a GeoTIFF (GDAL reads it as " + driver + ")");
  if (ds->GetRasterCount() < 3)
    throw InputError(name + ": expected 3 bands (elevation, land cover, DEM source), found " +
                     std::to_string(ds->GetRasterCount()));
  double gt[6];
  ds->GetGeoTransform(gt);
  if (gt[2] != 0 || gt[4] != 0 || gt[1] <= 0 || gt[5] >= 0 || std::abs(gt[1] + gt[5]) > 1e-9 * gt[1])
    throw InputError(name + ": expected a north-up grid with square cells");

  // A corrupt or hostile header can declare a raster far larger than the file; refuse it
  // before allocating (the whole island at 100 m is about 1.1e8 cells).
  const double cells = static_cast<double>(ds->GetRasterXSize()) * ds->GetRasterYSize();
  if (cells > static_cast<double>(kMaxStackCells))
    throw InputError(name + ": raster of " + std::to_string(ds->GetRasterXSize()) + " x " +
                     std::to_string(ds->GetRasterYSize()) + " cells exceeds the limit of " +
                     std::to_string(kMaxStackCells) + " cells");

  TerrainStack s;
  s.grid.west_m = gt[0];
  s.grid.north_m = gt[3];
  s.grid.cell_m = gt[1];
  s.grid.cols = ds->GetRasterXSize();
  s.grid.rows = ds->GetRasterYSize();
  const OGRSpatialReference* srs = ds->GetSpatialRef();
  char* wkt = nullptr;
  srs->exportToWkt(&wkt);
  s.crs_wkt = wkt ? wkt : "";
  CPLFree(wkt);
  require_metric_projected_crs(s.crs_wkt, name);
  if (!std::isfinite(gt[0]) || !std::isfinite(gt[3]) || !std::isfinite(gt[1]) || std::abs(gt[0]) > kMaxStackCoordinateM ||
      std::abs(gt[3]) > kMaxStackCoordinateM) {
    std::ostringstream os;
    os << name << ": grid origin " << gt[0] << ", " << gt[3] << " m: expected finite coordinates within "
       << kMaxStackCoordinateM << " m of the CRS's origin";
    throw InputError(os.str());
  }
  if (gt[1] < kMinStackCellM || gt[1] > kMaxStackCellM) {
    std::ostringstream os;
    os << name << ": cell size " << gt[1] << " m: expected " << kMinStackCellM << ".." << kMaxStackCellM << " m";
    throw InputError(os.str());
  }
  if (ds->GetRasterXSize() < 2 || ds->GetRasterYSize() < 2)
    throw InputError(name + ": grid of " + std::to_string(ds->GetRasterXSize()) + " x " +
                     std::to_string(ds->GetRasterYSize()) + " cells, expected at least 2 x 2");
  require_true_scale_crs(s.crs_wkt, s.grid, name);
  s.epsg = 0;
  const char* auth = srs->GetAuthorityName(nullptr);
  const char* code = srs->GetAuthorityCode(nullptr);
  if (auth && code && std::strcmp(auth, "EPSG") == 0) s.epsg = std::atoi(code);

  s.elevation_m = gdal::read_band_f32(*ds, 1, name);
  int has_nodata = 0;
  const double nodata = ds->GetRasterBand(1)->GetNoDataValue(&has_nodata);
  std::size_t bad = 0, first_bad = 0;
  for (std::size_t i = 0; i < s.elevation_m.size(); ++i) {
    const float z = s.elevation_m[i];
    if (!std::isfinite(z) || (has_nodata && static_cast<double>(z) == nodata)) {
      if (bad++ == 0) first_bad = i;
    }
  }
  if (bad > 0)
    throw InputError(name + ": elevation band has " + std::to_string(bad) + " nodata/NaN cells (first at col " +
                     std::to_string(first_bad % s.grid.cols) + ", row " + std::to_string(first_bad / s.grid.cols) +
                     ")");
  validate_elevation_range(s, name);
  const auto read_codes = [&](int band, int max_code, const char* what) {
    const std::vector<float> v = gdal::read_band_f32(*ds, band, name);
    std::vector<std::uint8_t> out(v.size());
    for (std::size_t i = 0; i < v.size(); ++i) {
      const float x = v[i];
      if (!(x >= 0 && x <= static_cast<float>(max_code)) || x != std::floor(x))
        throw InputError(name + ": " + what + " band holds " + std::to_string(x) + " at col " +
                         std::to_string(i % s.grid.cols) + ", row " + std::to_string(i / s.grid.cols) +
                         ", expected an integer 0.." + std::to_string(max_code));
      out[i] = static_cast<std::uint8_t>(x);
    }
    return out;
  };
  s.landcover = read_codes(2, kLandClassCount - 1, "land-cover class");
  s.source = read_codes(3, 255, "DEM source");

  // Only skyrelay's own provenance items make up `metadata`, so that a reloaded stack
  // equals the stack that was written: GDAL's items (AREA_OR_POINT, ...) are dropped and
  // the DEM source names go to source_names alone.
  std::map<std::string, std::string> sources;
  if (char** md = ds->GetMetadata()) {
    for (char** p = md; *p; ++p) {
      char* key = nullptr;
      const char* value = CPLParseNameValue(*p, &key);
      if (key && value) {
        const std::string k = key;
        if (k.rfind(kSourceKeyPrefix, 0) == 0)
          sources[k] = value;
        else if (k.rfind(kMetadataPrefix, 0) == 0)
          s.metadata[k] = value;
      }
      CPLFree(key);
    }
  }
  for (std::size_t i = 0;; ++i) {
    const auto it = sources.find(kSourceKeyPrefix + std::to_string(i));
    if (it == sources.end()) break;
    s.source_names.push_back(it->second);
  }
  return s;
}

}  // namespace skyrelay
