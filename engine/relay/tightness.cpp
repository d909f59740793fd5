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

TightnessConfig resolve_tightness_config(TightnessConfig c, const Scenario& s) {
  if (c.dense_min_agl_m < 0) c.dense_min_agl_m = s.uav.min_agl_m;
  if (c.dense_max_agl_m < 0) c.dense_max_agl_m = s.uav.max_agl_m;
  return c;
}

void validate_tightness_config(const TightnessConfig& config, const Scenario& s) {
  const TightnessConfig c = resolve_tightness_config(config, s);
  if (!(c.dense_spacing_m > 0) || !std::isfinite(c.dense_spacing_m))
    throw InputError("tightness: dense spacing must be a finite number > 0 m");
  if (!(c.dense_agl_step_m > 0) || !std::isfinite(c.dense_agl_step_m))
    throw InputError("tightness: dense altitude step must be a finite number > 0 m");
  if (!(c.dense_min_agl_m <= c.dense_max_agl_m) || !std::isfinite(c.dense_min_agl_m) || !std::isfinite(c.dense_max_agl_m))
    throw InputError("tightness: dense altitudes: expected finite min <= max");
  if (c.dense_min_agl_m < s.uav.min_agl_m || c.dense_max_agl_m > s.uav.max_agl_m)
    throw InputError("tightness: dense altitudes must lie within the UAV's range [uav.min_agl_m, uav.max_agl_m]");
  const double level_steps = (c.dense_max_agl_m - c.dense_min_agl_m) / c.dense_agl_step_m;
  if (level_steps > 31 + 1e-9) throw InputError("tightness: at most 32 dense altitudes (raise the altitude step)");
  const double levels = std::floor(level_steps + 1e-9) + 1;
  if (c.refine_max_candidates < 0) throw InputError("tightness: the refinement budget must be >= 0 candidates");
  const double sites = std::floor(s.region.width_m / c.dense_spacing_m + 1e-9) *
                       std::floor(s.region.height_m / c.dense_spacing_m + 1e-9);
  if (sites * levels > kMaxDenseCandidates)
    throw InputError(fmt::format("tightness: the dense lattice would hold {:.3g} candidates (at most {}): raise --spacing "
                                 "or --agl-step", sites * levels, kMaxDenseCandidates));
}

namespace {

/// The dense altitudes, after validate_tightness_config (which bounds their number).
std::vector<double> validated_levels(const TightnessConfig& config, const Scenario& s) {
  validate_tightness_config(config, s);
  const TightnessConfig c = resolve_tightness_config(config, s);
  std::vector<double> out;
  for (double a = c.dense_min_agl_m; a <= c.dense_max_agl_m + 1e-9; a += c.dense_agl_step_m) out.push_back(a);
  return out;
}

}  // namespace

DenseLattice::DenseLattice(const RelayWorld& world, const TightnessConfig& c, Progress* progress)
    : world_(world), levels_agl_m_(validated_levels(c, world.scenario())) {
  const GridSpec& r = world.region();
  sites_grid_.west_m = r.west_m;
  sites_grid_.north_m = r.north_m;
  sites_grid_.cell_m = c.dense_spacing_m;
  sites_grid_.cols = static_cast<int>(std::floor((r.east_m() - r.west_m) / c.dense_spacing_m + 1e-9));
  sites_grid_.rows = static_cast<int>(std::floor((r.north_m - r.south_m()) / c.dense_spacing_m + 1e-9));
  if (sites_grid_.cols < 1 || sites_grid_.rows < 1) throw InputError("tightness: dense spacing larger than the region");
  const std::size_t S = sites_grid_.size(), L = levels();
  ground_m_.resize(S);
  for (std::size_t s = 0; s < S; ++s) {
    const Point2 p = site(s);
    ground_m_[s] = world.terrain().surface_elevation_m(p.e_m, p.n_m);
  }
  backhaul_.assign(S, 0);
  const auto t0 = std::chrono::steady_clock::now();
  progress_begin(progress, "dense lattice backhaul", S);
  parallel::for_range(tbb::blocked_range<std::size_t>(0, S, 16), [&](const tbb::blocked_range<std::size_t>& br) {
    for (std::size_t s = br.begin(); s != br.end(); ++s) {
      std::uint32_t bits = 0;
      for (std::size_t l = 0; l < L; ++l)
        if (world.backhaul_ok(world.backhaul_rssi_dbm(position(s, l)))) bits |= std::uint32_t{1} << l;
      backhaul_[s] = bits;
    }
    progress_advance(progress, br.size());
  });
  progress_end(progress);
  backhaul_s_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  for (std::uint32_t b : backhaul_) backhaul_count_ += static_cast<std::size_t>(std::popcount(b));
}

DenseCsfub::DenseCsfub(const DenseLattice& lattice) : lattice_(lattice), mask_(lattice.size(), 0) {}

