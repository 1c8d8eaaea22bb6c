// The generic search on toy domains with known answers.
#include <catch2/catch.hpp>
#include <lfmcts/core/core.hpp>
#include <numeric>
#include <span>

#include "toy_domains.hpp"

using lfmcts::DefaultRng;
using lfmcts::PuctVariant4;
using lfmcts::Search;
using lfmcts::SearchConfig;
using lfmcts::Uct;

namespace {
std::uint64_t child_visit_sum(const lfmcts::SearchResult& r) {
  std::uint64_t sum = 0;
  for (const auto& c : r.children) sum += c.visits;
  return sum;
}
}  // namespace

TEST_CASE("root and child visits add up to the iterations", "[search]") {
  const toy::Corridor corridor;
  for (std::uint64_t n : {1u, 7u, 100u, 1000u}) {
    Search<toy::Corridor> search(SearchConfig{.iterations = n});
    DefaultRng rng(3);
    const auto& r = search.run(corridor, {}, rng);
    CHECK(r.iterations == n);
    CHECK(child_visit_sum(r) == n);
    CHECK(search.nodes()[0].visits == n);
    CHECK(r.stop_reason == lfmcts::StopReason::iterations);
    // Every expanded node's visits are the sum of its children's, plus the visits it took as a
    // leaf before its expansion.
    for (const auto& node : search.nodes()) {
      if (node.child_count == 0) continue;
      std::uint64_t children = 0;
      for (std::uint32_t c = 0; c < node.child_count; ++c)
        children += search.nodes()[node.first_child + c].visits;
      CHECK(children <= node.visits);
    }
    const float total =
        std::accumulate(r.visit_distribution.begin(), r.visit_distribution.end(), 0.0f);
    CHECK(total == Approx(1.0f));
  }
}

TEMPLATE_TEST_CASE("UCT and PUCT find the best arm of a bandit", "[search]", Uct, PuctVariant4) {
  const toy::Bandit bandit{{0.2, 0.5, 0.8, 0.4, 0.6}};
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    Search<toy::Bandit, TestType> search(SearchConfig{.iterations = 2000});
    DefaultRng rng(seed);
    const auto& r = search.run(bandit, {}, rng);
    CHECK(r.action == 2);
    // The estimates converge on the means of the arms that were tried often.
    CHECK(r.children[2].q == Approx(0.8).margin(0.05));
  }
}

TEMPLATE_TEST_CASE("UCT and PUCT find the best first step in a corridor", "[search]", Uct,
                   PuctVariant4) {
  const toy::Corridor corridor;
  // Default constants and threshold; 20 seeds, every one must find it.
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    Search<toy::Corridor, TestType> search(SearchConfig{.iterations = 1000});
    DefaultRng rng(seed);
    CHECK(search.run(corridor, {}, rng).action == 2);
  }
}

TEST_CASE("a prior that favours the right action finds it in fewer iterations", "[search][prior]") {
  // 20 arms, the best (mean 0.7) is the last; the others have mean 0.5. With a uniform prior
  // the search must try every arm first; with a prior of 0.5 on the best arm it starts there.
  std::vector<double> means(20, 0.5);
  means.back() = 0.7;
  const toy::Bandit bandit{means};
  auto informed = [](const toy::Bandit::State&) {
    std::vector<float> p(20, 0.5f / 19.0f);
    p.back() = 0.5f;
    return p;
  };
  const std::vector<std::uint64_t> budgets{20, 40, 80, 160, 320, 640, 1280};
  // For each seed: the smallest budget from which on the search picks the best arm.
  auto first_correct = [&](bool with_prior, std::uint64_t seed) {
    std::size_t first = budgets.size();
    for (std::size_t i = budgets.size(); i-- > 0;) {
      Search<toy::Bandit, PuctVariant4> search(SearchConfig{.iterations = budgets[i]},
                                               PuctVariant4{.c_b = 0.5, .c_pb = 2.0});
      DefaultRng rng(seed);
      const auto& r = with_prior ? search.run(bandit, {}, rng, lfmcts::CallablePrior(informed))
                                 : search.run(bandit, {}, rng);
      if (r.action != 19) break;
      first = i;
    }
    return first;
  };
  double uniform_mean = 0.0, prior_mean = 0.0;
  const int seeds = 20;
  for (int seed = 1; seed <= seeds; ++seed) {
    uniform_mean += static_cast<double>(first_correct(false, static_cast<std::uint64_t>(seed)));
    prior_mean += static_cast<double>(first_correct(true, static_cast<std::uint64_t>(seed)));
  }
  uniform_mean /= seeds;
  prior_mean /= seeds;
  INFO("mean index of the first budget that finds the best arm: uniform "
       << uniform_mean << ", informed prior " << prior_mean);
  CHECK(prior_mean + 1.0 <= uniform_mean);
}

