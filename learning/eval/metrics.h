#pragma once
// The paper's evaluation metrics (DESIGN.md section 8, docs/evaluation.md) over one
// episode's trace of served users N_srv(t) and the bound N*(t), and the bootstrap
// confidence interval that aggregates them over seeds. Plain C++: no simulator here.
#include <array>
#include <cstdint>
#include <span>
#include <vector>

namespace skyrelay::eval {

/// Discount of the CS-FUB-normalised return (paper: 0.99).
inline constexpr double kDefaultGamma = 0.99;

/// One episode as the evaluator records it: per step t = 1..T (after each action) the
/// served users N_srv(t) and the bound N*(t) over P_t and the UAV, N_srv(t) <= N*(t).
struct EpisodeTrace {
  int users = 0;                ///< U
  std::vector<int> served;      ///< N_srv(t)
  std::vector<int> n_star;      ///< N*(t)
};

/// Time-to-feasible for one target: the first step t (1-based, after t actions) at which
/// N_srv(t) >= target while N*(t) >= target. `achievable` is false when N*(t) never
/// reaches the target in the episode (then `steps` is -1 and the episode has no time to
/// feasible); `steps` is -1 too when it is achievable but never reached (censored).
struct TimeToFeasible {
  bool achievable = false;
  int steps = -1;
  [[nodiscard]] bool reached() const { return steps >= 0; }
};

/// The per-episode metrics.
struct EpisodeMetrics {
  int steps = 0;
  double avg_served = 0;             ///< mean of N_srv(t)
  int peak_served = 0;               ///< max of N_srv(t)
  double avg_n_star = 0;             ///< mean of N*(t)
  /// sum gamma^(t-1) N_srv / sum gamma^(t-1) N*; NaN when N* = 0 throughout.
  double normalised_return = 0;
  /// sum N_srv / sum N* (undiscounted); NaN when N* = 0 throughout.
  double normalised_ratio = 0;
  double avg_gap = 0;                ///< mean of N*(t) - N_srv(t)
  std::vector<int> gap_histogram;    ///< steps with gap g, g = 0..U
  std::array<int, 3> csfub_breakdown{};     ///< steps with N* = 0 / 0 < N* < U / N* = U
  std::array<int, 3> realised_breakdown{};  ///< steps with N_srv = 0 / 0 < N_srv < U / N_srv = U
  TimeToFeasible ttf_one;            ///< target: at least one user
  /// Target: all achievable users, N_srv(t) = N*(t) >= 1 (achievable when N* >= 1 at some step).
  TimeToFeasible ttf_all;
};

/// Metrics of one trace. Throws InputError when the trace is empty, its series differ in
/// length, or a step has N_srv > N*, N_srv < 0 or N* > U.
EpisodeMetrics episode_metrics(const EpisodeTrace& trace, double gamma = kDefaultGamma);

/// Mean and percentile-bootstrap 95 % confidence interval of the mean.
struct MeanCi {
  std::size_t n = 0;
  double mean = 0, lo = 0, hi = 0;
};
/// Over the finite values of `values` (NaN ones are left out and not counted in n):
/// `resamples` resamples with replacement, drawn from `seed`; the 2.5 and 97.5
/// percentiles of their means. n = 0 gives NaN everywhere; n = 1 gives lo = hi = mean.
MeanCi bootstrap_mean_ci(std::span<const double> values, int resamples = 10'000, std::uint64_t seed = 1);

}  // namespace skyrelay::eval
