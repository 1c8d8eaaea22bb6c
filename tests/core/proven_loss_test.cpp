// The solver for proven losses (SearchConfig::avoid_proven_losses), against hand computations.
#include <array>
#include <catch2/catch.hpp>
#include <cstdint>
#include <lfmcts/core/core.hpp>
#include <lfmcts/core/root_parallel.hpp>
#include <lfmcts/core/tree_parallel.hpp>
#include <stdexcept>
#include <vector>

using Catch::Matchers::Contains;
using lfmcts::DefaultRng;
using lfmcts::Search;
using lfmcts::SearchConfig;

namespace {

/// From the root: action 0 crashes at once (a terminal state, reward -10); action 1 leads to a
/// trap, which looks good (a leaf there scores 0.9) but every action from it crashes; action 2
/// leads to a safe state (0.5), and every action from a safe state to another one. Only a
/// crash is terminal.
struct Trap {
  enum Kind : std::uint8_t { root, trap, safe, crash };
  struct State {
    Kind kind = root;
  };
  static constexpr std::size_t action_count = 3;
  State step(const State& s, lfmcts::Action a) const {
    if (s.kind == root) return {a == 0 ? crash : a == 1 ? trap : safe};
    if (s.kind == trap) return {crash};
    return {safe};
  }
  bool is_terminal(const State& s) const { return s.kind == crash; }
  double evaluate(const State& s, DefaultRng&) const {
    switch (s.kind) {
      case trap:
        return 0.9;
      case safe:
        return 0.5;
      case crash:
        return -10.0;
      default:
        return 0.0;
    }
  }
};

struct Run {
  std::vector<std::uint32_t> visits;
  lfmcts::Action action = 0;
};

template <class P, class Prior = lfmcts::UniformPrior>
Run run(SearchConfig config, P policy, Prior prior = {}) {
  Search<Trap, P> search(config, policy);
  DefaultRng rng(1);
  const auto& r = search.run(Trap{}, Trap::State{}, rng, prior);
  Run out;
  for (const auto& c : r.children) out.visits.push_back(c.visits);
  out.action = r.action;
  return out;
}

using V = std::vector<std::uint32_t>;

}  // namespace

TEST_CASE("proven losses: a terminal child is never selected, a trap is left once proven",
          "[search][proven_loss]") {
  // UCT (C = 1), unvisited first, uniform prior, expansion at 2 visits.
  // Without the solver: 1: the unvisited children by index: arm 0, -10. 2: arm 1, 0.9.
  // 3: arm 2, 0.5. 4: N = 3: arm 0: -10 + sqrt(ln 3) = -8.95; arm 1: 0.9 + 1.048 = 1.948;
  //    arm 2: 0.5 + 1.048 = 1.548: arm 1, its second visit: 0.9. Visits (1, 2, 1).
  // With it: arm 0 is proven lost at the root's expansion. 1: arm 1 (the first unvisited one
  //    not lost), 0.9. 2: arm 2, 0.5. 3: N = 2: arm 1: 0.9 + sqrt(ln 2) = 1.733, arm 2: 1.333:
  //    arm 1, 0.9. 4: N = 3: arm 1: 0.9 + sqrt(ln 3 / 2) = 1.641; arm 2: 0.5 + 1.048 = 1.548:
  //    arm 1, which has 2 visits: it is expanded, its three children all crash, so it is
  //    proven lost, and its first child gives -10. Visits (0, 3, 1): the most visited child is
  //    proven lost, so the action is arm 2. 5 on: arm 2 is the only child not lost.
  const SearchConfig base{.iterations = 4, .expansion_threshold = 2};
  const lfmcts::Uct uct{.c = 1.0};
  SearchConfig on = base;
  on.avoid_proven_losses = true;

  const Run off4 = run(base, uct);
  CHECK(off4.visits == V{1, 2, 1});
  CHECK(off4.action == 1);

  for (std::uint64_t n = 1; n <= 4; ++n) {
    INFO("iterations " << n);
    on.iterations = n;
    const std::array<V, 4> expected{{{0, 1, 0}, {0, 1, 1}, {0, 2, 1}, {0, 3, 1}}};
    CHECK(run(on, uct).visits == expected[n - 1]);
  }
  on.iterations = 4;
  CHECK(run(on, uct).action == 2);
  for (std::uint64_t n : {5u, 30u, 100u}) {
    INFO("iterations " << n);
    on.iterations = n;
    const Run r = run(on, uct);
    CHECK(r.visits == V{0, 3, static_cast<std::uint32_t>(n - 3)});
    CHECK(r.action == 2);
  }
}

