#pragma once
// Summary statistics of a terrain stack: grid, extent, class shares, elevation stats
// (printed by `skyrelay terrain info`, written as terrain.json by `terrain prepare`).
#include <array>
#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include "terrain/terrain_stack.h"

namespace skyrelay {

/// Counts and statistics over every cell of a stack.
struct TerrainSummary {
  std::array<std::size_t, kLandClassCount> class_cells{};  ///< cells per LandClass
  std::vector<std::size_t> source_cells;  ///< cells per DEM source index (size = source_names.size())
  std::size_t cells_without_dem = 0;      ///< cells whose source index names no DEM
  double min_elevation_m = 0, max_elevation_m = 0, mean_elevation_m = 0;
  double mean_land_elevation_m = 0;       ///< mean over non-water cells (0 if none)
  Point2 highest_itm;                     ///< centre of the highest cell, in the stack's CRS
};

/// Computes the summary. Throws RunError (via SKYRELAY_CHECK) for an inconsistent stack.
TerrainSummary summarize_terrain(const TerrainStack& stack);

/// Multi-line human-readable report (grid, extent, class shares, elevation stats, sources).
std::string format_terrain_summary(const TerrainStack& stack, const TerrainSummary& summary);

/// The summary as JSON text: grid, extent, class histogram, elevation stats, sources,
/// content hash and provenance metadata.
std::string terrain_summary_json(const TerrainStack& stack, const TerrainSummary& summary);

/// Writes terrain_summary_json() to `path` atomically.
void write_terrain_json(const TerrainStack& stack, const std::filesystem::path& path);

}  // namespace skyrelay
