#pragma once
// Seeded synthetic terrain for tests and benchmarks: fractal hills, a lake, a forest
// patch and a town on a small grid, built in memory in milliseconds.
#include <cstdint>

#include "terrain/terrain_stack.h"

namespace skyrelay {

/// Options of make_synthetic_terrain().
struct SyntheticTerrainOptions {
  int cols = 256;             ///< grid width, cells (>= 2)
  int rows = 256;             ///< grid height, cells (>= 2)
  double cell_m = 400.0;      ///< cell size, m (> 0)
  std::uint64_t seed = 1;     ///< same seed and options -> identical arrays
  double west_m = 500000.0;   ///< easting of the grid's west edge, m
  double north_m = 800000.0;  ///< northing of the grid's north edge, m
  int epsg = 2157;            ///< CRS recorded in the stack (0: none)
  double base_m = 20.0;       ///< height of the lowest ground, m AMSL
  double relief_m = 400.0;    ///< height range of the hills, m
};

/// Builds the synthetic stack. Elevation is value-noise fBm (5 octaves, largest
/// wavelength a third of the grid), sharpened so valleys are broad; a flat lake (water)
/// sits at the lowest ground of its ellipse, a dense-vegetation patch and a square town
/// (built_up) sit in other quadrants, high ground is sparse vegetation, the rest open.
/// The positions depend on the seed; their centres are recorded in the metadata
/// (SKYRELAY_SYNTHETIC_LAKE / _FOREST / _TOWN as "E,N" in metres). Pure integer hashing
/// and double arithmetic: the same options give the same bytes. Throws InputError for
/// a grid smaller than 2 x 2 or a non-positive cell size.
TerrainStack make_synthetic_terrain(const SyntheticTerrainOptions& options = {});

}  // namespace skyrelay
