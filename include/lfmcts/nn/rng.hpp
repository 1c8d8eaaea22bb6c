#pragma once
/// @file rng.hpp
/// The network module's random engine: the core's xoshiro256** (Blackman and Vigna 2018) seeded
/// through SplitMix64. Every draw is specified here, bit for bit, so that training with the same
/// seed gives identical weights on every standard library (std:: distributions are not specified
/// that way, so they are never used in nn/).

#include <cstdint>

#include "../core/random.hpp"

namespace lfmcts::nn {

/// The core's xoshiro256** (same seeding, same raw stream) with the derived draws training uses.
class Rng {
 public:
  using result_type = std::uint64_t;

  /// Seeds the four state words from SplitMix64(seed), which is never all zero.
  explicit Rng(std::uint64_t seed = 0) noexcept : engine_(seed) {}

  static constexpr result_type min() noexcept { return 0; }
  static constexpr result_type max() noexcept { return ~result_type{0}; }

  /// Next raw 64-bit output.
  result_type operator()() noexcept { return engine_(); }

  /// Uniform double in [0, 1): the top 53 bits times 2^-53.
  double uniform() noexcept { return uniform_real01(engine_); }

  /// Uniform double in [lo, hi): lo + (hi - lo) * uniform().
  double uniform(double lo, double hi) noexcept { return lo + (hi - lo) * uniform(); }

  /// Uniform integer in [0, n) for n > 0, unbiased (rejection of the short final interval).
  /// Kept distinct from lfmcts::uniform_index so that training streams stay as they were.
  std::uint64_t index(std::uint64_t n) noexcept {
    const std::uint64_t threshold = (0 - n) % n;  // 2^64 mod n
    for (;;) {
      const std::uint64_t r = engine_();
      if (r >= threshold) return r % n;
    }
  }

 private:
  Xoshiro256 engine_;
};

}  // namespace lfmcts::nn
