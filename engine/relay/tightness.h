#pragma once
// How tight is the CS-FUB? (docs/csfub.md, "Tightness"). N*(t) over the finite candidate
// set P_t against N**(t) over a dense set: a lattice of sites every dense_spacing_m over
// the region times altitudes every dense_agl_step_m, limited at each step to the
// candidates within access range of some user that have backhaul. And an adaptive
// refinement: a budgeted search of the same lattice for one more user than N*, cheap
// enough to run per step, whose share of the shortfall it recovers is measured.
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "core/geometry.h"
#include "core/progress.h"
#include "relay/csfub.h"
#include "relay/world.h"

namespace skyrelay {

/// Settings of the dense set and the refinement.
struct TightnessConfig {
  /// Horizontal spacing of the dense lattice, m (its sites are cell centres of that size
  /// over the region).
  double dense_spacing_m = 100.0;
  /// Lowest dense altitude above the surface, m; negative: the scenario's uav.min_agl_m.
  double dense_min_agl_m = -1.0;
  /// Highest dense altitude above the surface, m; negative: the scenario's uav.max_agl_m.
  double dense_max_agl_m = -1.0;
  /// Spacing of the dense altitudes, m (at most 32 altitudes).
  double dense_agl_step_m = 15.0;
  /// Refinement: the most lattice candidates whose access links one step evaluates.
  int refine_max_candidates = 256;
};

/// Most candidates a dense lattice may hold (its per-step masks take 8 bytes each).
inline constexpr double kMaxDenseCandidates = 5e7;

/// `c` with its negative altitude limits replaced by the scenario's UAV limits.
[[nodiscard]] TightnessConfig resolve_tightness_config(TightnessConfig c, const Scenario& s);

/// Throws InputError unless (once resolved) spacings are > 0, altitudes ordered, within the UAV's range
/// and at most 32, the lattice at most kMaxDenseCandidates, and the refinement budget >= 0.
void validate_tightness_config(const TightnessConfig& c, const Scenario& s);

/// The dense lattice: sites every dense_spacing_m over the region (cell centres of that
/// size) times altitudes every dense_agl_step_m, with BackhaulOK of every candidate,
/// computed once at construction in parallel (backhaul does not depend on t, as for
/// exact mode's grid). Read-only afterwards, so thread-safe.
class DenseLattice {
 public:
  DenseLattice(const RelayWorld& world, const TightnessConfig& c, Progress* progress = nullptr);
  [[nodiscard]] const RelayWorld& world() const { return world_; }
  [[nodiscard]] const GridSpec& sites_grid() const { return sites_grid_; }
  [[nodiscard]] std::size_t sites() const { return ground_m_.size(); }
  [[nodiscard]] std::size_t levels() const { return levels_agl_m_.size(); }
  /// Candidates (sites x levels).
  [[nodiscard]] std::size_t size() const { return sites() * levels(); }
  [[nodiscard]] double level_agl_m(std::size_t level) const { return levels_agl_m_[level]; }
  /// Site position (the centre of its lattice cell), m in the terrain CRS.
  [[nodiscard]] Point2 site(std::size_t s) const {
    const auto cols = static_cast<std::size_t>(sites_grid_.cols);
    return sites_grid_.itm_from_cell(static_cast<int>(s % cols), static_cast<int>(s / cols));
  }
  /// Candidate position, m AMSL (world.above_surface of the site at that level).
  [[nodiscard]] Point3 position(std::size_t s, std::size_t level) const {
    const Point2 p = site(s);
    return {p.e_m, p.n_m, ground_m_[s] + levels_agl_m_[level]};
  }
  /// Bit l set: BackhaulOK at level l of site s.
  [[nodiscard]] std::uint32_t backhaul_levels(std::size_t s) const { return backhaul_[s]; }
  /// Candidates with BackhaulOK.
  [[nodiscard]] std::size_t backhaul_candidates() const { return backhaul_count_; }
  /// Wall time of the backhaul computation, s.
  [[nodiscard]] double backhaul_seconds() const { return backhaul_s_; }

