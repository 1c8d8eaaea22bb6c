// Stepped searches (Search::start, step) and Interleaved, which runs many of them with their
// evaluations batched: the same trees as run(), whatever the batching, and clear errors.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <lfmcts/core/core.hpp>
#include <lfmcts/core/interleaved.hpp>
#include <span>
#include <stdexcept>
#include <vector>

#include "../../examples/connect_four.hpp"
#include "toy_domains.hpp"

namespace {

using connect_four::Game;
using lfmcts::ExpansionRequest;
using lfmcts::Fpu;
using lfmcts::Interleaved;
using lfmcts::LeafRequest;
using lfmcts::LeafValues;
using lfmcts::PuctVariant4;
using lfmcts::Search;
using lfmcts::SearchConfig;
using lfmcts::SearchStep;

/// Every field of every node, so two trees compare bit for bit.
template <class S>
void require_same_tree(const S& a, const S& b) {
  const auto x = a.nodes();
  const auto y = b.nodes();
  REQUIRE(x.size() == y.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    INFO("node " << i);
    REQUIRE(x[i].visits == y[i].visits);
    REQUIRE(x[i].value_sum == y[i].value_sum);  // exact: the same additions in the same order
    REQUIRE(x[i].prior == y[i].prior);
    REQUIRE(x[i].parent == y[i].parent);
    REQUIRE(x[i].action == y[i].action);
    REQUIRE(x[i].first_child == y[i].first_child);
    REQUIRE(x[i].child_count == y[i].child_count);
    REQUIRE(x[i].terminal == y[i].terminal);
  }
  REQUIRE(a.result().action == b.result().action);
  REQUIRE(a.result().iterations == b.result().iterations);
  REQUIRE(a.result().root_value == b.result().root_value);
}

/// Openings of Connect Four: the empty board, and the puzzles of connect_four.hpp.
std::vector<Game::State> positions() {
  std::vector<Game::State> out{Game::State{}};
  for (const auto& p : connect_four::puzzles) out.push_back(connect_four::parse(p.rows));
  return out;
}

/// The batch form of connect_four::heuristic_prior: one row per request.
void heuristic_rows(std::span<const ExpansionRequest<Game::State>> requests, std::span<float> out) {
  REQUIRE(out.size() == requests.size() * Game::action_count);
  for (std::size_t i = 0; i < requests.size(); ++i)
    connect_four::heuristic_prior(requests[i].state,
                                  out.subspan(i * Game::action_count, Game::action_count));
}

/// A deterministic toy value: the stone balance on the centre column, from player 0's view.
double centre_value(const Game::State& s) {
  if (s.winner >= 0) return s.winner == 0 ? 1.0 : -1.0;
  const std::uint64_t mine = (s.moves & 1) == 0 ? s.to_move : s.to_move ^ s.all;
  const std::uint64_t theirs = s.all ^ mine;
  const auto centre = connect_four::column_bits(3);
  return 0.1 * (std::popcount(mine & centre) - std::popcount(theirs & centre));
}

struct CentreEvaluator {
  double evaluate(const Game::State& s, std::uint32_t, lfmcts::DefaultRng&) const {
    return centre_value(s);
  }
};

SearchConfig nn_like(std::uint64_t iterations) {
  return SearchConfig{.iterations = iterations, .fpu = Fpu::relative(0.1)};
}

using C4Search = Search<Game, PuctVariant4>;

/// `n` searches (Search is movable, not copyable).
std::vector<C4Search> searches_of(std::size_t n, std::uint64_t iterations) {
  std::vector<C4Search> out;
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i) out.emplace_back(nn_like(iterations));
  return out;
}

/// Each root searched alone by run(), with engine seed0 + i: the reference trees.
template <class... Evaluator>
std::vector<C4Search> references(const std::vector<Game::State>& roots, std::uint64_t iterations,
                                 std::uint64_t seed0, Evaluator... evaluator) {
  std::vector<C4Search> out = searches_of(roots.size(), iterations);
  for (std::size_t i = 0; i < roots.size(); ++i) {
    lfmcts::DefaultRng rng(seed0 + i);
    out[i].run(Game{}, roots[i], rng, lfmcts::CallablePrior(connect_four::heuristic_prior),
               evaluator...);
  }
  return out;
}

/// The same searches started in steps, each with engine seed0 + i, added to `driver`.
struct Stepped {
  std::vector<C4Search> searches;
  std::vector<lfmcts::DefaultRng> rngs;
  Stepped(const std::vector<Game::State>& roots, std::uint64_t iterations, std::uint64_t seed0,
          LeafValues leaves, Interleaved<Game, PuctVariant4>& driver)
      : searches(searches_of(roots.size(), iterations)) {
    rngs.reserve(roots.size());
    for (std::size_t i = 0; i < roots.size(); ++i) {
      rngs.emplace_back(seed0 + i);
      searches[i].start(Game{}, roots[i], leaves);
      driver.add(searches[i], game_, rngs[i]);
    }
  }
  static inline const Game game_{};
};

}  // namespace

