#pragma once
// Coverage rasters: RSSI from one transmitter to a receiver above every cell.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/grid.h"
#include "core/units.h"
#include "core/progress.h"
#include "coverage/link.h"
#include "figure/hillshade.h"

namespace skyrelay {

/// One coverage computation. Defaults: a UAV access transmitter (docs/propagation.md).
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
  double k_factor = kStandardK;    ///< effective Earth-radius factor used (from the LOS scene)
  double earth_radius_m = kEarthRadius_m;  ///< Earth radius used, m
  CoverageOptions options;         ///< what it was computed with (the figure prints the link)
};

/// Throws InputError unless `options` is usable on `terrain`: transmitter inside the
/// grid and finite, tx_agl_m and rx_agl_m as validate_terminal_heights says (a negative
/// height puts a terminal inside the ground), radius >= 0 (+inf: every cell), budget and model in range.
void validate_coverage_options(const CoverageOptions& options, const TerrainStack& terrain);

/// The height checks of validate_coverage_options, which need no terrain: throws
/// InputError unless tx_agl_m and rx_agl_m are finite, >= 0 and at most
/// kMaxTerminalHeightM (propagation/validation.h). Commands that load the
/// terrain after parsing (bench) call it first.
void validate_terminal_heights(double tx_agl_m, double rx_agl_m);

/// Look of the coverage PNG.
struct CoverageFigureOptions {
  double contour_dbm = -90.0;     ///< RSSI threshold drawn as a contour (tau_a), dBm
  double rssi_min_dbm = -130.0;   ///< RSSI at the bottom of the colour scale, dBm
  double rssi_max_dbm = -50.0;    ///< RSSI at the top of the colour scale, dBm
  HillshadeOptions shading;       ///< hillshade under the map (the terrain figures' by default)
  int map_size_px = 900;          ///< the longer side of the map panel, pixels (cells are upscaled to it)
  /// The map shows the bounding box of the covered cells, grown by this factor about its
  /// centre and clamped to the grid.
  double crop_margin = 1.08;
};

/// Whether some finite RSSI of the raster lies below rssi_min_dbm or above rssi_max_dbm
/// of the figure's colour scale (drawn in the scale's end colours): the PNG's colour bar
/// then ends in a pointed cap on that side.
struct ColourScaleClipping {
  bool below = false;
  bool above = false;
};
ColourScaleClipping colour_scale_clipping(const CoverageRaster& raster, const CoverageFigureOptions& options);

/// Fills a coverage raster for every cell of the terrain grid. Throws InputError if the
/// transmitter lies outside the terrain, below the surface, or any value is non-finite
/// or out of range (negative radius, ...): see validate_coverage_options.
/// The transmitter stands tx_agl_m above TerrainStack::surface_elevation_m at tx_itm.
/// LOS of every cell comes from one LosScene::visible_raster call (its 255 marks the
/// cells outside the radius); RSSI per cell then runs in parallel (TBB) through
/// LinkEvaluator::evaluate_known_los. Progress: one unit per row.
CoverageRaster compute_coverage(const LinkEvaluator& links, const CoverageOptions& options,
                                Progress* progress = nullptr);

/// Writes band 1 RSSI (float32, unit dBm) and band 2 LOS (1 visible, 0 blocked) as a tiled,
/// compressed GeoTIFF on the terrain CRS, atomically. Both bands are float32 (a GeoTIFF
/// holds one type for all bands) and hold the file's single nodata value, NaN (GDAL_NODATA
/// is one tag per file), outside the radius. Metadata: transmitter, heights, radius, model
/// and its parameters, k, frequency, power and gains, land-cover losses (all from
/// raster.options), terrain hash and provenance, software version, then `extra_metadata`
/// (key, value).
void write_coverage_geotiff(const CoverageRaster& raster, const TerrainStack& terrain,
                            const std::filesystem::path& path,
                            const std::vector<std::pair<std::string, std::string>>& extra_metadata = {});

/// What a coverage GeoTIFF holds, as read back by read_coverage_geotiff.
struct CoverageGeotiffContents {
  std::string metadata_value;      ///< the metadata item asked for ("" if absent)
  std::vector<float> rssi_dbm;     ///< band 1
  std::vector<float> los;          ///< band 2: 1, 0, and 255 where the file holds NaN (outside the radius)
};

/// Reads a GeoTIFF written by write_coverage_geotiff, with its metadata item `key`.
/// nullopt if the file is missing, unreadable, or not a 2-band raster of `grid`'s size.
std::optional<CoverageGeotiffContents> read_coverage_geotiff(const std::filesystem::path& path,
                                                             const GridSpec& grid, const std::string& key);

/// Writes a PNG: hillshade, RSSI colour map with colour bar, the threshold contour,
/// the transmitter marker, a scale bar, a north arrow and the terrain's data attribution
/// (attribution_lines()). Atomically.
void write_coverage_png(const CoverageRaster& raster, const TerrainStack& terrain,
                        double contour_dbm, const std::filesystem::path& path);
/// Same, with every figure setting. The map is cropped to the covered cells (plus
/// crop_margin) and upscaled by an integer factor; RSSI is not interpolated.
void write_coverage_png(const CoverageRaster& raster, const TerrainStack& terrain,
                        const CoverageFigureOptions& figure, const std::filesystem::path& path);

}  // namespace skyrelay
