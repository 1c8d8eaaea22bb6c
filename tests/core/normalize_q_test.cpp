// SearchConfig::normalize_q: selection on Q mapped onto [0, 1] by the tree's value range.
#include <catch2/catch.hpp>
#include <lfmcts/core/core.hpp>
#include <vector>

#include "toy_domains.hpp"

namespace {
std::vector<std::uint32_t> root_visits(const toy::ScaledBandit& d, bool normalize,
                                       std::uint64_t seed) {
  lfmcts::Search<toy::ScaledBandit> search(
      lfmcts::SearchConfig{.iterations = 400, .expansion_threshold = 1, .normalize_q = normalize});
  lfmcts::DefaultRng rng(seed);
  const lfmcts::SearchResult& r = search.run(d, toy::ScaledBandit::State{}, rng);
  std::vector<std::uint32_t> v;
  for (const auto& c : r.children) v.push_back(c.visits);
  return v;
}
}  // namespace

TEST_CASE("normalize_q: the search does not depend on the reward's scale and offset",
          "[core][normalize_q]") {
  const std::vector<double> means{0.2, 0.5, 0.55, 0.3};
  const toy::ScaledBandit unit{means, 1.0, 0.0};
  const toy::ScaledBandit scaled{means, 64.0, -32.0};  // powers of two: the same rounding
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    INFO("seed " << seed);
    CHECK(root_visits(unit, true, seed) == root_visits(scaled, true, seed));
    // Without normalisation the exploration term is swamped by the scaled Q: the trees differ.
    CHECK(root_visits(unit, false, seed) != root_visits(scaled, false, seed));
  }
}

TEST_CASE("normalize_q: an arm whose first rewards were bad is tried again",
          "[core][normalize_q]") {
  // Rewards on a scale of -10 (crash-like) to 1: with UCT c = 1 on raw Q, an arm that drew a few
  // -10s is starved; normalised, its exploration term is compared with Q on [0, 1].
  const std::vector<double> means{0.5, 0.45};
  const toy::ScaledBandit d{means, 11.0, -10.0};  // r in {-10, 1}
  std::uint32_t raw_min = 1000, normalized_min = 1000;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const auto raw = root_visits(d, false, seed);
    const auto norm = root_visits(d, true, seed);
    raw_min = std::min({raw_min, raw[0], raw[1]});
    normalized_min = std::min({normalized_min, norm[0], norm[1]});
  }
  CHECK(normalized_min > raw_min);
  CHECK(normalized_min >= 50);  // both arms keep being sampled
}

TEST_CASE("normalize_q: off by default, so existing searches are unchanged",
          "[core][normalize_q]") {
  CHECK_FALSE(lfmcts::SearchConfig{}.normalize_q);
}