int DenseCsfub::evaluate(std::span<const Point3> users) {
  const std::size_t U = users.size();
  SKYRELAY_CHECK(U >= 1 && U <= 64, "1..64 users");
  const RelayWorld& world = lattice_.world();
  const GridSpec& sg = lattice_.sites_grid();
  const std::size_t L = lattice_.levels();
  // Candidates with backhaul within range of some user, per user.
  std::vector<std::uint32_t> cand;
  std::vector<std::uint8_t> cand_user;
  std::vector<Segment> segs;
  for (std::size_t u = 0; u < U; ++u) {
    const double range = ground_access_range_m(world, users[u]);
    const CellWindow win = window_around(sg, users[u], range);
    for (int row = win.r0; row <= win.r1; ++row)
      for (int col = win.c0; col <= win.c1; ++col) {
        const std::size_t s = sg.index(col, row);
        const std::uint32_t bits = lattice_.backhaul_levels(s);
        for (std::size_t l = 0; l < L; ++l) {
          if (!(bits >> l & 1)) continue;
          const Point3 p = lattice_.position(s, l);
          if (distance_3d_m(p, users[u]) > range) continue;
          cand.push_back(static_cast<std::uint32_t>(s * L + l));
          cand_user.push_back(static_cast<std::uint8_t>(u));
          segs.push_back({p, users[u]});
        }
      }
  }
  std::vector<std::uint8_t> ok(segs.size());
  world.access_ok_batch(segs, ok);
  int best = 0;
  for (std::size_t k = 0; k < segs.size(); ++k) {
    if (!ok[k]) continue;
    std::uint64_t& m = mask_[cand[k]];
    m |= std::uint64_t{1} << cand_user[k];
    best = std::max(best, std::popcount(m));
  }
  for (std::uint32_t i : cand) mask_[i] = 0;
  last_links_ = segs.size();
  return best;
}

RefineResult refine_csfub(const DenseLattice& lattice, const TightnessConfig& c, std::span<const Point3> users,
                          int n_star) {
  const std::size_t U = users.size();
  SKYRELAY_CHECK(U >= 1 && U <= 64, "1..64 users");
  SKYRELAY_CHECK(n_star >= 0 && n_star <= static_cast<int>(U), "N* between 0 and the number of users");
  RefineResult r;
  r.n = n_star;
  if (n_star >= static_cast<int>(U) || c.refine_max_candidates == 0) return r;
  const RelayWorld& world = lattice.world();
  const GridSpec& sg = lattice.sites_grid();
  const std::size_t L = lattice.levels();
  std::vector<double> range(U);
  for (std::size_t u = 0; u < U; ++u) range[u] = ground_access_range_m(world, users[u]);

  // Candidates that could serve n_star + 1 users: BackhaulOK, within range of that many.
  struct Candidate {
    Point3 p;
    std::uint64_t in_range = 0;  ///< users within the range bound
    double depth = 0.0;          ///< the (n_star + 1)-th smallest distance / range
    std::size_t level = 0;
  };
  const int first_target = n_star + 1;
  std::vector<Candidate> cands;
  std::vector<double> ratio(U);
  for (std::size_t u = 0; u < U; ++u) {
    const CellWindow win = window_around(sg, users[u], range[u]);
    for (int row = win.r0; row <= win.r1; ++row)
      for (int col = win.c0; col <= win.c1; ++col) {
        const std::size_t s = sg.index(col, row);
        const std::uint32_t bits = lattice.backhaul_levels(s);
        if (!bits) continue;
        // Each site once: from the window of the first user whose range can hold it.
        const Point2 q = lattice.site(s);
        std::uint64_t near = 0;
        for (std::size_t v = 0; v < U; ++v)
          if (std::hypot(q.e_m - users[v].e_m, q.n_m - users[v].n_m) <= range[v]) near |= std::uint64_t{1} << v;
        if (std::popcount(near) < first_target || std::countr_zero(near) != static_cast<int>(u)) continue;
        for (std::size_t l = 0; l < L; ++l) {
          if (!(bits >> l & 1)) continue;
          Candidate k;
          k.p = lattice.position(s, l);
          k.level = l;
          for (std::size_t v = 0; v < U; ++v) {
            ratio[v] = distance_3d_m(k.p, users[v]) / range[v];
            if (ratio[v] <= 1.0) k.in_range |= std::uint64_t{1} << v;
          }
          if (std::popcount(k.in_range) < first_target) continue;
          std::nth_element(ratio.begin(), ratio.begin() + (first_target - 1), ratio.end());
          k.depth = ratio[static_cast<std::size_t>(first_target - 1)];
          cands.push_back(k);
        }
      }
  }
  // Highest first (winners sit near the ceiling: docs/csfub.md), then deepest in range.
  const std::size_t budget = std::min(cands.size(), static_cast<std::size_t>(c.refine_max_candidates));
  const auto before = [](const Candidate& a, const Candidate& b) {
    if (a.level != b.level) return a.level > b.level;
    return a.depth < b.depth;
  };
  std::partial_sort(cands.begin(), cands.begin() + static_cast<std::ptrdiff_t>(budget), cands.end(), before);
  std::vector<std::size_t> order(U);
  for (std::size_t i = 0; i < budget && r.n < static_cast<int>(U); ++i) {
    const Candidate& k = cands[i];
    const int target = r.n + 1;
    int left = std::popcount(k.in_range);
    if (left < target) continue;  // cannot beat the count found so far
    ++r.candidates;
    // The users in range, farthest (relative to range) first: the likeliest to fail.
    std::size_t n = 0;
    for (std::size_t v = 0; v < U; ++v)
      if (k.in_range >> v & 1) {
        ratio[v] = distance_3d_m(k.p, users[v]) / range[v];
        order[n++] = v;
      }
    std::sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(n),
              [&](std::size_t a, std::size_t b) { return ratio[a] > ratio[b]; });
    int served = 0;
    for (std::size_t j = 0; j < n && served + left >= target; ++j) {
      --left;
      ++r.links;
      if (world.access_ok(world.access_rssi_dbm(k.p, users[order[j]]))) ++served;
    }
    r.n = std::max(r.n, served);
  }
  return r;
}

