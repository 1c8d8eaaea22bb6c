// First-play urgency (SearchConfig::fpu, an Fpu) and the prior contract.
#include <array>
#include <catch2/catch.hpp>
#include <cmath>
#include <lfmcts/core/core.hpp>
#include <lfmcts/core/tree_parallel.hpp>
#include <limits>
#include <optional>
#include <vector>

#include "toy_domains.hpp"

using lfmcts::DefaultRng;
using lfmcts::FpuMode;
using lfmcts::PuctAlphaZero;
using lfmcts::Search;
using lfmcts::SearchConfig;

namespace {

/// Three arms with fixed rewards (no randomness), so that a search can be followed by hand.
struct Arms {
  struct State {
    int arm = -1;
  };
  static constexpr std::size_t action_count = 3;
  std::array<double, 3> reward{0.5, 0.9, 0.1};
  State step(const State&, lfmcts::Action a) const { return {static_cast<int>(a)}; }
  bool is_terminal(const State& s) const { return s.arm >= 0; }
  double evaluate(const State& s, DefaultRng&) const {
    return s.arm < 0 ? 0.0 : reward[static_cast<std::size_t>(s.arm)];
  }
};

auto arms_prior() {
  return lfmcts::CallablePrior([](const Arms::State&) {
    return std::array<float, 3>{0.2f, 0.5f, 0.3f};
  });
}

/// Arms two levels deep: every node has the three arms, a leaf scores the reward of the arm
/// that led to it, and the game ends after two moves.
struct NestedArms {
  struct State {
    int depth = 0;
    int arm = -1;
  };
  static constexpr std::size_t action_count = 3;
  std::array<double, 3> reward{0.5, 0.9, 0.1};
  State step(const State& s, lfmcts::Action a) const { return {s.depth + 1, static_cast<int>(a)}; }
  bool is_terminal(const State& s) const { return s.depth >= 2; }
  double evaluate(const State& s, DefaultRng&) const {
    return s.arm < 0 ? 0.0 : reward[static_cast<std::size_t>(s.arm)];
  }
};

template <class D, class P, class Prior = lfmcts::UniformPrior>
std::vector<std::uint32_t> root_visits(const D& d, SearchConfig config, P policy,
                                       std::uint64_t seed, Prior prior = {}) {
  Search<D, P> search(config, policy);
  DefaultRng rng(seed);
  const auto& r = search.run(d, typename D::State{}, rng, prior);
  std::vector<std::uint32_t> v;
  for (const auto& c : r.children) v.push_back(c.visits);
  return v;
}

}  // namespace

TEST_CASE("relative FPU: the hand-computed search with AlphaZero PUCT", "[search][fpu]") {
  // Rewards 0.5, 0.9, 0.1; priors 0.2, 0.5, 0.3; C = 1; reduction 0.2.
  // 1: N = 0 (floored to 1), Q(parent) = 0, no visited mass: fpu 0; scores = P: arm 1.
  // 2: Q(parent) = 0.9, visited mass 0.5, fpu = 0.9 - 0.2 sqrt(0.5) = 0.758579.
  //    arm 1: 0.9 + 0.5 * 1 / 2 = 1.15; arm 0: 0.758579 + 0.2 = 0.958579; arm 2: 1.058579.
  // 3: fpu 0.758579, sqrt(2) = 1.414214. arm 1: 0.9 + 0.5 * 1.414214 / 3 = 1.135702;
  //    arm 0: 0.758579 + 0.282843 = 1.041421; arm 2: 0.758579 + 0.424264 = 1.182843: arm 2.
  // 4: Q(parent) = 1.9 / 3, mass 0.8: fpu = 0.633333 - 0.2 * 0.894427 = 0.454448;
  //    sqrt(3) = 1.732051. arm 1: 0.9 + 0.288675 = 1.188675; arm 2: 0.1 + 0.259808;
  //    arm 0: 0.454448 + 0.346410 = 0.800858: arm 1.
  const std::array<std::array<std::uint32_t, 3>, 4> expected{
      {{0, 1, 0}, {0, 2, 0}, {0, 2, 1}, {0, 3, 1}}};
  for (std::uint64_t n = 1; n <= 4; ++n) {
    INFO("iterations " << n);
    const auto v =
        root_visits(Arms{}, SearchConfig{.iterations = n, .fpu = lfmcts::Fpu::relative(0.2)},
                    PuctAlphaZero{.c = 1.0}, 1, arms_prior());
    CHECK(v == std::vector<std::uint32_t>(expected[n - 1].begin(), expected[n - 1].end()));
  }
  // Unvisited first (the default) tries all three before any second visit.
  CHECK(root_visits(Arms{}, SearchConfig{.iterations = 3}, PuctAlphaZero{.c = 1.0}, 1,
                    arms_prior()) == std::vector<std::uint32_t>{1, 1, 1});
}

