// Stochastic domains: step(state, action, rng) makes Search open-loop (search.hpp).
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <lfmcts/core/core.hpp>
#include <lfmcts/core/root_parallel.hpp>
#include <vector>

#include "toy_domains.hpp"

namespace {

using lfmcts::Action;
using lfmcts::DefaultRng;
using lfmcts::Search;
using lfmcts::SearchConfig;

/// A bridge of `length` planks to a goal. Walking (action 0) is free but slips off the bridge
/// with probability `slip`; crawling (action 1) is safe and costs `crawl_cost`. Reaching the
/// goal pays 1 minus the crawling costs, falling pays 0. A leaf is valued by crawling the rest
/// of the way (a fixed policy, no randomness), so every random number is the slips'.
///
/// With W_k the best value of k planks still to cross (costs so far excluded): W_0 = 1,
/// W_k = max((1 - slip) W_{k-1}, W_{k-1} - crawl_cost), and at the start
/// Q(walk) = (1 - slip) W_{length-1}, Q(crawl) = W_{length-1} - crawl_cost. By hand, for
/// length 3 and crawl_cost 0.1:
///   slip 0.02: W_1 = 0.98, W_2 = 0.9604: Q(walk) = 0.941192, Q(crawl) = 0.8604 -> walk;
///   slip 0.3:  W_1 = 0.9, W_2 = 0.8:      Q(walk) = 0.56,     Q(crawl) = 0.7    -> crawl.
struct SlipBridge {
  struct State {
    int position = 0;
    bool fallen = false;
    double cost = 0.0;
  };
  static constexpr std::size_t action_count = 2;
  static constexpr Action walk = 0, crawl = 1;
  int length = 3;
  double slip = 0.1;
  double crawl_cost = 0.1;

  State step(const State& s, Action a, DefaultRng& rng) const {
    State next = s;
    if (a == walk) {
      if (lfmcts::uniform_real01(rng) < slip)
        next.fallen = true;
      else
        next.position += 1;
    } else {
      next.position += 1;
      next.cost += crawl_cost;
    }
    return next;
  }
  bool is_terminal(const State& s) const { return s.fallen || s.position >= length; }
  double evaluate(const State& s, DefaultRng&) const {
    if (s.fallen) return 0.0;
    return 1.0 - s.cost - crawl_cost * static_cast<double>(length - s.position);
  }
};

/// The optimal Q values at the start of the bridge, by the recursion above.
std::pair<double, double> bridge_q(const SlipBridge& b) {
  double w = 1.0;
  for (int k = 1; k < b.length; ++k) w = std::max((1.0 - b.slip) * w, w - b.crawl_cost);
  return {(1.0 - b.slip) * w, w - b.crawl_cost};
}

/// toy::Corridor with only a stochastic step, which ignores the engine: a deterministic domain
/// run through the open-loop path. (Its step hides Corridor's deterministic one.)
struct OpenLoopCorridor : toy::Corridor {
  State step(const State& s, Action a, DefaultRng&) const { return toy::Corridor::step(s, a); }
};

static_assert(lfmcts::HasStochasticStep<SlipBridge, DefaultRng>);
static_assert(!lfmcts::HasStep<SlipBridge>);
static_assert(lfmcts::Domain<SlipBridge>);
static_assert(Search<SlipBridge>::open_loop);
static_assert(Search<OpenLoopCorridor>::open_loop);
static_assert(!Search<toy::Corridor>::open_loop);

}  // namespace

TEST_CASE("stochastic: the hand-computed optimal Q values of the bridge", "[core][stochastic]") {
  SlipBridge bridge;
  bridge.slip = 0.02;
  auto [walk, crawl] = bridge_q(bridge);
  CHECK(walk == Approx(0.941192).margin(1e-12));
  CHECK(crawl == Approx(0.8604).margin(1e-12));
  bridge.slip = 0.3;
  std::tie(walk, crawl) = bridge_q(bridge);
  CHECK(walk == Approx(0.56).margin(1e-12));
  CHECK(crawl == Approx(0.7).margin(1e-12));
}

