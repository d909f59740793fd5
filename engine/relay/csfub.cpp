#include "relay/csfub.h"

#include <oneapi/tbb/blocked_range.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>

#include "core/error.h"
#include "core/parallel.h"
#include "relay/reach.h"

namespace skyrelay {
namespace {

/// Bit-sliced maximum: counts per candidate lane of up to 127 users, per word.
struct WordMax {
  int value = -1;
  std::size_t word = 0;
  int lane = 0;
};

}  // namespace

const char* feasibility_name(Feasibility f) {
  switch (f) {
    case Feasibility::kFull: return "full";
    case Feasibility::kPartial: return "partial";
    case Feasibility::kNone: return "none";
  }
  return "?";
}

Feasibility classify_feasibility(int n_star, int users) {
  if (n_star <= 0) return Feasibility::kNone;
  return n_star >= users ? Feasibility::kFull : Feasibility::kPartial;
}

// ---- cached evaluation -----------------------------------------------------------------

CachedCsfub::CachedCsfub(const RelayWorld& world, const CsfubCache& cache) : world_(world), cache_(cache) {}

std::size_t CachedCsfub::receiver_cell(const Point3& user) const {
  const GridSpec& g = world_.region();
  const int col = std::clamp(static_cast<int>(std::floor(g.col_f(user.e_m))), 0, g.cols - 1);
  const int row = std::clamp(static_cast<int>(std::floor(g.row_f(user.n_m))), 0, g.rows - 1);
  return g.index(col, row);
}

CsfubResult CachedCsfub::evaluate(std::span<const Point3> users) const {
  std::size_t cells[64];
  const std::size_t n = std::min<std::size_t>(users.size(), 64);
  for (std::size_t u = 0; u < n; ++u) cells[u] = receiver_cell(users[u]);
  CsfubResult r = evaluate_cells({cells, n});
  if (r.n_star <= 0 || !world_.scenario().candidates.dynamic) return r;
  // Ties: prefer the per-step candidates (snapped to their grid sites), centroid first,
  // then the MEC centre, then above each user; lowest level first.
  const std::vector<Point2> dyn = dynamic_candidate_sites(users.first(n));
  const CandidateGrid& g = cache_.grid();
  const std::uint64_t* bh = cache_.backhaul_bits();
  auto try_site = [&](const Point2& p) {
    const std::size_t site = g.nearest_site(p);
    for (std::size_t lvl = 0; lvl < g.levels_agl_m.size(); ++lvl) {
      const std::size_t i = g.index(site, lvl);
      if (!((bh[i / 64] >> (i % 64)) & 1u)) continue;
      std::uint64_t mask = 0;
      for (std::size_t u = 0; u < n; ++u)
        if ((cache_.access_bits(cells[u])[i / 64] >> (i % 64)) & 1u) mask |= std::uint64_t{1} << u;
      if (std::popcount(mask) == r.n_star) {
        r.candidate = static_cast<long long>(i);
        r.served_mask = mask;
        const Point2 q = g.position(i);
        r.p_star_agl_m = g.agl_m(i);
        r.p_star = world_.above_surface(q.e_m, q.n_m, r.p_star_agl_m);
        return true;
      }
    }
    return false;
  };
  for (std::size_t k = n; k < dyn.size(); ++k)
    if (try_site(dyn[k])) return r;
  for (std::size_t k = 0; k < n; ++k)
    if (try_site(dyn[k])) return r;
  return r;
}

CsfubResult CachedCsfub::evaluate_cells(std::span<const std::size_t> cells) const {
  const std::size_t U = cells.size();
  SKYRELAY_CHECK(U >= 1 && U <= 64, "1..64 users");
  const std::uint64_t* bh = cache_.backhaul_bits();
  const std::uint64_t* a[64];
  for (std::size_t u = 0; u < U; ++u) a[u] = cache_.access_bits(cells[u]);
  const std::size_t W = cache_.words();
  const int top_plane = std::bit_width(U) - 1;  // planes 0..top_plane hold counts up to U
  WordMax best;
  for (std::size_t w = 0; w < W; ++w) {
    const std::uint64_t b = bh[w];
    if (!b) continue;
    std::uint64_t plane[7] = {0, 0, 0, 0, 0, 0, 0};
    std::uint64_t any = 0;
    for (std::size_t u = 0; u < U; ++u) {
      std::uint64_t carry = a[u][w] & b;
      any |= carry;
      for (int k = 0; carry && k <= top_plane; ++k) {
        const std::uint64_t t = plane[k] & carry;
        plane[k] ^= carry;
        carry = t;
      }
    }
    if (!any) continue;
    std::uint64_t lanes = any;
    int value = 0;
    for (int k = top_plane; k >= 0; --k) {
      const std::uint64_t m = lanes & plane[k];
      if (m) {
        lanes = m;
        value |= 1 << k;
      }
    }
    if (value > best.value) {
      best = {value, w, std::countr_zero(lanes)};
      if (static_cast<std::size_t>(value) == U) break;
    }
  }
  CsfubResult r;
  if (best.value <= 0) {
    r.feasibility = Feasibility::kNone;
    return r;
  }
  const std::size_t i = best.word * 64 + best.lane;
  r.n_star = best.value;
  r.feasibility = classify_feasibility(r.n_star, static_cast<int>(U));
  r.candidate = static_cast<long long>(i);
  const Point2 p = cache_.grid().position(i);
  r.p_star_agl_m = cache_.grid().agl_m(i);
  r.p_star = world_.above_surface(p.e_m, p.n_m, r.p_star_agl_m);
  for (std::size_t u = 0; u < U; ++u)
    if ((a[u][best.word] >> best.lane) & 1u) r.served_mask |= std::uint64_t{1} << u;
  return r;
}

// ---- exact evaluation ------------------------------------------------------------------

ExactCsfub::ExactCsfub(const RelayWorld& world)
    : world_(world), grid_(CandidateGrid::from_scenario(world.scenario(), world.region())) {
  positions_.resize(grid_.size());
  backhaul_.resize(grid_.size());
  parallel::for_each_index(std::size_t{0}, grid_.size(), [&](std::size_t i) {
    const Point2 p = grid_.position(i);
    positions_[i] = world_.above_surface(p.e_m, p.n_m, grid_.agl_m(i));
    backhaul_[i] = world_.backhaul_ok(world_.backhaul_rssi_dbm(positions_[i])) ? 1 : 0;
  });
}

std::vector<Point3> ExactCsfub::candidates(std::span<const Point3> users) const {
  std::vector<Point3> out = positions_;
  if (world_.scenario().candidates.dynamic)
    for (const Point2& site : dynamic_candidate_sites(users))
      for (double agl : grid_.levels_agl_m) out.push_back(world_.above_surface(site.e_m, site.n_m, agl));
  return out;
}

CsfubResult ExactCsfub::evaluate(std::span<const Point3> users) const {
  const std::size_t U = users.size();
  SKYRELAY_CHECK(U >= 1 && U <= 64, "1..64 users");
  const Scenario& s = world_.scenario();
  const GridSpec& sg = grid_.sites_grid;
  const std::size_t G = grid_.size();

  // Per-step candidates with fresh backhaul.
  std::vector<Point3> dyn;
  if (s.candidates.dynamic)
    for (const Point2& site : dynamic_candidate_sites(users))
      for (double agl : grid_.levels_agl_m) dyn.push_back(world_.above_surface(site.e_m, site.n_m, agl));
  std::vector<std::uint8_t> dyn_bh(dyn.size());
  for (std::size_t k = 0; k < dyn.size(); ++k) dyn_bh[k] = world_.backhaul_ok(world_.backhaul_rssi_dbm(dyn[k]));

  std::vector<std::uint64_t> mask(G + dyn.size(), 0);
  std::vector<Segment> segs;
  std::vector<std::uint32_t> seg_cand;
  std::vector<std::uint8_t> seg_user;
  for (std::size_t u = 0; u < U; ++u) {
    const Point3& q = users[u];
    const double range = ground_access_range_m(world_, q);
    const CellWindow win = window_around(sg, q, range);
    for (std::size_t lvl = 0; lvl < grid_.levels_agl_m.size(); ++lvl)
      for (int row = win.r0; row <= win.r1; ++row)
        for (int col = win.c0; col <= win.c1; ++col) {
          const std::size_t i = grid_.index(sg.index(col, row), lvl);
          if (!backhaul_[i] || distance_3d_m(positions_[i], q) > range) continue;
          segs.push_back({positions_[i], q});
          seg_cand.push_back(static_cast<std::uint32_t>(i));
          seg_user.push_back(static_cast<std::uint8_t>(u));
        }
    for (std::size_t k = 0; k < dyn.size(); ++k) {
      if (!dyn_bh[k] || distance_3d_m(dyn[k], q) > range) continue;
      segs.push_back({dyn[k], q});
      seg_cand.push_back(static_cast<std::uint32_t>(G + k));
      seg_user.push_back(static_cast<std::uint8_t>(u));
    }
  }
  std::vector<std::uint8_t> ok(segs.size());
  world_.access_ok_batch(segs, ok);
  for (std::size_t j = 0; j < segs.size(); ++j)
    if (ok[j]) mask[seg_cand[j]] |= std::uint64_t{1} << seg_user[j];

  CsfubResult r;
  int best = 0;
  std::size_t best_i = 0;
  for (std::size_t i = 0; i < mask.size(); ++i) {
    const int n = std::popcount(mask[i]);
    if (n > best) {
      best = n;
      best_i = i;
    }
  }
  // Ties: prefer the per-step candidates, centroid first, then the MEC centre, then
  // above each user (lowest level first), as cached mode does; else the lowest index.
  if (best > 0 && !dyn.empty()) {
    const std::size_t L = grid_.levels_agl_m.size();
    std::vector<std::size_t> order;
    for (std::size_t k = U; k < U + 2; ++k) order.push_back(k);
    for (std::size_t k = 0; k < U; ++k) order.push_back(k);
    bool found = false;
    for (std::size_t site : order) {
      for (std::size_t lvl = 0; lvl < L && !found; ++lvl) {
        const std::size_t i = G + site * L + lvl;
        if (std::popcount(mask[i]) == best) {
          best_i = i;
          found = true;
        }
      }
      if (found) break;
    }
  }
  r.n_star = best;
  r.feasibility = classify_feasibility(best, static_cast<int>(U));
  if (best == 0) return r;
  r.candidate = static_cast<long long>(best_i);
  r.served_mask = mask[best_i];
  if (best_i < G) {
    r.p_star = positions_[best_i];
    r.p_star_agl_m = grid_.agl_m(best_i);
  } else {
    r.p_star = dyn[best_i - G];
    r.p_star_agl_m = grid_.levels_agl_m[(best_i - G) % grid_.levels_agl_m.size()];
  }
  return r;
}

CsfubResult ExactCsfub::evaluate(std::span<const Point3> users, const LinkSnapshot& uav_links) const {
  SKYRELAY_CHECK(uav_links.access_rssi_dbm.size() == users.size(), "UAV links of other users");
  CsfubResult r = evaluate(users);
  if (uav_links.served > r.n_star) {
    r.n_star = uav_links.served;
    r.feasibility = classify_feasibility(r.n_star, static_cast<int>(users.size()));
    r.candidate = kUavCandidate;
    r.p_star = uav_links.uav;
    r.p_star_agl_m = std::numeric_limits<double>::quiet_NaN();
    r.served_mask = uav_links.served_mask;
  }
  return r;
}

}  // namespace skyrelay
