#include "propagation/path_loss_bound.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/error.h"
#include "core/units.h"
#include "propagation/rma_av.h"
#include "propagation/validation.h"

namespace skyrelay {

double minimum_path_loss_db(PathLossFamily family, double d3d_m, double freq_ghz) {
  require_finite_value(d3d_m, "path-loss bound distance (m)");
  if (d3d_m <= 0.0) {
    std::ostringstream os;
    os << "path-loss bound distance " << d3d_m << " m: expected a distance > 0 m";
    throw InputError(os.str());
  }
  const double lambda_m = wavelength_m(freq_ghz);
  // Same expression as free_space_loss_db, so the two agree to the last bit.
  const double fspl_db = 20.0 * std::log10(4.0 * kPi * d3d_m / lambda_m);
  if (family == PathLossFamily::kFreeSpace) return fspl_db;

  // RMa-AV LoS, written as in rma_av.cpp: slope * log10(d) + 20 log10(40 pi f / 3), with
  // the slope at its extremes over the accepted heights (20 at and above 146.8 m; the
  // steepest at the lowest accepted height, which is the minimum when log10(d) < 0).
  const double log_d = std::log10(d3d_m);
  const double steepest = std::max(23.9 - 1.8 * std::log10(kRmaAvMinHeightM), 20.0);
  const double constant_db = 20.0 * std::log10(40.0 * kPi * freq_ghz / 3.0);
  const double rma_db = std::min(20.0 * log_d, steepest * log_d) + constant_db;
  // A nano-decibel below, so the bound holds whatever the compiler does with rounding
  // (e.g. fused multiply-adds in one translation unit and not the other).
  constexpr double kRoundingMarginDb = 1e-9;
  return std::min(fspl_db, rma_db) - kRoundingMarginDb;
}

}  // namespace skyrelay
