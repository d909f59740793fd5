#include "eval/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "core/error.h"
#include "relay/random.h"

namespace skyrelay::eval {

EpisodeMetrics episode_metrics(const EpisodeTrace& tr, double gamma) {
  const std::size_t T = tr.served.size();
  if (T == 0) throw InputError("episode trace: no steps");
  if (tr.n_star.size() != T)
    throw InputError("episode trace: " + std::to_string(T) + " served values but " + std::to_string(tr.n_star.size()) +
                     " bound values");
  if (tr.users < 1) throw InputError("episode trace: users must be >= 1");
  if (!(gamma > 0 && gamma <= 1)) throw InputError("discount gamma must be in (0, 1]");
  const int U = tr.users;
  EpisodeMetrics m;
  m.steps = static_cast<int>(T);
  m.gap_histogram.assign(static_cast<std::size_t>(U) + 1, 0);
  double sum_srv = 0, sum_star = 0, disc_srv = 0, disc_star = 0, w = 1;
  for (std::size_t i = 0; i < T; ++i) {
    const int s = tr.served[i], n = tr.n_star[i];
    const int t = static_cast<int>(i) + 1;
    if (s < 0 || s > n || n > U)
      throw InputError("episode trace, step " + std::to_string(t) + ": N_srv = " + std::to_string(s) + ", N* = " +
                       std::to_string(n) + " (expected 0 <= N_srv <= N* <= " + std::to_string(U) + ")");
    sum_srv += s;
    sum_star += n;
    disc_srv += w * s;
    disc_star += w * n;
    w *= gamma;
    m.peak_served = std::max(m.peak_served, s);
    ++m.gap_histogram[static_cast<std::size_t>(n - s)];
    ++m.csfub_breakdown[n == 0 ? 0 : (n == U ? 2 : 1)];
    ++m.realised_breakdown[s == 0 ? 0 : (s == U ? 2 : 1)];
    if (n >= 1) {
      m.ttf_one.achievable = m.ttf_all.achievable = true;
      if (s >= 1 && !m.ttf_one.reached()) m.ttf_one.steps = t;
      if (s == n && !m.ttf_all.reached()) m.ttf_all.steps = t;
    }
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  m.avg_served = sum_srv / static_cast<double>(T);
  m.avg_n_star = sum_star / static_cast<double>(T);
  m.avg_gap = (sum_star - sum_srv) / static_cast<double>(T);
  m.normalised_return = disc_star > 0 ? disc_srv / disc_star : nan;
  m.normalised_ratio = sum_star > 0 ? sum_srv / sum_star : nan;
  return m;
}

MeanCi bootstrap_mean_ci(std::span<const double> values, int resamples, std::uint64_t seed) {
  if (resamples < 1) throw InputError("bootstrap: resamples must be >= 1");
  std::vector<double> x;
  for (double v : values)
    if (std::isfinite(v)) x.push_back(v);
  MeanCi r;
  r.n = x.size();
  if (x.empty()) {
    r.mean = r.lo = r.hi = std::numeric_limits<double>::quiet_NaN();
    return r;
  }
  double sum = 0;
  for (double v : x) sum += v;
  r.mean = sum / static_cast<double>(x.size());
  if (x.size() == 1) {
    r.lo = r.hi = r.mean;
    return r;
  }
  SplitMix64 rng(seed);
  std::vector<double> means(static_cast<std::size_t>(resamples));
  for (double& m : means) {
    double s = 0;
    for (std::size_t i = 0; i < x.size(); ++i) s += x[rng.index(x.size())];
    m = s / static_cast<double>(x.size());
  }
  std::sort(means.begin(), means.end());
  // Percentiles by linear interpolation between order statistics (numpy's default).
  const auto pct = [&](double q) {
    const double pos = q * static_cast<double>(means.size() - 1);
    const std::size_t i = static_cast<std::size_t>(pos);
    const double f = pos - static_cast<double>(i);
    return i + 1 < means.size() ? means[i] + f * (means[i + 1] - means[i]) : means[i];
  };
  r.lo = pct(0.025);
  r.hi = pct(0.975);
  // A constant sample gives exactly the constant (its resample means differ from it by
  // rounding alone).
  if (std::all_of(x.begin(), x.end(), [&](double v) { return v == x[0]; })) r.lo = r.hi = r.mean = x[0];
  return r;
}

}  // namespace skyrelay::eval
