// UCT's screened selection (Search::select_uct_screened, on with SSE2) must choose exactly as
// the exact scan: the same tree, bit for bit, as a user policy with the same formula (which
// takes the generic path), on domains built for ties and near-ties, with more than 64 children,
// with normalised Q, and with extreme exploration constants.
#include <bit>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <lfmcts/core/core.hpp>
#include <vector>

#include "toy_domains.hpp"

using toy::TieTree;

namespace {

/// Uct's formula as a user policy: the search cannot recognise it, so it scores every child
/// with score() in the generic loop.
struct ScalarUct {
  double c = 1.4142135623730951;
  double score(const lfmcts::SelectionStats& s) const noexcept {
    return s.q + c * std::sqrt(s.log_parent_visits / static_cast<double>(s.child_visits));
  }
  double unvisited_score(double fpu, const lfmcts::SelectionStats&) const noexcept { return fpu; }
};

template <class P>
std::vector<lfmcts::NodeStats> tree_of(const TieTree& domain, lfmcts::SearchConfig config, P policy,
                                       std::uint64_t seed, lfmcts::Action& action) {
  lfmcts::Search<TieTree, P> search(config, policy);
  lfmcts::DefaultRng rng(seed);
  action = search.run(domain, TieTree::State{}, rng).action;
  return {search.nodes().begin(), search.nodes().end()};
}

void require_same_tree(const TieTree& domain, const lfmcts::SearchConfig& config, double c,
                       std::uint64_t seed) {
  lfmcts::Action a = 0, b = 0;
  const auto screened = tree_of(domain, config, lfmcts::Uct{c}, seed, a);
  const auto exact = tree_of(domain, config, ScalarUct{c}, seed, b);
  INFO("actions " << domain.actions << ", noise " << domain.noise << ", c " << c << ", seed "
                  << seed << ", normalize_q " << config.normalize_q);
  REQUIRE(screened.size() == exact.size());
  for (std::size_t i = 0; i < exact.size(); ++i) {
    INFO("node " << i);
    REQUIRE(screened[i].visits == exact[i].visits);
    REQUIRE(std::bit_cast<std::uint64_t>(screened[i].value_sum) ==
            std::bit_cast<std::uint64_t>(exact[i].value_sum));
    REQUIRE(screened[i].first_child == exact[i].first_child);
  }
  REQUIRE(a == b);
}

}  // namespace

TEST_CASE("screened UCT selection: the exact scan's tree, bit for bit, with ties",
          "[search][policy][screening]") {
  lfmcts::SearchConfig config;
  config.iterations = 3000;
  for (const std::size_t actions : {std::size_t{2}, std::size_t{3}, std::size_t{15},
                                    std::size_t{64}, std::size_t{65}, std::size_t{130}}) {
    for (const bool noise : {false, true}) {
      const TieTree domain{actions, actions > 15 ? 2u : 4u, noise};
      for (const double c : {1.4142135623730951, 0.0, 1e-9, 50.0})
        for (const std::uint64_t seed : {1u, 2u, 3u}) require_same_tree(domain, config, c, seed);
    }
  }
}

TEST_CASE("screened UCT selection: the exact scan's tree with normalised Q and large values",
          "[search][policy][screening]") {
  lfmcts::SearchConfig config;
  config.iterations = 2000;
  config.normalize_q = true;
  const TieTree domain{15, 4, true};
  for (const std::uint64_t seed : {1u, 2u, 3u, 4u}) require_same_tree(domain, config, 0.7, seed);
  config.normalize_q = false;
  for (const std::uint64_t seed : {5u, 6u}) require_same_tree(domain, config, 1e12, seed);
  // Rewards near 1e7 that spread over 0.75: normalised Q is (q - q_min) / 0.75, and q * scale
  // is about 1e7 times the normalised value. The screen's allowance must cover the rounding
  // of q * scale + offset, which a compiler may fuse into one FMA in the exact score (clang
  // -march=native did) but not in the SSE2 pass.
  config.normalize_q = true;
  for (const double base : {1e7, -3e12}) {
    const TieTree far{15, 4, true, base};
    for (const std::uint64_t seed : {7u, 8u, 9u}) require_same_tree(far, config, 1.4, seed);
  }
}
