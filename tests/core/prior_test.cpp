// Prior providers: every form gives the same probabilities, hence the same search.
#include <catch2/catch.hpp>
#include <lfmcts/core/core.hpp>

#include "toy_domains.hpp"

using lfmcts::DefaultRng;
using lfmcts::PuctVariant4;
using lfmcts::Search;
using lfmcts::SearchConfig;

namespace {

using State = toy::Corridor::State;

struct SinglePredictor {
  std::uint64_t* calls;
  void operator()(const State& s, std::span<float> out) const {
    ++*calls;
    const auto p = toy::corridor_prior(s);
    std::copy(p.begin(), p.end(), out.begin());
  }
};

struct BatchPredictor {
  std::uint64_t* calls;
  std::uint64_t* states;
  void operator()(std::span<const State> batch, std::span<float> out) const {
    ++*calls;
    *states += batch.size();
    REQUIRE(out.size() == batch.size() * 3);
    for (std::size_t i = 0; i < batch.size(); ++i) {
      const auto p = toy::corridor_prior(batch[i]);
      std::copy(p.begin(), p.end(), out.begin() + static_cast<std::ptrdiff_t>(3 * i));
    }
  }
};

template <class Prior>
std::vector<lfmcts::NodeStats> tree_of(Prior&& prior, std::uint64_t iterations = 2000) {
  Search<toy::Corridor, PuctVariant4> search(
      SearchConfig{.iterations = iterations, .expansion_threshold = 1},
      PuctVariant4{.c_b = 0.5, .c_pb = 1.0});
  DefaultRng rng(21);
  search.run(toy::Corridor{}, {}, rng, prior);
  return {search.nodes().begin(), search.nodes().end()};
}

void require_same_tree(const std::vector<lfmcts::NodeStats>& a,
                       const std::vector<lfmcts::NodeStats>& b) {
  REQUIRE(a.size() == b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    INFO("node " << i);
    REQUIRE(a[i].visits == b[i].visits);
    REQUIRE(a[i].value_sum == b[i].value_sum);
    REQUIRE(a[i].prior == b[i].prior);
    REQUIRE(a[i].first_child == b[i].first_child);
  }
}

}  // namespace

TEST_CASE("callable, batched and precomputed priors give the same search", "[prior]") {
  std::uint64_t plain_calls = 0;
  const auto plain = tree_of(lfmcts::CallablePrior(SinglePredictor{&plain_calls}));
  // Returning a range instead of writing into a span is the same callable form.
  const auto by_value =
      tree_of(lfmcts::CallablePrior([](const State& s) { return toy::corridor_prior(s); }));
  require_same_tree(plain, by_value);
  // The callable is asked once per expanded node: memoized per node.
  std::uint64_t expanded = 0;
  for (const auto& n : plain) expanded += n.child_count > 0;
  CHECK(plain_calls == expanded);

  SECTION("batched per expansion") {
    std::uint64_t singles = 0, batches = 0, states = 0;
    lfmcts::BatchedChildPrior prior(BatchPredictor{&batches, &states}, SinglePredictor{&singles});
    const auto batched = tree_of(prior);
    require_same_tree(plain, batched);
    CHECK(singles == 1);            // the root only
    CHECK(batches == expanded);     // one batch per expansion
    CHECK(states == 3 * expanded);  // of all children
    CHECK(prior.batch_calls() == expanded);
  }
  SECTION("precomputed to depth K, single calls past it") {
    for (std::size_t depth : {0u, 1u, 2u, 3u, 5u}) {
      std::uint64_t singles = 0, batches = 0, states = 0;
      lfmcts::PrecomputedPrior prior(BatchPredictor{&batches, &states}, SinglePredictor{&singles},
                                     depth);
      const auto pre = tree_of(prior);
      require_same_tree(plain, pre);
      CHECK(states ==
            lfmcts::PrecomputedPrior<BatchPredictor, SinglePredictor>::state_count(3, depth));
      CHECK(batches == (depth > 0 ? 1u : 0u));
      std::uint64_t deep_expanded = 0;
      for (const auto& n : pre) deep_expanded += n.child_count > 0 && n.depth >= depth;
      CHECK(singles == deep_expanded);
    }
  }
}

TEST_CASE("the precomputed tree has 1 + A + ... + A^(K-1) states: 241 for 15 actions, K = 3",
          "[prior]") {
  using Pre = lfmcts::PrecomputedPrior<BatchPredictor, SinglePredictor>;
  CHECK(Pre::state_count(15, 1) == 1);
  CHECK(Pre::state_count(15, 2) == 16);
  CHECK(Pre::state_count(15, 3) == 241);
  CHECK(Pre::state_count(15, 4) == 3616);
  CHECK_THROWS_WITH(Pre(BatchPredictor{}, SinglePredictor{}, 9),
                    Catch::Matchers::Contains("depth"));
}

TEST_CASE("expansion requests carry the node's path, depth and children", "[prior]") {
  const toy::Corridor corridor;
  struct Checker {
    const toy::Corridor* domain;
    std::uint64_t requests = 0;
    void begin(const toy::Corridor&, const State&) {}
    void priors(const lfmcts::ExpansionRequest<State>& r, std::span<float> out) {
      ++requests;
      REQUIRE(r.path.size() == r.depth);
      State replay{};
      for (const auto a : r.path) replay = domain->step(replay, a);
      REQUIRE(replay == r.state);
      REQUIRE(r.children.size() == 3);
      for (lfmcts::Action a = 0; a < 3; ++a) REQUIRE(r.children[a] == domain->step(r.state, a));
      std::fill(out.begin(), out.end(), 1.0f / 3.0f);
    }
  } checker{&corridor};
  Search<toy::Corridor> search(SearchConfig{.iterations = 500, .expansion_threshold = 1});
  DefaultRng rng(4);
  search.run(corridor, {}, rng, checker);
  CHECK(checker.requests > 10);
}

TEST_CASE("a predictor returning the wrong number of probabilities is an error", "[prior]") {
  Search<toy::Corridor> search(SearchConfig{.iterations = 10});
  DefaultRng rng(1);
  auto wrong = [](const State&) { return std::vector<float>{0.5f, 0.5f}; };
  CHECK_THROWS_WITH(search.run(toy::Corridor{}, {}, rng, lfmcts::CallablePrior(wrong)),
                    Catch::Matchers::Contains("2 probabilities for 3 actions"));
}