TEST_CASE("proven losses: a confident prior on a dead end is overruled after one visit",
          "[search][proven_loss][fpu]") {
  // PUCT variant 4 (c_b = sqrt 2, c_pb = 1), relative FPU 0.1 without a floor (the earlier
  // nn-mcts rule), priors (0.005, 0.99, 0.005), expansion on the first visit.
  // Without the solver (as in fpu_test.cpp's collision): 1: no visits, fpu 0, scores fpu + P:
  //    arm 1 (0.99); expanded, its children all crash: -10. 2: Q(parent) = -10, visited mass
  //    0.99: fpu = -10.0995; arm 1: -10 + 0 + 0.99 / 2 = -9.505, arms 0, 2: -10.0945: arm 1,
  //    and every later visit too (its score stays above -10, the others' below).
  // With it: arm 0 is proven lost at the root's expansion; 1: arm 1 as before, and once
  //    expanded it is proven lost (all its children are). 2 on: arm 2, the only child left.
  auto sure = lfmcts::CallablePrior([](const Trap::State&) {
    return std::array<float, 3>{0.005f, 0.99f, 0.005f};
  });
  const lfmcts::PuctVariant4 puct{};
  for (std::uint64_t n : {1u, 2u, 30u, 100u}) {
    INFO("iterations " << n);
    SearchConfig c{.iterations = n, .expansion_threshold = 0, .fpu = lfmcts::Fpu::relative(0.1)};
    const Run off = run(c, puct, sure);
    CHECK(off.visits == V{0, static_cast<std::uint32_t>(n), 0});
    CHECK(off.action == 1);
    c.avoid_proven_losses = true;
    const Run on = run(c, puct, sure);
    CHECK(on.visits == V{0, 1, static_cast<std::uint32_t>(n - 1)});
    // At 1 iteration arm 1 is the most visited child, and lost: the action is arm 2, the one
    // child not lost (no visits: the highest prior among those).
    CHECK(on.action == 2);
  }
}

TEST_CASE("proven losses: when every root child is lost the search chooses as without them",
          "[search][proven_loss]") {
  // From the trap state every child crashes: nothing is left out, so the search is the plain
  // one (UCT, unvisited first: 1, 2, 3 visit the children by index, then equal scores give
  // the lowest index).
  Search<Trap, lfmcts::Uct> plain(SearchConfig{.iterations = 7});
  Search<Trap, lfmcts::Uct> solver(SearchConfig{.iterations = 7, .avoid_proven_losses = true});
  DefaultRng a(3), b(3);
  const auto& p = plain.run(Trap{}, Trap::State{Trap::trap}, a);
  const auto& s = solver.run(Trap{}, Trap::State{Trap::trap}, b);
  for (std::size_t i = 0; i < 3; ++i) CHECK(p.children[i].visits == s.children[i].visits);
  CHECK(p.action == s.action);
}

TEST_CASE("proven losses: tree reuse settles the kept subtree again", "[search][proven_loss]") {
  // 30 iterations as in the first case: the root's arms 0 and 1 are lost. Advancing into arm 2
  // (safe) keeps a subtree with nothing lost: it searches on as a plain search would.
  Search<Trap, lfmcts::Uct> s(
      SearchConfig{.iterations = 30, .expansion_threshold = 2, .avoid_proven_losses = true},
      lfmcts::Uct{.c = 1.0});
  DefaultRng rng(1);
  CHECK(s.run(Trap{}, Trap::State{}, rng).action == 2);
  s.advance(2);
  const auto& r = s.resume(Trap{}, rng);
  std::uint32_t total = 0;
  for (const auto& c : r.children) total += c.visits;
  // Every visit of the kept root but the two it had as a leaf (expansion at 2 visits).
  CHECK(total + 2 == s.nodes()[0].visits);
  CHECK(r.iterations == 30);
  // Into the trap (proven lost): every child of the new root is lost, and the search goes on.
  Search<Trap, lfmcts::Uct> t(
      SearchConfig{.iterations = 30, .expansion_threshold = 2, .avoid_proven_losses = true},
      lfmcts::Uct{.c = 1.0});
  t.run(Trap{}, Trap::State{}, rng);
  t.advance(1);
  const auto& u = t.resume(Trap{}, rng);
  std::uint32_t trap_total = 0;
  for (const auto& c : u.children) trap_total += c.visits;
  // The one visit its expansion gave its first child, and one a search iteration.
  CHECK(trap_total == u.iterations + 1);
}

namespace {
struct TwoPlayers {
  struct State {
    int depth = 0;
  };
  static constexpr std::size_t action_count = 2;
  State step(const State& s, lfmcts::Action) const { return {s.depth + 1}; }
  bool is_terminal(const State& s) const { return s.depth >= 2; }
  double evaluate(const State&, DefaultRng&) const { return 0.0; }
  int player(const State& s) const { return s.depth % 2; }
};
struct Noisy {
  struct State {
    int depth = 0;
  };
  static constexpr std::size_t action_count = 2;
  State step(const State& s, lfmcts::Action, DefaultRng&) const { return {s.depth + 1}; }
  bool is_terminal(const State& s) const { return s.depth >= 2; }
  double evaluate(const State&, DefaultRng&) const { return 0.0; }
};
}  // namespace

TEST_CASE("proven losses: refused where a terminal state is no loss or the tree is shared",
          "[search][proven_loss]") {
  const SearchConfig c{.iterations = 10, .avoid_proven_losses = true};
  CHECK_THROWS_AS((Search<TwoPlayers>(c)), std::invalid_argument);
  CHECK_THROWS_WITH((Search<TwoPlayers>(c)),
                    Contains("SearchConfig.avoid_proven_losses = true") && Contains("two-player"));
  CHECK_THROWS_WITH((Search<Noisy>(c)),
                    Contains("SearchConfig.avoid_proven_losses = true") && Contains("stochastic"));
  CHECK_THROWS_WITH((lfmcts::TreeParallelSearch<Trap>(c, {.threads = 2})),
                    Contains("avoid_proven_losses"));
  CHECK_THROWS_WITH((lfmcts::RootParallelSearch<Trap>(c, {.threads = 2})),
                    Contains("avoid_proven_losses"));
  CHECK_NOTHROW((Search<Trap>(c)));
}
