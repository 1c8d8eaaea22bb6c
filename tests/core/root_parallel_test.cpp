// Root parallelism (root_parallel.hpp): T independent trees on T threads, merged at the root.
// Also built alone as test_core_threads, which scripts/test.sh runs under ThreadSanitizer.
#include <atomic>
#include <catch2/catch.hpp>
#include <cmath>
#include <lfmcts/core/core.hpp>
#include <lfmcts/core/root_parallel.hpp>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "../../examples/connect_four.hpp"
#include "toy_domains.hpp"

using lfmcts::DefaultRng;
using lfmcts::RootParallelSearch;
using lfmcts::Search;
using lfmcts::SearchConfig;
using lfmcts::SearchResult;

namespace {

/// Everything of a result but the wall time, compared bit for bit.
void require_same(const SearchResult& a, const SearchResult& b) {
  REQUIRE(a.action == b.action);
  REQUIRE(a.iterations == b.iterations);
  REQUIRE(a.nodes == b.nodes);
  REQUIRE(a.max_depth == b.max_depth);
  REQUIRE(a.stop_reason == b.stop_reason);
  REQUIRE(a.root_value == b.root_value);
  REQUIRE(a.children.size() == b.children.size());
  for (std::size_t i = 0; i < a.children.size(); ++i) {
    REQUIRE(a.children[i].action == b.children[i].action);
    REQUIRE(a.children[i].visits == b.children[i].visits);
    REQUIRE(a.children[i].q == b.children[i].q);
    REQUIRE(a.children[i].prior == b.children[i].prior);
    REQUIRE(a.children[i].legal == b.children[i].legal);
    REQUIRE(a.visit_distribution[i] == b.visit_distribution[i]);
  }
}

std::uint64_t visit_sum(const SearchResult& r) {
  std::uint64_t sum = 0;
  for (const auto& c : r.children) sum += c.visits;
  return sum;
}

/// A leaf evaluator that counts its calls (one copy per tree).
struct CountingEvaluator {
  std::uint64_t calls = 0;
  double evaluate(const toy::Corridor::State& s, std::uint32_t, DefaultRng& rng) {
    ++calls;
    return toy::Corridor{}.evaluate(s, rng);
  }
};

}  // namespace

TEST_CASE("root parallel: bad arguments name what is wrong and what is allowed",
          "[root_parallel]") {
  using RP = RootParallelSearch<toy::Corridor>;
  CHECK_THROWS_WITH(RP(SearchConfig{.iterations = 100}, {.threads = 0}),
                    "lfmcts::RootParallelSearch: ParallelConfig.threads = 0: allowed 1 .. 4096");
  CHECK_THROWS_WITH(RP(SearchConfig{.iterations = 10000}, {.threads = 5000}),
                    "lfmcts::RootParallelSearch: ParallelConfig.threads = 5000: allowed 1 .. 4096");
  CHECK_THROWS_WITH(RP(SearchConfig{.iterations = 3}, {.threads = 4}),
                    Catch::Matchers::Contains("SearchConfig.iterations = 3 with threads = 4: "
                                              "allowed iterations >= threads"));
  // The configuration itself is validated as Search validates it.
  CHECK_THROWS_WITH(RP(SearchConfig{.iterations = 0}, {.threads = 2}),
                    Catch::Matchers::StartsWith("SearchConfig.iterations = 0"));
  // Virtual loss is the tree-parallel search's: independent trees refuse it.
  CHECK_THROWS_WITH(RP(SearchConfig{.iterations = 100}, {.threads = 2, .virtual_loss = -1.0}),
                    Catch::Matchers::Contains("ParallelConfig.virtual_loss = -1") &&
                        Catch::Matchers::Contains("allowed 0"));
  CHECK_NOTHROW(RP(SearchConfig{.iterations = 4}, {.threads = 4}));
  CHECK_NOTHROW(RP(SearchConfig{.iterations = 0, .time_budget_s = 0.01}, {.threads = 4}));
}

