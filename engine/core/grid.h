#pragma once
// A north-up raster grid in a projected CRS, with square cells.
#include <cstddef>
#include <optional>
#include <string>

#include "core/geometry.h"

namespace skyrelay {

/// North-up grid with square cells. Cell (col, row) spans
/// e in [west_m + col*cell_m, west_m + (col+1)*cell_m) and
/// n in (north_m - (row+1)*cell_m, north_m - row*cell_m]; its centre is the sample point.
struct GridSpec {
  double west_m = 0.0;   ///< easting of the left edge, m
  double north_m = 0.0;  ///< northing of the top edge, m
  double cell_m = 400.0; ///< cell size, m
  int cols = 0;
  int rows = 0;

  [[nodiscard]] std::size_t size() const { return static_cast<std::size_t>(cols) * rows; }
  [[nodiscard]] double east_m() const { return west_m + cols * cell_m; }
  [[nodiscard]] double south_m() const { return north_m - rows * cell_m; }
  [[nodiscard]] std::size_t index(int col, int row) const {
    return static_cast<std::size_t>(row) * cols + col;
  }
  [[nodiscard]] bool contains(int col, int row) const {
    return col >= 0 && row >= 0 && col < cols && row < rows;
  }
  /// Centre of a cell in the grid's CRS.
  [[nodiscard]] Point2 itm_from_cell(int col, int row) const {
    return {west_m + (col + 0.5) * cell_m, north_m - (row + 0.5) * cell_m};
  }
  /// Cell holding a point, or nullopt if the point lies outside the grid.
  [[nodiscard]] std::optional<CellIndex> cell_from_itm(double e_m, double n_m) const;
  /// Whether a point lies in the hull of the cell centres (edges included): the part of the
  /// grid that the LOS mesh, whose vertices are the cell centres, covers. The outermost
  /// half-cell all round is outside it.
  [[nodiscard]] bool within_centres(double e_m, double n_m) const {
    const double h = 0.5 * cell_m;
    return e_m >= west_m + h && e_m <= east_m() - h && n_m >= south_m() + h && n_m <= north_m - h;
  }
  /// Continuous cell coordinates: (0.5, 0.5) is the centre of cell (0, 0).
  [[nodiscard]] double col_f(double e_m) const { return (e_m - west_m) / cell_m; }
  [[nodiscard]] double row_f(double n_m) const { return (north_m - n_m) / cell_m; }
  /// GDAL geotransform (6 doubles).
  void geotransform(double gt[6]) const;
  /// Centre of the grid's extent.
  [[nodiscard]] Point2 centre() const { return {west_m + 0.5 * cols * cell_m, north_m - 0.5 * rows * cell_m}; }

  friend bool operator==(const GridSpec&, const GridSpec&) = default;
};

/// "lies within half a cell of the terrain's edge, outside the LOS mesh, ... (E a-b, N c-d)":
/// the end of an error for a position that is in the grid but not within_centres.
[[nodiscard]] std::string outside_centres_text(const GridSpec& grid);

}  // namespace skyrelay
