#include "core/grid.h"

#include <cmath>

namespace skyrelay {

std::optional<CellIndex> GridSpec::cell_from_itm(double e_m, double n_m) const {
  if (!std::isfinite(e_m) || !std::isfinite(n_m)) return std::nullopt;
  const double cf = std::floor(col_f(e_m));
  const double rf = std::floor(row_f(n_m));
  if (cf < 0 || rf < 0 || cf >= cols || rf >= rows) return std::nullopt;
  return CellIndex{static_cast<int>(cf), static_cast<int>(rf)};
}

void GridSpec::geotransform(double gt[6]) const {
  gt[0] = west_m;
  gt[1] = cell_m;
  gt[2] = 0.0;
  gt[3] = north_m;
  gt[4] = 0.0;
  gt[5] = -cell_m;
}

}  // namespace skyrelay