TEST_CASE("relative FPU after tree reuse: the kept root's own visited prior mass",
          "[search][fpu][reuse]") {
  // Rewards 0.5, 0.9, 0.1 by the last arm, priors 0.2, 0.5, 0.3 at every node, AlphaZero PUCT
  // with C = 1, reduction 0.3, a leaf expanded from its first visit on. fpu(0.5) = 0.9 -
  // 0.3 sqrt(0.5) = 0.687868 is the first-play value of a node with Q 0.9 and arm 1 visited.
  // 1: root fpu 0, scores = P: arm 1 (leaf, 0.9).
  // 2: root: arm 1 0.9 + 0.5 / 2 = 1.15 beats 0.687868 + 0.3 = 0.987868. Arm 1 is expanded:
  //    its fpu is 0.9 (nothing visited), so its child 1 (0.9 + 0.5) is tried: 0.9.
  // 3: root N = 2: arm 1 0.9 + 0.5 * 1.414214 / 3 = 1.135702, arm 2 0.687868 + 0.424264 =
  //    1.112132: arm 1; there child 1 (1.253553) again: 0.9.
  // 4: root N = 3: arm 1 0.9 + 0.5 * 1.732051 / 4 = 1.116506, arm 2 0.687868 + 0.519615 =
  //    1.207483: arm 2 (leaf, 0.1). Root visits 0, 3, 1; arm 1 has N = 3, Q = 0.9 and children
  //    visited 0, 2, 0.
  // advance(1), then one more iteration from arm 1 (N = 3, visited mass 0.5): child 1 scores
  //    0.9 + 0.5 * 1.732051 / 3 = 1.188675, child 2 0.687868 + 0.519615 = 1.207483: child 2.
  //    With the old root's visited mass (0.8: arms 1 and 2) child 2 would score 1.151287 and
  //    lose. (With no mass, fpu 0.9, child 2 would win as well: the second search below.)
  // One iteration a call: run, then resume three times, is the 4-iteration search.
  Search<NestedArms, PuctAlphaZero> search(
      SearchConfig{.iterations = 1, .expansion_threshold = 1, .fpu = lfmcts::Fpu::relative(0.3)},
      PuctAlphaZero{.c = 1.0});
  DefaultRng rng(1);
  auto prior = lfmcts::CallablePrior([](const NestedArms::State&) {
    return std::array<float, 3>{0.2f, 0.5f, 0.3f};
  });
  const auto visits = [](const lfmcts::SearchResult& r) {
    std::vector<std::uint32_t> v;
    for (const auto& c : r.children) v.push_back(c.visits);
    return v;
  };
  CHECK(visits(search.run(NestedArms{}, {}, rng, prior)) == std::vector<std::uint32_t>{0, 1, 0});
  CHECK(visits(search.resume(NestedArms{}, rng, prior)) == std::vector<std::uint32_t>{0, 2, 0});
  CHECK(visits(search.resume(NestedArms{}, rng, prior)) == std::vector<std::uint32_t>{0, 3, 0});
  CHECK(visits(search.resume(NestedArms{}, rng, prior)) == std::vector<std::uint32_t>{0, 3, 1});
  search.advance(1);
  REQUIRE(search.nodes()[0].visits == 3);
  CHECK(visits(search.resume(NestedArms{}, rng, prior)) == std::vector<std::uint32_t>{0, 2, 1});

  // Reduction 0.5, fpu(0.5) = 0.9 - 0.5 sqrt(0.5) = 0.546447. 1 and 2 as above (arm 1, then its
  // child 1). 3: root N = 2: arm 1 1.135702 beats arm 2 0.546447 + 0.424264 = 0.970711; there
  // child 1 (1.253553) beats child 2 (0.970711) again. Root visits 0, 3, 0, the old root's mass
  // is 0.5 as well. advance(1), one iteration from arm 1 (N = 3, mass 0.5): child 1 1.188675,
  // child 2 0.546447 + 0.519615 = 1.066062: child 1. With no mass (fpu 0.9) child 2 would win
  // (0.9 + 0.519615 = 1.419615).
  Search<NestedArms, PuctAlphaZero> deeper(
      SearchConfig{.iterations = 1, .expansion_threshold = 1, .fpu = lfmcts::Fpu::relative(0.5)},
      PuctAlphaZero{.c = 1.0});
  CHECK(visits(deeper.run(NestedArms{}, {}, rng, prior)) == std::vector<std::uint32_t>{0, 1, 0});
  CHECK(visits(deeper.resume(NestedArms{}, rng, prior)) == std::vector<std::uint32_t>{0, 2, 0});
  CHECK(visits(deeper.resume(NestedArms{}, rng, prior)) == std::vector<std::uint32_t>{0, 3, 0});
  deeper.advance(1);
  REQUIRE(deeper.nodes()[0].visits == 3);
  CHECK(visits(deeper.resume(NestedArms{}, rng, prior)) == std::vector<std::uint32_t>{0, 3, 0});
}

