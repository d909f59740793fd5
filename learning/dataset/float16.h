#pragma once
// IEEE 754 binary16 ("half") conversion for the dataset's float16 observations. Written
// out by hand rather than through _Float16 or HDF5's soft conversion, so the bytes are
// the same on every compiler and CPU.
#include <bit>
#include <cstdint>

namespace skyrelay::dataset {

/// The largest finite binary16 value.
inline constexpr float kHalfMax = 65504.0f;
/// False for the binary16 infinities and NaNs (all exponent bits set).
inline constexpr bool half_is_finite(std::uint16_t h) { return (h & 0x7c00u) != 0x7c00u; }

/// float32 -> binary16, round to nearest, ties to even; overflow gives +-inf, NaN stays
/// NaN (quiet), values below the smallest subnormal (2^-24) round to signed zero.
inline std::uint16_t half_from_float(float f) {
  const std::uint32_t x = std::bit_cast<std::uint32_t>(f);
  const std::uint32_t sign = (x >> 16) & 0x8000u;
  const std::uint32_t abs = x & 0x7fffffffu;
  if (abs >= 0x7f800000u) return static_cast<std::uint16_t>(sign | (abs > 0x7f800000u ? 0x7e00u : 0x7c00u));
  if (abs >= 0x477ff000u) return static_cast<std::uint16_t>(sign | 0x7c00u);  // rounds to >= 65520: inf
  if (abs < 0x38800000u) {  // below 2^-14: subnormal half (or zero)
    if (abs < 0x33000000u) return static_cast<std::uint16_t>(sign);  // < 2^-25: rounds to 0
    const std::uint32_t mant = (abs & 0x7fffffu) | 0x800000u;
    const int shift = 126 - static_cast<int>(abs >> 23);  // 14..24 for exponents 112..102
    const std::uint32_t q = mant >> shift, rem = mant & ((1u << shift) - 1), halfway = 1u << (shift - 1);
    const std::uint32_t r = q + ((rem > halfway || (rem == halfway && (q & 1u))) ? 1u : 0u);
    return static_cast<std::uint16_t>(sign | r);
  }
  // Normal: rebias the exponent (127 -> 15), keep 10 mantissa bits, round on the 13 dropped.
  const std::uint32_t base = ((abs >> 13) - (112u << 10));
  const std::uint32_t rem = abs & 0x1fffu;
  const std::uint32_t r = base + ((rem > 0x1000u || (rem == 0x1000u && (base & 1u))) ? 1u : 0u);
  return static_cast<std::uint16_t>(sign | r);
}

/// binary16 -> float32 (exact).
inline float float_from_half(std::uint16_t h) {
  const std::uint32_t sign = static_cast<std::uint32_t>(h & 0x8000u) << 16;
  const std::uint32_t exp = (h >> 10) & 0x1fu, mant = h & 0x3ffu;
  if (exp == 0x1f) return std::bit_cast<float>(sign | 0x7f800000u | (mant << 13));
  if (exp == 0) {
    if (mant == 0) return std::bit_cast<float>(sign);
    const float v = static_cast<float>(mant) * 0x1.0p-24f;  // exact
    return sign ? -v : v;
  }
  return std::bit_cast<float>(sign | ((exp + 112u) << 23) | (mant << 13));
}

}  // namespace skyrelay::dataset
