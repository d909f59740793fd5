#pragma once
// A small deterministic random generator, so that seeded outputs are identical on every
// platform and standard library (std:: distributions are not).
#include <cstddef>
#include <cstdint>

namespace skyrelay {

/// SplitMix64 (Steele, Lea & Flood 2014): 64-bit state, passes BigCrush when used as here.
class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : state_(seed) {}
  /// Next 64 random bits.
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  /// Uniform double in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  /// Uniform index in [0, n), n > 0 (Lemire's multiply-shift; bias < n / 2^64).
  std::size_t index(std::size_t n) {
    __extension__ using u128 = unsigned __int128;
    return static_cast<std::size_t>((static_cast<u128>(next()) * n) >> 64);
  }

 private:
  std::uint64_t state_;
};

/// Generator k of the family keyed by `seed`: (seed, k) hashed through two SplitMix64
/// outputs, so that neighbouring keys such as (seed, k) and (seed + 1, k - 1) share nothing.
inline SplitMix64 keyed_rng(std::uint64_t seed, std::uint64_t k) {
  const std::uint64_t a = SplitMix64(seed).next();
  const std::uint64_t b = SplitMix64(0xD1B54A32D192ED03ull * (k + 1)).next();
  return SplitMix64(a ^ b);
}

}  // namespace skyrelay