TEST_CASE("unvisited children are tried first in descending prior order", "[search][prior]") {
  const toy::Bandit bandit{{0.5, 0.5, 0.5, 0.5}};
  auto prior = [](const toy::Bandit::State&) { return std::vector<float>{0.1f, 0.4f, 0.1f, 0.4f}; };
  // Order: 1 and 3 (prior 0.4, lower index first), then 0 and 2.
  const std::array<std::uint32_t, 4> order{1, 3, 0, 2};
  for (std::uint64_t n = 1; n <= 4; ++n) {
    Search<toy::Bandit> search(SearchConfig{.iterations = n});
    DefaultRng rng(1);
    const auto& r = search.run(bandit, {}, rng, lfmcts::CallablePrior(prior));
    for (std::uint64_t k = 0; k < 4; ++k) CHECK(r.children[order[k]].visits == (k < n ? 1u : 0u));
  }
}

TEST_CASE("first-play urgency replaces trying unvisited children first", "[search]") {
  const toy::Bandit bandit{{1.0, 1.0, 1.0}};  // every evaluation returns 1
  SECTION("a low urgency keeps exploiting the first child tried") {
    Search<toy::Bandit> search(SearchConfig{.iterations = 50, .fpu = lfmcts::Fpu::fixed(-1e9)});
    DefaultRng rng(1);
    const auto& r = search.run(bandit, {}, rng);
    CHECK(r.children[0].visits == 50);
    CHECK(r.children[1].visits == 0);
    CHECK(r.children[2].visits == 0);
  }
  SECTION("a high urgency tries every child before revisiting") {
    Search<toy::Bandit> search(SearchConfig{.iterations = 3, .fpu = lfmcts::Fpu::fixed(1e9)});
    DefaultRng rng(1);
    const auto& r = search.run(bandit, {}, rng);
    for (const auto& c : r.children) CHECK(c.visits == 1);
  }
}

TEST_CASE("the expansion threshold delays expansion of leaves", "[search]") {
  const toy::Corridor corridor;
  SECTION("threshold 0 expands a leaf on its first visit") {
    Search<toy::Corridor> search(SearchConfig{.iterations = 1, .expansion_threshold = 0});
    DefaultRng rng(1);
    const auto& r = search.run(corridor, {}, rng);
    CHECK(r.nodes == 1 + 3 + 3);
    CHECK(r.max_depth == 2);
  }
  for (std::uint32_t threshold : {1u, 3u, 5u}) {
    Search<toy::Corridor> search(SearchConfig{.iterations = 500, .expansion_threshold = threshold});
    DefaultRng rng(2);
    search.run(corridor, {}, rng);
    // An expanded non-root node took `threshold` visits as a leaf, then one more that expanded it.
    for (std::size_t i = 1; i < search.nodes().size(); ++i) {
      const auto& node = search.nodes()[i];
      if (node.child_count > 0) CHECK(node.visits >= threshold + 1);
    }
  }
}

