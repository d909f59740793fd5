#include "relay/mobility.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <queue>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/units.h"
#include "relay/random.h"
#include "terrain/crs.h"

namespace skyrelay {
namespace {

constexpr int kDc[8] = {1, -1, 0, 0, 1, 1, -1, -1};
constexpr int kDr[8] = {0, 0, 1, -1, 1, -1, 1, -1};

/// Land walk graph on the region grid: 8-connected, a diagonal step only where both
/// side cells are land (so the straight step never touches a water cell's interior).
class LandGraph {
 public:
  LandGraph(const GridSpec& g, std::vector<std::uint8_t> land) : g_(g), land_(std::move(land)) {
    label_.assign(g.size(), -1);
    int next = 0;
    for (std::size_t i = 0; i < g.size(); ++i) {
      if (!land_[i] || label_[i] >= 0) continue;
      std::vector<std::size_t> stack{i};
      label_[i] = next;
      members_.emplace_back();
      while (!stack.empty()) {
        const std::size_t k = stack.back();
        stack.pop_back();
        members_[next].push_back(k);
        for_neighbours(k, [&](std::size_t n, double) {
          if (label_[n] < 0) {
            label_[n] = next;
            stack.push_back(n);
          }
        });
      }
      ++next;
    }
  }

  [[nodiscard]] bool land(int c, int r) const { return g_.contains(c, r) && land_[g_.index(c, r)]; }
  [[nodiscard]] int label(std::size_t k) const { return label_[k]; }
  [[nodiscard]] const std::vector<std::size_t>& members(int label) const { return members_[label]; }
  [[nodiscard]] const GridSpec& grid() const { return g_; }

  template <class F>
  void for_neighbours(std::size_t k, F&& f) const {
    const int c = static_cast<int>(k % g_.cols), r = static_cast<int>(k / g_.cols);
    for (int i = 0; i < 8; ++i) {
      const int nc = c + kDc[i], nr = r + kDr[i];
      if (!land(nc, nr)) continue;
      if (i >= 4 && !(land(nc, r) && land(c, nr))) continue;
      f(g_.index(nc, nr), i >= 4 ? std::sqrt(2.0) : 1.0);
    }
  }

  /// Shortest land path (cell indices, from..to inclusive), Dijkstra.
  [[nodiscard]] std::vector<std::size_t> path(std::size_t from, std::size_t to) const {
    std::vector<double> dist(g_.size(), std::numeric_limits<double>::infinity());
    std::vector<std::size_t> prev(g_.size(), std::numeric_limits<std::size_t>::max());
    using Item = std::pair<double, std::size_t>;
    std::priority_queue<Item, std::vector<Item>, std::greater<>> pq;
    dist[from] = 0;
    pq.emplace(0.0, from);
    while (!pq.empty()) {
      // Plain variables, not a structured binding: the lambda below captures them.
      const double d = pq.top().first;
      const std::size_t k = pq.top().second;
      pq.pop();
      if (d > dist[k]) continue;
      if (k == to) break;
      for_neighbours(k, [&](std::size_t n, double w) {
        if (d + w < dist[n]) {
          dist[n] = d + w;
          prev[n] = k;
          pq.emplace(d + w, n);
        }
      });
    }
    std::vector<std::size_t> out;
    for (std::size_t k = to; k != std::numeric_limits<std::size_t>::max(); k = prev[k]) {
      out.push_back(k);
      if (k == from) break;
    }
    std::reverse(out.begin(), out.end());
    return out;
  }

  /// True if every cell the segment crosses is land.
  [[nodiscard]] bool segment_on_land(const Point2& a, const Point2& b) const {
    for (const CellIndex& c : cells_on_segment(g_, a, b))
      if (!land(c.col, c.row)) return false;
    return true;
  }