TEST_CASE("root parallel: the iterations are split with the remainder on the first trees",
          "[root_parallel]") {
  CHECK(lfmcts::root_parallel_share(1001, 4, 0) == 251);
  CHECK(lfmcts::root_parallel_share(1001, 4, 1) == 250);
  CHECK(lfmcts::root_parallel_share(1001, 4, 3) == 250);
  CHECK(lfmcts::root_parallel_share(7, 3, 0) == 3);
  CHECK(lfmcts::root_parallel_share(7, 3, 2) == 2);
  CHECK(lfmcts::root_parallel_seed(42, 0) == 42);
  CHECK(lfmcts::root_parallel_seed(42, 1) == lfmcts::derive_seed(42, 1));

  const toy::Corridor corridor;
  RootParallelSearch<toy::Corridor> search(SearchConfig{.iterations = 1001}, {.threads = 4});
  const SearchResult& r = search.run(corridor, {}, 9);
  CHECK(r.iterations == 1001);
  CHECK(visit_sum(r) == 1001);
  CHECK(r.stop_reason == lfmcts::StopReason::iterations);
  std::size_t nodes = 0, depth = 0;
  for (std::size_t i = 0; i < 4; ++i) {
    CHECK(search.tree(i).config().iterations == (i == 0 ? 251u : 250u));
    CHECK(search.tree_result(i).iterations == search.tree(i).config().iterations);
    CHECK(search.tree(i).nodes()[0].visits == search.tree(i).config().iterations);
    nodes += search.tree_result(i).nodes;
    depth = std::max(depth, search.tree_result(i).max_depth);
  }
  CHECK(r.nodes == nodes);
  CHECK(r.max_depth == depth);
}

TEST_CASE("root parallel: one thread is Search::run with the same seed, bit for bit",
          "[root_parallel]") {
  const toy::Corridor corridor;
  for (std::uint64_t seed : {1u, 2u, 77u}) {
    for (auto rule : {lfmcts::RootActionRule::most_visits, lfmcts::RootActionRule::max_q}) {
      const SearchConfig config{.iterations = 500, .root_action = rule};
      Search<toy::Corridor, lfmcts::PuctVariant4> single(config);
      DefaultRng rng(seed);
      const SearchResult& expected =
          single.run(corridor, {}, rng, lfmcts::CallablePrior(toy::corridor_prior));
      RootParallelSearch<toy::Corridor, lfmcts::PuctVariant4> parallel(config, {.threads = 1});
      const SearchResult& got =
          parallel.run(corridor, {}, seed, lfmcts::CallablePrior(toy::corridor_prior));
      require_same(got, expected);
    }
  }
}

TEST_CASE("root parallel: the same seed and thread count give the same result, run twice",
          "[root_parallel][determinism]") {
  const toy::Corridor corridor;
  for (std::size_t threads : {2u, 3u, 4u}) {
    for (std::uint64_t seed : {5u, 6u}) {
      const SearchConfig config{.iterations = 2000, .expansion_threshold = 1};
      RootParallelSearch<toy::Corridor> a(config, {.threads = threads});
      RootParallelSearch<toy::Corridor> b(config, {.threads = threads});
      const SearchResult first = a.run(corridor, {}, seed);  // a copy
      require_same(b.run(corridor, {}, seed), first);
      require_same(a.run(corridor, {}, seed), first);  // the same object again
      // Each tree is the single-tree search with its own seed and share.
      for (std::size_t i = 0; i < threads; ++i) {
        Search<toy::Corridor> single(SearchConfig{
            .iterations = lfmcts::root_parallel_share(2000, threads, i), .expansion_threshold = 1});
        DefaultRng rng(lfmcts::root_parallel_seed(seed, i));
        require_same(a.tree_result(i), single.run(corridor, {}, rng));
      }
    }
  }
}

TEST_CASE("root parallel: across runs, a pinned result for seed 7 on 2 threads",
          "[root_parallel][determinism]") {
  // Pins the seed rule and the merge: any change to either shows here (as golden_test.cpp
  // pins the single-tree search).
  const toy::Corridor corridor;
  RootParallelSearch<toy::Corridor> search(SearchConfig{.iterations = 1000}, {.threads = 2});
  const SearchResult& r = search.run(corridor, {}, 7);
  INFO("visits " << r.children[0].visits << " " << r.children[1].visits << " "
                 << r.children[2].visits << ", nodes " << r.nodes);
  CHECK(r.action == 2);
  CHECK(r.children[0].visits == 62);
  CHECK(r.children[1].visits == 60);
  CHECK(r.children[2].visits == 878);
  CHECK(r.nodes == 140);
}

