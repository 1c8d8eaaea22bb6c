// Tree reuse: Search::advance(action) keeps the chosen child's subtree as the new root, and
// Search::resume() searches on from it.
#include <catch2/catch.hpp>
#include <lfmcts/core/core.hpp>
#include <vector>

#include "../../examples/connect_four.hpp"
#include "toy_domains.hpp"

using lfmcts::DefaultRng;
using lfmcts::Search;
using lfmcts::SearchConfig;

namespace {

/// The subtree of old node `old_id` equals the new tree below `new_id`, node by node: the same
/// statistics and states, the same shape.
template <class State>
std::size_t require_same_subtree(const std::vector<lfmcts::NodeStats>& old_nodes,
                                 const std::vector<State>& old_states, std::uint32_t old_id,
                                 std::span<const lfmcts::NodeStats> nodes,
                                 std::span<const State> states, std::uint32_t new_id,
                                 std::uint16_t depth_offset) {
  const auto& a = old_nodes[old_id];
  const auto& b = nodes[new_id];
  REQUIRE(a.visits == b.visits);
  REQUIRE(a.value_sum == b.value_sum);
  REQUIRE(a.prior == b.prior);
  REQUIRE(a.action == b.action);
  REQUIRE(a.child_count == b.child_count);
  REQUIRE(a.terminal == b.terminal);
  REQUIRE(a.mover == b.mover);
  REQUIRE(a.depth == b.depth + depth_offset);
  REQUIRE(old_states[old_id] == states[new_id]);
  std::size_t count = 1;
  for (std::uint32_t c = 0; c < a.child_count; ++c) {
    REQUIRE(nodes[b.first_child + c].parent == new_id);
    count += require_same_subtree(old_nodes, old_states, a.first_child + c, nodes, states,
                                  b.first_child + c, depth_offset);
  }
  return count;
}

struct C4State {
  connect_four::Game::State s;
  friend bool operator==(const C4State& x, const C4State& y) {
    return x.s.all == y.s.all && x.s.to_move == y.s.to_move && x.s.moves == y.s.moves &&
           x.s.winner == y.s.winner;
  }
};

}  // namespace

TEST_CASE("reuse: advance keeps exactly the chosen child's subtree", "[search][reuse]") {
  const toy::Corridor corridor{.length = 8, .horizon = 20};
  Search<toy::Corridor> search(SearchConfig{.iterations = 3000, .expansion_threshold = 1});
  DefaultRng rng(2);
  const auto& r = search.run(corridor, {}, rng);
  const std::vector<lfmcts::NodeStats> old_nodes(search.nodes().begin(), search.nodes().end());
  const std::vector<toy::Corridor::State> old_states(search.states().begin(),
                                                     search.states().end());
  const lfmcts::Action a = r.action;
  const std::uint32_t child = old_nodes[0].first_child + a;
  const std::uint32_t child_visits = old_nodes[child].visits;
  search.advance(a);
  const std::size_t kept =
      require_same_subtree(old_nodes, old_states, child, search.nodes(), search.states(), 0, 1);
  CHECK(kept == search.nodes().size());
  CHECK(kept < old_nodes.size());
  CHECK(search.nodes()[0].parent == 0);

  SECTION("resume adds exactly the configured iterations") {
    const auto& next = search.resume(corridor, rng);
    CHECK(next.iterations == 3000);
    CHECK(search.nodes()[0].visits == child_visits + 3000);
    std::uint64_t child_sum = 0;
    for (const auto& c : next.children) child_sum += c.visits;
    // The root's visits are its children's plus those it took as a leaf before its expansion.
    CHECK(child_sum <= search.nodes()[0].visits);
    CHECK(child_sum >= 3000);
    // And the old statistics are still in there: every child has at least its old visits.
    for (std::uint32_t c = 0; c < old_nodes[child].child_count; ++c)
      CHECK(next.children[c].visits >= old_nodes[old_nodes[child].first_child + c].visits);
  }
  SECTION("the same seeds give the same reused search") {
    Search<toy::Corridor> other(SearchConfig{.iterations = 3000, .expansion_threshold = 1});
    DefaultRng r1(2);
    other.run(corridor, {}, r1);
    other.advance(a);
    DefaultRng ra(9), rb(9);
    search.resume(corridor, ra);
    other.resume(corridor, rb);
    REQUIRE(search.nodes().size() == other.nodes().size());
    for (std::size_t i = 0; i < search.nodes().size(); ++i) {
      REQUIRE(search.nodes()[i].visits == other.nodes()[i].visits);
      REQUIRE(search.nodes()[i].value_sum == other.nodes()[i].value_sum);
    }
  }
}

TEST_CASE("reuse: resume without advance continues the same tree", "[search][reuse]") {
  const toy::Corridor corridor;
  Search<toy::Corridor> search(SearchConfig{.iterations = 500});
  DefaultRng rng(4);
  search.run(corridor, {}, rng);
  const auto& r = search.resume(corridor, rng);
  CHECK(r.iterations == 500);
  CHECK(search.nodes()[0].visits == 1000);
}