TEST_CASE("stochastic: open-loop search finds the optimal first action under slip, 20 seeds",
          "[core][stochastic]") {
  for (const double slip : {0.02, 0.3}) {
    SlipBridge bridge;
    bridge.slip = slip;
    const auto [q_walk, q_crawl] = bridge_q(bridge);
    const Action best = q_walk > q_crawl ? SlipBridge::walk : SlipBridge::crawl;
    const double best_q = std::max(q_walk, q_crawl);
    for (std::uint64_t seed = 1; seed <= 20; ++seed) {
      INFO("slip " << slip << ", seed " << seed);
      Search<SlipBridge> search(SearchConfig{.iterations = 3000});
      DefaultRng rng(seed);
      const auto& r = search.run(bridge, SlipBridge::State{}, rng);
      CHECK(r.action == best);
      // Its mean is the average over the outcomes of the search's own continuations, which
      // explore (the default constant, sqrt 2, explores a gap of 0.08 almost evenly): between
      // the worst continuation's value and the optimum.
      CHECK(r.children[best].q <= best_q + 0.02);
      CHECK(r.children[best].q >= best_q - 0.15);
      // With little exploration the mean comes close to the optimal value.
      Search<SlipBridge> greedy(SearchConfig{.iterations = 10000}, lfmcts::Uct{0.5});
      DefaultRng rng2(seed);
      const auto& g = greedy.run(bridge, SlipBridge::State{}, rng2);
      CHECK(g.action == best);
      CHECK(g.children[best].q == Approx(best_q).margin(0.02));
    }
  }
}

TEST_CASE("stochastic: states are sampled anew on every iteration", "[core][stochastic]") {
  SlipBridge bridge;
  bridge.slip = 0.5;
  Search<SlipBridge> search(SearchConfig{.iterations = 400});
  DefaultRng rng(7);
  const auto& r = search.run(bridge, SlipBridge::State{}, rng);
  const auto nodes = search.nodes();
  const auto states = search.states();
  // The root's walk child: about half of its visits fell (value 0), so its mean is strictly
  // between the fall and the best outcome, which a single fixed sample could not give.
  const auto& walk = nodes[nodes[0].first_child + SlipBridge::walk];
  REQUIRE(walk.visits > 10);
  const double q = walk.value_sum / walk.visits;
  CHECK(q > 0.05);
  CHECK(q < 0.75);
  CHECK(r.children[SlipBridge::walk].q == Approx(q));
  // Each node's kept state is the last sample along its action path: position = depth on the
  // bridge, unless a walk on the path slipped; a crawl-only path never falls.
  for (std::size_t n = 1; n < nodes.size(); ++n) {
    if (nodes[n].visits == 0) continue;
    const auto& s = states[n];
    if (!s.fallen) CHECK(s.position == nodes[n].depth);
    bool crawl_only = true;
    for (std::uint32_t m = static_cast<std::uint32_t>(n); m != 0; m = nodes[m].parent)
      crawl_only = crawl_only && nodes[m].action == SlipBridge::crawl;
    if (crawl_only) CHECK_FALSE(s.fallen);
  }
}

TEST_CASE("stochastic: a terminal sample ends the descent, so it is never expanded",
          "[core][stochastic]") {
  SlipBridge bridge;
  bridge.slip = 1.0;  // every walk falls
  Search<SlipBridge> search(SearchConfig{.iterations = 500});
  DefaultRng rng(3);
  const auto& r = search.run(bridge, SlipBridge::State{}, rng);
  const auto nodes = search.nodes();
  const auto& walk = nodes[nodes[0].first_child + SlipBridge::walk];
  const auto& crawl = nodes[nodes[0].first_child + SlipBridge::crawl];
  CHECK(walk.visits > 0);
  CHECK(walk.value_sum == 0.0);
  CHECK(walk.child_count == 0);
  CHECK(walk.terminal == 1);
  CHECK(crawl.child_count == 2);
  CHECK(r.action == SlipBridge::crawl);
  // Crawling to the end pays 1 - 3 x 0.1 on every visit; the crawl child's mean is lower, as
  // its exploration of walking (always 0) is averaged in.
  std::uint32_t n = 0;
  for (int depth = 0; depth < 3 && nodes[n].child_count != 0; ++depth)
    n = nodes[n].first_child + SlipBridge::crawl;
  REQUIRE(nodes[n].depth == 3);
  REQUIRE(nodes[n].visits > 0);
  CHECK(nodes[n].value_sum / nodes[n].visits == Approx(0.7).margin(1e-12));
  CHECK(r.children[SlipBridge::crawl].q < 0.7);
}

