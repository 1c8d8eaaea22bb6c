// PUCT variant 4 with first-play urgency (fixed or relative) selects by scoring only the visited
// children and the best unvisited ones (Search::select_sparse). It must choose exactly as the
// scan over all children: the same tree, bit for bit, as a user policy with the same formulas
// (which takes the generic scan), with priors built for exact ties and one-ulp near-ties (which
// score the same once the first-play value is large: 1e9), with more than 64 children (the
// scan), with normalised Q, after tree reuse, and on domains with legal actions, two players or
// stochastic steps (open loop).
#include <bit>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <lfmcts/core/core.hpp>
#include <span>
#include <vector>

#include "toy_domains.hpp"

using toy::TieTree;

namespace {

/// PuctVariant4's formulas as a user policy: the search cannot recognise it, so it scores every
/// child in the generic loop.
struct ScalarPuct4 {
  double c_b = 1.4142135623730951;
  double c_pb = 1.0;
  double score(const lfmcts::SelectionStats& s) const noexcept {
    const double n = static_cast<double>(s.child_visits);
    return s.q + c_b * std::sqrt(s.log_parent_visits / n) +
           c_pb * static_cast<double>(s.prior) / (n + 1.0);
  }
  double unvisited_score(double fpu, const lfmcts::SelectionStats& s) const noexcept {
    return fpu + c_pb * static_cast<double>(s.prior);
  }
};

/// Priors from five levels: 0.3 twice (exact ties), the float right above and right below it
/// (near-ties, whose scores fpu + c_pb P round onto 0.3's when fpu is about 1e9), and 0.05.
auto tie_prior(std::size_t actions) {
  return lfmcts::CallablePrior([actions](const TieTree::State& s) {
    const float levels[5] = {0.3f, 0.3f, std::nextafter(0.3f, 1.0f), std::nextafter(0.3f, 0.0f),
                             0.05f};
    std::vector<float> p(actions);
    for (std::size_t a = 0; a < actions; ++a)
      p[a] = levels[((s.path + a) * 0x9E3779B97F4A7C15ULL >> 40) % 5];
    return p;
  });
}

struct Tree {
  std::vector<lfmcts::NodeStats> nodes;
  lfmcts::Action action = 0;
};

template <class Domain, class P>
Tree tree_of(const Domain& domain, const lfmcts::SearchConfig& config, P policy, std::uint64_t seed,
             bool reuse) {
  lfmcts::Search<Domain, P> search(config, policy);
  lfmcts::DefaultRng rng(seed);
  auto prior = tie_prior(domain.actions);
  lfmcts::Action action = search.run(domain, typename Domain::State{}, rng, prior).action;
  if (reuse) {  // the kept subtree's masks and prior order are rebuilt
    if constexpr (lfmcts::HasStochasticStep<Domain, lfmcts::DefaultRng>)
      search.advance(action, domain.step(typename Domain::State{}, action, rng));
    else
      search.advance(action);
    action = search.resume(domain, rng, prior).action;
  }
  return {{search.nodes().begin(), search.nodes().end()}, action};
}

template <class Domain>
void require_same_tree(const Domain& domain, const lfmcts::SearchConfig& config, double c_pb,
                       std::uint64_t seed, bool reuse = false) {
  const Tree sparse = tree_of(domain, config, lfmcts::PuctVariant4{.c_pb = c_pb}, seed, reuse);
  const Tree scan = tree_of(domain, config, ScalarPuct4{.c_pb = c_pb}, seed, reuse);
  INFO("actions " << domain.actions << ", fpu mode " << config.effective_fpu().to_string()
                  << ", c_pb " << c_pb << ", seed " << seed << ", normalize_q "
                  << config.normalize_q << ", reuse " << reuse);
  REQUIRE(sparse.nodes.size() == scan.nodes.size());
  for (std::size_t i = 0; i < scan.nodes.size(); ++i) {
    INFO("node " << i);
    REQUIRE(sparse.nodes[i].visits == scan.nodes[i].visits);
    REQUIRE(std::bit_cast<std::uint64_t>(sparse.nodes[i].value_sum) ==
            std::bit_cast<std::uint64_t>(scan.nodes[i].value_sum));
    REQUIRE(sparse.nodes[i].first_child == scan.nodes[i].first_child);
  }
  REQUIRE(sparse.action == scan.action);
}

/// TieTree where a third of the actions are illegal, another third at each node: its children are
/// the legal ones only, their priors renormalised over them.
struct LegalTieTree : TieTree {
  void legal_actions(const State& s, std::span<bool> legal) const {
    for (std::size_t a = 0; a < legal.size(); ++a)
      if ((s.path + a) % 3 == 1) legal[a] = false;
  }
};

/// LegalTieTree as a two-player zero-sum game: the players alternate, and the relative first-play
/// value takes the parent's mean from the other player's view.
struct GameTieTree : LegalTieTree {
  int player(const State& s) const { return static_cast<int>(s.depth % 2); }
};

/// TieTree with a stochastic step (one of two successors at random): the search is open-loop.
/// (Declaring this step hides TieTree's deterministic one.)
struct OpenLoopTieTree : TieTree {
  State step(const State& s, lfmcts::Action a, lfmcts::DefaultRng& rng) const {
    return {s.path * 1000003u + a + 1 + (lfmcts::uniform_index(rng, 2) << 20), s.depth + 1};
  }
};

lfmcts::SearchConfig relative(double reduction) {
  return {.iterations = 2000, .expansion_threshold = 1, .fpu = lfmcts::Fpu::relative(reduction)};
}

}  // namespace

