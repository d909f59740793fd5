#include "relay/candidates.h"

#include <algorithm>
#include <cmath>

namespace skyrelay {

CandidateGrid CandidateGrid::from_scenario(const Scenario& s, const GridSpec& region) {
  CandidateGrid c;
  c.stride = std::max(1, static_cast<int>(std::lround(s.candidates.spacing_m / region.cell_m)));
  c.sites_grid = region;
  c.sites_grid.cell_m = region.cell_m * c.stride;
  c.sites_grid.cols = region.cols / c.stride;
  c.sites_grid.rows = region.rows / c.stride;
  c.levels_agl_m = s.candidates.altitudes_agl_m;
  return c;
}

std::size_t CandidateGrid::nearest_site(const Point2& p) const {
  const int col = std::clamp(static_cast<int>(std::floor(sites_grid.col_f(p.e_m))), 0, sites_grid.cols - 1);
  const int row = std::clamp(static_cast<int>(std::floor(sites_grid.row_f(p.n_m))), 0, sites_grid.rows - 1);
  return sites_grid.index(col, row);
}

std::vector<Point2> dynamic_candidate_sites(std::span<const Point3> users) {
  std::vector<Point2> out;
  std::vector<Point2> flat;
  Point2 centroid{0, 0};
  for (const Point3& u : users) {
    out.push_back({u.e_m, u.n_m});
    flat.push_back({u.e_m, u.n_m});
    centroid.e_m += u.e_m;
    centroid.n_m += u.n_m;
  }
  if (users.empty()) return out;
  centroid.e_m /= static_cast<double>(users.size());
  centroid.n_m /= static_cast<double>(users.size());
  out.push_back(centroid);
  out.push_back(min_enclosing_circle_centre(flat));
  return out;
}

}  // namespace skyrelay