 private:
  const RelayWorld& world_;
  GridSpec sites_grid_;
  std::vector<double> levels_agl_m_;
  std::vector<double> ground_m_;        ///< surface elevation per site, m AMSL
  std::vector<std::uint32_t> backhaul_;  ///< per site, bit per level
  std::size_t backhaul_count_ = 0;
  double backhaul_s_ = 0.0;
};

/// N** over the dense lattice. Not thread-safe (its own loops run in parallel).
class DenseCsfub {
 public:
  explicit DenseCsfub(const DenseLattice& lattice);
  /// N** for users at these positions (m AMSL): the most users any dense candidate serves.
  [[nodiscard]] int evaluate(std::span<const Point3> users);
  /// Access links the last evaluate() computed.
  [[nodiscard]] std::size_t last_links() const { return last_links_; }

 private:
  const DenseLattice& lattice_;
  std::vector<std::uint64_t> mask_;  ///< per candidate, reset after each step
  std::size_t last_links_ = 0;
};

/// The adaptive refinement of one step.
struct RefineResult {
  int n = 0;              ///< n_star, or more: the most users a lattice candidate it tried serves
  std::size_t candidates = 0;  ///< lattice candidates whose links it evaluated
  std::size_t links = 0;  ///< access links it evaluated
};

/// Refines N* = n_star for these users on the lattice: it looks for a candidate that serves
/// n_star + 1 users, then n_star + 2, ... Only candidates with BackhaulOK that lie within
/// the exact access range bound of at least n_star + 1 users can, so it gathers all of
/// those (from each user's range window), orders them highest lattice level (AGL) first,
/// then deepest inside the users' ranges, and tries the first c.refine_max_candidates of
/// that order: each candidate's users farthest relative to their range first (the likeliest
/// to fail), dropped as soon as it cannot beat the count found so far. Its candidates are
/// dense candidates, so n_star <= n <= N**; without a budget limit n = max(n_star, N**).
RefineResult refine_csfub(const DenseLattice& lattice, const TightnessConfig& c, std::span<const Point3> users,
                          int n_star);

/// One step of the tightness study.
struct TightnessStep {
  std::uint64_t seed = 0;  ///< the episode's user seed
  int t = 0;               ///< the users' sample, 0..T (the last is T, after the episode's final step)
  int n_star = 0;     ///< over P_t (ExactCsfub::evaluate(users))
  int n_dense = 0;    ///< N** over the dense set and P_t (so >= n_star)
  int n_refined = 0;  ///< refine_csfub (>= n_star, <= n_dense)
  double exact_s = 0, dense_s = 0, refine_s = 0;
  std::size_t refine_links = 0;  ///< access links the refinement evaluated
};

/// A study: its steps, and the one-off lattice backhaul it needed.
struct TightnessRun {
  std::vector<TightnessStep> steps;
  std::size_t lattice_candidates = 0;
  std::size_t lattice_backhaul_ok = 0;
  double lattice_backhaul_s = 0.0;
};

/// The study: episodes with user seeds first_seed.. (users only: the bound does not depend
/// on the UAV), every `every_steps`-th sample t = 0, K, 2K, ... <= T of the users' T + 1
/// samples (an episode evaluates t < T), each step timed: exact mode, the
/// dense set, the refinement (which starts from exact mode's N*; its time excludes it).
TightnessRun run_tightness(const RelayWorld& world, const TightnessConfig& c, std::uint64_t first_seed, int episodes,
                           int every_steps, int steps = -1, Progress* progress = nullptr);

/// The study's summary as a Markdown table (how often P_t falls short of N**, by how
/// many users, what the refinement recovers, the time per step of each mode, and the
/// lattice's one-off backhaul).
std::string tightness_table(const TightnessRun& run);

/// One CSV row per step: n_star, n_dense, n_refined, the three times in microseconds and
/// the refinement's access links, with a header.
std::string tightness_csv(std::span<const TightnessStep> steps);

}  // namespace skyrelay