TEST_CASE("root parallel: merged statistics are sums and visit-weighted means of the trees'",
          "[root_parallel]") {
  const toy::Bandit bandit{{0.2, 0.5, 0.8, 0.4, 0.6}};
  RootParallelSearch<toy::Bandit> search(SearchConfig{.iterations = 3000}, {.threads = 3});
  const SearchResult& r = search.run(bandit, {}, 11);
  double root_sum = 0.0;
  std::uint64_t root_visits = 0;
  for (std::size_t a = 0; a < 5; ++a) {
    std::uint64_t visits = 0;
    double value = 0.0;
    for (std::size_t i = 0; i < 3; ++i) {
      const auto& c = search.tree_result(i).children[a];
      visits += c.visits;
      value += c.q * c.visits;
    }
    CHECK(r.children[a].visits == visits);
    CHECK(r.children[a].q == Approx(visits ? value / static_cast<double>(visits) : 0.0));
    CHECK(r.visit_distribution[a] == Approx(static_cast<double>(visits) / 3000.0));
    CHECK(r.children[a].prior == search.tree_result(0).children[a].prior);
  }
  for (std::size_t i = 0; i < 3; ++i) {
    root_sum += search.tree(i).nodes()[0].value_sum;
    root_visits += search.tree(i).nodes()[0].visits;
  }
  CHECK(r.root_value == root_sum / static_cast<double>(root_visits));
  CHECK(r.action == 2);
  CHECK(r.children[2].q == Approx(0.8).margin(0.05));
}

TEMPLATE_TEST_CASE("root parallel finds what single-tree search finds: the corridor's first step",
                   "[root_parallel]", lfmcts::Uct, lfmcts::PuctVariant4) {
  // The corridor of examples/corridor.cpp (length 6, horizon 15): the reward comes only at the
  // far end, so the first step is found only through the tree below it.
  const toy::Corridor corridor{.length = 6, .horizon = 15, .step_cost = 0.05};
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    Search<toy::Corridor, TestType> single(SearchConfig{.iterations = 2000});
    DefaultRng rng(seed);
    REQUIRE(single.run(corridor, {}, rng).action == 2);
    for (std::size_t threads : {2u, 4u}) {
      RootParallelSearch<toy::Corridor, TestType> parallel(SearchConfig{.iterations = 2000},
                                                           {.threads = threads});
      const SearchResult& r = parallel.run(corridor, {}, seed);
      INFO("seed " << seed << ", " << threads << " threads");
      CHECK(r.action == 2);
      CHECK(visit_sum(r) == 2000);
    }
  }
}

TEST_CASE("root parallel finds what single-tree search finds: Connect Four wins and blocks",
          "[root_parallel][two_players]") {
  // Blocks need the opponent's reply in the tree; the heuristic prior is copied per tree.
  for (const auto& puzzle : connect_four::puzzles) {
    const auto start = connect_four::parse(puzzle.rows);
    for (std::uint64_t seed = 1; seed <= 5; ++seed) {
      Search<connect_four::Game, lfmcts::PuctVariant4> single(SearchConfig{.iterations = 1000});
      DefaultRng rng(seed);
      const auto& s = single.run(connect_four::Game{}, start, rng,
                                 lfmcts::CallablePrior(connect_four::heuristic_prior));
      REQUIRE(((puzzle.answers >> s.action) & 1) != 0);
      RootParallelSearch<connect_four::Game, lfmcts::PuctVariant4> parallel(
          SearchConfig{.iterations = 1000}, {.threads = 2});
      const auto& r = parallel.run(connect_four::Game{}, start, seed,
                                   lfmcts::CallablePrior(connect_four::heuristic_prior));
      INFO(puzzle.name << ", seed " << seed << ": column " << r.action);
      CHECK(((puzzle.answers >> r.action) & 1) != 0);
      CHECK(visit_sum(r) == 1000);
      for (lfmcts::Action a = 0; a < 7; ++a) CHECK(r.children[a].legal == s.children[a].legal);
    }
  }
}

