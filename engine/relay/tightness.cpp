#include "relay/tightness.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <bit>
#include <cmath>
#include <limits>

#include "core/error.h"
#include "core/parallel.h"
#include "relay/mobility.h"
#include "relay/reach.h"
#include "relay/simulator.h"

namespace skyrelay {

void validate_tightness_config(const TightnessConfig& c, const Scenario& s) {
  if (!(c.dense_spacing_m > 0) || !std::isfinite(c.dense_spacing_m))
    throw InputError("tightness: dense spacing must be a finite number > 0 m");
  if (!(c.dense_agl_step_m > 0) || !std::isfinite(c.dense_agl_step_m))
    throw InputError("tightness: dense altitude step must be a finite number > 0 m");
  if (!(c.dense_min_agl_m <= c.dense_max_agl_m) || !std::isfinite(c.dense_min_agl_m) || !std::isfinite(c.dense_max_agl_m))
    throw InputError("tightness: dense altitudes: expected finite min <= max");
  if (c.dense_min_agl_m < s.uav.min_agl_m || c.dense_max_agl_m > s.uav.max_agl_m)
    throw InputError("tightness: dense altitudes must lie within the UAV's range [uav.min_agl_m, uav.max_agl_m]");
  if (c.refine_starts < 0 || c.refine_moves < 0 || c.refine_coarse_steps < 1)
    throw InputError("tightness: refinement counts must be >= 0 and the coarse step >= 1");
  const double region_m = std::max(s.region.width_m, s.region.height_m);
  if (region_m / c.dense_spacing_m > 20000) throw InputError("tightness: dense spacing too fine for the region");
}

namespace {

std::vector<double> dense_levels(const TightnessConfig& c) {
  std::vector<double> out;
  for (double a = c.dense_min_agl_m; a <= c.dense_max_agl_m + 1e-9; a += c.dense_agl_step_m) out.push_back(a);
  return out;
}

/// Score of a point for the climb, compared lexicographically: users served, then how
/// close the best unserved user is to service (min(access - tau_a, backhaul - tau_b); +inf
/// when all are served), then the served users' worst margin.
struct Score {
  int served = 0;
  double next = -std::numeric_limits<double>::infinity();
  double margin = -std::numeric_limits<double>::infinity();
  bool operator>(const Score& o) const {
    if (served != o.served) return served > o.served;
    if (next != o.next) return next > o.next;
    return margin > o.margin;
  }
};

Score score_links(const RelayWorld& w, const LinkSnapshot& l) {
  const Scenario& s = w.scenario();
  const double bh = l.backhaul_rssi_dbm - s.link.tau_backhaul_dbm;
  Score sc;
  sc.served = l.served;
  sc.margin = l.served > 0 ? std::numeric_limits<double>::infinity() : -std::numeric_limits<double>::infinity();
  bool unserved = false;
  for (std::size_t u = 0; u < l.access_rssi_dbm.size(); ++u) {
    const double m = std::min(l.access_rssi_dbm[u] - s.link.tau_access_dbm, bh);
    if (l.served_mask >> u & 1) {
      sc.margin = std::min(sc.margin, m);
    } else {
      sc.next = std::max(sc.next, m);
      unserved = true;
    }
  }
  if (!unserved) sc.next = std::numeric_limits<double>::infinity();
  return sc;
}

}  // namespace

DenseCsfub::DenseCsfub(const RelayWorld& world, const TightnessConfig& c) : world_(world), levels_(dense_levels(c)) {
  validate_tightness_config(c, world.scenario());
  const GridSpec& r = world.region();
  sites_grid_.west_m = r.west_m;
  sites_grid_.north_m = r.north_m;
  sites_grid_.cell_m = c.dense_spacing_m;
  sites_grid_.cols = static_cast<int>(std::floor((r.east_m() - r.west_m) / c.dense_spacing_m + 1e-9));
  sites_grid_.rows = static_cast<int>(std::floor((r.north_m - r.south_m()) / c.dense_spacing_m + 1e-9));
  if (sites_grid_.cols < 1 || sites_grid_.rows < 1) throw InputError("tightness: dense spacing larger than the region");
  sites_.reserve(sites_grid_.size());
  for (int row = 0; row < sites_grid_.rows; ++row)
    for (int col = 0; col < sites_grid_.cols; ++col) sites_.push_back(sites_grid_.itm_from_cell(col, row));
  backhaul_.assign(size(), 0);
  mask_.assign(size(), 0);
}

int DenseCsfub::evaluate(std::span<const Point3> users) {
  const std::size_t U = users.size();
  SKYRELAY_CHECK(U >= 1 && U <= 64, "1..64 users");
  const std::size_t L = levels_.size();
  // Candidates within range of some user, per user.
  std::vector<std::uint32_t> cand;
  std::vector<std::uint8_t> cand_user;
  std::vector<Point3> cand_pos;
  std::vector<double> range(U);
  for (std::size_t u = 0; u < U; ++u) {
    range[u] = ground_access_range_m(world_, users[u]);
    const CellWindow win = window_around(sites_grid_, users[u], range[u]);
    for (int row = win.r0; row <= win.r1; ++row)
      for (int col = win.c0; col <= win.c1; ++col) {
        const std::size_t site = sites_grid_.index(col, row);
        for (std::size_t l = 0; l < L; ++l) {
          const Point3 p = world_.above_surface(sites_[site].e_m, sites_[site].n_m, levels_[l]);
          if (distance_3d_m(p, users[u]) > range[u]) continue;
          cand.push_back(static_cast<std::uint32_t>(site * L + l));
          cand_user.push_back(static_cast<std::uint8_t>(u));
          cand_pos.push_back(p);
        }
      }
  }
  // Backhaul of the candidates not seen before (each candidate written by one task).
  std::vector<std::uint32_t> unknown;
  for (std::uint32_t i : cand)
    if (backhaul_[i] == 0) {
      backhaul_[i] = 3;  // queued
      unknown.push_back(i);
    }
  parallel::for_range(tbb::blocked_range<std::size_t>(0, unknown.size(), 64), [&](const tbb::blocked_range<std::size_t>& br) {
    for (std::size_t j = br.begin(); j != br.end(); ++j) {
      const std::uint32_t i = unknown[j];
      const Point2& site = sites_[i / L];
      const Point3 p = world_.above_surface(site.e_m, site.n_m, levels_[i % L]);
      backhaul_[i] = world_.backhaul_ok(world_.backhaul_rssi_dbm(p)) ? 1 : 2;
    }
  });
  // Access links of the candidates with backhaul.
  std::vector<Segment> segs;
  std::vector<std::size_t> seg_of;
  for (std::size_t j = 0; j < cand.size(); ++j)
    if (backhaul_[cand[j]] == 1) {
      segs.push_back({cand_pos[j], users[cand_user[j]]});
      seg_of.push_back(j);
    }
  std::vector<std::uint8_t> los(segs.size()), ok(segs.size());
  world_.scene().visible_batch(segs, los);
  const double tau_a = world_.scenario().link.tau_access_dbm;
  parallel::for_range(tbb::blocked_range<std::size_t>(0, segs.size(), 256), [&](const tbb::blocked_range<std::size_t>& br) {
    for (std::size_t k = br.begin(); k != br.end(); ++k)
      ok[k] = world_.access_links().evaluate_known_los(segs[k].a, segs[k].b, los[k] != 0, world_.access_budget()).rssi_dbm >= tau_a;
  });
  int best = 0;
  for (std::size_t k = 0; k < segs.size(); ++k) {
    if (!ok[k]) continue;
    const std::size_t j = seg_of[k];
    std::uint64_t& m = mask_[cand[j]];
    m |= std::uint64_t{1} << cand_user[j];
    best = std::max(best, std::popcount(m));
  }
  for (std::uint32_t i : cand) mask_[i] = 0;
  last_links_ = segs.size();
  return best;
}

RefineResult refine_csfub(const RelayWorld& world, const ExactCsfub& exact, const TightnessConfig& c,
                          std::span<const Point3> users) {
  const std::vector<Point3> all = exact.candidates(users);
  // Rank P_t's candidates that can serve someone: grid candidates with backhaul (the
  // bound's own flags) and per-step ones, within access range of some user.
  const std::size_t G = exact.grid().size();
  std::vector<double> range(users.size());
  for (std::size_t u = 0; u < users.size(); ++u) range[u] = ground_access_range_m(world, users[u]);
  std::vector<Point3> pt;
  for (std::size_t i = 0; i < all.size(); ++i) {
    if (i < G && !exact.grid_backhaul_ok(i)) continue;
    for (std::size_t u = 0; u < users.size(); ++u)
      if (distance_3d_m(all[i], users[u]) <= range[u]) {
        pt.push_back(all[i]);
        break;
      }
  }
  std::vector<Score> scores(pt.size());
  parallel::for_each_index(std::size_t{0}, pt.size(), [&](std::size_t i) { scores[i] = score_links(world, evaluate_links(world, pt[i], users)); });
  std::vector<std::size_t> order(pt.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  const std::size_t k = std::min<std::size_t>(static_cast<std::size_t>(c.refine_starts), order.size());
  std::partial_sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(k), order.end(),
                    [&](std::size_t a, std::size_t b) { return scores[a] > scores[b] || (!(scores[b] > scores[a]) && a < b); });
  RefineResult r;
  for (const Score& s : scores) r.n = std::max(r.n, s.served);
  const GridSpec& reg = world.region();
  const double h = c.dense_spacing_m, dz = c.dense_agl_step_m;
  const auto snap = [&](double v, double origin, double step) { return origin + (std::floor((v - origin) / step) + 0.5) * step; };
  const double e_lo = reg.west_m + 0.5 * h, e_hi = reg.east_m() - 0.5 * h;
  const double n_lo = reg.south_m() + 0.5 * h, n_hi = reg.north_m - 0.5 * h;
  for (std::size_t s = 0; s < k; ++s) {
    const Point3& p0 = pt[order[s]];
    // Start on the dense lattice: the lattice site holding p0, the nearest dense level.
    double e = std::clamp(snap(p0.e_m, reg.west_m, h), e_lo, e_hi);
    double n = std::clamp(snap(p0.n_m, reg.south_m(), h), n_lo, n_hi);
    const double agl0 = p0.z_m - world.terrain().surface_elevation_m(p0.e_m, p0.n_m);
    double agl = std::clamp(c.dense_min_agl_m + std::round((agl0 - c.dense_min_agl_m) / dz) * dz, c.dense_min_agl_m,
                            c.dense_max_agl_m);
    Score cur = score_links(world, evaluate_links(world, world.above_surface(e, n, agl), users));
    ++r.points;
    r.n = std::max(r.n, cur.served);
    // Coarse to fine: moves of `scale` lattice steps, halving the scale at each local maximum.
    int scale = c.refine_coarse_steps;
    for (int m = 0; m < c.refine_moves && scale >= 1; ++m) {
      const double H = scale * h, Z = scale * dz;
      const double moves[6][3] = {{H, 0, 0}, {-H, 0, 0}, {0, H, 0}, {0, -H, 0}, {0, 0, Z}, {0, 0, -Z}};
      Score best = cur;
      int best_m = -1;
      Score sc[6];
      std::uint8_t valid[6] = {0, 0, 0, 0, 0, 0};
      parallel::for_each_index(std::size_t{0}, std::size_t{6}, [&](std::size_t j) {
        const double ne = e + moves[j][0], nn = n + moves[j][1], na = agl + moves[j][2];
        if (ne < e_lo - 1e-6 || ne > e_hi + 1e-6 || nn < n_lo - 1e-6 || nn > n_hi + 1e-6 ||
            na < c.dense_min_agl_m - 1e-6 || na > c.dense_max_agl_m + 1e-6)
          return;  // off the lattice
        sc[j] = score_links(world, evaluate_links(world, world.above_surface(ne, nn, na), users));
        valid[j] = 1;
      });
      for (int j = 0; j < 6; ++j) {
        if (!valid[j]) continue;
        ++r.points;
        if (sc[j] > best) {
          best = sc[j];
          best_m = j;
        }
      }
      if (best_m < 0) {  // a local maximum at this scale
        scale /= 2;
        continue;
      }
      e += moves[best_m][0];
      n += moves[best_m][1];
      agl += moves[best_m][2];
      cur = best;
      r.n = std::max(r.n, cur.served);
    }
  }
  return r;
}

std::vector<TightnessStep> run_tightness(const RelayWorld& world, const TightnessConfig& c, std::uint64_t first_seed,
                                         int episodes, int every_steps, int steps, Progress* progress) {
  if (episodes < 1) throw InputError("tightness: episodes must be >= 1");
  if (every_steps < 1) throw InputError("tightness: --every must be >= 1");
  DenseCsfub dense(world, c);  // validates c
  const ExactCsfub exact(world);
  using Clock = std::chrono::steady_clock;
  const auto secs = [](Clock::time_point a) { return std::chrono::duration<double>(Clock::now() - a).count(); };
  std::vector<TightnessStep> out;
  for (int ep = 0; ep < episodes; ++ep) {
    const UserTrajectories users =
        generate_user_trajectories(world.scenario(), world.terrain(), first_seed + static_cast<std::uint64_t>(ep), steps);
    for (int t = 0; t <= users.steps; t += every_steps) {
      const auto now = users.step(t);
      TightnessStep st;
      auto t0 = Clock::now();
      st.n_star = exact.evaluate(now).n_star;
      st.exact_s = secs(t0);
      t0 = Clock::now();
      st.n_dense = std::max(st.n_star, dense.evaluate(now));
      st.dense_s = secs(t0);
      t0 = Clock::now();
      st.n_refined = refine_csfub(world, exact, c, now).n;
      st.refine_s = secs(t0);
      SKYRELAY_CHECK(st.n_refined >= st.n_star && st.n_refined <= st.n_dense,
                     "refined count between N* and N** (lattice points are dense candidates)");
      out.push_back(st);
      progress_advance(progress, 1);
    }
  }
  return out;
}

std::string tightness_table(std::span<const TightnessStep> steps) {
  std::size_t short_steps = 0, recovered = 0, improved = 0;
  std::array<std::size_t, 65> by{};
  double exact = 0, dense = 0, refine = 0;
  for (const TightnessStep& s : steps) {
    exact += s.exact_s;
    dense += s.dense_s;
    refine += s.refine_s;
    if (s.n_dense <= s.n_star) continue;
    ++short_steps;
    ++by[static_cast<std::size_t>(s.n_dense - s.n_star)];
    if (s.n_refined == s.n_dense) ++recovered;
    if (s.n_refined > s.n_star) ++improved;
  }
  const double n = static_cast<double>(std::max<std::size_t>(steps.size(), 1));
  const auto pct = [](double a, double b) { return b > 0 ? fmt::format("{:.1f} %", 100 * a / b) : std::string("n/a"); };
  std::string o = "| quantity | value |\n|---|---|\n";
  o += fmt::format("| steps evaluated | {} |\n", steps.size());
  o += fmt::format("| steps with N** > N* (P_t falls short) | {} ({}) |\n", short_steps, pct(short_steps, n));
  for (std::size_t k = 1; k < by.size(); ++k)
    if (by[k]) o += fmt::format("| ... short by {} user{} | {} |\n", k, k > 1 ? "s" : "", by[k]);
  o += fmt::format("| shortfall steps the refinement recovers fully (N_ref = N**) | {} ({}) |\n", recovered,
                   pct(recovered, static_cast<double>(short_steps)));
  o += fmt::format("| shortfall steps the refinement improves (N_ref > N*) | {} ({}) |\n", improved,
                   pct(improved, static_cast<double>(short_steps)));
  o += fmt::format("| time per step: exact over P_t | {:.0f} us |\n", 1e6 * exact / n);
  o += fmt::format("| time per step: dense set | {:.0f} us ({:.1f}x exact) |\n", 1e6 * dense / n, exact > 0 ? dense / exact : 0.0);
  o += fmt::format("| time per step: refinement | {:.0f} us ({:.2f}x exact) |\n", 1e6 * refine / n, exact > 0 ? refine / exact : 0.0);
  return o;
}

std::string tightness_csv(std::span<const TightnessStep> steps) {
  std::string o = "step,n_star,n_dense,n_refined,exact_us,dense_us,refine_us\n";
  for (std::size_t i = 0; i < steps.size(); ++i) {
    const TightnessStep& s = steps[i];
    o += fmt::format("{},{},{},{},{:.1f},{:.1f},{:.1f}\n", i, s.n_star, s.n_dense, s.n_refined, 1e6 * s.exact_s,
                     1e6 * s.dense_s, 1e6 * s.refine_s);
  }
  return o;
}

}  // namespace skyrelay
