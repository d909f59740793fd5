#pragma once
// How tight is the CS-FUB? (docs/csfub.md, "Tightness"). N*(t) over the finite candidate
// set P_t against N**(t) over a dense set: a lattice of sites every dense_spacing_m over
// the region times altitudes every dense_agl_step_m, limited at each step to the
// candidates within access range of some user that have backhaul. And an adaptive
// refinement: a hill climb on that lattice from the best candidates of P_t, cheap enough
// to run per step, whose share of the shortfall it recovers is measured.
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
  /// Lowest dense altitude above the surface, m.
  double dense_min_agl_m = 30.0;
  /// Highest dense altitude above the surface, m.
  double dense_max_agl_m = 300.0;
  /// Spacing of the dense altitudes, m.
  double dense_agl_step_m = 15.0;
  /// Refinement: hill climbs start from this many of P_t's best candidates (by users
  /// served, then margin).
  int refine_starts = 2;
  /// Refinement: moves of each hill climb (each evaluates 6 lattice neighbours: +-scale
  /// spacings in E and N, +-scale altitude steps).
  int refine_moves = 8;
  /// Refinement: the first scale of a climb, in lattice steps; it halves at each local
  /// maximum, down to 1 (coarse to fine).
  int refine_coarse_steps = 4;
};

/// Throws InputError unless spacings are > 0, altitudes ordered and within the UAV's
/// range, and the refinement counts >= 0.
void validate_tightness_config(const TightnessConfig& c, const Scenario& s);

/// N**(t) over the dense set. Backhaul of each dense candidate is computed once, when a
/// step first needs it, and kept. Not thread-safe (its own loops run in parallel).
class DenseCsfub {
 public:
  DenseCsfub(const RelayWorld& world, const TightnessConfig& c);
  /// N** for users at these positions (m AMSL): the most users any dense candidate serves.
  [[nodiscard]] int evaluate(std::span<const Point3> users);
  /// Dense candidates (sites x levels).
  [[nodiscard]] std::size_t size() const { return sites_.size() * levels_.size(); }
  /// Access links the last evaluate() computed.
  [[nodiscard]] std::size_t last_links() const { return last_links_; }

 private:
  const RelayWorld& world_;
  GridSpec sites_grid_;
  std::vector<Point2> sites_;
  std::vector<double> levels_;
  std::vector<std::uint8_t> backhaul_;  ///< per candidate: 0 unknown, 1 ok, 2 not
  std::vector<std::uint64_t> mask_;     ///< per candidate, reset after each step
  std::size_t last_links_ = 0;
};

/// The adaptive refinement of one step.
struct RefineResult {
  int n = 0;              ///< most users served by P_t or a point the climbs visited
  std::size_t points = 0; ///< lattice points evaluated by the climbs
};

/// Refines P_t for these users: ranks P_t's candidates that can serve someone (backhaul
/// OK, within access range of some user) by users served, then how close the best
/// unserved user is to service (min(access - tau_a, backhaul - tau_b)), then the served
/// users' worst margin; then climbs from the best c.refine_starts of them over the dense
/// lattice by the same score (a move never loses a served user unless it gains another).
RefineResult refine_csfub(const RelayWorld& world, const ExactCsfub& exact, const TightnessConfig& c,
                          std::span<const Point3> users);

/// One step of the tightness study.
struct TightnessStep {
  int n_star = 0;     ///< over P_t (ExactCsfub::evaluate(users))
  int n_dense = 0;    ///< N** over the dense set and P_t (so >= n_star)
  int n_refined = 0;  ///< refine_csfub (>= n_star, <= n_dense)
  double exact_s = 0, dense_s = 0, refine_s = 0;
};

/// The study: episodes with user seeds first_seed.. (users only: the bound does not depend
/// on the UAV), every `every_steps`-th step from t = 0, each step timed: exact mode, the
/// dense set, the refinement.
std::vector<TightnessStep> run_tightness(const RelayWorld& world, const TightnessConfig& c, std::uint64_t first_seed,
                                         int episodes, int every_steps, int steps = -1, Progress* progress = nullptr);

/// The study's summary as a Markdown table (how often P_t falls short of N**, by how
/// many users, what the refinement recovers, and the time per step of each mode).
std::string tightness_table(std::span<const TightnessStep> steps);

/// One CSV row per step: episode-independent fields n_star, n_dense, n_refined and the
/// three times in microseconds, with a header.
std::string tightness_csv(std::span<const TightnessStep> steps);

}  // namespace skyrelay