 private:
  GridSpec g_;
  std::vector<std::uint8_t> land_;
  std::vector<int> label_;
  std::vector<std::vector<std::size_t>> members_;
};

/// A point at fractions (fu, fv) in [0, 1) of the way across cell (c, r) of `g` from its
/// north-west corner. Rounding of west + (c + fu) * cell can land the point on the cell's
/// east or south edge (that is, in the next cell, or outside the grid); such a coordinate
/// is nudged back towards the cell centre, so cell_from_itm always gives (c, r).
Point2 point_in_cell(const GridSpec& g, int c, int r, double fu, double fv) {
  const Point2 centre = g.itm_from_cell(c, r);
  Point2 p{g.west_m + (c + fu) * g.cell_m, g.north_m - (r + fv) * g.cell_m};
  for (int k = 0; k < 64 && std::floor(g.col_f(p.e_m)) != c; ++k) p.e_m = std::nextafter(p.e_m, centre.e_m);
  for (int k = 0; k < 64 && std::floor(g.row_f(p.n_m)) != r; ++k) p.n_m = std::nextafter(p.n_m, centre.n_m);
  if (std::floor(g.col_f(p.e_m)) != c) p.e_m = centre.e_m;
  if (std::floor(g.row_f(p.n_m)) != r) p.n_m = centre.n_m;
  return p;
}

/// The cell holding `p`, clamped into the grid (a point on the outer edge, through
/// rounding, belongs to the edge cell).
std::size_t clamped_cell(const GridSpec& g, const Point2& p) {
  const int c = std::clamp(static_cast<int>(std::floor(g.col_f(p.e_m))), 0, g.cols - 1);
  const int r = std::clamp(static_cast<int>(std::floor(g.row_f(p.n_m))), 0, g.rows - 1);
  return g.index(c, r);
}

/// One user's walk.
class Walker {
 public:
  Walker(const LandGraph& graph, Point2 start, SplitMix64& rng, double speed_mps, double pause_s)
      : graph_(graph), pos_(start), rng_(rng), speed_(speed_mps), pause_(pause_s) {
    const auto c = graph.grid().cell_from_itm(start.e_m, start.n_m);
    SKYRELAY_CHECK(c && graph.land(c->col, c->row), "walker starts on land");
    component_ = graph.label(graph.grid().index(c->col, c->row));
  }

  [[nodiscard]] const Point2& position() const { return pos_; }

  void advance(double dt_s) {
    double time_left = dt_s;
    for (int guard = 0; time_left > 0 && guard < 100'000; ++guard) {
      if (pause_left_ > 0) {
        const double d = std::min(pause_left_, time_left);
        pause_left_ -= d;
        time_left -= d;
        continue;
      }
      if (route_.empty()) plan();
      const Point2 target = route_.front();
      const double dist = std::hypot(target.e_m - pos_.e_m, target.n_m - pos_.n_m);
      const double need = dist / speed_;
      if (need <= time_left) {
        pos_ = target;
        route_.erase(route_.begin());
        time_left -= need;
        if (route_.empty()) pause_left_ = pause_;
      } else {
        const double f = speed_ * time_left / dist;
        pos_ = {pos_.e_m + f * (target.e_m - pos_.e_m), pos_.n_m + f * (target.n_m - pos_.n_m)};
        time_left = 0;
      }
    }
  }

 private:
  void plan() {
    const GridSpec& g = graph_.grid();
    const auto& cells = graph_.members(component_);
    const std::size_t dest = cells[rng_.index(cells.size())];
    const int dc = static_cast<int>(dest % g.cols), dr = static_cast<int>(dest / g.cols);
    const double fu = rng_.uniform();
    const double fv = rng_.uniform();
    const Point2 goal = point_in_cell(g, dc, dr, fu, fv);
    const std::vector<std::size_t> cells_path = graph_.path(clamped_cell(g, pos_), dest);
    // Waypoints: the centres of the intermediate cells, then the goal.
    std::vector<Point2> pts;
    for (std::size_t i = 1; i + 1 < cells_path.size(); ++i) {
      const std::size_t k = cells_path[i];
      pts.push_back(g.itm_from_cell(static_cast<int>(k % g.cols), static_cast<int>(k / g.cols)));
    }
    pts.push_back(goal);
    // String pulling: from the current point, jump to the farthest waypoint reachable in
    // a straight line over land.
    route_.clear();
    Point2 from = pos_;
    std::size_t i = 0;
    while (i < pts.size()) {
      std::size_t j = pts.size() - 1;
      while (j > i && !graph_.segment_on_land(from, pts[j])) --j;
      route_.push_back(pts[j]);
      from = pts[j];
      i = j + 1;
    }
  }

