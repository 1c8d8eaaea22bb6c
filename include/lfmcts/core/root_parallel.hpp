#pragma once
/// @file root_parallel.hpp
/// Root parallelism (Chaslot, Winands & van den Herik 2008): one decision searched by T
/// independent trees on T threads, merged at the root. For a user with one agent and several
/// cores; the highway's thread pool, which spreads vehicles over threads, is another matter.
///
/// RootParallelSearch<D, P, Rng> owns T lfmcts::Search objects. run(domain, root, seed):
///   - tree i searches from `root` with its own engine Rng(root_parallel_seed(seed, i)):
///     tree 0 takes `seed` itself, tree i >= 1 takes derive_seed(seed, i);
///   - tree i runs root_parallel_share(iterations, T, i) iterations: iterations / T each, and
///     one more for the first iterations % T trees (so the trees add up to `iterations`); with a
///     time budget, every tree gets the whole budget (they run at the same time);
///   - max_nodes caps each tree (memory up to T times one tree's);
///   - tree 0 runs on the calling thread, trees 1 .. T-1 on T-1 threads that the search starts
///     at its first run and keeps until it is destroyed (detail::ForkJoinTeam, fork_join.hpp);
///   - the root statistics are merged per action: visits summed, Q = (sum of the trees' value
///     sums) / (sum of their visits), i.e. the visit-weighted mean of the trees' Q; the priors
///     and legal flags are tree 0's (every tree expands the same root). The root action is then
///     chosen from the merged statistics by the configuration's root_action rule, as Search does.
/// Determinism: each tree is a Search of its own, with its own engine, prior provider and leaf
/// evaluator, and the merge runs in tree order after all threads have joined; so for a given
/// seed, thread count, root and configuration (iteration budget) the result is the same bit for
/// bit, whatever the scheduling. With one thread it is Search::run with Rng(seed), bit for bit.
///
/// Sharing between threads: the domain is shared (const&) and used through its const member
/// functions only, so those must be safe to call concurrently (no mutable caches). Each tree
/// gets its own prior provider and leaf evaluator: pass either a provider (evaluator) object,
/// which is copied once per tree on the calling thread (the copies still share whatever they
/// refer to, e.g. a network captured by reference, which must then be safe to call
/// concurrently), or a factory `f(std::size_t tree)` returning one, called once per tree on the
/// calling thread, in tree order, before any thread starts.
///
/// Linking: this header starts std::threads; link Threads::Threads (lfmcts::lfmcts does; the
/// rest of lfmcts::core does not need it).

#include <chrono>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <type_traits>
#include <utility>
#include <vector>

#include "fork_join.hpp"
#include "search.hpp"

