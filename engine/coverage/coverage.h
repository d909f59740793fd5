#pragma once
// Coverage rasters: RSSI from one transmitter to a receiver above every cell.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <vector>

#include "core/grid.h"
#include "core/progress.h"
#include "coverage/link.h"

namespace skyrelay {

/// One coverage computation. Defaults: a UAV access transmitter (DESIGN §2).
struct CoverageOptions {
  Point2 tx_itm;               ///< transmitter position in the terrain CRS, m
  double tx_agl_m = 120.0;     ///< transmitter height above the surface, m
  double rx_agl_m = 1.5;       ///< receiver height above the surface at each cell centre, m
  double radius_m = 30'000.0;  ///< cells farther than this (horizontally) are left out, m
  LinkBudget budget;           ///< transmit power, gains, frequency
  LinkModel model;             ///< obstruction model and land-cover loss
};

/// A coverage raster on the terrain grid (or a window of it).
struct CoverageRaster {
  GridSpec grid;
  std::vector<float> rssi_dbm;     ///< NaN outside the radius
  std::vector<std::uint8_t> los;   ///< 1 visible, 0 blocked, 255 outside the radius
  Point3 tx;                       ///< transmitter, z m AMSL
};

/// Fills a coverage raster for every cell of the terrain grid. Throws InputError if the
/// transmitter lies outside the terrain, below the surface, or any value is non-finite
/// or out of range (negative radius, ...).
CoverageRaster compute_coverage(const LinkEvaluator& links, const CoverageOptions& options,
                                Progress* progress = nullptr);

/// Writes band 1 RSSI (float32 dBm, nodata NaN) and band 2 LOS (1/0/255, nodata 255)
/// as a tiled, compressed GeoTIFF on the terrain CRS, atomically.
void write_coverage_geotiff(const CoverageRaster& raster, const TerrainStack& terrain,
                            const CoverageOptions& options, const std::filesystem::path& path);

/// Writes a PNG: hillshade, RSSI colour map with colour bar, the threshold contour,
/// the transmitter marker and a scale bar. Atomically.
void write_coverage_png(const CoverageRaster& raster, const TerrainStack& terrain,
                        double contour_dbm, const std::filesystem::path& path);

}  // namespace skyrelay