TEST_CASE("reuse: an unexpanded kept child is expanded by resume", "[search][reuse]") {
  const toy::Bandit bandit{{0.2, 0.8}};
  Search<toy::Bandit> search(SearchConfig{.iterations = 2});
  DefaultRng rng(1);
  search.run(bandit, {}, rng);
  search.advance(1);  // a terminal arm: one node, never expanded
  REQUIRE(search.nodes().size() == 1);
  const auto& r = search.resume(bandit, rng);
  CHECK(r.children.size() == 2);
  CHECK(r.iterations == 2);
}

TEST_CASE("reuse: two players and legal actions", "[search][reuse][two_players][legal]") {
  // x blocks o's row at column 3; then o moves, and its search reuses x's subtree.
  const auto start = connect_four::parse(connect_four::puzzles[3].rows);
  Search<connect_four::Game, lfmcts::PuctVariant4> search(SearchConfig{.iterations = 2000});
  DefaultRng rng(1);
  auto prior = lfmcts::CallablePrior(connect_four::heuristic_prior);
  const auto& r = search.run(connect_four::Game{}, start, rng, prior);
  REQUIRE(r.action == 3);
  std::vector<lfmcts::NodeStats> old_nodes(search.nodes().begin(), search.nodes().end());
  std::vector<C4State> old_states;
  for (const auto& s : search.states()) old_states.push_back({s});
  std::uint32_t child = 0;
  for (std::uint32_t c = 0; c < old_nodes[0].child_count; ++c)
    if (old_nodes[old_nodes[0].first_child + c].action == 3) child = old_nodes[0].first_child + c;
  search.advance(3);
  std::vector<C4State> new_states;
  for (const auto& s : search.states()) new_states.push_back({s});
  require_same_subtree(old_nodes, old_states, child, search.nodes(),
                       std::span<const C4State>(new_states), 0, 1);
  CHECK(search.nodes()[0].mover == 0);  // x moved into the new root; o is to move
  const auto& next = search.resume(connect_four::Game{}, rng, prior);
  CHECK(next.iterations == 2000);
  CHECK(next.children[next.action].legal);
  CHECK(search.nodes()[0].visits == old_nodes[child].visits + 2000);
  // Column 3 now holds two stones; it is still legal, and o's Q values are for o. There is no
  // column 7 (0 .. 6): no child under that action.
  CHECK_THROWS_AS(search.advance(7), std::invalid_argument);
}

TEST_CASE("reuse: misuse is an error", "[search][reuse]") {
  Search<toy::Corridor> search(SearchConfig{.iterations = 10});
  DefaultRng rng(1);
  CHECK_THROWS_AS(search.advance(0), std::logic_error);
  CHECK_THROWS_AS(search.resume(toy::Corridor{}, rng), std::logic_error);
  search.run(toy::Corridor{}, {}, rng);
  CHECK_THROWS_WITH(search.advance(5), Catch::Matchers::Contains("no child under action 5"));
}

