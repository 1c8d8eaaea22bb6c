// Connect Four with the lfmcts core: a two-player zero-sum game (`player`) with legal actions
// (`legal_actions`), on bitboards (examples/connect_four.hpp).
//
// Without options, searches the hand-built puzzles of connect_four.hpp (immediate wins and
// blocks, for either player) and prints each choice. With --fpu-table, measures how often the
// search finds the block in the puzzle "x blocks o's column" over 50 seeds, at small budgets,
// for several selection policies and first-play urgencies: the table of docs/core.md "Tuning".
// With --reuse-match, plays games between a player that reuses its tree and one that does not.
// With --batched, runs many searches at once through lfmcts::Interleaved (docs/core.md,
// "Stepped search and batched evaluations").
//
// Run: connect_four [--iterations N] [--seed N] [--policy uct|puct|alphazero]
//      connect_four --fpu-table [--seeds 50] [--fpu-reduction 0.25]
//      connect_four --reuse-match GAMES [--iterations N]   (tree reuse against none)
//      connect_four --batched N [--iterations N]   (N searches, their prior calls batched)
#include <CLI/CLI.hpp>
#include <cstdio>
#include <functional>
#include <lfmcts/core/core.hpp>
#include <span>
#include <string>
#include <vector>

#include "connect_four.hpp"

