// Legal actions (the optional domain member legal_actions) and two-player zero-sum games (the
// optional member player), on toy domains and on the Connect Four example.
#include <catch2/catch.hpp>
#include <lfmcts/core/core.hpp>
#include <lfmcts/core/root_parallel.hpp>
#include <lfmcts/core/tree_parallel.hpp>
#include <numeric>
#include <span>
#include <vector>

#include "../../examples/connect_four.hpp"
#include "toy_domains.hpp"

using lfmcts::DefaultRng;
using lfmcts::Search;
using lfmcts::SearchConfig;

namespace {

/// The bandit of toy_domains.hpp, two levels deep, where some arms are illegal: `illegal_root`
/// at the root, `illegal_below` below it.
struct MaskedBandit {
  struct State {
    int arm = -1;
    int depth = 0;
  };
  std::vector<double> means;
  std::vector<bool> illegal_root;
  std::vector<bool> illegal_below;
  std::size_t action_count() const { return means.size(); }
  void legal_actions(const State& s, std::span<bool> legal) const {
    const auto& illegal = s.depth == 0 ? illegal_root : illegal_below;
    for (std::size_t a = 0; a < legal.size(); ++a)
      if (illegal[a]) legal[a] = false;
  }
  State step(const State& s, lfmcts::Action a) const {
    return {s.depth == 0 ? static_cast<int>(a) : s.arm, s.depth + 1};
  }
  bool is_terminal(const State& s) const { return s.depth >= 3; }
  double evaluate(const State& s, DefaultRng& rng) const {
    if (s.arm < 0) return 0.0;
    return lfmcts::uniform_real01(rng) < means[static_cast<std::size_t>(s.arm)] ? 1.0 : 0.0;
  }
};

const MaskedBandit masked{{0.2, 0.9, 0.5, 0.4},
                          {false, true, false, false},   // the best arm is illegal at the root
                          {false, false, true, false}};  // and arm 2 below it

auto skewed_prior() {
  return lfmcts::CallablePrior([](const MaskedBandit::State&) {
    return std::vector<float>{0.1f, 0.6f, 0.2f, 0.1f};
  });
}

/// The actions that domain.legal_actions allows in `s`.
template <class D>
std::vector<bool> legal_of(const D& d, const typename D::State& s) {
  std::unique_ptr<bool[]> mask(new bool[lfmcts::action_count_of(d)]);
  std::fill_n(mask.get(), lfmcts::action_count_of(d), true);
  d.legal_actions(s, std::span<bool>(mask.get(), lfmcts::action_count_of(d)));
  return std::vector<bool>(mask.get(), mask.get() + lfmcts::action_count_of(d));
}

/// No node of the last tree is the successor under an action that was illegal in its parent.
template <class S, class D>
void require_legal_tree(const S& search, const D& domain) {
  const auto nodes = search.nodes();
  const auto states = search.states();
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    if (nodes[i].child_count == 0) continue;
    const std::vector<bool> legal = legal_of(domain, states[i]);
    const auto n_legal = static_cast<std::size_t>(std::count(legal.begin(), legal.end(), true));
    REQUIRE(nodes[i].child_count == n_legal);
    float prior_sum = 0.0f;
    for (std::uint32_t c = 0; c < nodes[i].child_count; ++c) {
      const auto& child = nodes[nodes[i].first_child + c];
      REQUIRE(legal[child.action]);
      prior_sum += child.prior;
    }
    REQUIRE(prior_sum == Approx(1.0f).epsilon(1e-5));
  }
}

}  // namespace

TEMPLATE_TEST_CASE("legal actions: an illegal best arm is never created, selected or returned",
                   "[search][legal]", lfmcts::Uct, lfmcts::PuctVariant4, lfmcts::PuctAlphaZero) {
  std::vector<SearchConfig> configs{
      SearchConfig{.iterations = 2000},
      SearchConfig{.iterations = 2000, .expansion_threshold = 0, .fpu = lfmcts::Fpu::fixed(0.5)}};
  // Relative FPU needs a prior term to try a second child (with Uct's score, a node's one
  // visited child always beats the parent's Q minus a reduction): PUCT policies only.
  if constexpr (!std::is_same_v<TestType, lfmcts::Uct>)
    configs.push_back(SearchConfig{.iterations = 2000,
                                   .root_action = lfmcts::RootActionRule::max_q,
                                   .fpu = lfmcts::Fpu::relative(0.2)});
  for (const SearchConfig& config : configs) {
    for (std::uint64_t seed = 1; seed <= 10; ++seed) {
      Search<MaskedBandit, TestType> search(config);
      DefaultRng rng(seed);
      const auto& r = search.run(masked, {}, rng, skewed_prior());
      INFO("seed " << seed);
      CHECK(r.action == 2);  // the best legal arm
      REQUIRE(r.children.size() == 4);
      CHECK_FALSE(r.children[1].legal);
      CHECK(r.children[1].visits == 0);
      CHECK(r.children[1].prior == 0.0f);
      CHECK(r.visit_distribution[1] == 0.0f);
      for (lfmcts::Action a : {0, 2, 3}) CHECK(r.children[a].legal);
      // The prior mass is renormalised over the legal arms: 0.1, 0.2, 0.1 over 0.4.
      CHECK(r.children[0].prior == Approx(0.25f));
      CHECK(r.children[2].prior == Approx(0.5f));
      CHECK(r.children[3].prior == Approx(0.25f));
      CHECK(r.nodes == 1 + 3 + (r.nodes - 4));  // the root has 3 children
      CHECK(search.nodes()[0].child_count == 3);
      require_legal_tree(search, masked);
    }
  }
}