TEST_CASE("relative FPU: the parent's Q is normalised like the children's", "[search][fpu]") {
  // With normalize_q, a search on rewards 64 r - 32 is the search on r: the parent's Q and the
  // reduction are on the same [0, 1] scale as the children's Q.
  const std::vector<double> means{0.2, 0.5, 0.55, 0.3};
  const toy::ScaledBandit unit{means, 1.0, 0.0};
  const toy::ScaledBandit scaled{means, 64.0, -32.0};
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    INFO("seed " << seed);
    const SearchConfig config{.iterations = 400,
                              .expansion_threshold = 1,
                              .fpu = lfmcts::Fpu::relative(0.25),
                              .normalize_q = true};
    const auto a = root_visits(unit, config, lfmcts::Uct{}, seed);
    CHECK(a == root_visits(scaled, config, lfmcts::Uct{}, seed));
    // And relative FPU is not unvisited-first: the trees differ.
    SearchConfig plain = config;
    plain.fpu = lfmcts::Fpu::unvisited_first();
    CHECK(a != root_visits(unit, plain, lfmcts::Uct{}, seed));
  }
}

TEST_CASE("Fpu: one value, made by its factories, checked by validate()", "[config][fpu]") {
  using Catch::Matchers::Contains;
  using lfmcts::Fpu;
  // The factories and what they hold (the other fields read 0 or unset).
  CHECK(Fpu{} == Fpu::unvisited_first());
  CHECK(SearchConfig{}.fpu == Fpu::unvisited_first());
  CHECK(Fpu::fixed(0.4).mode() == FpuMode::fixed);
  CHECK(Fpu::fixed(0.4).value() == 0.4);
  CHECK(Fpu::fixed(0.4).reduction() == 0.0);
  CHECK_FALSE(Fpu::fixed(0.4).floor().has_value());
  CHECK(Fpu::relative(0.3).mode() == FpuMode::relative);
  CHECK(Fpu::relative(0.3).reduction() == 0.3);
  CHECK(Fpu::relative(0.3).value() == 0.0);
  CHECK_FALSE(Fpu::relative(0.3).floor().has_value());
  CHECK(Fpu::relative(0.3, -1.0).floor() == -1.0);
  CHECK(Fpu::relative(0.3, 0.0) != Fpu::relative(0.3));
  CHECK(Fpu::fixed(0.0) != Fpu::unvisited_first());
  CHECK(Fpu::relative(0.1, 0.0).to_string() == "relative(0.1, floor 0)");
  CHECK(Fpu::fixed(-2.5).to_string() == "fixed(-2.5)");
  CHECK(SearchConfig{.fpu = Fpu::fixed(0.4)}.effective_fpu() == Fpu::fixed(0.4));
  // validate() refuses the numbers that are not finite, and a negative reduction.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH((SearchConfig{.fpu = Fpu::fixed(nan)}.validate()),
                    Contains("SearchConfig.fpu = fixed(nan)") && Contains("a finite value"));
  CHECK_THROWS_WITH((SearchConfig{.fpu = Fpu::relative(-0.1)}.validate()),
                    Contains("SearchConfig.fpu = relative(-0.1)") && Contains("reduction >= 0"));
  CHECK_THROWS_WITH((SearchConfig{.fpu = Fpu::relative(nan)}.validate()),
                    Contains("SearchConfig.fpu = relative(nan)"));
  CHECK_THROWS_WITH(
      (SearchConfig{.fpu = Fpu::relative(0.1, std::numeric_limits<double>::infinity())}.validate()),
      Contains("relative(0.1, floor inf)") && Contains("a finite floor or none"));
  CHECK_NOTHROW((SearchConfig{.fpu = Fpu::relative(0.3, -1.0)}.validate()));
  CHECK_NOTHROW((SearchConfig{.fpu = Fpu::fixed(1.0)}.validate()));
  CHECK_NOTHROW((SearchConfig{.full_widening_visits = 30}.validate()));
  CHECK(std::string(lfmcts::fpu_mode_name(FpuMode::relative)) == "relative");
}