TEST_CASE("stepped: start and step by hand build run()'s tree, bit for bit", "[core][stepped]") {
  for (const std::uint64_t iterations : {1u, 7u, 200u}) {
    for (const std::uint64_t seed : {1u, 2u, 3u}) {
      INFO("iterations " << iterations << ", seed " << seed);
      const Game game;
      Search<Game, PuctVariant4> reference(nn_like(iterations));
      lfmcts::DefaultRng r1(seed);
      reference.run(game, Game::State{}, r1, lfmcts::CallablePrior(connect_four::heuristic_prior));

      Search<Game, PuctVariant4> stepped(nn_like(iterations));
      lfmcts::DefaultRng r2(seed);
      stepped.start(game, Game::State{});
      std::uint64_t asked = 0;
      for (;;) {
        const SearchStep need = stepped.step(game, r2);
        if (need == SearchStep::done) break;
        REQUIRE(need == SearchStep::need_priors);  // rollouts are the search's own
        REQUIRE(stepped.stepping());
        connect_four::heuristic_prior(stepped.pending_expansion().state, stepped.prior_output());
        ++asked;
      }
      REQUIRE_FALSE(stepped.stepping());
      require_same_tree(reference, stepped);
      // One request per expansion: the root's and one per expanded node below it.
      std::uint64_t expanded = 0;
      for (const auto& n : stepped.nodes()) expanded += n.child_count > 0 ? 1 : 0;
      CHECK(asked == expanded);
      CHECK(stepped.result().iterations == iterations);
      REQUIRE(r1() == r2());  // the engines drew the same numbers
    }
  }
}

TEST_CASE("stepped: Interleaved gives every search its own run()'s tree, at any batch bound",
          "[core][stepped]") {
  const std::vector<Game::State> roots = positions();
  constexpr std::uint64_t iterations = 150;
  const std::vector<C4Search> reference = references(roots, iterations, 100);
  for (const std::size_t max_batch : {std::size_t{0}, std::size_t{1}, std::size_t{4}}) {
    INFO("max_batch " << max_batch);
    Interleaved<Game, PuctVariant4> driver(max_batch);
    Stepped stepped(roots, iterations, 100, LeafValues::domain, driver);
    const std::vector<C4Search>& searches = stepped.searches;
    const lfmcts::InterleavedStats& stats = driver.run(heuristic_rows);
    std::uint64_t expanded = 0;
    for (std::size_t i = 0; i < roots.size(); ++i) {
      INFO("search " << i);
      require_same_tree(reference[i], searches[i]);
      for (const auto& n : searches[i].nodes()) expanded += n.child_count > 0 ? 1 : 0;
    }
    CHECK(stats.prior_rows == expanded);
    CHECK(stats.value_rows == 0);
    CHECK(stats.widest_batch <= (max_batch == 0 ? roots.size() : max_batch));
    if (max_batch == 0) {
      // The first round asks every search for its root's priors, in one call.
      CHECK(stats.widest_batch == roots.size());
      CHECK(stats.prior_batches < stats.prior_rows);
    }
    if (max_batch == 1) CHECK(stats.prior_batches == stats.prior_rows);
  }
}

TEST_CASE("stepped: leaf values from the caller build run()'s tree with that leaf evaluator",
          "[core][stepped]") {
  const std::vector<Game::State> roots = positions();
  constexpr std::uint64_t iterations = 120;
  const std::vector<C4Search> reference = references(roots, iterations, 7, CentreEvaluator{});
  Interleaved<Game, PuctVariant4> driver;
  Stepped stepped(roots, iterations, 7, LeafValues::caller, driver);
  const std::vector<C4Search>& searches = stepped.searches;
  std::vector<std::size_t> seen;
  const auto& stats = driver.run(
      heuristic_rows, [&](std::span<const LeafRequest<Game::State>> leaves, std::span<double> out) {
        REQUIRE(out.size() == leaves.size());
        for (std::size_t i = 0; i < leaves.size(); ++i) {
          out[i] = centre_value(leaves[i].state);
          seen.push_back(leaves[i].search);
        }
      });
  for (std::size_t i = 0; i < roots.size(); ++i) {
    INFO("search " << i);
    require_same_tree(reference[i], searches[i]);
  }
  // One value per iteration of every search, and each from its own search.
  CHECK(stats.value_rows == iterations * roots.size());
  for (std::size_t i = 0; i < roots.size(); ++i)
    CHECK(static_cast<std::uint64_t>(std::count(seen.begin(), seen.end(), i)) == iterations);
}