TEST_CASE("legal actions: a prior with no mass on the legal actions becomes uniform over them",
          "[search][legal]") {
  Search<MaskedBandit, lfmcts::PuctVariant4> search(SearchConfig{.iterations = 10});
  DefaultRng rng(1);
  const auto& r = search.run(masked, {}, rng, lfmcts::CallablePrior([](const auto&) {
                               return std::vector<float>{0.0f, 1.0f, 0.0f, 0.0f};
                             }));
  for (lfmcts::Action a : {0, 2, 3}) CHECK(r.children[a].prior == Approx(1.0f / 3.0f));
  CHECK(r.children[1].prior == 0.0f);
}

TEST_CASE("legal actions: providers learn the legal actions - batched and callable agree",
          "[search][legal][prior]") {
  using State = connect_four::Game::State;
  const State start = connect_four::parse(connect_four::puzzles[2].rows);
  struct Checker {
    std::uint64_t requests = 0;
    void begin(const connect_four::Game&, const State&) {}
    void priors(const lfmcts::ExpansionRequest<State>& r, std::span<float> out) {
      ++requests;
      const std::vector<bool> legal = legal_of(connect_four::Game{}, r.state);
      REQUIRE(r.legal.size() == r.children.size());
      std::size_t i = 0;
      for (lfmcts::Action a = 0; a < 7; ++a)
        if (legal[a]) {
          REQUIRE(r.legal[i] == a);
          REQUIRE(r.children[i].all == connect_four::Game{}.step(r.state, a).all);
          ++i;
        }
      REQUIRE(i == r.legal.size());
      connect_four::heuristic_prior(r.state, out);
    }
  } checker;
  auto tree = [&](auto&& prior) {
    Search<connect_four::Game, lfmcts::PuctVariant4> search(
        SearchConfig{.iterations = 3000, .expansion_threshold = 1});
    DefaultRng rng(5);
    search.run(connect_four::Game{}, start, rng, prior);
    require_legal_tree(search, connect_four::Game{});
    return std::vector<lfmcts::NodeStats>(search.nodes().begin(), search.nodes().end());
  };
  const auto checked = tree(checker);
  CHECK(checker.requests > 100);
  const auto plain = tree(lfmcts::CallablePrior(connect_four::heuristic_prior));
  lfmcts::BatchedChildPrior batched(
      [](std::span<const State> states, std::span<float> rows) {
        for (std::size_t i = 0; i < states.size(); ++i)
          connect_four::heuristic_prior(states[i], rows.subspan(7 * i, 7));
      },
      connect_four::heuristic_prior);
  const auto by_batch = tree(batched);
  REQUIRE(plain.size() == checked.size());
  REQUIRE(plain.size() == by_batch.size());
  for (std::size_t i = 0; i < plain.size(); ++i) {
    REQUIRE(plain[i].visits == by_batch[i].visits);
    REQUIRE(plain[i].value_sum == by_batch[i].value_sum);
    REQUIRE(plain[i].prior == by_batch[i].prior);
    REQUIRE(plain[i].visits == checked[i].visits);
  }
}

TEST_CASE("legal actions: a non-terminal state with none is an error", "[search][legal]") {
  MaskedBandit none = masked;
  none.illegal_root = {true, true, true, true};
  Search<MaskedBandit> search(SearchConfig{.iterations = 10});
  DefaultRng rng(1);
  CHECK_THROWS_WITH(search.run(none, {}, rng), Catch::Matchers::Contains("marks no action legal"));
}

