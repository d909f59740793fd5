#pragma once
// Tiny hand-built terrain stacks for the coverage tests.
#include <limits>

#include "terrain/terrain_stack.h"

namespace skyrelay::test {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

/// A flat stack of cols x rows cells of 400 m at `height_m`, all open land, ITM origin
/// (500000, 700000) at the top-left corner.
inline TerrainStack flat_stack(int cols, int rows, float height_m) {
  TerrainStack t;
  t.grid = GridSpec{.west_m = 500'000.0, .north_m = 700'000.0, .cell_m = 400.0, .cols = cols, .rows = rows};
  t.epsg = 2157;
  t.elevation_m.assign(t.grid.size(), height_m);
  t.landcover.assign(t.grid.size(), static_cast<std::uint8_t>(LandClass::kOpen));
  t.source.assign(t.grid.size(), 0);
  t.source_names = {"synthetic"};
  t.metadata["source"] = "hand-built test stack";
  return t;
}

/// Sets every cell of column `col` to `height_m`: a ridge across the grid (the
/// triangulated surface is a tent whose crest runs along that column's centres).
inline void add_ridge(TerrainStack& t, int col, float height_m) {
  for (int r = 0; r < t.grid.rows; ++r) t.elevation_m[t.grid.index(col, r)] = height_m;
}

}  // namespace skyrelay::test
