// The one translation unit of skyrelay that includes CGAL (it needs -frounding-math,
// which CGAL's target spreads to whatever includes it).
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Min_circle_2.h>
#include <CGAL/Min_circle_2_traits_2.h>

#include <cmath>
#include <vector>

#include "core/error.h"
#include "relay/candidates.h"

namespace skyrelay {
namespace {

using Kernel = CGAL::Exact_predicates_exact_constructions_kernel;
using Traits = CGAL::Min_circle_2_traits_2<Kernel>;
using MinCircle = CGAL::Min_circle_2<Traits>;

struct Circle {
  Point2 centre;
  double radius_m;
};

Circle min_circle(std::span<const Point2> pts) {
  if (pts.empty()) throw InputError("minimum enclosing circle of an empty point set");
  // Work relative to the first point: exact either way, but smaller numbers are faster.
  const Point2 o = pts.front();
  std::vector<Kernel::Point_2> p;
  p.reserve(pts.size());
  for (const Point2& q : pts) {
    if (!std::isfinite(q.e_m) || !std::isfinite(q.n_m))
      throw InputError("minimum enclosing circle: non-finite point");
    p.emplace_back(q.e_m - o.e_m, q.n_m - o.n_m);
  }
  MinCircle mc(p.begin(), p.end(), /*randomize=*/true);
  const auto& c = mc.circle();
  const Kernel::Point_2 ctr = c.center();
  return {{CGAL::to_double(ctr.x()) + o.e_m, CGAL::to_double(ctr.y()) + o.n_m},
          std::sqrt(CGAL::to_double(c.squared_radius()))};
}

}  // namespace

Point2 min_enclosing_circle_centre(std::span<const Point2> pts) { return min_circle(pts).centre; }
double min_enclosing_circle_radius(std::span<const Point2> pts) { return min_circle(pts).radius_m; }

}  // namespace skyrelay