TEST_CASE("sparse PUCT variant 4 selection: the full scan's tree, bit for bit",
          "[search][policy][fpu]") {
  for (const std::size_t actions : {std::size_t{2}, std::size_t{15}, std::size_t{64}}) {
    const TieTree domain{actions, actions > 15 ? 3u : 6u, true};
    for (const double c_pb : {1.0, 0.0, 3.0, 1e-300})
      for (const std::uint64_t seed : {1u, 2u}) {
        require_same_tree(domain, relative(0.1), c_pb, seed);
        require_same_tree(domain, relative(0.0), c_pb, seed);
        require_same_tree(domain,
                          lfmcts::SearchConfig{.iterations = 2000, .fpu = lfmcts::Fpu::fixed(0.4)},
                          c_pb, seed);
      }
    // Near-ties: with a first-play value near 1e9 (fixed, or relative with rewards near 1e9),
    // 0.3 and its float neighbours score the same (an ulp of 1e9 is 1.2e-7), 0.05 does not.
    for (const std::uint64_t seed : {3u, 4u}) {
      require_same_tree(domain,
                        lfmcts::SearchConfig{.iterations = 2000, .fpu = lfmcts::Fpu::fixed(1e9)},
                        1.0, seed);
      require_same_tree(TieTree{actions, domain.depth, true, 1e9}, relative(0.1), 1.0, seed);
    }
  }
}

TEST_CASE("sparse PUCT variant 4 selection: more than 64 children, normalised Q, reuse",
          "[search][policy][fpu][reuse]") {
  // 65 and 130 children: no 64-bit mask, so both take the scan (and must still agree).
  for (const std::size_t actions : {std::size_t{65}, std::size_t{130}})
    require_same_tree(TieTree{actions, 2, true}, relative(0.1), 1.0, 3);
  lfmcts::SearchConfig normalised = relative(0.25);
  normalised.normalize_q = true;
  for (const std::uint64_t seed : {4u, 5u})
    require_same_tree(TieTree{15, 6}, normalised, 1.0, seed);
  for (const std::uint64_t seed : {6u, 7u}) {
    require_same_tree(TieTree{15, 6}, relative(0.1), 1.0, seed, true);
    require_same_tree(TieTree{15, 6},
                      lfmcts::SearchConfig{.iterations = 2000, .fpu = lfmcts::Fpu::fixed(0.9)}, 2.0,
                      seed, true);
  }
  // A negative prior weight (under which unvisited scores would fall as the prior grows, and
  // the sparse path would not hold) is refused by the policy's validation.
  CHECK_THROWS_WITH((lfmcts::Search<TieTree, lfmcts::PuctVariant4>(
                        relative(0.1), lfmcts::PuctVariant4{.c_b = 1.0, .c_pb = -0.5})),
                    Catch::Matchers::Contains("PuctVariant4.c_pb = -0.5"));
}

TEST_CASE("sparse PUCT variant 4 selection: legal actions, two players, open loop",
          "[search][policy][fpu][legal][player]") {
  static_assert(lfmcts::HasLegalActions<LegalTieTree> && !lfmcts::HasPlayer<LegalTieTree>);
  static_assert(lfmcts::HasLegalActions<GameTieTree> && lfmcts::HasPlayer<GameTieTree>);
  static_assert(lfmcts::HasStochasticStep<OpenLoopTieTree, lfmcts::DefaultRng> &&
                !lfmcts::HasStep<OpenLoopTieTree>);
  for (const std::uint64_t seed : {1u, 2u})
    for (const bool reuse : {false, true}) {
      const lfmcts::SearchConfig fixed{.iterations = 2000, .fpu = lfmcts::Fpu::fixed(0.4)};
      for (const std::size_t actions : {std::size_t{2}, std::size_t{15}, std::size_t{64}}) {
        const TieTree tree{actions, 5, true};
        require_same_tree(LegalTieTree{tree}, relative(0.1), 1.0, seed, reuse);
        require_same_tree(LegalTieTree{tree}, fixed, 1.0, seed, reuse);
        require_same_tree(GameTieTree{{tree}}, relative(0.1), 1.0, seed, reuse);
        require_same_tree(GameTieTree{{tree}}, fixed, 3.0, seed, reuse);
      }
      require_same_tree(OpenLoopTieTree{{15, 6}}, relative(0.1), 1.0, seed, reuse);
      require_same_tree(OpenLoopTieTree{{15, 6}}, fixed, 1.0, seed, reuse);
      // Near-ties among the legal children (first-play values near 1e9).
      require_same_tree(LegalTieTree{{15, 4, true, 1e9}}, relative(0.1), 1.0, seed, reuse);
    }
}
