#pragma once
// Two-tier input validation shared by the propagation models (after NTIA ITM):
//  * outside a model's hard limits (NaN, negative distance, frequency out of range, ...)
//    the call throws InputError naming the value and the accepted range;
//  * near a limit (inside the hard range but outside the range the model was fitted or
//    validated on) the result is still returned, and a warning is logged once per
//    process and per kind through spdlog. Every occurrence is counted, so callers and
//    tests can see how often a model was extrapolated.
// The table of warnings and errors is in docs/propagation.md.
#include <cmath>
#include <cstdint>
#include <string>

namespace skyrelay {

/// Kinds of near-limit warning raised by the propagation models.
enum class PropagationWarning : int {
  kFrequencyOutsideValidated = 0,  ///< f outside 0.03-100 GHz (P.525/P.526 scope used here)
  kFreeSpaceNearField,             ///< d < 10 wavelengths: far-field FSPL is optimistic
  kRmaAvFrequency,                 ///< RMa-AV outside 0.5-7 GHz
  kRmaAvLowHeight,                 ///< RMa-AV aerial terminal at 1.5-10 m (TR 36.777 uses terrestrial RMa there)
  kRmaAvHighHeight,                ///< RMa-AV aerial terminal above 300 m
  kRmaAvLongDistance,              ///< RMa-AV d_2D beyond 10 km
  kRmaAvNlosHeight,                ///< RMa-AV NLoS with the aerial terminal above 40 m
  kLargeLandcoverLoss,             ///< a land-cover loss above 40 dB
};
inline constexpr int kPropagationWarningCount = 8;

/// Logs `message` (spdlog warn) the first time `kind` occurs in this process and
/// counts every occurrence. Thread-safe and cheap after the first call.
void warn_near_limit(PropagationWarning kind, const std::string& message);

/// How many times `kind` has been raised in this process.
std::uint64_t propagation_warning_count(PropagationWarning kind);

/// Throws InputError "<what>: expected a finite number, got <v>".
[[noreturn]] void throw_not_finite(double v, const char* what);

/// Throws InputError "<what>: expected a finite number, got <v>" unless v is finite.
/// Inline: it guards every sample of a diffraction profile.
inline void require_finite_value(double v, const char* what) {
  if (!std::isfinite(v)) throw_not_finite(v, what);
}

/// Hard range of a carrier frequency, GHz.
inline constexpr double kMinFreqGhz = 0.001, kMaxFreqGhz = 1000.0;
/// Hard ranges of a link budget and of terminal heights, shared by every command that
/// takes them (coverage, batch sites, bench, scenarios). Beyond them the models mean
/// nothing, and the geometry leaves what float32 rays and the CS-FUB's path-loss bound
/// can hold: a 1e19 m mast stopped Embree, a 1e39 dBm transmitter made every RSSI +inf.
inline constexpr double kMinPowerDbm = -50.0, kMaxPowerDbm = 90.0;  ///< transmit powers
inline constexpr double kMinGainDbi = -30.0, kMaxGainDbi = 60.0;    ///< antenna gains
inline constexpr double kMaxTerminalHeightM = 10'000.0;             ///< heights above ground, m

/// Checks a carrier frequency, GHz. Hard range 0.001-1000 GHz (InputError outside);
/// warns (kFrequencyOutsideValidated) outside 0.03-100 GHz.
void validate_frequency_ghz(double freq_ghz);

/// Free-space wavelength, m, of a carrier in GHz (validated as above).
double wavelength_m(double freq_ghz);

}  // namespace skyrelay
