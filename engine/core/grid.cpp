#include "core/grid.h"

#include <cmath>
#include <sstream>

namespace skyrelay {

std::optional<CellIndex> GridSpec::cell_from_itm(double e_m, double n_m) const {
  if (!std::isfinite(e_m) || !std::isfinite(n_m)) return std::nullopt;
  const double cf = std::floor(col_f(e_m));
  const double rf = std::floor(row_f(n_m));
  if (cf < 0 || rf < 0 || cf >= cols || rf >= rows) return std::nullopt;
  return CellIndex{static_cast<int>(cf), static_cast<int>(rf)};
}

std::string outside_centres_text(const GridSpec& g) {
  std::ostringstream os;
  os.precision(10);
  const double h = 0.5 * g.cell_m;
  os << "lies within half a cell of the terrain's edge, outside the LOS mesh, which joins the cell centres (E "
     << g.west_m + h << "-" << g.east_m() - h << ", N " << g.south_m() + h << "-" << g.north_m - h << ")";
  return os.str();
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