TEMPLATE_TEST_CASE("two players: Connect Four takes immediate wins and blocks immediate losses",
                   "[search][two_players]", lfmcts::Uct, lfmcts::PuctVariant4,
                   lfmcts::PuctAlphaZero) {
  for (const auto& puzzle : connect_four::puzzles) {
    const auto start = connect_four::parse(puzzle.rows);
    for (std::uint64_t seed = 1; seed <= 20; ++seed) {
      Search<connect_four::Game, TestType> search(SearchConfig{.iterations = 1000});
      DefaultRng rng(seed);
      const auto& r = search.run(connect_four::Game{}, start, rng,
                                 lfmcts::CallablePrior(connect_four::heuristic_prior));
      INFO(puzzle.name << ", seed " << seed << ": column " << r.action);
      CHECK(((puzzle.answers >> r.action) & 1) != 0);
      // Q is from the view of the player to move at the root: a winning column is worth 1.
      for (lfmcts::Action a = 0; a < 7; ++a)
        if (((puzzle.answers >> a) & 1) &&
            std::string(puzzle.name).find("wins") != std::string::npos && r.children[a].visits > 0)
          CHECK(r.children[a].q == 1.0);
    }
  }
}

TEST_CASE("two players: values are kept from the view of the player who moved",
          "[search][two_players]") {
  // Every node's value is for the player who moved into it, so along any path the winner's
  // nodes hold +1 on a terminal win and the loser's -1.
  const auto start = connect_four::parse(connect_four::puzzles[0].rows);  // x wins at 1 or 5
  Search<connect_four::Game> search(SearchConfig{.iterations = 2000, .expansion_threshold = 0});
  DefaultRng rng(3);
  search.run(connect_four::Game{}, start, rng);
  const auto nodes = search.nodes();
  const auto states = search.states();
  std::size_t terminal_wins = 0;
  for (std::size_t i = 1; i < nodes.size(); ++i) {
    if (!nodes[i].terminal || nodes[i].visits == 0 || states[i].winner < 0) continue;
    ++terminal_wins;
    // The winner is the player who moved into the terminal node.
    CHECK(nodes[i].mover == states[i].winner);
    CHECK(nodes[i].value_sum == static_cast<double>(nodes[i].visits));
    // Its parent was moved into by the other player, who lost there.
    const auto& parent = nodes[nodes[i].parent];
    CHECK(parent.mover != nodes[i].mover);
  }
  CHECK(terminal_wins > 0);
  // The root counts as moved into by the player not to move (o here).
  CHECK(nodes[0].mover == 1);
}

TEST_CASE("two players: root_value is for the player to move at the root, as the children's q",
          "[search][two_players]") {
  // x to move and wins at once (columns 1 or 5): the search's value of the root is x's, near
  // +1, with the sign of the winning child's q, and exactly minus the root's stored sum (kept
  // for o, who moved into it). The same in the tree- and root-parallel searches.
  const auto start = connect_four::parse(connect_four::puzzles[0].rows);
  Search<connect_four::Game> search(SearchConfig{.iterations = 2000});
  DefaultRng rng(5);
  const auto& r = search.run(connect_four::Game{}, start, rng);
  REQUIRE((r.action == 1 || r.action == 5));
  CHECK(r.children[r.action].q == 1.0);
  CHECK(r.root_value > 0.5);
  CHECK(r.root_value == -search.nodes()[0].value_sum / search.nodes()[0].visits);
  lfmcts::TreeParallelSearch<connect_four::Game> tree(SearchConfig{.iterations = 2000},
                                                      {.threads = 2});
  CHECK(tree.run(connect_four::Game{}, start, 5).root_value > 0.5);
  lfmcts::RootParallelSearch<connect_four::Game> roots(SearchConfig{.iterations = 2000},
                                                       {.threads = 2});
  CHECK(roots.run(connect_four::Game{}, start, 5).root_value > 0.5);
}

namespace {
struct BadPlayer {
  struct State {
    int depth = 0;
  };
  static constexpr std::size_t action_count = 2;
  int player(const State&) const { return 2; }
  State step(const State& s, lfmcts::Action) const { return {s.depth + 1}; }
  bool is_terminal(const State& s) const { return s.depth >= 2; }
  double evaluate(const State&, DefaultRng&) const { return 0.0; }
};
}  // namespace

TEST_CASE("two players: player() outside {0, 1} is an error", "[search][two_players]") {
  Search<BadPlayer> search(SearchConfig{.iterations = 10});
  DefaultRng rng(1);
  CHECK_THROWS_WITH(search.run(BadPlayer{}, {}, rng),
                    Catch::Matchers::Contains("player() returned 2"));
}
