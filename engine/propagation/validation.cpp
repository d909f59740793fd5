#include "propagation/validation.h"

#include <spdlog/spdlog.h>

#include <array>
#include <atomic>
#include <cmath>
#include <sstream>

#include "core/error.h"
#include "core/units.h"

namespace skyrelay {
namespace {

std::array<std::atomic<std::uint64_t>, kPropagationWarningCount>& counters() {
  static std::array<std::atomic<std::uint64_t>, kPropagationWarningCount> c{};
  return c;
}

}  // namespace

void warn_near_limit(PropagationWarning kind, const std::string& message) {
  const auto i = static_cast<std::size_t>(kind);
  if (counters()[i].fetch_add(1, std::memory_order_relaxed) == 0)
    spdlog::warn("{} (logged once; later occurrences are counted silently)", message);
}

std::uint64_t propagation_warning_count(PropagationWarning kind) {
  return counters()[static_cast<std::size_t>(kind)].load(std::memory_order_relaxed);
}

void throw_not_finite(double v, const char* what) {
  std::ostringstream os;
  os << what << ": expected a finite number, got " << v;
  throw InputError(os.str());
}

void validate_frequency_ghz(double freq_ghz) {
  require_finite_value(freq_ghz, "frequency (GHz)");
  if (freq_ghz < kMinFreqGhz || freq_ghz > kMaxFreqGhz) {
    std::ostringstream os;
    os << "frequency " << freq_ghz << " GHz is outside the accepted range " << kMinFreqGhz << "-" << kMaxFreqGhz
       << " GHz";
    throw InputError(os.str());
  }
  if (freq_ghz < 0.03 || freq_ghz > 100.0) {
    std::ostringstream os;
    os << "frequency " << freq_ghz
       << " GHz is outside 0.03-100 GHz, where free-space + knife-edge diffraction "
          "(ITU-R P.525/P.526) is used here; gaseous and rain attenuation are not modelled";
    warn_near_limit(PropagationWarning::kFrequencyOutsideValidated, os.str());
  }
}

double wavelength_m(double freq_ghz) {
  validate_frequency_ghz(freq_ghz);
  return kSpeedOfLight_mps / (freq_ghz * 1e9);
}

}  // namespace skyrelay
