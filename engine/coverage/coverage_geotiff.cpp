// GeoTIFF output of a coverage raster (GDAL GTiff driver, written atomically).
#include <cpl_error.h>
#include <gdal_priv.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/provenance.h"
#include "core/version.h"
#include "coverage/coverage.h"
#include "terrain/gdal_env.h"
#include "terrain/gdal_raii.h"

namespace skyrelay {
namespace {

std::string num(double v) {
  std::ostringstream os;
  os.precision(12);
  os << v;
  return os.str();
}

void write_band(GDALDataset& ds, int band, const std::vector<float>& data, const GridSpec& g,
                const char* description, const std::filesystem::path& path, const gdal::ErrorCollector& errors) {
  GDALRasterBand* b = ds.GetRasterBand(band);
  b->SetDescription(description);
  if (b->RasterIO(GF_Write, 0, 0, g.cols, g.rows, const_cast<float*>(data.data()), g.cols, g.rows,
                  GDT_Float32, 0, 0) != CE_None) {
    throw RunError(path.string() + ": cannot write band " + std::to_string(band) + ": " + errors.failure());
  }
}

}  // namespace

void write_coverage_geotiff(const CoverageRaster& raster, const TerrainStack& terrain,
                            const std::filesystem::path& path,
                            const std::vector<std::pair<std::string, std::string>>& extra_metadata) {
  const GridSpec& g = raster.grid;
  const CoverageOptions& options = raster.options;
  SKYRELAY_CHECK(raster.rssi_dbm.size() == g.size() && raster.los.size() == g.size(),
                 "coverage raster arrays do not match its grid");
  ensure_gdal_ready();
  GDALDriver* driver = GetGDALDriverManager()->GetDriverByName("GTiff");
  if (!driver) throw RunError("GDAL has no GTiff driver");

  AtomicOutput out(path);
  gdal::ErrorCollector errors;  // a write that fails (a full disk) says why first
  {
    const char* create_options[] = {"TILED=YES",      "BLOCKXSIZE=256",   "BLOCKYSIZE=256",
                                    "COMPRESS=DEFLATE", "PREDICTOR=3",    "BIGTIFF=IF_SAFER",
                                    nullptr};
    gdal::DatasetPtr ds(driver->Create(out.temp_path().c_str(), g.cols, g.rows, 2, GDT_Float32,
                                 const_cast<char**>(create_options)));
    if (!ds) throw RunError(path.string() + ": cannot create GeoTIFF: " + errors.failure());
    double gt[6];
    g.geotransform(gt);
    ds->SetGeoTransform(gt);
    if (!terrain.crs_wkt.empty()) ds->SetProjection(terrain.crs_wkt.c_str());

    // A GeoTIFF holds one nodata value for all its bands (the GDAL_NODATA tag): NaN, which
    // both bands hold outside the radius, so GIS tools mask the same cells in each.
    constexpr float kNoData = std::numeric_limits<float>::quiet_NaN();
    ds->GetRasterBand(1)->SetNoDataValue(kNoData);
    write_band(*ds, 1, raster.rssi_dbm, g, "rssi_dbm", path, errors);
    ds->GetRasterBand(1)->SetUnitType("dBm");
    std::vector<float> los(raster.los.size());
    std::transform(raster.los.begin(), raster.los.end(), los.begin(),
                   [](std::uint8_t v) { return v == 255 ? kNoData : static_cast<float>(v); });
    write_band(*ds, 2, los, g, "los (1 visible, 0 blocked, nodata outside radius)", path, errors);

    // Provenance first (the terrain's sources and attributions), then this product's keys.
    for (const auto& [key, value] : terrain.metadata)
      ds->SetMetadataItem(("terrain_" + key).c_str(), value.c_str());
    const LinkModel& m = options.model;
    const std::pair<const char*, std::string> items[] = {
        {"product", "skyrelay coverage raster"},
        {"software", software_id()},
        {"tx_e_m", num(raster.tx.e_m)},
        {"tx_n_m", num(raster.tx.n_m)},
        {"tx_z_m_amsl", num(raster.tx.z_m)},
        {"tx_agl_m", num(options.tx_agl_m)},
        {"rx_agl_m", num(options.rx_agl_m)},
        {"radius_m", num(options.radius_m)},
        {"model", obstruction_model_name(m.model)},
        {"constant_nlos_db", num(m.constant_nlos_db)},
        {"deygout_max_edges", std::to_string(m.deygout_max_edges)},
        {"diffraction_on_los", m.diffraction_on_los ? "true" : "false"},
        {"landcover_at_ground", m.landcover_at_ground ? "true" : "false"},
        {"landcover_loss_db", [&] {
           std::ostringstream os;
           for (std::size_t c = 0; c < kLandClassNames.size(); ++c)
             os << (c ? "," : "") << kLandClassNames[c] << "=" << num(m.landcover_loss.loss_db[c]);
           return os.str();
         }()},
        {"k_factor", std::isinf(raster.k_factor) ? std::string("inf") : num(raster.k_factor)},
        {"earth_radius_m", num(raster.earth_radius_m)},
        {"freq_ghz", num(options.budget.freq_ghz)},
        {"tx_power_dbm", num(options.budget.tx_power_dbm)},
        {"tx_gain_dbi", num(options.budget.tx_gain_dbi)},
        {"rx_gain_dbi", num(options.budget.rx_gain_dbi)},
        {"los_values", "1 visible, 0 blocked, NaN (nodata) outside the radius (band 2)"},
        {"rssi_formula", "P_tx + G_tx + G_rx - path_loss - obstruction - landcover"},
        {"terrain_hash", terrain.content_hash()},
    };
    for (const auto& [key, value] : items) ds->SetMetadataItem(key, value.c_str());
    for (const auto& [key, value] : extra_metadata) ds->SetMetadataItem(key.c_str(), value.c_str());

    // Closing flushes the tiles; GDAL 3.6's GDALClose returns nothing, so read the error state.
    CPLErrorReset();
    GDALClose(GDALDataset::ToHandle(ds.release()));
    if (CPLGetLastErrorType() >= CE_Failure)
      throw RunError(path.string() + ": write failed (" + errors.failure() + ")");
  }
  out.commit();
}

std::optional<CoverageGeotiffContents> read_coverage_geotiff(const std::filesystem::path& path,
                                                             const GridSpec& grid, const std::string& key) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return std::nullopt;
  ensure_gdal_ready();
  CPLErrorReset();
  CPLPushErrorHandler(CPLQuietErrorHandler);
  gdal::DatasetPtr ds(GDALDataset::FromHandle(GDALOpenEx(path.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY,
                                                         nullptr, nullptr, nullptr)));
  std::optional<CoverageGeotiffContents> out;
  if (ds && ds->GetRasterCount() == 2 && ds->GetRasterXSize() == grid.cols && ds->GetRasterYSize() == grid.rows) {
    CoverageGeotiffContents c;
    const char* v = ds->GetMetadataItem(key.c_str());
    c.metadata_value = v ? v : "";
    c.rssi_dbm.resize(grid.size());
    c.los.resize(grid.size());
    if (ds->GetRasterBand(1)->RasterIO(GF_Read, 0, 0, grid.cols, grid.rows, c.rssi_dbm.data(), grid.cols, grid.rows,
                                       GDT_Float32, 0, 0) == CE_None &&
        ds->GetRasterBand(2)->RasterIO(GF_Read, 0, 0, grid.cols, grid.rows, c.los.data(), grid.cols, grid.rows,
                                       GDT_Float32, 0, 0) == CE_None) {
      for (float& l : c.los)
        if (std::isnan(l)) l = 255.0f;
      out = std::move(c);
    }
  }
  ds.reset();
  CPLPopErrorHandler();
  CPLErrorReset();
  return out;
}

}  // namespace skyrelay
