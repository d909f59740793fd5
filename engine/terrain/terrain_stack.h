#pragma once
// The terrain stack: elevation, land-cover class and DEM source on one north-up grid
// in a projected CRS (EPSG:2157 by default), as built by `skyrelay terrain prepare`.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "core/grid.h"
#include "core/land_class.h"

namespace skyrelay {


/// Elevation, land cover and DEM source index on one grid. Arrays are row-major,
/// row 0 at the north edge, `grid.size()` entries each.
struct TerrainStack {
  GridSpec grid;
  std::string crs_wkt;                 ///< WKT of the grid's CRS
  int epsg = 2157;                     ///< EPSG code of the CRS (0 if none)
  std::vector<float> elevation_m;      ///< metres AMSL; ocean clamped to 0
  std::vector<std::uint8_t> landcover; ///< LandClass codes
  std::vector<std::uint8_t> source;    ///< index into source_names of the DEM used per cell
  std::vector<std::string> source_names; ///< DEM source file names (or "synthetic")
  /// Provenance, written as GeoTIFF metadata. Keys start with "SKYRELAY_"; only those
  /// are read back (and not SKYRELAY_DEM_SOURCE_<i>, which source_names holds), so a
  /// written and reloaded stack has the same metadata map as the one written.
  std::map<std::string, std::string> metadata;

  [[nodiscard]] float elevation_at(int col, int row) const { return elevation_m[grid.index(col, row)]; }
  [[nodiscard]] LandClass landclass_at(int col, int row) const {
    return static_cast<LandClass>(landcover[grid.index(col, row)]);
  }
  /// Height (m AMSL, no curvature) of the triangulated terrain surface at a point of the
  /// grid's CRS: vertices at cell centres, each quad of four centres split into two
  /// triangles along its NW-SE diagonal (the same surface the LOS mesh uses). Points
  /// outside the centre hull are clamped to the nearest edge. Use it to place terminals.
  [[nodiscard]] double surface_elevation_m(double e_m, double n_m) const;
  /// Stable hash of grid + arrays, used as a cache key by later stages.
  [[nodiscard]] std::string content_hash() const;
};

/// Largest stack load_terrain_stack() accepts, in cells (about 5 GB of arrays).
inline constexpr std::size_t kMaxStackCells = 400'000'000;
/// Cell sizes a stack may have, m: the engine's geometry (curvature, Fresnel zones, the
/// knife edge) is built for cells of metres to kilometres.
inline constexpr double kMinStackCellM = 0.1;
inline constexpr double kMaxStackCellM = 100'000.0;
/// Largest |easting| or |northing| of a stack's origin, m: beyond the Earth's size no
/// projected CRS places a grid.
inline constexpr double kMaxStackCoordinateM = 1e8;
/// Accepted range of a stack's elevations, m: the deepest ocean trench to above the
/// highest summit. A value outside is a DEM in another unit or an untagged nodata value
/// (-1e30, -32768 m), which would stand as a wall or a pit in every ray.
inline constexpr double kMinElevationM = -12'000.0, kMaxElevationM = 9'000.0;

/// Throws InputError "<name>: elevation ... is outside ..." unless every elevation lies in
/// kMinElevationM..kMaxElevationM (load_terrain_stack and terrain prepare check it).
void validate_elevation_range(const TerrainStack& stack, const std::string& name);

/// Reads a terrain stack GeoTIFF written by write_terrain_stack(). Throws InputError
/// (naming the file) if it is missing, not a GeoTIFF, not georeferenced, has fewer than
/// three bands, or holds nodata/NaN elevations, and says "truncated or corrupt" when the
/// file is cut short or its pixels cannot be read. `metadata` gets the file's SKYRELAY_*
/// items except SKYRELAY_DEM_SOURCE_<i>, which become source_names.
TerrainStack load_terrain_stack(const std::filesystem::path& path);

/// The values of the land-cover band, for a stack's SKYRELAY_BANDS item: "0 water, 1 open, ...".
std::string landcover_band_values();

/// Writes the stack as a 3-band float32 GeoTIFF (elevation_m, landcover_class,
/// dem_source), tiled and DEFLATE-compressed, with band descriptions and metadata.
/// Written atomically (temp file + rename).
void write_terrain_stack(const TerrainStack& stack, const std::filesystem::path& path);

}  // namespace skyrelay