TEST_CASE("the same seed gives the same search - another seed another one", "[search]") {
  const toy::Corridor corridor;
  Search<toy::Corridor> a(SearchConfig{.iterations = 500});
  Search<toy::Corridor> b(SearchConfig{.iterations = 500});
  DefaultRng ra(11), rb(11);
  const auto& x = a.run(corridor, {}, ra);
  const auto& y = b.run(corridor, {}, rb);
  REQUIRE(x.nodes == y.nodes);
  for (std::size_t i = 0; i < x.children.size(); ++i) {
    CHECK(x.children[i].visits == y.children[i].visits);
    CHECK(x.children[i].q == y.children[i].q);
  }
  // Re-running the same Search object from the same seed repeats it too (the pool is reused).
  DefaultRng rc(11);
  const auto visits_before = x.children[0].visits;
  const double q_before = x.children[0].q;
  const auto& z = a.run(corridor, {}, rc);
  CHECK(z.children[0].visits == visits_before);
  CHECK(z.children[0].q == q_before);
  DefaultRng rd(12);
  Search<toy::Corridor> d(SearchConfig{.iterations = 500});
  const auto& w = d.run(corridor, {}, rd);
  bool any_difference = w.nodes != y.nodes;
  for (std::size_t i = 0; i < w.children.size(); ++i)
    any_difference = any_difference || w.children[i].q != y.children[i].q;
  CHECK(any_difference);
}

TEST_CASE("the node cap stops the search", "[search]") {
  const toy::Corridor corridor;
  Search<toy::Corridor> search(
      SearchConfig{.iterations = 100000, .expansion_threshold = 0, .max_nodes = 40});
  DefaultRng rng(1);
  const auto& r = search.run(corridor, {}, rng);
  CHECK(r.stop_reason == lfmcts::StopReason::node_cap);
  CHECK(r.nodes <= 40);
  CHECK(r.nodes + 3 > 40);  // it stopped because the next expansion would not fit
  CHECK(r.iterations < 100000);
}

TEST_CASE("the time budget stops an unlimited search", "[search]") {
  const toy::Corridor corridor;
  Search<toy::Corridor> search(
      SearchConfig{.iterations = 0, .time_budget_s = 0.02, .max_nodes = std::size_t{1} << 24});
  DefaultRng rng(1);
  const auto& r = search.run(corridor, {}, rng);
  CHECK(r.stop_reason == lfmcts::StopReason::time_budget);
  CHECK(r.elapsed_s >= 0.02);
  CHECK(r.iterations > 0);
  // With both budgets, the iteration count can end it first.
  Search<toy::Corridor> both(SearchConfig{.iterations = 10, .time_budget_s = 60.0});
  CHECK(both.run(corridor, {}, rng).stop_reason == lfmcts::StopReason::iterations);
}

TEST_CASE("root action rules", "[search]") {
  // Arm 1 pays 1 with probability 0.7, the others never. Most visits picks arm 1; max-Q picks
  // the child whose estimate is highest.
  const toy::Bandit bandit{{0.0, 0.7, 0.0}};
  Search<toy::Bandit> most(SearchConfig{.iterations = 300});
  DefaultRng rng(5);
  const auto& r = most.run(bandit, {}, rng);
  CHECK(r.action == 1);
  // Max Q: the child with the highest mean among the visited.
  Search<toy::Bandit> maxq(
      SearchConfig{.iterations = 300, .root_action = lfmcts::RootActionRule::max_q});
  DefaultRng rng2(5);
  const auto& q = maxq.run(bandit, {}, rng2);
  std::size_t best = 0;
  for (std::size_t a = 1; a < q.children.size(); ++a)
    if (q.children[a].q > q.children[best].q) best = a;
  CHECK(q.action == best);
  SECTION("most visits breaks ties by Q") {
    // Two iterations over two arms: one visit each; arm 1 pays 1, arm 0 pays 0.
    const toy::Bandit sure{{0.0, 1.0}};
    Search<toy::Bandit> s(SearchConfig{.iterations = 2});
    DefaultRng r3(1);
    const auto& t = s.run(sure, {}, r3);
    CHECK(t.children[0].visits == 1);
    CHECK(t.children[1].visits == 1);
    CHECK(t.action == 1);
  }
}