TEST_CASE("stochastic: a deterministic domain through the open-loop path gives the same tree",
          "[core][stochastic]") {
  toy::Corridor closed;
  closed.length = 6;
  closed.horizon = 12;
  OpenLoopCorridor open;
  open.length = closed.length;
  open.horizon = closed.horizon;
  auto compare = [](const auto& a, const auto& b) {
    REQUIRE(a.nodes().size() == b.nodes().size());
    for (std::size_t n = 0; n < a.nodes().size(); ++n) {
      const auto& x = a.nodes()[n];
      const auto& y = b.nodes()[n];
      REQUIRE(x.visits == y.visits);
      REQUIRE(x.value_sum == y.value_sum);  // bit for bit
      REQUIRE(x.action == y.action);
      REQUIRE(x.parent == y.parent);
      REQUIRE(x.child_count == y.child_count);
      REQUIRE(x.prior == y.prior);
      REQUIRE(a.states()[n] == b.states()[n]);
    }
  };
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    INFO("seed " << seed);
    {
      Search<toy::Corridor> a(SearchConfig{.iterations = 500, .expansion_threshold = 2});
      Search<OpenLoopCorridor> b(SearchConfig{.iterations = 500, .expansion_threshold = 2});
      DefaultRng ra(seed), rb(seed);
      const Action choice_a = a.run(closed, {}, ra).action;
      const Action choice_b = b.run(open, {}, rb).action;
      CHECK(choice_a == choice_b);
      compare(a, b);
      CHECK(ra() == rb());  // the same draws were taken
    }
    {
      SearchConfig config{.iterations = 300};
      config.fpu = lfmcts::Fpu::relative(0.0);
      Search<toy::Corridor, lfmcts::PuctVariant4> a(config);
      Search<OpenLoopCorridor, lfmcts::PuctVariant4> b(config);
      auto prior = [](const toy::Corridor::State& s) { return toy::corridor_prior(s); };
      DefaultRng ra(seed), rb(seed);
      CHECK(a.run(closed, {}, ra, lfmcts::CallablePrior(prior)).action ==
            b.run(open, {}, rb, lfmcts::CallablePrior(prior)).action);
      compare(a, b);
    }
  }
}

TEST_CASE("stochastic: advance(action, observed) keeps the subtree and takes the observed root",
          "[core][stochastic][reuse]") {
  SlipBridge bridge;
  bridge.slip = 0.3;
  Search<SlipBridge> search(SearchConfig{.iterations = 600});
  DefaultRng rng(11);
  search.run(bridge, SlipBridge::State{}, rng);
  const auto old = search.nodes();
  const std::uint32_t kept = old[0].first_child + SlipBridge::crawl;
  const std::uint32_t kept_visits = old[kept].visits;
  const double kept_sum = old[kept].value_sum;
  std::vector<std::uint32_t> grandchildren;
  for (std::uint32_t c = 0; c < old[kept].child_count; ++c)
    grandchildren.push_back(old[old[kept].first_child + c].visits);
  REQUIRE(kept_visits > 0);
  REQUIRE(grandchildren.size() == 2);

  const SlipBridge::State observed{1, false, 0.1};
  search.advance(SlipBridge::crawl, observed);
  const auto now = search.nodes();
  CHECK(search.states()[0].position == 1);
  CHECK(search.states()[0].cost == 0.1);
  CHECK(now[0].visits == kept_visits);
  CHECK(now[0].value_sum == kept_sum);
  REQUIRE(now[0].child_count == 2);
  for (std::uint32_t c = 0; c < 2; ++c)
    CHECK(now[now[0].first_child + c].visits == grandchildren[c]);

  const auto& r = search.resume(bridge, rng);
  CHECK(r.iterations == 600);
  CHECK(search.nodes()[0].visits == kept_visits + 600);
  CHECK(r.action == SlipBridge::crawl);  // two planks left at slip 0.3: crawl (0.8 against 0.63)
}

TEST_CASE("stochastic: advance(action, observed) from an unexpanded root takes the observed root",
          "[core][stochastic][reuse]") {
  // 2 iterations: the root's two children are leaves. Advancing into one and then again (its
  // never-expanded child) restarts the tree at each observed state, with no statistics.
  SlipBridge bridge;
  bridge.length = 5;
  Search<SlipBridge> search(SearchConfig{.iterations = 2});
  DefaultRng rng(3);
  search.run(bridge, SlipBridge::State{}, rng);
  search.advance(SlipBridge::crawl, SlipBridge::State{1, false, 0.1});
  REQUIRE(search.nodes()[0].child_count == 0);
  search.advance(SlipBridge::walk, SlipBridge::State{2, false, 0.1});
  REQUIRE(search.nodes().size() == 1);
  CHECK(search.nodes()[0].visits == 0);
  CHECK(search.states()[0].position == 2);
  const auto& r = search.resume(bridge, rng);
  CHECK(r.iterations == 2);
  CHECK(search.nodes()[0].visits == 2);
  CHECK(search.states()[0].position == 2);
}

TEST_CASE("stochastic: root parallelism runs open-loop too, the same run after run",
          "[core][stochastic][root_parallel]") {
  SlipBridge bridge;
  bridge.slip = 0.3;
  lfmcts::RootParallelSearch<SlipBridge> search(SearchConfig{.iterations = 2000}, {.threads = 2});
  const auto first = search.run(bridge, SlipBridge::State{}, 5);
  CHECK(first.action == SlipBridge::crawl);
  const auto again = search.run(bridge, SlipBridge::State{}, 5);
  CHECK(again.action == first.action);
  for (std::size_t a = 0; a < 2; ++a) {
    CHECK(again.children[a].visits == first.children[a].visits);
    CHECK(again.children[a].q == first.children[a].q);
  }
}
