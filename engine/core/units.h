#pragma once
// Physical constants and unit helpers. Every physical quantity in skyrelay carries
// its unit in its name (height_m, loss_db, freq_ghz).
#include <cmath>
#include <limits>

namespace skyrelay {

/// Speed of light in vacuum, m/s.
inline constexpr double kSpeedOfLight_mps = 299'792'458.0;
/// Mean Earth radius (IUGG), m.
inline constexpr double kEarthRadius_m = 6'371'008.8;
/// Standard-atmosphere effective Earth-radius factor (ITU-R P.453 median).
inline constexpr double kStandardK = 4.0 / 3.0;
inline constexpr double kPi = 3.14159265358979323846;

inline double db_from_linear(double ratio) { return 10.0 * std::log10(ratio); }
inline double linear_from_db(double db) { return std::pow(10.0, db / 10.0); }

/// Curvature drop of a point at horizontal distance r_m from the tangent point of a
/// sphere of effective radius k * R: r^2 / (2 k R). k = +inf gives 0 (flat Earth).
inline double curvature_drop_m(double r_m, double k_factor, double earth_radius_m = kEarthRadius_m) {
  if (std::isinf(k_factor)) return 0.0;
  return r_m * r_m / (2.0 * k_factor * earth_radius_m);
}

}  // namespace skyrelay
