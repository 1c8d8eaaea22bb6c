// Tree parallelism with virtual loss (tree_parallel.hpp): one tree, T threads. Not
// deterministic, so these tests check what holds whatever the scheduling. Also built in
// test_core_threads, which scripts/test.sh runs under ThreadSanitizer.
#include <catch2/catch.hpp>
#include <cmath>
#include <lfmcts/core/core.hpp>
#include <lfmcts/core/tree_parallel.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "../../examples/connect_four.hpp"
#include "toy_domains.hpp"

using lfmcts::DefaultRng;
using lfmcts::Search;
using lfmcts::SearchConfig;
using lfmcts::SearchResult;
using lfmcts::TreeParallelSearch;

namespace {

std::uint64_t child_visits(const SearchResult& r) {
  std::uint64_t sum = 0;
  for (const auto& c : r.children) sum += c.visits;
  return sum;
}

/// The corridor with a constant reward of 0.5, so that every node's value sum must be exactly
/// 0.5 times its visits once the virtual losses are gone.
struct HalfCorridor : toy::Corridor {
  double evaluate(const State&, DefaultRng& rng) const {
    (void)rng();
    return 0.5;
  }
};

}  // namespace

TEST_CASE("tree parallel: bad arguments name what is wrong and what is allowed",
          "[tree_parallel]") {
  using TP = TreeParallelSearch<toy::Corridor>;
  CHECK_THROWS_WITH(TP(SearchConfig{.iterations = 100}, {.threads = 0}),
                    "lfmcts::TreeParallelSearch: ParallelConfig.threads = 0: allowed 1 .. 4096");
  CHECK_THROWS_WITH(TP(SearchConfig{.iterations = 3}, {.threads = 4}),
                    Catch::Matchers::Contains("SearchConfig.iterations = 3 with threads = 4: "
                                              "allowed iterations >= threads"));
  CHECK_THROWS_WITH(TP(SearchConfig{.iterations = 100, .normalize_q = true}, {.threads = 2}),
                    Catch::Matchers::Contains("normalize_q = true: allowed false"));
  CHECK_THROWS_WITH(
      TP(SearchConfig{.iterations = 100}, {.threads = 2, .virtual_loss = std::nan("")}),
      Catch::Matchers::Contains("virtual_loss = nan: allowed a finite reward"));
  CHECK_THROWS_WITH(TP(SearchConfig{.iterations = 0}, {.threads = 2}),
                    Catch::Matchers::StartsWith("SearchConfig.iterations = 0"));
}

TEST_CASE("tree parallel: the root takes the budget's visits and no virtual loss is left",
          "[tree_parallel]") {
  const HalfCorridor corridor;
  for (std::size_t threads : {1u, 2u, 4u}) {
    for (std::uint64_t n : {7u, 100u, 3000u}) {
      for (std::uint32_t threshold : {0u, 5u}) {
        TreeParallelSearch<HalfCorridor> search(
            SearchConfig{.iterations = n, .expansion_threshold = threshold},
            {.threads = threads, .virtual_loss = -1.0});
        const SearchResult& r = search.run(corridor, {}, 3);
        INFO(threads << " threads, " << n << " iterations, threshold " << threshold);
        REQUIRE(r.iterations == n);
        REQUIRE(child_visits(r) == n);
        REQUIRE(r.stop_reason == lfmcts::StopReason::iterations);
        const auto nodes = search.nodes();
        REQUIRE(nodes.size() == r.nodes);
        REQUIRE(nodes[0].visits == n);
        for (const auto& node : nodes) {
          REQUIRE(node.value_sum == 0.5 * node.visits);  // exact: no virtual loss remains
          if (node.child_count == 0) continue;
          std::uint64_t children = 0;
          for (std::uint32_t c = 0; c < node.child_count; ++c)
            children += nodes[node.first_child + c].visits;
          REQUIRE(children <= node.visits);
        }
      }
    }
  }
}