namespace lfmcts {

/// The seed of tree `tree` in a root-parallel search with base seed `seed`: `seed` itself for
/// tree 0 (so one thread is a plain Search with that seed), derive_seed(seed, tree) otherwise.
/// It does not depend on the thread count: tree i of a T-thread search has the engine of tree i
/// of any other.
constexpr std::uint64_t root_parallel_seed(std::uint64_t seed, std::size_t tree) noexcept {
  return tree == 0 ? seed : derive_seed(seed, static_cast<std::uint64_t>(tree));
}

/// The iterations of tree `tree` of `trees` for a budget of `iterations`: iterations / trees,
/// plus one for the first iterations % trees trees.
constexpr std::uint64_t root_parallel_share(std::uint64_t iterations, std::size_t trees,
                                            std::size_t tree) noexcept {
  const auto t = static_cast<std::uint64_t>(trees);
  return iterations / t + (static_cast<std::uint64_t>(tree) < iterations % t ? 1 : 0);
}

namespace detail {

/// The prior provider of one tree: a copy of `arg` if it is a provider, else `arg(tree)`.
template <class D, class Arg>
auto tree_prior(Arg& arg, [[maybe_unused]] std::size_t tree) {
  using A = std::remove_cvref_t<Arg>;
  if constexpr (PriorProvider<A, D>) {
    return A(arg);
  } else if constexpr (std::invocable<Arg&, std::size_t>) {
    using R = std::remove_cvref_t<std::invoke_result_t<Arg&, std::size_t>>;
    static_assert(PriorProvider<R, D>,
                  "lfmcts::RootParallelSearch: the prior factory (the fourth argument of run) "
                  "must return a prior provider (`begin(domain, root_state)` and "
                  "`priors(const ExpansionRequest<State>&, std::span<float>)`)");
    return R(arg(tree));
  } else {
    static_assert(PriorProvider<A, D>,
                  "lfmcts::RootParallelSearch: the fourth argument of run must be a prior "
                  "provider (copied once per tree) or a factory `f(std::size_t tree)` returning "
                  "one; wrap a predictor in lfmcts::CallablePrior(f)");
    return UniformPrior{};
  }
}

/// The leaf evaluator of one tree: DomainEvaluation, a copy of `arg` if it is an evaluator,
/// else `arg(tree)`.
template <class State, class Rng, class Arg>
auto tree_evaluator(Arg& arg, [[maybe_unused]] std::size_t tree) {
  using A = std::remove_cvref_t<Arg>;
  if constexpr (std::is_same_v<A, DomainEvaluation> || LeafEvaluator<A, State, Rng>) {
    return A(arg);
  } else if constexpr (std::invocable<Arg&, std::size_t>) {
    using R = std::remove_cvref_t<std::invoke_result_t<Arg&, std::size_t>>;
    static_assert(LeafEvaluator<R, State, Rng>,
                  "lfmcts::RootParallelSearch: the evaluator factory (the fifth argument of run) "
                  "must return a leaf evaluator (`double evaluate(const State&, std::uint32_t "
                  "node, Rng&)`)");
    return R(arg(tree));
  } else {
    static_assert(LeafEvaluator<A, State, Rng>,
                  "lfmcts::RootParallelSearch: the fifth argument of run must be a leaf "
                  "evaluator (`double evaluate(const State&, std::uint32_t node, Rng&)`, copied "
                  "once per tree) or a factory `f(std::size_t tree)` returning one");
    return DomainEvaluation{};
  }
}

}  // namespace detail

/// T independent searches of one decision on T threads, merged at the root (see the file
/// comment for the seeds, the iteration split, the merge and what is shared).
template <class D, class P = Uct, class Rng = DefaultRng>
class RootParallelSearch {
  static_assert(std::is_constructible_v<Rng, std::uint64_t>,
                "lfmcts::RootParallelSearch: the random engine must be constructible from a "
                "std::uint64_t seed (each tree seeds its own engine)");

 public:
  using State = typename D::State;
  using Tree = Search<D, P, Rng>;

  /// Largest thread count accepted.
  static constexpr std::size_t max_threads = 4096;

  /// `parallel.threads` trees, searched on as many threads. Throws std::invalid_argument on a
  /// bad configuration field (as Search does), on threads outside 1 .. max_threads, on an
  /// iteration budget below the thread count (every tree needs an iteration), on a
  /// virtual loss other than 0 (the trees are independent), and on avoid_proven_losses.
  RootParallelSearch(SearchConfig config, ParallelConfig parallel, P policy = {})
      : config_(std::move(config)) {
    config_.validate();
    const std::size_t threads = parallel.threads;
    if (config_.avoid_proven_losses)
      throw std::invalid_argument(
          "lfmcts::RootParallelSearch: SearchConfig.avoid_proven_losses = true: allowed false "
          "(the solver for proven losses is Search's only; the merged choice would not see it)");
    if (threads < 1 || threads > max_threads)
      throw std::invalid_argument(
          "lfmcts::RootParallelSearch: ParallelConfig.threads = " + std::to_string(threads) +
          ": allowed 1 .. " + std::to_string(max_threads));
    if (parallel.virtual_loss != 0.0)
      throw std::invalid_argument(
          "lfmcts::RootParallelSearch: ParallelConfig.virtual_loss = " +
          std::to_string(parallel.virtual_loss) +
          ": allowed 0 (root-parallel trees are independent; virtual loss is "
          "TreeParallelSearch's)");
    if (config_.iterations != 0 && config_.iterations < threads)
      throw std::invalid_argument(
          "lfmcts::RootParallelSearch: SearchConfig.iterations = " +
          std::to_string(config_.iterations) + " with threads = " + std::to_string(threads) +
          ": allowed iterations >= threads (every tree needs one iteration), or 0 with a time "
          "budget");
    trees_.reserve(threads);
    for (std::size_t i = 0; i < threads; ++i) {
      SearchConfig tree_config = config_;
      tree_config.iterations = root_parallel_share(config_.iterations, threads, i);
      trees_.emplace_back(tree_config, policy);
    }
    errors_.resize(threads);
    results_.resize(threads);
    team_ = std::make_unique<detail::ForkJoinTeam>(threads);
  }