TEST_CASE("SearchConfig::fpu_from_fields: the flat fields' rules, by name", "[config][fpu]") {
  using Catch::Matchers::Contains;
  using lfmcts::Fpu;
  const auto from = [](FpuMode mode, std::optional<double> urgency, double reduction,
                       std::optional<double> floor) {
    return SearchConfig::fpu_from_fields(mode, urgency, reduction, floor);
  };
  // An urgency alone always meant the fixed value; a reduction is ignored unless relative.
  CHECK(from(FpuMode::unvisited_first, 0.5, 0.0, {}) == Fpu::fixed(0.5));
  CHECK(from(FpuMode::fixed, 0.5, 0.0, {}) == Fpu::fixed(0.5));
  CHECK(from(FpuMode::unvisited_first, {}, 0.3, {}) == Fpu::unvisited_first());
  CHECK(from(FpuMode::relative, {}, 0.3, -1.0) == Fpu::relative(0.3, -1.0));
  CHECK_THROWS_WITH(from(FpuMode::fixed, {}, 0.0, {}),
                    Contains("first_play_urgency") && Contains("fpu_mode = fixed"));
  CHECK_THROWS_WITH(from(FpuMode::relative, 0.0, 0.0, {}),
                    Contains("first_play_urgency") && Contains("relative"));
  CHECK_THROWS_WITH(from(FpuMode::relative, {}, -0.1, {}), Contains("fpu_reduction"));
  CHECK_THROWS_WITH(
      from(FpuMode::unvisited_first, {}, std::numeric_limits<double>::quiet_NaN(), {}),
      Contains("fpu_reduction"));
  CHECK_THROWS_WITH(from(static_cast<FpuMode>(7), {}, 0.0, {}), Contains("fpu_mode = 7"));
  CHECK_THROWS_WITH(from(FpuMode::relative, {}, 0.0, std::numeric_limits<double>::quiet_NaN()),
                    Contains("fpu_floor = nan") && Contains("a finite number or unset"));
  CHECK_THROWS_WITH(from(FpuMode::unvisited_first, {}, 0.0, 0.0),
                    Contains("fpu_floor = 0") && Contains("unless fpu_mode = relative"));
  CHECK_THROWS_WITH(from(FpuMode::fixed, 1.0, 0.0, -1.0), Contains("fpu_floor"));
}