TightnessRun run_tightness(const RelayWorld& world, const TightnessConfig& c, std::uint64_t first_seed, int episodes,
                           int every_steps, int steps, Progress* progress) {
  if (episodes < 1) throw InputError("tightness: episodes must be >= 1");
  if (every_steps < 1) throw InputError("tightness: --every must be >= 1");
  const DenseLattice lattice(world, c, progress);  // validates c
  DenseCsfub dense(lattice);
  const ExactCsfub exact(world);
  using Clock = std::chrono::steady_clock;
  const auto secs = [](Clock::time_point a) { return std::chrono::duration<double>(Clock::now() - a).count(); };
  TightnessRun run;
  run.lattice_candidates = lattice.size();
  run.lattice_backhaul_ok = lattice.backhaul_candidates();
  run.lattice_backhaul_s = lattice.backhaul_seconds();
  std::vector<UserTrajectories> trajectories;
  std::size_t total = 0;
  for (int ep = 0; ep < episodes; ++ep) {
    trajectories.push_back(
        generate_user_trajectories(world.scenario(), world.terrain(), first_seed + static_cast<std::uint64_t>(ep), steps));
    total += static_cast<std::size_t>(trajectories.back().steps / every_steps + 1);
  }
  progress_begin(progress, "tightness steps", total);
  for (std::size_t ep = 0; ep < trajectories.size(); ++ep) {
    const UserTrajectories& users = trajectories[ep];
    for (int t = 0; t <= users.steps; t += every_steps) {
      const auto now = users.step(t);
      TightnessStep st;
      st.seed = first_seed + ep;
      st.t = t;
      auto t0 = Clock::now();
      st.n_star = exact.evaluate(now).n_star;
      st.exact_s = secs(t0);
      t0 = Clock::now();
      st.n_dense = std::max(st.n_star, dense.evaluate(now));
      st.dense_s = secs(t0);
      t0 = Clock::now();
      const RefineResult ref = refine_csfub(lattice, c, now, st.n_star);
      st.refine_s = secs(t0);
      st.n_refined = ref.n;
      st.refine_links = ref.links;
      SKYRELAY_CHECK(st.n_refined >= st.n_star && st.n_refined <= st.n_dense,
                     "refined count between N* and N** (lattice points are dense candidates)");
      run.steps.push_back(st);
      progress_advance(progress, 1);
    }
  }
  progress_end(progress);
  return run;
}

std::string tightness_table(const TightnessRun& run) {
  const std::span<const TightnessStep> steps = run.steps;
  std::size_t short_steps = 0, recovered = 0, improved = 0, links = 0;
  std::array<std::size_t, 65> by{};
  double exact = 0, dense = 0, refine = 0;
  for (const TightnessStep& s : steps) {
    exact += s.exact_s;
    dense += s.dense_s;
    refine += s.refine_s;
    links += s.refine_links;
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
  o += fmt::format("| time per step: refinement | {:.0f} us ({:.2f}x exact; {:.1f} access links) |\n", 1e6 * refine / n,
                   exact > 0 ? refine / exact : 0.0, static_cast<double>(links) / n);
  o += fmt::format("| dense lattice: candidates, with backhaul | {}, {} |\n", run.lattice_candidates, run.lattice_backhaul_ok);
  o += fmt::format("| dense lattice: backhaul, computed once | {:.2f} s |\n", run.lattice_backhaul_s);
  return o;
}

std::string tightness_csv(std::span<const TightnessStep> steps) {
  std::string o = "seed,t,n_star,n_dense,n_refined,exact_us,dense_us,refine_us,refine_links\n";
  for (const TightnessStep& s : steps)
    o += fmt::format("{},{},{},{},{},{:.1f},{:.1f},{:.1f},{}\n", s.seed, s.t, s.n_star, s.n_dense, s.n_refined,
                     1e6 * s.exact_s, 1e6 * s.dense_s, 1e6 * s.refine_s, s.refine_links);
  return o;
}

}  // namespace skyrelay
