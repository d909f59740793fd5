#pragma once
// Building the terrain stack from source rasters (`skyrelay terrain prepare`):
// data-folder search, DEM fusion, land-cover classes, cache, and the output products.
//
// Every input is warped by GDAL (GDALWarp) onto the target grid, whatever its CRS:
// - a DEM whose native cell is finer than (or equal to) the target cell is
//   average-resampled, a coarser one cubic-resampled; where several DEMs are valid, the
//   one with the finest native cell wins (ties keep the given order);
// - land cover takes the modal code per cell ("mode") and is mapped through a CSV class
//   table; the land/ocean mask ("mode" too) sets ocean cells to water at 0 m and inland
//   water (mask value 2) to water; land-cover nodata becomes water;
// - ocean cells no DEM covers get 0 m and source index kNoDemSource; any other cell without
//   a DEM value (a nodata void, or land beyond the DEMs' edge) is an InputError.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/progress.h"
#include "terrain/terrain_stack.h"

namespace skyrelay {

/// Default file names inside the data folder (those of the Ireland data set).
inline constexpr const char* kDefaultGebcoDem = "dem_ireland_src.tif";
inline constexpr const char* kDefaultShannonDem = "dem_shannon_mapzen_z10_src.tif";
inline constexpr const char* kDefaultLandcover = "landcover_clc2018_ireland_src.tif";
inline constexpr const char* kDefaultLandmask = "landmask_gshhg_f_ireland_15s.tif";
/// Default land-cover class table, relative to the source tree.
inline constexpr const char* kDefaultClassTable = "assets/clc_to_class.csv";
/// Band-3 value of ocean cells that no DEM covers (their elevation is set to 0 m).
inline constexpr std::uint8_t kNoDemSource = 255;
/// Version of the stack layout and of the cache key; bump when either changes.
inline constexpr const char* kTerrainFormatVersion = "skyrelay-terrain-2";

/// Options of `terrain prepare`. Paths left empty are taken from the data folder.
struct PrepareOptions {
  /// Data folder; if unset, searched as described at find_data_dir().
  std::optional<std::filesystem::path> data_dir;
  /// DEM files or directories of DEM tiles (mosaicked with GDALBuildVRT), any CRS.
  /// Empty: the data folder's Shannon SRTM DEM and GEBCO DEM.
  std::vector<std::filesystem::path> dems;
  /// Categorical land-cover raster (CORINE level-3 codes by default). Unset: data folder.
  std::optional<std::filesystem::path> landcover;
  /// Land/ocean mask raster (0 ocean, 1 land, 2 inland water). Unset: data folder.
  std::optional<std::filesystem::path> landmask;
  /// CSV mapping land-cover codes to classes. Unset: assets/clc_to_class.csv.
  std::optional<std::filesystem::path> class_table;
  /// Target cell size, m (CRS units). Must be > 0.
  double res_m = 400.0;
  /// Extent in the target CRS, m; snapped outwards to multiples of res_m.
  double west_m = 400000.0;
  double south_m = 500000.0;
  double east_m = 780000.0;
  double north_m = 980000.0;
  /// EPSG code of the target CRS (2157: Irish Transverse Mercator).
  int epsg = 2157;
  /// Raise land (non-ocean) cells whose fused height is below 0 m (bathymetry that cubic
  /// resampling spreads over coastal cells) to 0 m.
  bool floor_land_at_sea_level = true;
  /// Extra attribution lines for the outputs' metadata (for user-supplied data; the
  /// Ireland files' attributions are added automatically).
  std::vector<std::string> attributions;
};

/// The snapped output grid of `options`. Throws InputError for a non-positive or
/// non-finite resolution or an empty/non-finite extent.
GridSpec terrain_grid(const PrepareOptions& options);

/// The Ireland data that ships with skyrelay, relative to the checkout (and to the working
/// directory): GEBCO, Shannon SRTM, CORINE and GSHHG rasters with their PROVENANCE.md.
inline constexpr const char* kShippedDataDir = "assets/data/ireland";

/// Directories searched for the data folder, in order: `explicit_dir`, $SKYRELAY_DATA,
/// then kShippedDataDir under the working directory and under the source tree (the
/// source tree is found from the running executable, /proc/self/exe).
std::vector<std::filesystem::path> data_search_path(const std::optional<std::filesystem::path>& explicit_dir);

/// The first directory of data_search_path() that holds any of the default data files
/// (an explicit directory is taken as is if it exists). Throws InputError listing every
/// place it looked.
std::filesystem::path find_data_dir(const std::optional<std::filesystem::path>& explicit_dir);

/// One resolved input file (or tile directory) and its SHA-256.
struct TerrainInput {
  std::string role;             ///< "dem", "landcover", "landmask" or "class_table"
  std::filesystem::path path;   ///< as resolved
  std::string sha256;           ///< of the file, or of the sorted tile list for a directory
  std::vector<std::string> tile_sha256;  ///< each tile's own, for a directory (sorted by name)
};

/// Inputs, grid and cache key of one prepare run, resolved without reading pixels.
struct TerrainPlan {
  PrepareOptions options;
  GridSpec grid;
  std::vector<TerrainInput> inputs;  ///< DEMs in the given order, then landcover, landmask, class_table
  std::string cache_key;             ///< SHA-256 over format version, input hashes and every option
};

/// Resolves and hashes the inputs of `options`. Throws InputError for missing files.
TerrainPlan plan_terrain(const PrepareOptions& options);

/// Builds the terrain stack in memory (see the file comment for the rules). Throws
/// InputError naming the file for unreadable or ungeoreferenced inputs, land-cover codes
/// missing from the class table, or an extent outside all DEM data.
TerrainStack prepare_terrain(const PrepareOptions& options, Progress* progress = nullptr);
/// The same, from an already resolved plan.
TerrainStack prepare_terrain(const TerrainPlan& plan, Progress* progress = nullptr);

/// Writes terrain.tif (write_terrain_stack) and, beside it with the same stem, the
/// hillshade PNG and the JSON summary. Each file is written atomically; the GeoTIFF last.
void write_terrain_products(const TerrainStack& stack, const std::filesystem::path& tif_path);

/// Outcome of prepare_terrain_cached().
struct PrepareResult {
  TerrainStack stack;
  bool reused = false;     ///< true: the existing GeoTIFF had this run's cache key (sidecars may be rewritten)
  std::string cache_key;
  std::string reason;      ///< why it was reused or rebuilt, one line
};

/// prepare_terrain() + write_terrain_products(), unless `tif_path` already exists with
/// metadata SKYRELAY_CACHE_KEY equal to this run's key, in which case the existing stack
/// is loaded instead. The PNG and JSON beside it are kept only if the JSON records the
/// same key and the PNG is not newer than the JSON (a run killed part-way can leave its
/// own PNG/JSON beside another run's GeoTIFF); otherwise both are rewritten from the
/// loaded stack. Any changed input byte or option changes the key and forces a rebuild.
PrepareResult prepare_terrain_cached(const PrepareOptions& options, const std::filesystem::path& tif_path,
                                     Progress* progress = nullptr);

/// Sibling path of a terrain GeoTIFF with another extension (".png", ".json").
std::filesystem::path terrain_sidecar(const std::filesystem::path& tif_path, const char* extension);

}  // namespace skyrelay