TEST_CASE("an FPU floor lets the search leave a prior's favourite that collides",
          "[search][fpu][robust]") {
  // Arm 0 is a collision (-10), arms 1 and 2 are safe (0.5, 0.4); the prior is sure of arm 0
  // (0.99, 0.005, 0.005). PUCT variant 4 (c_b = sqrt 2, c_pb = 1), relative FPU 0.1.
  // 1: no visits: fpu = 0, scores fpu + P: arm 0 (0.99): -10.
  // 2: Q(parent) = -10, visited mass 0.99: fpu = -10 - 0.1 sqrt(0.99) = -10.0995. Arm 0:
  //    -10 + sqrt2 sqrt(ln 1 / 1) + 0.99 / 2 = -9.505; arms 1, 2: -10.0995 + 0.005. Arm 0,
  //    and so on: its score stays above -10, the others' below. Every visit goes to arm 0.
  // With the floor 0: 2: fpu = max(-10.0995, 0) = 0; arms 1, 2 score 0.005 > -9.505: arm 1
  //    (the lower index of equal scores): 0.5. 3: Q(parent) = -4.75, fpu 0 again; arm 1:
  //    0.5 + sqrt2 sqrt(ln 2) + 0.005 / 2 = 1.680, arm 0: -10 + 1.177 + 0.495 = -8.33, arm 2:
  //    0.005: arm 1. From then on arm 1's score stays above 0.5 and arm 2's at 0.005.
  const Arms collide{{-10.0, 0.5, 0.4}};
  auto sure = lfmcts::CallablePrior([](const Arms::State&) {
    return std::array<float, 3>{0.99f, 0.005f, 0.005f};
  });
  auto with = [&](std::uint64_t iterations, std::optional<double> floor,
                  std::uint32_t widening = 0) {
    SearchConfig c{.fpu = lfmcts::Fpu::relative(0.1, floor)};
    c.iterations = iterations;
    c.full_widening_visits = widening;
    return root_visits(collide, c, lfmcts::PuctVariant4{}, 1, sure);
  };
  using V = std::vector<std::uint32_t>;
  CHECK(with(1, std::nullopt) == V{1, 0, 0});
  CHECK(with(2, std::nullopt) == V{2, 0, 0});
  CHECK(with(100, std::nullopt) == V{100, 0, 0});
  CHECK(with(1, 0.0) == V{1, 0, 0});
  CHECK(with(2, 0.0) == V{1, 1, 0});
  CHECK(with(3, 0.0) == V{1, 2, 0});
  CHECK(with(100, 0.0) == V{1, 99, 0});
  // A floor below the collision's value changes nothing: fpu = max(-10.0995, -20).
  CHECK(with(100, -20.0) == V{100, 0, 0});
  // Full widening from 2 visits, no floor: arm 0 twice, then the unvisited ones by prior
  // (arm 1 before arm 2 at equal priors). 5: all visited, N = 4. Arm 0: -10 + sqrt2
  // sqrt(ln 4 / 2) + 0.99 / 3 = -8.49; arm 1: 0.5 + sqrt2 sqrt(ln 4) + 0.005 / 2 = 2.168;
  // arm 2: 2.068: arm 1.
  CHECK(with(2, std::nullopt, 2) == V{2, 0, 0});
  CHECK(with(3, std::nullopt, 2) == V{2, 1, 0});
  CHECK(with(4, std::nullopt, 2) == V{2, 1, 1});
  CHECK(with(5, std::nullopt, 2) == V{2, 2, 1});
  // The search's choice (most visits) is a safe arm with the floor, the collision without.
  for (std::uint64_t n : {30u, 100u, 1000u}) {
    INFO(n << " iterations");
    const V v = with(n, 0.0);
    CHECK(v[0] < v[1]);
    const V none = with(n, std::nullopt);
    CHECK(none[0] == n);
  }
}

TEST_CASE("prior_mix gives each child (1 - eps) P + eps / n, in both searches", "[fpu][prior]") {
  // Arms' prior (0.2, 0.5, 0.3) with eps = 0.3 over n = 3 children:
  // 0.7 * 0.2 + 0.1 = 0.24, 0.7 * 0.5 + 0.1 = 0.45, 0.7 * 0.3 + 0.1 = 0.31.
  const SearchConfig config{.iterations = 10, .prior_mix = 0.3};
  Search<Arms> search(config);
  DefaultRng rng(1);
  const auto& r = search.run(Arms{}, Arms::State{}, rng, arms_prior());
  CHECK(r.children[0].prior == Approx(0.24).epsilon(1e-6));
  CHECK(r.children[1].prior == Approx(0.45).epsilon(1e-6));
  CHECK(r.children[2].prior == Approx(0.31).epsilon(1e-6));
  lfmcts::TreeParallelSearch<Arms> tree(config, {.threads = 2});
  const auto& t = tree.run(Arms{}, Arms::State{}, 1, arms_prior());
  for (std::size_t a = 0; a < 3; ++a) CHECK(t.children[a].prior == r.children[a].prior);
  // A prior of all its mass on one action: the others keep eps / n = 0.1 each.
  auto sure = lfmcts::CallablePrior([](const Arms::State&) {
    return std::array<float, 3>{0.0f, 1.0f, 0.0f};
  });
  const auto& s = search.run(Arms{}, Arms::State{}, rng, sure);
  CHECK(s.children[0].prior == Approx(0.1).epsilon(1e-6));
  CHECK(s.children[1].prior == Approx(0.8).epsilon(1e-6));
  // 0 leaves the provider's values untouched, bit for bit.
  Search<Arms> plain(SearchConfig{.iterations = 10});
  CHECK(plain.run(Arms{}, Arms::State{}, rng, arms_prior()).children[1].prior == 0.5f);
}

TEST_CASE("prior_mix below 0, above 1 or NaN is refused naming the field", "[fpu][prior]") {
  using Catch::Matchers::Contains;
  for (const double bad : {-0.1, 1.5, std::numeric_limits<double>::quiet_NaN()})
    CHECK_THROWS_WITH((SearchConfig{.prior_mix = bad}.validate()),
                      Contains("SearchConfig.prior_mix") && Contains("allowed a number in [0, 1]"));
  CHECK_NOTHROW((SearchConfig{.prior_mix = 1.0}.validate()));
}