  const LandGraph& graph_;
  Point2 pos_;
  SplitMix64& rng_;
  double speed_, pause_;
  double pause_left_ = 0;
  int component_ = 0;
  std::vector<Point2> route_;
};

}  // namespace

std::vector<CellIndex> cells_on_segment(const GridSpec& grid, const Point2& a, const Point2& b) {
  std::vector<CellIndex> out;
  auto push = [&](int c, int r) {
    if (grid.contains(c, r)) out.push_back({c, r});
  };
  const double x0 = grid.col_f(a.e_m), y0 = grid.row_f(a.n_m);
  const double x1 = grid.col_f(b.e_m), y1 = grid.row_f(b.n_m);
  int cx = static_cast<int>(std::floor(x0)), cy = static_cast<int>(std::floor(y0));
  const int ex = static_cast<int>(std::floor(x1)), ey = static_cast<int>(std::floor(y1));
  const double dx = x1 - x0, dy = y1 - y0;
  const int sx = dx > 0 ? 1 : -1, sy = dy > 0 ? 1 : -1;
  const double inf = std::numeric_limits<double>::infinity();
  const double tdx = dx != 0 ? std::abs(1.0 / dx) : inf, tdy = dy != 0 ? std::abs(1.0 / dy) : inf;
  double tmx = dx != 0 ? ((dx > 0 ? (cx + 1 - x0) : (x0 - cx)) * tdx) : inf;
  double tmy = dy != 0 ? ((dy > 0 ? (cy + 1 - y0) : (y0 - cy)) * tdy) : inf;
  push(cx, cy);
  const int max_steps = std::abs(ex - cx) + std::abs(ey - cy) + 2;
  for (int k = 0; k < max_steps && !(cx == ex && cy == ey); ++k) {
    if (std::min(tmx, tmy) > 1.0) break;
    if (std::abs(tmx - tmy) < 1e-12) {  // through a corner: both side cells count
      push(cx + sx, cy);
      push(cx, cy + sy);
      cx += sx;
      cy += sy;
      tmx += tdx;
      tmy += tdy;
    } else if (tmx < tmy) {
      cx += sx;
      tmx += tdx;
    } else {
      cy += sy;
      tmy += tdy;
    }
    push(cx, cy);
  }
  return out;
}

std::vector<std::uint8_t> region_land_mask(const TerrainStack& terrain, const GridSpec& region) {
  std::vector<std::uint8_t> land(region.size(), 0);
  for (int r = 0; r < region.rows; ++r)
    for (int c = 0; c < region.cols; ++c) {
      const Point2 p = region.itm_from_cell(c, r);
      const auto tc = terrain.grid.cell_from_itm(p.e_m, p.n_m);
      land[region.index(c, r)] = tc && terrain.landclass_at(tc->col, tc->row) != LandClass::kWater;
    }
  return land;
}

UserTrajectories generate_user_trajectories(const Scenario& s, const TerrainStack& terrain, std::uint64_t seed,
                                            int steps) {
  const GridSpec g = region_grid(s, terrain);
  LandGraph graph(g, region_land_mask(terrain, g));
  std::vector<std::size_t> land_cells;
  for (std::size_t i = 0; i < g.size(); ++i)
    if (graph.label(i) >= 0) land_cells.push_back(i);
  if (land_cells.empty())
    throw InputError(scenario_origin(s) + ": the region holds no land cell; users move over land only");

  UserTrajectories t;
  t.users = s.users.count;
  t.steps = steps >= 0 ? steps : s.uav.steps;
  if (t.steps < 0 || t.steps > kMaxEpisodeSteps)
    throw InputError("user trajectories: " + std::to_string(t.steps) + " steps requested, expected 0.." +
                     std::to_string(kMaxEpisodeSteps));
  t.dt_s = s.uav.dt_s;
  t.seed = seed;
  t.positions.resize(static_cast<std::size_t>(t.steps + 1) * t.users);

  auto random_land_point = [&](SplitMix64& rng) {
    const std::size_t k = land_cells[rng.index(land_cells.size())];
    const int c = static_cast<int>(k % g.cols), r = static_cast<int>(k / g.cols);
    const double fu = rng.uniform();
    const double fv = rng.uniform();
    return point_in_cell(g, c, r, fu, fv);
  };
  // The common start centre has its own stream; each user has one too, so adding a user
  // never changes the others.
  SplitMix64 centre_rng(seed * 0x9E3779B97F4A7C15ull + 0x5851F42D4C957F2Dull);
  const Point2 centre = random_land_point(centre_rng);
  std::vector<SplitMix64> rngs;
  std::vector<Walker> walkers;
  rngs.reserve(t.users);
  walkers.reserve(t.users);
  for (int u = 0; u < t.users; ++u) {
    rngs.emplace_back(seed * 0x9E3779B97F4A7C15ull + static_cast<std::uint64_t>(u) * 0xD1B54A32D192ED03ull + 1);
    Point2 start;
    if (!s.users.start_itm.empty()) {
      start = s.users.start_itm[u];
      const auto c = g.cell_from_itm(start.e_m, start.n_m);
      if (!c || !graph.land(c->col, c->row))
        throw InputError(scenario_origin(s) + ": key 'users.start_itm': user " + std::to_string(u) +
                         " starts on water or outside the region; users move over land only");
    } else if (s.users.start_radius_m > 0) {
      // Rejection sampling in the disc around the common centre, on land connected to it;
      // the centre's own cell is the fallback.
      const CellIndex cc = *g.cell_from_itm(centre.e_m, centre.n_m);
      const int label = graph.label(g.index(cc.col, cc.row));
      start = centre;
      for (int attempt = 0; attempt < 1000; ++attempt) {
        const double rad = s.users.start_radius_m * std::sqrt(rngs[u].uniform());
        const double ang = 2.0 * kPi * rngs[u].uniform();
        const Point2 p{centre.e_m + rad * std::cos(ang), centre.n_m + rad * std::sin(ang)};
        const auto c = g.cell_from_itm(p.e_m, p.n_m);
        if (c && graph.label(g.index(c->col, c->row)) == label) {
          start = p;
          break;
        }
      }
    } else {
      start = random_land_point(rngs[u]);
    }
    walkers.emplace_back(graph, start, rngs[u], s.users.speed_mps, s.users.pause_s);
  }
  // rngs must not move after the walkers took references.
  for (int step = 0; step <= t.steps; ++step) {
    for (int u = 0; u < t.users; ++u) {
      if (step > 0) walkers[u].advance(t.dt_s);
      const Point2 p = walkers[u].position();
      t.positions[static_cast<std::size_t>(step) * t.users + u] = {
          p.e_m, p.n_m, terrain.surface_elevation_m(p.e_m, p.n_m) + s.users.height_m};
    }
  }
  return t;
}

void write_users_csv(const UserTrajectories& traj, const TerrainStack& terrain, const std::filesystem::path& path) {
  const Wgs84Transform tf = Wgs84Transform::for_stack(terrain);
  AtomicOutput out(path);
  {
    std::ofstream f(out.temp_path());
    if (!f) throw InputError(path.string() + ": cannot write");
    f << "t,time_s,user,e_m,n_m,z_m,lon_deg,lat_deg\n";
    char buf[256];
    for (int t = 0; t <= traj.steps; ++t)
      for (int u = 0; u < traj.users; ++u) {
        const Point3& p = traj.at(t, u);
        const Point2 ll = tf.inverse(p.e_m, p.n_m);
        std::snprintf(buf, sizeof buf, "%d,%.3f,%d,%.3f,%.3f,%.3f,%.7f,%.7f\n", t, t * traj.dt_s, u, p.e_m, p.n_m,
                      p.z_m, ll.e_m, ll.n_m);
        f << buf;
      }
    if (!f.flush()) throw RunError(path.string() + ": write failed");
  }
  out.commit();
}

void write_users_geojson(const UserTrajectories& traj, const TerrainStack& terrain,
                         const std::filesystem::path& path) {
  const Wgs84Transform tf = Wgs84Transform::for_stack(terrain);
  nlohmann::json features = nlohmann::json::array();
  for (int u = 0; u < traj.users; ++u) {
    nlohmann::json coords = nlohmann::json::array();
    for (int t = 0; t <= traj.steps; ++t) {
      const Point3& p = traj.at(t, u);
      const Point2 ll = tf.inverse(p.e_m, p.n_m);
      coords.push_back({std::round(ll.e_m * 1e7) / 1e7, std::round(ll.n_m * 1e7) / 1e7});
    }
    features.push_back({{"type", "Feature"},
                        {"properties", {{"user", u}, {"seed", traj.seed}, {"dt_s", traj.dt_s}, {"steps", traj.steps}}},
                        {"geometry", {{"type", "LineString"}, {"coordinates", coords}}}});
  }
  const nlohmann::json doc = {{"type", "FeatureCollection"}, {"features", features}};
  write_file_atomic(path, doc.dump() + "\n");
}

}  // namespace skyrelay
