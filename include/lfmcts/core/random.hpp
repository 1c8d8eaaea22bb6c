#pragma once
/// @file random.hpp
/// Small, fast, portable random number generation for searches and simulations.
///
/// The standard distributions (`std::uniform_int_distribution`, ...) are implementation-defined,
/// so the same seed gives different numbers under libstdc++ and libc++. Everything here is fully
/// specified, so a seed means the same search on every compiler and platform.
///
/// References: Blackman & Vigna, "Scrambled linear pseudorandom number generators" (2021) for
/// xoshiro256**; Steele, Lea & Flood (2014) for SplitMix64; Lemire, "Fast random integer
/// generation in an interval" (2019) for `uniform_index`.

#include <array>
#include <cstdint>
#include <limits>

namespace lfmcts {

/// SplitMix64: used to expand one 64-bit seed into a generator state and to mix seeds.
constexpr std::uint64_t splitmix64(std::uint64_t& state) noexcept {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

/// Mixes several 64-bit values into one seed (order matters). Used to derive per-agent,
/// per-step seeds such as (run seed, vehicle id, step), so that results do not depend on which
/// thread runs which agent.
template <class... Ts>
constexpr std::uint64_t derive_seed(std::uint64_t first, Ts... rest) noexcept {
  std::uint64_t state = first;
  std::uint64_t hash = splitmix64(state);
  ((state = hash ^ static_cast<std::uint64_t>(rest), hash = splitmix64(state)), ...);
  return hash;
}

/// xoshiro256**: a fast 64-bit generator with 256 bits of state. Satisfies
/// std::uniform_random_bit_generator. Not for cryptography.
class Xoshiro256 {
 public:
  using result_type = std::uint64_t;

  /// Seeds the 256-bit state from one 64-bit value through SplitMix64.
  constexpr explicit Xoshiro256(std::uint64_t seed = 0x853C49E6748FEA9Bull) noexcept {
    this->seed(seed);
  }

  constexpr void seed(std::uint64_t seed) noexcept {
    std::uint64_t sm = seed;
    for (auto& word : state_) word = splitmix64(sm);
  }

  static constexpr result_type min() noexcept { return 0; }
  static constexpr result_type max() noexcept { return std::numeric_limits<result_type>::max(); }

  constexpr result_type operator()() noexcept {
    const std::uint64_t result = rotl(state_[1] * 5, 7) * 9;
    const std::uint64_t t = state_[1] << 17;
    state_[2] ^= state_[0];
    state_[3] ^= state_[1];
    state_[1] ^= state_[2];
    state_[0] ^= state_[3];
    state_[2] ^= t;
    state_[3] = rotl(state_[3], 45);
    return result;
  }

  friend constexpr bool operator==(const Xoshiro256&, const Xoshiro256&) = default;

 private:
  static constexpr std::uint64_t rotl(std::uint64_t x, int k) noexcept {
    return (x << k) | (x >> (64 - k));
  }
  std::array<std::uint64_t, 4> state_{};
};

/// The generator the library uses by default.
using DefaultRng = Xoshiro256;

/// A uniformly distributed integer in [0, n), n >= 1, by Lemire's multiply-and-reject method.
/// Exact (no modulo bias) and the same on every platform for the same generator output.
namespace detail {
__extension__ typedef unsigned __int128 uint128;  // GCC and Clang; __extension__ for -pedantic
}  // namespace detail

template <class Rng>
constexpr std::uint64_t uniform_index(Rng& rng, std::uint64_t n) noexcept {
  static_assert(Rng::min() == 0 && Rng::max() == std::numeric_limits<std::uint64_t>::max(),
                "uniform_index needs a generator of full 64-bit words");
  detail::uint128 m = static_cast<detail::uint128>(rng()) * n;
  auto low = static_cast<std::uint64_t>(m);
  if (low < n) {
    const std::uint64_t threshold = (0 - n) % n;
    while (low < threshold) {
      m = static_cast<detail::uint128>(rng()) * n;
      low = static_cast<std::uint64_t>(m);
    }
  }
  return static_cast<std::uint64_t>(m >> 64);
}

/// A uniformly distributed double in [0, 1), from the top 53 bits of one generator word.
template <class Rng>
constexpr double uniform_real01(Rng& rng) noexcept {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

/// A uniformly distributed double in [lo, hi).
template <class Rng>
constexpr double uniform_real(Rng& rng, double lo, double hi) noexcept {
  return lo + (hi - lo) * uniform_real01(rng);
}

}  // namespace lfmcts
