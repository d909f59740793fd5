#pragma once
// Small in-memory terrain stacks for the raycast tests (the TerrainStack struct filled
// directly: no files, no GDAL).
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "terrain/terrain_stack.h"

namespace skyrelay::test {

/// A stack on an ITM-like grid (large absolute coordinates, like the real data), with
/// the given elevations (row-major, row 0 north). Land cover "open", source "synthetic".
inline TerrainStack make_stack(int cols, int rows, double cell_m, std::vector<float> elevation_m,
                               double west_m = 400'000.0, double north_m = 980'000.0) {
  TerrainStack t;
  t.grid = GridSpec{west_m, north_m, cell_m, cols, rows};
  t.epsg = 2157;
  t.elevation_m = std::move(elevation_m);
  t.landcover.assign(t.grid.size(), 1);
  t.source.assign(t.grid.size(), 0);
  t.source_names = {"synthetic"};
  return t;
}

inline TerrainStack make_flat(int cols, int rows, double cell_m, float height_m) {
  return make_stack(cols, rows, cell_m, std::vector<float>(static_cast<std::size_t>(cols) * rows, height_m));
}

/// Seeded rolling terrain: random Gaussian hills and ridges over a 0 m sea that covers
/// the western quarter, heights rounded to whole metres like an Int16 DEM.
inline TerrainStack make_hills(std::uint64_t seed, int cols, int rows, double cell_m = 400.0) {
  std::mt19937_64 rng(seed);
  auto uni = [&](double lo, double hi) {
    return lo + (hi - lo) * (static_cast<double>(rng() >> 11) * 0x1.0p-53);
  };
  struct Hill { double c, r, sc, sr, h; };
  std::vector<Hill> hills(60);
  for (auto& h : hills)
    h = {uni(0, cols), uni(0, rows), uni(2, 25), uni(2, 25), uni(-80, 500)};
  std::vector<float> z(static_cast<std::size_t>(cols) * rows);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      double v = 60.0 + 25.0 * std::sin(0.11 * c) * std::cos(0.07 * r);
      for (const auto& h : hills) {
        const double dc = (c - h.c) / h.sc, dr = (r - h.r) / h.sr;
        v += h.h * std::exp(-0.5 * (dc * dc + dr * dr));
      }
      if (c < cols / 4 || v < 0.0) v = 0.0;
      z[static_cast<std::size_t>(r) * cols + c] = static_cast<float>(std::round(v));
    }
  return make_stack(cols, rows, cell_m, std::move(z));
}

/// Point3 at the centre of cell (c, r), `agl_m` above the cell's elevation.
inline Point3 above_cell(const TerrainStack& t, int c, int r, double agl_m) {
  const Point2 p = t.grid.itm_from_cell(c, r);
  return {p.e_m, p.n_m, t.elevation_at(c, r) + agl_m};
}

}  // namespace skyrelay::test
