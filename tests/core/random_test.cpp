// The portable generator and distributions.
#include <array>
#include <catch2/catch.hpp>
#include <lfmcts/core/random.hpp>
#include <random>

TEST_CASE("Xoshiro256 is a uniform random bit generator and repeats with its seed", "[random]") {
  static_assert(std::uniform_random_bit_generator<lfmcts::Xoshiro256>);
  lfmcts::Xoshiro256 a(42), b(42), c(43);
  bool differs = false;
  for (int i = 0; i < 100; ++i) {
    const auto x = a();
    CHECK(x == b());
    differs = differs || x != c();
  }
  CHECK(differs);
}

TEST_CASE("SplitMix64 matches its reference output", "[random]") {
  // First outputs of SplitMix64 seeded with 1234567 (reference implementation by Vigna).
  std::uint64_t state = 1234567;
  CHECK(lfmcts::splitmix64(state) == 6457827717110365317ull);
  CHECK(lfmcts::splitmix64(state) == 3203168211198807973ull);
}

TEST_CASE("uniform_index covers 0 .. n-1 evenly and never leaves it", "[random]") {
  lfmcts::Xoshiro256 rng(7);
  std::array<int, 15> counts{};
  const int draws = 150000;
  for (int i = 0; i < draws; ++i) {
    const auto k = lfmcts::uniform_index(rng, 15);
    REQUIRE(k < 15);
    ++counts[k];
  }
  // Each bin expects 10000; 5 standard deviations is about 480.
  for (int c : counts) CHECK(std::abs(c - 10000) < 500);
  CHECK(lfmcts::uniform_index(rng, 1) == 0);
}

TEST_CASE("uniform_real01 stays below 1 and derive_seed separates its inputs", "[random]") {
  lfmcts::Xoshiro256 rng(9);
  double sum = 0.0;
  for (int i = 0; i < 10000; ++i) {
    const double u = lfmcts::uniform_real01(rng);
    REQUIRE(u >= 0.0);
    REQUIRE(u < 1.0);
    sum += u;
  }
  CHECK(sum / 10000 == Approx(0.5).margin(0.02));
  CHECK(lfmcts::derive_seed(1, 2, 3) == lfmcts::derive_seed(1, 2, 3));
  CHECK(lfmcts::derive_seed(1, 2, 3) != lfmcts::derive_seed(1, 3, 2));
  CHECK(lfmcts::derive_seed(1, 2, 3) != lfmcts::derive_seed(2, 2, 3));
}