TEST_CASE("root parallel: providers and evaluators, copied or made per tree",
          "[root_parallel][prior]") {
  const toy::Corridor corridor;
  const SearchConfig config{.iterations = 300};
  SECTION("a factory is called once per tree, in tree order, on the calling thread") {
    std::vector<std::size_t> made;
    const auto caller = std::this_thread::get_id();
    bool same_thread = true;
    auto factory = [&](std::size_t tree) {
      made.push_back(tree);
      same_thread = same_thread && std::this_thread::get_id() == caller;
      return lfmcts::CallablePrior(toy::corridor_prior);
    };
    RootParallelSearch<toy::Corridor, lfmcts::PuctVariant4> search(config, {.threads = 3});
    const SearchResult made_result = search.run(corridor, {}, 4, factory);
    CHECK(made == std::vector<std::size_t>{0, 1, 2});
    CHECK(same_thread);
    // The same priors as a provider copied per tree: the same search.
    require_same(search.run(corridor, {}, 4, lfmcts::CallablePrior(toy::corridor_prior)),
                 made_result);
  }
  SECTION("an evaluator is copied per tree; the caller's copy is untouched") {
    CountingEvaluator evaluator;
    RootParallelSearch<toy::Corridor> search(config, {.threads = 2});
    const SearchResult with_evaluator =
        search.run(corridor, {}, 4, lfmcts::UniformPrior{}, evaluator);
    CHECK(evaluator.calls == 0);
    // It evaluates as the domain does, so the search is the same as without it.
    require_same(search.run(corridor, {}, 4), with_evaluator);
  }
  SECTION("an evaluator factory") {
    std::size_t made = 0;
    RootParallelSearch<toy::Corridor> search(config, {.threads = 2});
    search.run(corridor, {}, 4, lfmcts::UniformPrior{}, [&](std::size_t) {
      ++made;
      return CountingEvaluator{};
    });
    CHECK(made == 2);
  }
}

TEST_CASE("root parallel: an exception in one tree reaches the caller after the join",
          "[root_parallel]") {
  const toy::Corridor corridor;
  RootParallelSearch<toy::Corridor> search(SearchConfig{.iterations = 200}, {.threads = 3});
  // Tree 2's prior is NaN: its search throws; trees 0 and 1 finish, then run() rethrows.
  auto factory = [](std::size_t tree) {
    return lfmcts::CallablePrior([tree](const toy::Corridor::State&, std::span<float> out) {
      for (float& p : out) p = tree == 2 ? std::nanf("") : 1.0f / 3.0f;
    });
  };
  CHECK_THROWS_WITH(search.tree_result(0), Catch::Matchers::Contains("no run yet"));
  CHECK_THROWS_WITH(search.run(corridor, {}, 1, factory),
                    Catch::Matchers::StartsWith("lfmcts::RootParallelSearch: tree 2 of 3: ") &&
                        Catch::Matchers::Contains("lfmcts prior: P(s, a = 0) = nan"));
  CHECK_THROWS_AS(search.run(corridor, {}, 1, factory), std::invalid_argument);
  CHECK(search.tree_result(0).iterations == 67);  // 200 = 67 + 67 + 66
  CHECK_THROWS_WITH(search.tree_result(2),
                    Catch::Matchers::Contains("tree 2 has no result (no run yet, or its search "
                                              "threw)"));
  // The object runs again afterwards.
  CHECK(search.run(corridor, {}, 1).iterations == 200);
}

TEST_CASE("root parallel: a time budget applies to every tree", "[root_parallel]") {
  const toy::Corridor corridor;
  RootParallelSearch<toy::Corridor> search(SearchConfig{.iterations = 0, .time_budget_s = 0.02},
                                           {.threads = 2});
  const SearchResult& r = search.run(corridor, {}, 3);
  CHECK(r.stop_reason == lfmcts::StopReason::time_budget);
  CHECK(r.iterations > 0);
  CHECK(visit_sum(r) == r.iterations);
  CHECK(r.elapsed_s >= 0.02);
}

