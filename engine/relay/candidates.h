#pragma once
// The CS-FUB candidate set P_t (docs/csfub.md): a fixed grid over the region at a few
// altitude levels, plus per-step points above the users, their centroid and the centre
// of their minimum enclosing circle.
#include <cstddef>
#include <span>
#include <vector>

#include "core/geometry.h"
#include "core/grid.h"
#include "relay/scenario.h"

namespace skyrelay {

/// Grid candidates: horizontal sites at the centres of the stride x stride blocks of
/// region cells that tile the region (a cell centre for an odd stride, a cell corner for
/// an even one), times the altitude levels. Index i = level * sites() + site, site = row * cols + col
/// on `sites_grid` (so one 64-bit word of a bitset covers 64 neighbouring sites at one
/// level).
struct CandidateGrid {
  GridSpec sites_grid;          ///< cell size = candidate spacing; centres are the sites
  std::vector<double> levels_agl_m;
  int stride = 1;               ///< spacing / terrain cell

  /// Builds the grid of scenario `s` over region cells `region` (terrain cell size).
  /// validate_scenario_on_terrain guarantees that the region's columns and rows are whole
  /// multiples of the stride; a remainder would be left without sites.
  static CandidateGrid from_scenario(const Scenario& s, const GridSpec& region);

  [[nodiscard]] std::size_t sites() const { return sites_grid.size(); }
  [[nodiscard]] std::size_t size() const { return sites() * levels_agl_m.size(); }
  [[nodiscard]] std::size_t index(std::size_t site, std::size_t level) const { return level * sites() + site; }
  [[nodiscard]] std::size_t site_of(std::size_t i) const { return i % sites(); }
  [[nodiscard]] std::size_t level_of(std::size_t i) const { return i / sites(); }
  /// Horizontal position of candidate i (ITM), and its AGL altitude.
  [[nodiscard]] Point2 position(std::size_t i) const {
    const std::size_t s = site_of(i);
    return sites_grid.itm_from_cell(static_cast<int>(s % sites_grid.cols), static_cast<int>(s / sites_grid.cols));
  }
  [[nodiscard]] double agl_m(std::size_t i) const { return levels_agl_m[level_of(i)]; }
  /// The site nearest to a point (clamped into the grid): the snap used by cached mode.
  [[nodiscard]] std::size_t nearest_site(const Point2& p) const;
};

/// Centre of the smallest circle enclosing `pts` (CGAL Min_circle_2, exact predicates);
/// the point itself for one point. Throws InputError for an empty or non-finite set.
Point2 min_enclosing_circle_centre(std::span<const Point2> pts);
/// Radius of that circle, m.
double min_enclosing_circle_radius(std::span<const Point2> pts);

/// Per-step horizontal sites: above each user (in order), then the users' centroid, then
/// the minimum-enclosing-circle centre. Each is used at every altitude level.
std::vector<Point2> dynamic_candidate_sites(std::span<const Point3> users);

}  // namespace skyrelay