TEMPLATE_TEST_CASE("tree parallel finds what single-tree search finds: the corridor's first step",
                   "[tree_parallel]", lfmcts::Uct, lfmcts::PuctVariant4) {
  // Single-tree search finds it for every seed; the parallel search is not deterministic (the
  // scheduling changes the tree), so it must find it for at least 8 of the 10 seeds.
  const toy::Corridor corridor{.length = 6, .horizon = 15, .step_cost = 0.05};
  for (std::size_t threads : {2u, 4u}) {
    int found = 0;
    for (std::uint64_t seed = 1; seed <= 10; ++seed) {
      Search<toy::Corridor, TestType> single(SearchConfig{.iterations = 2000});
      DefaultRng rng(seed);
      REQUIRE(single.run(corridor, {}, rng).action == 2);
      TreeParallelSearch<toy::Corridor, TestType> parallel(SearchConfig{.iterations = 2000},
                                                           {.threads = threads});
      const SearchResult& r = parallel.run(corridor, {}, seed);
      CHECK(child_visits(r) == 2000);
      found += r.action == 2 ? 1 : 0;
    }
    INFO(threads << " threads: the first step found for " << found << " of 10 seeds");
    CHECK(found >= 8);
  }
}

TEST_CASE("tree parallel finds what single-tree search finds: Connect Four wins and blocks",
          "[tree_parallel][two_players]") {
  // One prior provider for both threads (called under the mutex); virtual loss -1, a loss in
  // this game of [-1, 1]. Not deterministic: at least 4 of 5 seeds per position.
  for (const auto& puzzle : connect_four::puzzles) {
    const auto start = connect_four::parse(puzzle.rows);
    int found = 0;
    for (std::uint64_t seed = 1; seed <= 5; ++seed) {
      TreeParallelSearch<connect_four::Game, lfmcts::PuctVariant4> parallel(
          SearchConfig{.iterations = 1000}, {.threads = 2, .virtual_loss = -1.0});
      lfmcts::CallablePrior prior(connect_four::heuristic_prior);
      const auto& r = parallel.run(connect_four::Game{}, start, seed, prior);
      found += ((puzzle.answers >> r.action) & 1) != 0 ? 1 : 0;
      CHECK(child_visits(r) == 1000);
      // One prediction per expanded node, whichever thread expanded it.
      std::uint64_t expanded = 0;
      for (const auto& node : parallel.nodes()) expanded += node.child_count > 0 ? 1 : 0;
      CHECK(prior.calls() == expanded);
    }
    INFO(puzzle.name << ": found for " << found << " of 5 seeds");
    CHECK(found >= 4);
  }
}

TEST_CASE("tree parallel: node cap, time budget and errors", "[tree_parallel]") {
  const toy::Corridor corridor;
  SECTION("the node cap stops every thread") {
    TreeParallelSearch<toy::Corridor> search(
        SearchConfig{.iterations = 5000, .expansion_threshold = 0, .max_nodes = 40},
        {.threads = 2});
    const SearchResult& r = search.run(corridor, {}, 1);
    CHECK(r.stop_reason == lfmcts::StopReason::node_cap);
    CHECK(r.nodes <= 40);
    CHECK(r.iterations < 5000);
    CHECK(child_visits(r) == r.iterations);
    CHECK(search.nodes()[0].visits == r.iterations);
  }
  SECTION("a time budget") {
    // The pool is allocated at the start, max_nodes with a time budget alone: keep it small.
    TreeParallelSearch<toy::Corridor> search(
        SearchConfig{.iterations = 0, .time_budget_s = 0.2, .max_nodes = 100000}, {.threads = 2});
    const SearchResult& r = search.run(corridor, {}, 1);
    CHECK(r.stop_reason == lfmcts::StopReason::time_budget);
    CHECK(r.iterations > 0);
    CHECK(child_visits(r) == r.iterations);
  }
  SECTION("a bad prior below the root reaches the caller; the object runs again") {
    TreeParallelSearch<toy::Corridor> search(SearchConfig{.iterations = 500}, {.threads = 2});
    auto bad = [](const toy::Corridor::State& s, std::span<float> out) {
      for (float& p : out) p = s.steps > 0 ? -1.0f : 1.0f / 3.0f;
    };
    CHECK_THROWS_WITH(search.run(corridor, {}, 1, lfmcts::CallablePrior(bad)),
                      Catch::Matchers::Contains("lfmcts prior: P(s, a = 0) = -1"));
    CHECK(search.run(corridor, {}, 1).iterations == 500);
  }
}