TEST_CASE("a one-action domain and a terminal root still give an action", "[search]") {
  Search<toy::OneAction> search(SearchConfig{.iterations = 20, .expansion_threshold = 0});
  DefaultRng rng(1);
  const auto& r = search.run(toy::OneAction{}, {}, rng);
  CHECK(r.action == 0);
  CHECK(r.children.size() == 1);
  CHECK(r.max_depth == 3);  // depth 3 is terminal: never expanded further
  // A terminal root is expanded anyway.
  const toy::Bandit bandit{{0.1, 0.9}};
  Search<toy::Bandit> s(SearchConfig{.iterations = 100});
  const auto& t = s.run(bandit, toy::Bandit::State{0}, rng);
  CHECK(t.children.size() == 2);
  CHECK(t.iterations == 100);
}

TEST_CASE("invalid configuration is rejected with a message that names the field", "[config]") {
  using Catch::Matchers::Contains;
  CHECK_THROWS_WITH((SearchConfig{.iterations = 0}.validate()), Contains("iterations"));
  CHECK_THROWS_WITH((SearchConfig{.time_budget_s = -1.0}.validate()), Contains("time_budget_s"));
  CHECK_THROWS_WITH((SearchConfig{.max_nodes = 1}.validate()), Contains("max_nodes"));
  CHECK_THROWS_WITH(
      (SearchConfig{.fpu = lfmcts::Fpu::fixed(std::numeric_limits<double>::infinity())}.validate()),
      Contains("SearchConfig.fpu = fixed(inf)") && Contains("a finite value"));
  CHECK_THROWS_WITH((SearchConfig{.max_nodes = 1}.validate()), Contains("allowed"));
  CHECK_THROWS_AS((Search<toy::Corridor>(SearchConfig{.iterations = 0})), std::invalid_argument);
  CHECK_NOTHROW(SearchConfig{}.validate());
  CHECK_NOTHROW((SearchConfig{.iterations = 0, .time_budget_s = 0.1}.validate()));
  // A cap too small for the root's children is caught when the domain is known.
  Search<toy::Corridor> tiny(SearchConfig{.max_nodes = 3});
  DefaultRng rng(1);
  CHECK_THROWS_WITH(tiny.run(toy::Corridor{}, {}, rng), Contains("max_nodes"));
}

TEST_CASE("check_domain as a value and assert_domain as a statement", "[search][domain]") {
  // Under -Wall -Werror, a discarded check_domain<D>() statement would not build; the
  // statement form compiles clean, and the value form says whether D is a domain.
  lfmcts::assert_domain<toy::Corridor>();
  lfmcts::assert_domain<toy::Bandit, lfmcts::DefaultRng>();
  static_assert(lfmcts::check_domain<toy::Corridor>());
  CHECK(lfmcts::check_domain<toy::Bandit>());
}

TEST_CASE("run and resume take a seed as the parallel searches do", "[search]") {
  // search.run(domain, root, seed) is search.run(domain, root, Rng(seed)): the same tree.
  using lfmcts::DefaultRng;
  using lfmcts::Search;
  using lfmcts::SearchConfig;
  const toy::Corridor corridor;
  Search<toy::Corridor> a(SearchConfig{.iterations = 300});
  Search<toy::Corridor> b(SearchConfig{.iterations = 300});
  DefaultRng rng(42);
  const auto ra = a.run(corridor, {}, 42);
  const auto rb = b.run(corridor, {}, rng);
  CHECK(ra.action == rb.action);
  CHECK(ra.visit_distribution == rb.visit_distribution);
  CHECK(ra.root_value == rb.root_value);
  DefaultRng again(7);
  const auto sa = a.resume(corridor, 7);
  const auto sb = b.resume(corridor, again);
  CHECK(sa.visit_distribution == sb.visit_distribution);
  CHECK(a.nodes().size() == b.nodes().size());
  CHECK(a.nodes()[0].visits == 600);
}