TEST_CASE("reuse: advance with a new observation derives the kept states again",
          "[search][reuse][observed]") {
  const toy::Corridor before{.length = 8, .horizon = 20};
  Search<toy::Corridor> search(SearchConfig{.iterations = 3000, .expansion_threshold = 1});
  DefaultRng rng(3);
  const auto& r = search.run(before, {}, rng);
  const std::vector<lfmcts::NodeStats> old_nodes(search.nodes().begin(), search.nodes().end());
  const std::vector<toy::Corridor::State> old_states(search.states().begin(),
                                                     search.states().end());
  const lfmcts::Action a = r.action;
  const std::uint32_t child = old_nodes[0].first_child + a;

  SECTION("the predicted observation and the same model keep the tree as advance(action) does") {
    Search<toy::Corridor> plain(SearchConfig{.iterations = 3000, .expansion_threshold = 1});
    DefaultRng plain_rng(3);
    plain.run(before, {}, plain_rng);
    plain.advance(a);
    search.advance(before, a, old_states[child]);
    REQUIRE(search.nodes().size() == plain.nodes().size());
    for (std::size_t i = 0; i < plain.nodes().size(); ++i) {
      CHECK(search.states()[i] == plain.states()[i]);
      CHECK(search.nodes()[i].visits == plain.nodes()[i].visits);
      CHECK(search.nodes()[i].value_sum == plain.nodes()[i].value_sum);
      CHECK(search.nodes()[i].terminal == plain.nodes()[i].terminal);
    }
  }

  SECTION("another observation and model: states stepped from it, statistics kept") {
    // The ego turns out one cell further right than predicted, and the corridor is shorter.
    const toy::Corridor after{.length = 5, .horizon = 20};
    toy::Corridor::State observed = old_states[child];
    observed.position += 1;
    search.advance(after, a, observed);
    // Compared node by node with advance(action) alone, following the same action paths.
    Search<toy::Corridor> plain(SearchConfig{.iterations = 3000, .expansion_threshold = 1});
    DefaultRng plain_rng(3);
    plain.run(before, {}, plain_rng);
    plain.advance(a);
    const auto nodes = search.nodes();
    const auto states = search.states();
    const auto old = plain.nodes();
    CHECK(states[0] == observed);
    std::size_t reached = 0, changed = 0, cut = 0;
    std::vector<std::pair<std::uint32_t, std::uint32_t>> todo{{0, 0}};  // (new id, plain id)
    while (!todo.empty()) {
      const auto [n, o] = todo.back();
      todo.pop_back();
      ++reached;
      CHECK(nodes[n].visits == old[o].visits);
      CHECK(nodes[n].value_sum == old[o].value_sum);
      CHECK(nodes[n].action == old[o].action);
      if (n != 0) {
        const auto expected = after.step(states[nodes[n].parent], nodes[n].action);
        CHECK(states[n] == expected);
        CHECK(nodes[n].terminal == (after.is_terminal(expected) ? 1 : 0));
        changed += states[n] == plain.states()[o] ? 0 : 1;
      }
      if (n != 0 && nodes[n].terminal) {
        CHECK(nodes[n].child_count == 0);  // a terminal node keeps no children
        cut += old[o].child_count != 0 ? 1 : 0;
        continue;
      }
      REQUIRE(nodes[n].child_count == old[o].child_count);
      for (std::uint32_t c = 0; c < nodes[n].child_count; ++c) {
        CHECK(nodes[nodes[n].first_child + c].parent == n);
        todo.push_back({nodes[n].first_child + c, old[o].first_child + c});
      }
    }
    CHECK(reached == nodes.size());  // every kept node is on a path from the root
    CHECK(changed > 0);
    CHECK(cut > 0);  // the shorter corridor ends earlier: some subtrees were dropped
    CHECK(nodes.size() < old.size());
    std::vector<std::uint32_t> kept_visits;
    for (std::uint32_t c = 0; c < nodes[0].child_count; ++c)
      kept_visits.push_back(nodes[nodes[0].first_child + c].visits);
    const auto& next = search.resume(after, rng);
    CHECK(next.iterations == 3000);
    CHECK(search.nodes()[0].visits == old_nodes[child].visits + 3000);
    // No search goes on below a terminal node.
    for (std::size_t i = 1; i < search.nodes().size(); ++i)
      if (search.nodes()[i].terminal) CHECK(search.nodes()[i].child_count == 0);
    // The old statistics are kept and added to, not replaced: with this seed they even hold
    // the search on the old model's choice (stay) where a fresh search goes right. That is
    // why lanefree::Planner reuses a tree only when the observation matches the prediction.
    const auto grown = search.nodes();  // the pool may have moved: nodes is stale now
    for (std::uint32_t c = 0; c < kept_visits.size(); ++c)
      CHECK(next.children[grown[grown[0].first_child + c].action].visits >= kept_visits[c]);
  }
}

TEST_CASE("reuse: advance into a legal child that was never expanded starts a fresh root there",
          "[search][reuse][two_players][legal]") {
  // A newcomer's game loop: the search plays x, then advances by x's move and by o's reply.
  // With few iterations x's child is a leaf, so o's reply has no node yet: the tree restarts
  // at the state both moves (here three, chained) lead to.
  const connect_four::Game game;
  const auto start = connect_four::parse(connect_four::puzzles[3].rows);
  Search<connect_four::Game> search(SearchConfig{.iterations = 7});
  DefaultRng rng(1);
  search.run(game, start, rng);
  search.advance(3);
  REQUIRE(search.nodes()[0].child_count == 0);  // x's move: a leaf after 7 iterations
  search.advance(4);                            // o's reply: legal, never expanded
  search.advance(2);                            // and x's next move
  REQUIRE(search.nodes().size() == 1);
  const auto& r = search.resume(game, rng);
  const auto expected = game.step(game.step(game.step(start, 3), 4), 2);
  CHECK(search.states()[0].all == expected.all);
  CHECK(search.states()[0].to_move == expected.to_move);
  CHECK(search.states()[0].moves == expected.moves);
  CHECK(r.iterations == 7);
  CHECK(search.nodes()[0].visits == 7);
  // x moved last into the new root (the opponent of o, who is to move there).
  CHECK(search.nodes()[0].mover == (game.player(expected) == 0 ? 1 : 0));
  // Out of range into an unexpanded node: refused when resume() steps it, naming the range.
  search.advance(r.action);
  REQUIRE(search.nodes()[0].child_count == 0);  // 7 iterations: one visit per column, no expansion
  search.advance(9);
  CHECK_THROWS_WITH(search.resume(game, rng),
                    Catch::Matchers::Contains("advance(9) into an unexpanded node") &&
                        Catch::Matchers::Contains("allowed 0 .. 6"));
  // An expanded root still refuses an action it has no child for.
  search.run(game, start, rng);
  CHECK_THROWS_WITH(search.advance(9), Catch::Matchers::Contains("no child under action 9"));
}