TEST_CASE("stepped: tree reuse, UCT, an open-loop domain and the node cap step like run()",
          "[core][stepped]") {
  SECTION("start_resume after advance continues the kept tree as resume() does") {
    const Game game;
    Search<Game, PuctVariant4> a(nn_like(80)), b(nn_like(80));
    lfmcts::DefaultRng ra(5), rb(5);
    a.run(game, Game::State{}, ra, lfmcts::CallablePrior(connect_four::heuristic_prior));
    b.run(game, Game::State{}, rb, lfmcts::CallablePrior(connect_four::heuristic_prior));
    a.advance(3);
    b.advance(3);
    a.resume(game, ra, lfmcts::CallablePrior(connect_four::heuristic_prior));
    Interleaved<Game, PuctVariant4> driver;
    b.start_resume(game);
    driver.add(b, game, rb);
    driver.run(heuristic_rows);
    require_same_tree(a, b);
  }
  SECTION("UCT with a uniform prior on the corridor") {
    const toy::Corridor corridor;
    Search<toy::Corridor, lfmcts::Uct> a(SearchConfig{.iterations = 300});
    Search<toy::Corridor, lfmcts::Uct> b(SearchConfig{.iterations = 300});
    lfmcts::DefaultRng ra(11), rb(11);
    a.run(corridor, toy::Corridor::State{}, ra);
    b.start(corridor, toy::Corridor::State{});
    while (b.step(corridor, rb) != SearchStep::done) {
      const auto out = b.prior_output();
      std::fill(out.begin(), out.end(), 1.0f / 3.0f);
    }
    require_same_tree(a, b);
  }
  SECTION("the node cap ends a stepped search where it ends run()") {
    const Game game;
    SearchConfig config = nn_like(10000);
    config.max_nodes = 200;
    Search<Game, PuctVariant4> a(config), b(config);
    lfmcts::DefaultRng ra(9), rb(9);
    a.run(game, Game::State{}, ra, lfmcts::CallablePrior(connect_four::heuristic_prior));
    b.start(game, Game::State{});
    Interleaved<Game, PuctVariant4> driver;
    driver.add(b, game, rb);
    driver.run(heuristic_rows);
    require_same_tree(a, b);
    CHECK(b.result().stop_reason == lfmcts::StopReason::node_cap);
  }
}

TEST_CASE("stepped: misuse is a clear error", "[core][stepped]") {
  const Game game;
  Search<Game, PuctVariant4> s(nn_like(50));
  lfmcts::DefaultRng rng(1);
  CHECK_THROWS_WITH(s.step(game, rng), Catch::Contains("no stepped search in progress"));
  CHECK_THROWS_WITH(s.prior_output(), Catch::Contains("only after step() returned") &&
                                          Catch::Contains("need_priors"));
  SECTION("priors left unwritten fail the prior contract, naming the node") {
    s.start(game, Game::State{});
    REQUIRE(s.step(game, rng) == SearchStep::need_priors);
    CHECK_THROWS_AS(s.step(game, rng), std::invalid_argument);
    CHECK_THROWS_WITH(s.step(game, rng), Catch::Contains("no stepped search in progress"));
  }
  SECTION("a value not given, and tree reuse while a step waits") {
    s.start(game, Game::State{}, LeafValues::caller);
    REQUIRE(s.step(game, rng) == SearchStep::need_priors);
    connect_four::heuristic_prior(s.pending_expansion().state, s.prior_output());
    REQUIRE(s.step(game, rng) == SearchStep::need_value);
    CHECK_THROWS_WITH(s.advance(3), Catch::Contains("a stepped search is in progress"));
    CHECK_THROWS_WITH(s.resume(game, rng), Catch::Contains("a stepped search is in progress"));
    CHECK_THROWS_WITH(s.step(game, rng), Catch::Contains("the leaf's value was not given"));
  }
  SECTION("Interleaved without a value evaluator, for searches that ask for values") {
    s.start(game, Game::State{}, LeafValues::caller);
    Interleaved<Game, PuctVariant4> driver;
    driver.add(s, game, rng);
    CHECK_THROWS_WITH(driver.run(heuristic_rows), Catch::Contains("no value evaluator"));
  }
  SECTION("run() abandons a stepped search and builds its own tree") {
    s.start(game, Game::State{});
    REQUIRE(s.step(game, rng) == SearchStep::need_priors);
    s.run(game, Game::State{}, rng, lfmcts::CallablePrior(connect_four::heuristic_prior));
    CHECK_FALSE(s.stepping());
    CHECK(s.result().iterations == 50);
  }
}

TEST_CASE("stepped: Interleaved refuses searches with different action counts", "[core][stepped]") {
  const toy::Bandit three{{0.2, 0.5, 0.8}}, four{{0.2, 0.5, 0.8, 0.1}};
  Search<toy::Bandit> a(SearchConfig{.iterations = 10}), b(SearchConfig{.iterations = 10});
  lfmcts::DefaultRng ra(1), rb(2);
  a.start(three, toy::Bandit::State{});
  b.start(four, toy::Bandit::State{});
  Interleaved<toy::Bandit> driver;
  driver.add(a, three, ra);
  driver.add(b, four, rb);
  CHECK_THROWS_WITH(
      driver.run([](auto requests, std::span<float> out) {
        std::fill(out.begin(), out.end(), 1.0f / static_cast<float>(out.size() / requests.size()));
      }),
      Catch::Contains("search 1 has 4 actions") && Catch::Contains("allowed one action count"));
}