TEST_CASE("fork-join team: every member runs once per run, on threads kept between runs",
          "[root_parallel][team]") {
  lfmcts::detail::ForkJoinTeam team(3);
  CHECK(team.started_threads() == 0);  // nothing started before the first run
  std::vector<std::thread::id> first_ids(3);
  std::vector<int> calls(3, 0);
  for (int run = 0; run < 200; ++run) {
    std::vector<std::thread::id> ids(3);
    auto task = [&](std::size_t i) {
      ids[i] = std::this_thread::get_id();
      ++calls[i];
    };
    team.run(task);
    CHECK(team.started_threads() == 2);
    CHECK(ids[0] == std::this_thread::get_id());  // member 0 is the caller
    CHECK(ids[1] != ids[0]);
    CHECK(ids[2] != ids[1]);
    CHECK(ids[2] != ids[0]);
    if (run == 0) first_ids = ids;
    CHECK(ids == first_ids);  // the same threads every run
  }
  CHECK(calls == std::vector<int>{200, 200, 200});
  lfmcts::detail::ForkJoinTeam alone(1);
  int ran = 0;
  auto count = [&](std::size_t) { ++ran; };
  alone.run(count);
  CHECK(ran == 1);
  CHECK(alone.started_threads() == 0);
}

TEST_CASE("fork-join team: parallel_for runs every index once and rethrows the first error",
          "[root_parallel][team]") {
  lfmcts::detail::ForkJoinTeam team(3);
  team.start();  // eager: the threads run before any work
  CHECK(team.started_threads() == 2);
  for (int round = 0; round < 50; ++round) {
    std::vector<std::atomic<int>> hits(101);
    std::atomic<bool> bad_member{false};
    team.parallel_for(hits.size(), [&](std::size_t member, std::size_t i) {
      if (member >= 3) bad_member = true;
      hits[i].fetch_add(1);
    });
    for (auto& h : hits) REQUIRE(h.load() == 1);
    REQUIRE_FALSE(bad_member.load());
  }
  CHECK_THROWS_WITH(team.parallel_for(100,
                                      [](std::size_t, std::size_t i) {
                                        if (i == 41) throw std::runtime_error("index 41");
                                      }),
                    "index 41");
  std::atomic<int> after{0};
  team.parallel_for(7, [&](std::size_t, std::size_t) { ++after; });
  CHECK(after.load() == 7);  // usable after an error
  team.parallel_for(0, [](std::size_t, std::size_t) { FAIL("no index"); });
}

TEST_CASE("root parallel: advance and resume go on with every tree, deterministically",
          "[root_parallel][reuse]") {
  const toy::Corridor corridor{.length = 8, .horizon = 20};
  auto walk = [&] {
    RootParallelSearch<toy::Corridor> search(SearchConfig{.iterations = 2000}, {.threads = 2});
    const SearchResult& r = search.run(corridor, {}, 11);
    const lfmcts::Action a = r.action;
    std::vector<std::uint32_t> kept;
    for (std::size_t t = 0; t < 2; ++t) {
      const auto nodes = search.tree(t).nodes();
      kept.push_back(nodes[nodes[0].first_child + a].visits);
    }
    search.advance(a);
    for (std::size_t t = 0; t < 2; ++t) CHECK(search.tree(t).nodes()[0].visits == kept[t]);
    const SearchResult& next = search.resume(corridor, 12);
    CHECK(next.iterations == 2000);
    CHECK(search.tree(0).nodes()[0].visits == kept[0] + 1000);
    CHECK(search.tree(1).nodes()[0].visits == kept[1] + 1000);
    std::vector<double> out{static_cast<double>(next.action)};
    for (const auto& c : next.children) out.insert(out.end(), {double(c.visits), c.q});
    return out;
  };
  CHECK(walk() == walk());
  RootParallelSearch<toy::Corridor> fresh(SearchConfig{.iterations = 2000}, {.threads = 2});
  CHECK_THROWS_WITH(fresh.resume(corridor, 1), Catch::Matchers::Contains("no tree yet"));
  CHECK_THROWS_AS(fresh.advance(0), std::logic_error);
}
