#include "propagation/free_space.h"

#include <cmath>
#include <sstream>

#include "core/error.h"
#include "core/units.h"
#include "propagation/validation.h"

namespace skyrelay {

double free_space_loss_db(double distance_m, double freq_ghz) {
  require_finite_value(distance_m, "free-space distance (m)");
  if (distance_m <= 0.0) {
    std::ostringstream os;
    os << "free-space distance " << distance_m << " m: expected a distance > 0 m";
    throw InputError(os.str());
  }
  const double lambda_m = wavelength_m(freq_ghz);
  if (distance_m < 10.0 * lambda_m) {
    std::ostringstream os;
    os << "free-space distance " << distance_m << " m is under 10 wavelengths (" << 10.0 * lambda_m
       << " m at " << freq_ghz << " GHz): far-field FSPL is only approximate there";
    warn_near_limit(PropagationWarning::kFreeSpaceNearField, os.str());
  }
  return 20.0 * std::log10(4.0 * kPi * distance_m / lambda_m);
}

}  // namespace skyrelay