  /// Deprecated (one release): the thread count as a positional argument.
  [[deprecated(
      "use RootParallelSearch(config, ParallelConfig{.threads = T}, policy)")]] RootParallelSearch(SearchConfig
                                                                                                       config,
                                                                                                   std::size_t
                                                                                                       threads,
                                                                                                   P policy =
                                                                                                       {})
      : RootParallelSearch(std::move(config), ParallelConfig{.threads = threads},
                           std::move(policy)) {}

  const SearchConfig& config() const noexcept { return config_; }
  std::size_t threads() const noexcept { return trees_.size(); }
  /// Tree i (its config() holds its share of the iterations; nodes() and states() its last
  /// tree), for inspection and tests.
  const Tree& tree(std::size_t i) const { return trees_.at(i); }
  /// Tree i's own result of the last run (std::logic_error if there is none: no run yet, or
  /// tree i threw in the last one).
  const SearchResult& tree_result(std::size_t i) const {
    if (results_.at(i) == nullptr)
      throw std::logic_error("lfmcts::RootParallelSearch::tree_result: tree " + std::to_string(i) +
                             " has no result (no run yet, or its search threw)");
    return *results_[i];
  }

  /// Pre-allocates room for `nodes` nodes in every tree.
  void reserve(std::size_t nodes) {
    for (Tree& t : trees_) t.reserve(nodes);
  }

  /// Searches `root` with every tree, each on its own thread, and returns the merged result
  /// (owned by this object, overwritten by the next run). `prior` and `evaluator` are a prior
  /// provider and a leaf evaluator copied per tree, or factories `f(std::size_t tree)` (see
  /// the file comment). An exception thrown in a tree is rethrown here, once all threads have
  /// joined (the lowest tree's, if several threw), its message prefixed with the tree
  /// ("lfmcts::RootParallelSearch: tree 2 of 3: ..."); a std::invalid_argument, logic_error or
  /// runtime_error (or a type derived from one) is rethrown as that standard type, any other
  /// exception as it was.
  template <class Prior = UniformPrior, class Evaluator = DomainEvaluation>
  const SearchResult& run(const D& domain, const State& root, std::uint64_t seed,
                          Prior&& prior = {}, Evaluator&& evaluator = {}) {
    return search(domain, &root, seed, prior, evaluator);
  }

  /// Tree reuse: every tree keeps its root's child under `action` as its new root, with its
  /// subtree and statistics (Search::advance(action)). Follow with resume(). Throws as
  /// Search::advance does (before the first run, or for an action with no child; every tree
  /// expands the same root, so an action has a child in all of them or in none).
  void advance(Action action) {
    for (Tree& t : trees_) t.advance(action);
  }

  /// Tree reuse: every tree searches on from its current tree (after advance(), its kept
  /// subtree) for its share of the budget, with the engine Rng(root_parallel_seed(seed, i)),
  /// on the same threads as run(); the merged result as run() gives it. Deterministic in the
  /// same way. Throws std::logic_error before the first run.
  template <class Prior = UniformPrior, class Evaluator = DomainEvaluation>
  const SearchResult& resume(const D& domain, std::uint64_t seed, Prior&& prior = {},
                             Evaluator&& evaluator = {}) {
    return search(domain, nullptr, seed, prior, evaluator);
  }

  /// The merged result of the last run.
  const SearchResult& result() const noexcept { return result_; }

 private:
  /// "lfmcts::RootParallelSearch: tree i of n: ", the prefix of an error thrown in tree i.
  std::string tree_label(std::size_t i) const {
    return "lfmcts::RootParallelSearch: tree " + std::to_string(i) + " of " +
           std::to_string(trees_.size()) + ": ";
  }