namespace {

using connect_four::Game;

/// One search with policy P and the heuristic prior (which UCT ignores); a copy of its result.
template <class P>
lfmcts::SearchResult search_once(const Game::State& s, lfmcts::SearchConfig config, P policy,
                                 std::uint64_t seed) {
  lfmcts::Search<Game, P> search(config, policy);
  lfmcts::DefaultRng rng(seed);
  return search.run(Game{}, s, rng, lfmcts::CallablePrior(connect_four::heuristic_prior));
}

template <class P>
lfmcts::Action decide(const Game::State& s, lfmcts::SearchConfig config, P policy,
                      std::uint64_t seed) {
  return search_once(s, config, policy, seed).action;
}

struct Variant {
  std::string name;
  std::function<lfmcts::Action(const Game::State&, std::uint64_t iterations, std::uint64_t seed)>
      decide;
};

int fpu_table(int seeds, double reduction) {
  using lfmcts::FpuMode;
  using lfmcts::SearchConfig;
  const auto& puzzle = connect_four::puzzles[2];  // x blocks o's column (column 6)
  const Game::State s = connect_four::parse(puzzle.rows);
  const std::string r = std::to_string(reduction).substr(0, 4);
  const std::vector<Variant> variants{
      {"UCT (uniform prior)",
       [](const Game::State& st, std::uint64_t n, std::uint64_t seed) {
         lfmcts::Search<Game, lfmcts::Uct> search(SearchConfig{.iterations = n});
         lfmcts::DefaultRng rng(seed);
         return search.run(Game{}, st, rng).action;
       }},
      {"PUCT v4, c_pb = 1, unvisited first",
       [](const Game::State& st, std::uint64_t n, std::uint64_t seed) {
         return decide(st, SearchConfig{.iterations = n}, lfmcts::PuctVariant4{}, seed);
       }},
      {"PUCT v4, fixed FPU 0",
       [](const Game::State& st, std::uint64_t n, std::uint64_t seed) {
         return decide(st, SearchConfig{.iterations = n, .fpu = lfmcts::Fpu::fixed(0.0)},
                       lfmcts::PuctVariant4{}, seed);
       }},
      {"PUCT v4, relative FPU " + r,
       [reduction](const Game::State& st, std::uint64_t n, std::uint64_t seed) {
         return decide(st, SearchConfig{.iterations = n, .fpu = lfmcts::Fpu::relative(reduction)},
                       lfmcts::PuctVariant4{}, seed);
       }},
      {"AlphaZero PUCT, c = 1.25, unvisited first",
       [](const Game::State& st, std::uint64_t n, std::uint64_t seed) {
         return decide(st, SearchConfig{.iterations = n}, lfmcts::PuctAlphaZero{}, seed);
       }},
      {"AlphaZero PUCT, fixed FPU 0",
       [](const Game::State& st, std::uint64_t n, std::uint64_t seed) {
         return decide(st, SearchConfig{.iterations = n, .fpu = lfmcts::Fpu::fixed(0.0)},
                       lfmcts::PuctAlphaZero{}, seed);
       }},
      {"AlphaZero PUCT, relative FPU " + r,
       [reduction](const Game::State& st, std::uint64_t n, std::uint64_t seed) {
         return decide(st, SearchConfig{.iterations = n, .fpu = lfmcts::Fpu::relative(reduction)},
                       lfmcts::PuctAlphaZero{}, seed);
       }},
  };
  const std::vector<std::uint64_t> budgets{7, 30, 100};
  std::printf("Puzzle \"%s\": the block (column 6) found, of %d seeds\n\n", puzzle.name, seeds);
  std::printf("| policy and first-play urgency |");
  for (const auto n : budgets)
    std::printf(" %llu iterations |", static_cast<unsigned long long>(n));
  std::printf("\n|---|");
  for (std::size_t i = 0; i < budgets.size(); ++i) std::printf("---|");
  std::printf("\n");
  for (const Variant& v : variants) {
    std::printf("| %s |", v.name.c_str());
    for (const auto n : budgets) {
      int found = 0;
      for (int seed = 1; seed <= seeds; ++seed)
        found += ((puzzle.answers >> v.decide(s, n, static_cast<std::uint64_t>(seed))) & 1) != 0;
      std::printf(" %d/%d |", found, seeds);
    }
    std::printf("\n");
  }
  return 0;
}

/// Games between a player that reuses its tree (advance after its move and the opponent's, then
/// resume) and one that searches afresh, both adding `iterations` per move, PUCT variant 4 with
/// the heuristic prior; colours alternate. Prints the reusing player's wins, draws and losses.
int reuse_match(int games, std::uint64_t iterations) {
  using S = lfmcts::Search<Game, lfmcts::PuctVariant4>;
  const Game game;
  const lfmcts::SearchConfig config{.iterations = iterations};
  auto prior = lfmcts::CallablePrior(connect_four::heuristic_prior);
  int wins = 0, draws = 0, losses = 0;
  std::uint64_t kept_visits = 0, reused_decisions = 0, decisions = 0;
  for (int g = 0; g < games; ++g) {
    const int reuser = g % 2;
    S reuse(config), fresh(config);
    bool have_tree = false;
    lfmcts::DefaultRng rng_reuse(lfmcts::derive_seed(static_cast<std::uint64_t>(g), 1));
    lfmcts::DefaultRng rng_fresh(lfmcts::derive_seed(static_cast<std::uint64_t>(g), 2));
    Game::State s;
    while (!game.is_terminal(s)) {
      lfmcts::Action a;
      if (game.player(s) == reuser) {
        ++decisions;
        if (have_tree) {
          ++reused_decisions;
          kept_visits += reuse.nodes()[0].visits;
        }
        a = (have_tree ? reuse.resume(game, rng_reuse, prior)
                       : reuse.run(game, s, rng_reuse, prior))
                .action;
        reuse.advance(a);
        have_tree = true;
      } else {
        a = fresh.run(game, s, rng_fresh, prior).action;
        if (have_tree) {
          try {
            reuse.advance(a);
          } catch (const std::invalid_argument&) {
            have_tree = false;  // the kept root was never expanded: search afresh next time
          }
        }
      }
      s = game.step(s, a);
    }
    if (s.winner == reuser)
      ++wins;
    else if (s.winner < 0)
      ++draws;
    else
      ++losses;
  }
  std::printf(
      "%llu iterations per move, %d games: the reusing player wins %d, draws %d, loses %d; it "
      "reused a tree in %llu of %llu decisions, keeping %.0f visits on average\n",
      static_cast<unsigned long long>(iterations), games, wins, draws, losses,
      static_cast<unsigned long long>(reused_decisions), static_cast<unsigned long long>(decisions),
      reused_decisions ? static_cast<double>(kept_visits) / static_cast<double>(reused_decisions)
                       : 0.0);
  return 0;
}

/// --batched N: N searches (PUCT variant 4, relative first-play urgency, the heuristic prior
/// as a stand-in for a network) from N openings, stepped together by lfmcts::Interleaved with
/// one prior call per round; each checked against its own unbatched run().
int batched(int n, std::uint64_t iterations, std::uint64_t seed) {
  using Searcher = lfmcts::Search<Game, lfmcts::PuctVariant4>;
  const lfmcts::SearchConfig config{.iterations = iterations, .fpu = lfmcts::Fpu::relative(0.1)};
  const Game game;
  // Openings: a few random legal moves from the empty board, one position per search.
  std::vector<Game::State> roots;
  lfmcts::DefaultRng opening_rng(seed);
  for (int i = 0; i < n; ++i) {
    Game::State s;
    for (int m = 0; m < 4 && !game.is_terminal(s); ++m) {
      int column;
      do column = static_cast<int>(lfmcts::uniform_index(opening_rng, connect_four::width));
      while (s.all & connect_four::top_bit(column));
      s = game.step(s, static_cast<lfmcts::Action>(column));
    }
    roots.push_back(s);
  }
  std::vector<Searcher> searches;
  std::vector<lfmcts::DefaultRng> rngs;
  searches.reserve(roots.size());
  rngs.reserve(roots.size());
  lfmcts::Interleaved<Game, lfmcts::PuctVariant4> driver;
  for (std::size_t i = 0; i < roots.size(); ++i) {
    searches.emplace_back(config);
    rngs.emplace_back(seed + i);
    searches[i].start(game, roots[i]);
    driver.add(searches[i], game, rngs[i]);
  }
  // The toy evaluator: the heuristic prior, row by row (an evaluator would run one batch).
  const lfmcts::InterleavedStats& stats = driver.run(
      [](std::span<const lfmcts::ExpansionRequest<Game::State>> requests, std::span<float> out) {
        for (std::size_t r = 0; r < requests.size(); ++r)
          connect_four::heuristic_prior(requests[r].state,
                                        out.subspan(r * connect_four::width, connect_four::width));
      });
  int differ = 0;
  for (std::size_t i = 0; i < roots.size(); ++i) {
    Searcher alone(config);
    lfmcts::DefaultRng rng(seed + i);
    const lfmcts::SearchResult& r =
        alone.run(game, roots[i], rng, lfmcts::CallablePrior(connect_four::heuristic_prior));
    const bool same = r.action == searches[i].result().action &&
                      r.root_value == searches[i].result().root_value &&
                      alone.nodes().size() == searches[i].nodes().size();
    differ += same ? 0 : 1;
  }
  std::printf(
      "%d searches of %llu iterations: %llu rounds, %llu prior calls for %llu expansions "
      "(%.1f per call, widest %zu); %d of %d differ from their unbatched run\n",
      n, static_cast<unsigned long long>(iterations), static_cast<unsigned long long>(stats.rounds),
      static_cast<unsigned long long>(stats.prior_batches),
      static_cast<unsigned long long>(stats.prior_rows),
      static_cast<double>(stats.prior_rows) / static_cast<double>(stats.prior_batches),
      stats.widest_batch, differ, n);
  return differ == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Connect Four puzzles with the lfmcts core (two players, legal actions)"};
  std::uint64_t iterations = 1000;
  std::uint64_t seed = 1;
  std::string policy = "uct";
  bool table = false;
  int seeds = 50;
  double reduction = 0.25;
  app.add_option("--iterations", iterations, "MCTS iterations")->check(CLI::Range(1, 100000000));
  app.add_option("--seed", seed, "random seed");
  app.add_option("--policy", policy, "uct, puct (variant 4) or alphazero")
      ->check(CLI::IsMember({"uct", "puct", "alphazero"}));
  app.add_flag("--fpu-table", table, "measure the first-play urgency table of docs/core.md");
  app.add_option("--seeds", seeds, "seeds per cell of the table")->check(CLI::Range(1, 100000));
  app.add_option("--fpu-reduction", reduction, "the relative FPU reduction of the table")
      ->check(CLI::NonNegativeNumber);
  int match = 0;
  app.add_option("--reuse-match", match,
                 "play this many games, tree reuse against none, at --iterations per move")
      ->check(CLI::Range(1, 100000));
  int batch = 0;
  app.add_option("--batched", batch,
                 "run this many searches interleaved, their prior calls batched "
                 "(lfmcts::Interleaved), and check each against its unbatched run")
      ->check(CLI::Range(1, 100000));
  CLI11_PARSE(app, argc, argv);
  if (batch > 0) return batched(batch, iterations, seed);
  if (table) return fpu_table(seeds, reduction);
  if (match > 0) return reuse_match(match, iterations);

  int wrong = 0;
  for (const auto& puzzle : connect_four::puzzles) {
    const Game::State s = connect_four::parse(puzzle.rows);
    const lfmcts::SearchConfig config{.iterations = iterations};
    const lfmcts::SearchResult r = policy == "uct" ? search_once(s, config, lfmcts::Uct{}, seed)
                                   : policy == "puct"
                                       ? search_once(s, config, lfmcts::PuctVariant4{}, seed)
                                       : search_once(s, config, lfmcts::PuctAlphaZero{}, seed);
    const lfmcts::Action a = r.action;
    const bool right = ((puzzle.answers >> a) & 1) != 0;
    wrong += right ? 0 : 1;
    std::printf("%-40s %c to move: column %u (%s)\n", puzzle.name,
                Game{}.player(s) == 0 ? 'x' : 'o', static_cast<unsigned>(a),
                right ? "right" : "WRONG");
    for (const auto& c : r.children)
      if (c.legal)
        std::printf("    column %u: visits %5u  Q %+.3f  prior %.3f\n",
                    static_cast<unsigned>(c.action), c.visits, c.q, c.prior);
  }
  return wrong == 0 ? 0 : 1;
}