  /// run() (root given) or resume() (root null): every tree on the team, then the merge.
  template <class Prior, class Evaluator>
  const SearchResult& search(const D& domain, const State* root, std::uint64_t seed, Prior& prior,
                             Evaluator& evaluator) {
    if (root == nullptr && trees_[0].nodes().empty())
      throw std::logic_error("lfmcts::RootParallelSearch::resume: no tree yet (call run())");
    const auto started = std::chrono::steady_clock::now();
    using TreePrior = decltype(detail::tree_prior<D>(prior, 0));
    using TreeEvaluator = decltype(detail::tree_evaluator<State, Rng>(evaluator, 0));
    const std::size_t n = trees_.size();
    // Everything a tree uses is made here, on the calling thread, in tree order.
    std::vector<TreePrior> priors;
    std::vector<TreeEvaluator> evaluators;
    std::vector<Rng> engines;
    priors.reserve(n);
    evaluators.reserve(n);
    engines.reserve(n);
    for (std::size_t i = 0; i < n; ++i) {
      priors.push_back(detail::tree_prior<D>(prior, i));
      evaluators.push_back(detail::tree_evaluator<State, Rng>(evaluator, i));
      engines.emplace_back(root_parallel_seed(seed, i));
      errors_[i] = nullptr;
      results_[i] = nullptr;
    }
    auto work = [&](std::size_t i) {
      try {
        results_[i] = root ? &trees_[i].run(domain, *root, engines[i], priors[i], evaluators[i])
                           : &trees_[i].resume(domain, engines[i], priors[i], evaluators[i]);
      } catch (const std::invalid_argument& e) {
        errors_[i] = std::make_exception_ptr(std::invalid_argument(tree_label(i) + e.what()));
      } catch (const std::logic_error& e) {
        errors_[i] = std::make_exception_ptr(std::logic_error(tree_label(i) + e.what()));
      } catch (const std::runtime_error& e) {
        errors_[i] = std::make_exception_ptr(std::runtime_error(tree_label(i) + e.what()));
      } catch (...) {
        errors_[i] = std::current_exception();
      }
    };
    team_->run(work);  // tree 0 here, trees 1 .. n-1 on the team's threads; joins them all
    for (const std::exception_ptr& e : errors_)
      if (e) std::rethrow_exception(e);
    merge(domain, started);
    return result_;
  }

  void merge(const D& domain, std::chrono::steady_clock::time_point started) {
    const std::size_t actions = action_count_of(domain);
    SearchResult& r = result_;
    const SearchResult& first = *results_[0];
    r.children.assign(first.children.begin(), first.children.end());
    r.visit_distribution.resize(actions);
    value_sums_.assign(actions, 0.0);
    visits_.assign(actions, 0);
    double root_value_sum = 0.0;
    std::uint64_t root_visits = 0;
    r.iterations = 0;
    r.nodes = 0;
    r.max_depth = 0;
    r.stop_reason = StopReason::iterations;
    bool timed_out = false, capped = false;
    for (std::size_t i = 0; i < trees_.size(); ++i) {
      const auto nodes = trees_[i].nodes();
      const NodeStats& root = nodes[0];
      root_value_sum += root.value_sum;
      root_visits += root.visits;
      for (std::uint32_t c = root.first_child; c < root.first_child + root.child_count; ++c) {
        value_sums_[nodes[c].action] += nodes[c].value_sum;
        visits_[nodes[c].action] += nodes[c].visits;
      }
      const SearchResult& tr = *results_[i];
      r.iterations += tr.iterations;
      r.nodes += tr.nodes;
      if (tr.max_depth > r.max_depth) r.max_depth = tr.max_depth;
      timed_out = timed_out || tr.stop_reason == StopReason::time_budget;
      capped = capped || tr.stop_reason == StopReason::node_cap;
    }
    if (capped)
      r.stop_reason = StopReason::node_cap;
    else if (timed_out)
      r.stop_reason = StopReason::time_budget;
    std::uint64_t total = 0;
    for (std::size_t a = 0; a < actions; ++a) {
      ChildStatistics& c = r.children[a];
      c.visits = visits_[a] < 0xFFFFFFFFu ? static_cast<std::uint32_t>(visits_[a]) : 0xFFFFFFFFu;
      c.q = visits_[a] ? value_sums_[a] / static_cast<double>(visits_[a]) : 0.0;
      total += visits_[a];
    }
    for (std::size_t a = 0; a < actions; ++a)
      r.visit_distribution[a] =
          total ? static_cast<float>(static_cast<double>(visits_[a]) / static_cast<double>(total))
                : 0.0f;
    r.root_value = root_visits ? root_value_sum / static_cast<double>(root_visits) : 0.0;
    if constexpr (HasPlayer<D>) r.root_value = -r.root_value;  // for the player to move (Search)
    r.action = choose_root_action(r.children, total, config_.root_action);
    r.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  }

  SearchConfig config_;
  std::vector<Tree> trees_;
  std::vector<std::exception_ptr> errors_;
  std::vector<const SearchResult*> results_;  // tree i's result of the last run
  std::vector<double> value_sums_;            // merge: per action
  std::vector<std::uint64_t> visits_;
  SearchResult result_;
  // Kept between runs: trees 1 .. T-1 run on its threads, started at the first run. Held by
  // pointer, so that moving the search does not move what the threads refer to.
  std::unique_ptr<detail::ForkJoinTeam> team_;
};

}  // namespace lfmcts
