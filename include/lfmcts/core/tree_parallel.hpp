#pragma once
/// @file tree_parallel.hpp
/// Tree parallelism with virtual loss (as lc0 and KataGo do): one tree, T threads, one
/// decision. Not deterministic: which thread takes which iteration depends on scheduling, so
/// the tree differs from run to run even for the same seed (use RootParallelSearch for
/// reproducible parallel searches). What holds anyway: the root takes exactly the iteration
/// budget's visits (with an iteration budget and no node cap), no virtual loss is left in the
/// tree, and each node's visits are its children's plus the visits it took as a leaf.
///
/// One iteration of a thread, on the shared tree:
///   1. Selection as in Search (same policies, same FPU modes), on the nodes' current
///      statistics, which include the other threads' in-flight visits: every node on the path
///      takes a virtual loss on the way down (one visit and `virtual_loss` added to its value
///      sum, from the view of the player who moved into it), so that other threads prefer
///      other paths until this one is backed up.
///   2. Expansion under one mutex (the node pool, the prior provider, legal_actions): a leaf
///      that had `expansion_threshold` visits before this one is expanded by the first thread
///      that claims it; a thread that finds it claimed by another evaluates it as a leaf.
///      Children are published to the other threads with release/acquire on the child count.
///   3. Simulation outside any lock: domain.evaluate or the thread's own leaf evaluator, with
///      the thread's own engine.
///   4. Backpropagation: each node on the path takes the reward minus the virtual loss (its
///      visit was counted on the way down), by atomic additions.
/// Statistics are atomics (relaxed: a selection may see another thread's update late, which
/// only changes which child it picks); the structure (child lists, states, priors) is written
/// under the mutex before it is published and never changes afterwards.
///
/// Sharing: the domain is shared and used through const members (which must be safe to call
/// concurrently, and step/legal_actions/is_terminal are called under the mutex); one prior
/// provider serves all threads, always under the mutex; leaf evaluators are per thread (an
/// object copied per thread, or a factory `f(std::size_t thread)`, as for RootParallelSearch).
/// Thread i's engine is Rng(root_parallel_seed(seed, i)).
///
/// Limits: normalize_q is not offered (its value range would be shared state on every
/// backup); the node pool is allocated for the whole budget at the start of a run
/// (min(max_nodes, 1 + (iterations + threads) * actions) nodes; max_nodes with a time budget
/// only); no tree reuse. Link Threads::Threads.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <limits>
#include <memory>
#include <mutex>
#include <span>
#include <stdexcept>
#include <string>
#include <thread>
#include <type_traits>
#include <utility>
#include <vector>

#include "fork_join.hpp"
#include "root_parallel.hpp"
#include "search.hpp"

namespace lfmcts {

/// T threads searching one tree with virtual loss (see the file comment).
template <class D, class P = Uct, class Rng = DefaultRng>
class TreeParallelSearch {
  static constexpr bool domain_checked_ = check_domain<D, Rng>();
  static_assert(!domain_checked_ || SelectionPolicy<P>,
                "lfmcts: the selection policy must have `double score(const SelectionStats&) "
                "const` and `double unvisited_score(double, const SelectionStats&) const`");
  static_assert(!domain_checked_ || !HasStochasticStep<D, Rng>,
                "lfmcts::TreeParallelSearch searches deterministic domains (closed loop); for a "
                "stochastic step(state, action, rng) use Search or RootParallelSearch, which run "
                "open-loop");
  static_assert(std::is_constructible_v<Rng, std::uint64_t>,
                "lfmcts::TreeParallelSearch: the random engine must be constructible from a "
                "std::uint64_t seed (each thread seeds its own engine)");

 public:
  using State = typename D::State;
  static constexpr std::size_t max_threads = 4096;

  /// Throws std::invalid_argument on a bad configuration field (as Search does), on
  /// parallel.threads outside 1 .. max_threads, on an iteration budget below the thread count,
  /// on normalize_q, on avoid_proven_losses, and on a virtual loss that is not finite.
  TreeParallelSearch(SearchConfig config, ParallelConfig parallel, P policy = {})
      : config_(std::move(config)),
        policy_(std::move(policy)),
        threads_(parallel.threads),
        virtual_loss_(parallel.virtual_loss) {
    config_.validate();
    validate_policy(policy_);
    fpu_ = config_.effective_fpu();
    const std::string who = "lfmcts::TreeParallelSearch: ";
    if (config_.avoid_proven_losses)
      throw std::invalid_argument(who +
                                  "SearchConfig.avoid_proven_losses = true: allowed false "
                                  "(the solver for proven losses is Search's only)");
    if (threads_ < 1 || threads_ > max_threads)
      throw std::invalid_argument(who + "ParallelConfig.threads = " + std::to_string(threads_) +
                                  ": allowed 1 .. " + std::to_string(max_threads));
    if (config_.iterations != 0 && config_.iterations < threads_)
      throw std::invalid_argument(
          who + "SearchConfig.iterations = " + std::to_string(config_.iterations) +
          " with threads = " + std::to_string(threads_) +
          ": allowed iterations >= threads, or 0 with a time budget");
    if (config_.normalize_q)
      throw std::invalid_argument(who +
                                  "SearchConfig.normalize_q = true: allowed false (not offered "
                                  "by the tree-parallel search)");
    if (!std::isfinite(virtual_loss_))
      throw std::invalid_argument(who +
                                  "ParallelConfig.virtual_loss = " + std::to_string(virtual_loss_) +
                                  ": allowed a finite reward (the domain's worst, e.g. 0 for "
                                  "rewards in [0, 1], -1 for a game of [-1, 1])");
  }

  /// Deprecated (one release): the settings as positional arguments.
  [[deprecated(
      "use TreeParallelSearch(config, ParallelConfig{.threads = T, .virtual_loss = v}, "
      "policy)")]] TreeParallelSearch(SearchConfig config, std::size_t threads,
                                      double virtual_loss = 0.0, P policy = {})
      : TreeParallelSearch(std::move(config),
                           ParallelConfig{.threads = threads, .virtual_loss = virtual_loss},
                           std::move(policy)) {}

  const SearchConfig& config() const noexcept { return config_; }
  std::size_t threads() const noexcept { return threads_; }
  double virtual_loss() const noexcept { return virtual_loss_; }
  ParallelConfig parallel() const noexcept {
    return {.threads = threads_, .virtual_loss = virtual_loss_};
  }

  /// Searches `root` with all threads on one tree and returns the result (owned by this
  /// object, overwritten by the next run). `prior` is one provider for all threads (called
  /// under the mutex); `evaluator` a leaf evaluator copied per thread or a factory
  /// `f(std::size_t thread)`. An exception in a thread stops the others and is rethrown here
  /// once all have joined.
  template <class Prior = UniformPrior, class Evaluator = DomainEvaluation>
  const SearchResult& run(const D& domain, const State& root, std::uint64_t seed,
                          Prior&& prior = {}, Evaluator&& evaluator = {}) {
    if constexpr (!domain_checked_) {
      return result_;
    } else {
      static_assert(PriorProvider<std::remove_cvref_t<Prior>, D>,
                    "lfmcts::TreeParallelSearch: the fourth argument of run must be a prior "
                    "provider (one, shared under the mutex); wrap a predictor in "
                    "lfmcts::CallablePrior(f)");
      return run_checked(domain, root, seed, prior, evaluator);
    }
  }

  /// A copy of the last tree's node statistics (node 0 is the root), for inspection and tests.
  std::vector<NodeStats> nodes() const {
    std::vector<NodeStats> out(size_);
    for (std::size_t i = 0; i < size_; ++i) out[i] = snapshot(static_cast<std::uint32_t>(i));
    return out;
  }

 private:
  struct Node {
    std::atomic<double> value_sum{0.0};
    std::atomic<std::uint32_t> visits{0};
    std::atomic<std::uint16_t> child_count{0};  ///< published (release) after the children
    std::atomic<std::uint8_t> claimed{0};       ///< a thread is expanding it, or has
    std::uint32_t first_child = 0;
    std::uint32_t parent = 0;
    float prior = 0.0f;
    Action action = 0;
    std::uint16_t depth = 0;
    std::uint8_t terminal = 0;
    std::uint8_t mover = 0;
  };

  NodeStats snapshot(std::uint32_t i) const {
    const Node& n = nodes_[i];
    NodeStats s;
    s.value_sum = n.value_sum.load(std::memory_order_relaxed);
    s.visits = n.visits.load(std::memory_order_relaxed);
    s.child_count = n.child_count.load(std::memory_order_acquire);
    s.first_child = n.first_child;
    s.parent = n.parent;
    s.prior = n.prior;
    s.action = n.action;
    s.depth = n.depth;
    s.terminal = n.terminal;
    s.mover = n.mover;
    return s;
  }

  template <class Prior, class Evaluator>
  const SearchResult& run_checked(const D& domain, const State& root, std::uint64_t seed,
                                  Prior& prior, Evaluator& evaluator) {
    const auto started = std::chrono::steady_clock::now();
    const std::size_t actions = action_count_of(domain);
    if (actions == 0 || actions > 0xFFFF)
      throw std::invalid_argument("lfmcts::TreeParallelSearch: the domain's action count is " +
                                  std::to_string(actions) + "; allowed 1 .. 65535");
    if (config_.max_nodes < 1 + actions)
      throw std::invalid_argument("SearchConfig.max_nodes = " + std::to_string(config_.max_nodes) +
                                  ": allowed >= 1 + action count (" + std::to_string(1 + actions) +
                                  ") so that the root can be expanded");
    // Each iteration expands at most one node; in-flight iterations may each claim one more.
    std::size_t capacity = config_.max_nodes;
    if (config_.iterations != 0) {
      const double bound = 1.0 + static_cast<double>(config_.iterations + threads_ + 1) *
                                     static_cast<double>(actions);
      if (bound < static_cast<double>(capacity)) capacity = static_cast<std::size_t>(bound);
    }
    if (capacity > capacity_) {
      nodes_ = std::make_unique<Node[]>(capacity);
      capacity_ = capacity;
    } else {
      for (std::size_t i = 0; i < size_; ++i) reset(nodes_[i]);
    }
    states_.clear();
    states_.reserve(capacity);
    states_data_ = states_.data();  // no reallocation during the run: capacity is reserved
    run_capacity_ = capacity;
    size_ = 0;
    max_depth_ = 0;
    scratch_priors_.resize(actions);
    if constexpr (HasLegalActions<D>)
      if (mask_capacity_ < actions) {
        legal_mask_ = std::make_unique<bool[]>(actions);
        mask_capacity_ = actions;
      }
    legal_actions_.clear();
    legal_actions_.reserve(actions);

    using ThreadEvaluator = decltype(detail::tree_evaluator<State, Rng>(evaluator, 0));
    std::vector<ThreadEvaluator> evaluators;
    std::vector<Rng> engines;
    evaluators.reserve(threads_);
    engines.reserve(threads_);
    for (std::size_t i = 0; i < threads_; ++i) {
      evaluators.push_back(detail::tree_evaluator<State, Rng>(evaluator, i));
      engines.emplace_back(root_parallel_seed(seed, i));
    }
    errors_.assign(threads_, nullptr);

    // The root, on this thread before any other starts.
    states_.push_back(root);
    size_ = 1;
    Node& r = nodes_[0];
    r.terminal = domain.is_terminal(root) ? 1 : 0;
    if constexpr (HasPlayer<D>) r.mover = detail::checked_player(domain, root, 0) == 0 ? 1 : 0;
    prior.begin(domain, root);
    std::vector<Action> root_path;
    r.claimed.store(1, std::memory_order_relaxed);
    expand(domain, 0, actions, prior, root_path);

    claimed_.store(0, std::memory_order_relaxed);
    completed_.store(0, std::memory_order_relaxed);
    stop_.store(0, std::memory_order_relaxed);
    const std::uint64_t limit =
        config_.iterations == 0 ? std::numeric_limits<std::uint64_t>::max() : config_.iterations;
    const bool timed = config_.time_budget_s > 0.0;
    const auto deadline = started + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                        std::chrono::duration<double>(config_.time_budget_s));
    auto work = [&](std::size_t i) {
      try {
        worker(domain, actions, prior, evaluators[i], engines[i], limit, timed, deadline);
      } catch (...) {
        errors_[i] = std::current_exception();
        stop_.store(stop_error, std::memory_order_relaxed);
      }
    };
    team_->run(work);  // thread 0 is this one; 1 .. T-1 are the team's, kept between runs
    for (const std::exception_ptr& e : errors_)
      if (e) std::rethrow_exception(e);
    const std::uint64_t done = completed_.load(std::memory_order_relaxed);
    StopReason reason = StopReason::iterations;
    const int stop = stop_.load(std::memory_order_relaxed);
    if (stop == stop_node_cap)
      reason = StopReason::node_cap;
    else if (stop == stop_time && done < limit)
      reason = StopReason::time_budget;
    fill_result(actions, done, reason, started);
    return result_;
  }

  static void reset(Node& n) {
    n.value_sum.store(0.0, std::memory_order_relaxed);
    n.visits.store(0, std::memory_order_relaxed);
    n.child_count.store(0, std::memory_order_relaxed);
    n.claimed.store(0, std::memory_order_relaxed);
    n.first_child = n.parent = 0;
    n.prior = 0.0f;
    n.action = 0;
    n.depth = 0;
    n.terminal = n.mover = 0;
  }

  /// A virtual visit: one visit and the virtual loss. Returns the visits before it.
  std::uint32_t add_virtual_loss(Node& n) const {
    n.value_sum.fetch_add(virtual_loss_, std::memory_order_relaxed);
    return n.visits.fetch_add(1, std::memory_order_relaxed);
  }

  void revert_virtual_loss(std::span<const std::uint32_t> path) const {
    for (const std::uint32_t id : path) {
      nodes_[id].value_sum.fetch_sub(virtual_loss_, std::memory_order_relaxed);
      nodes_[id].visits.fetch_sub(1, std::memory_order_relaxed);
    }
  }

  template <class Prior, class Evaluator>
  void worker(const D& domain, std::size_t actions, Prior& prior, Evaluator& evaluator, Rng& rng,
              std::uint64_t limit, bool timed, std::chrono::steady_clock::time_point deadline) {
    constexpr bool domain_evaluation =
        std::is_same_v<std::remove_cvref_t<Evaluator>, DomainEvaluation>;
    std::vector<std::uint32_t> ids;  // the path's node ids, root first
    std::vector<Action> path;        // the path's actions (for the prior provider)
    std::uint64_t mine = 0;
    for (;;) {
      if (stop_.load(std::memory_order_relaxed) != 0) return;
      if (timed && (mine & 7u) == 0 && std::chrono::steady_clock::now() >= deadline) {
        stop_.store(stop_time, std::memory_order_relaxed);
        return;
      }
      if (claimed_.fetch_add(1, std::memory_order_relaxed) >= limit) return;
      ++mine;
      // 1. Selection, with a virtual loss on every node of the path.
      ids.clear();
      path.clear();
      std::uint32_t node = 0;
      std::uint32_t before = add_virtual_loss(nodes_[0]);
      ids.push_back(0);
      while (nodes_[node].child_count.load(std::memory_order_acquire) != 0) {
        node = select_child(node);
        before = add_virtual_loss(nodes_[node]);
        ids.push_back(node);
        path.push_back(nodes_[node].action);
      }
      // 2. Expansion, by the thread that claims the leaf.
      Node& leaf = nodes_[node];
      if (leaf.terminal == 0 && before >= config_.expansion_threshold &&
          leaf.claimed.exchange(1, std::memory_order_relaxed) == 0) {
        bool expanded = false;
        {
          std::lock_guard<std::mutex> lock(mutex_);
          if (size_ + actions <= run_capacity_) {
            expand(domain, node, actions, prior, path);
            expanded = true;
          }
        }
        if (!expanded) {
          revert_virtual_loss(ids);
          stop_.store(stop_node_cap, std::memory_order_relaxed);
          return;
        }
        node = select_child(node);
        add_virtual_loss(nodes_[node]);
        ids.push_back(node);
      }
      // 3. Simulation (no lock: states are immutable once published).
      double reward;
      if constexpr (domain_evaluation)
        reward = static_cast<double>(domain.evaluate(states_data_[node], rng));
      else
        reward = static_cast<double>(evaluator.evaluate(states_data_[node], node, rng));
      // 4. Backpropagation: the reward replaces the virtual loss (the visit is already there).
      for (const std::uint32_t id : ids) {
        Node& n = nodes_[id];
        double r = reward;
        if constexpr (HasPlayer<D>) r = n.mover == 0 ? reward : -reward;
        n.value_sum.fetch_add(r - virtual_loss_, std::memory_order_relaxed);
      }
      completed_.fetch_add(1, std::memory_order_relaxed);
    }
  }

  /// Under the mutex (or before the threads start). Writes the children, then publishes them.
  template <class Prior>
  void expand(const D& domain, std::uint32_t node, std::size_t actions, Prior& prior,
              std::span<const Action> path) {
    const auto first = static_cast<std::uint32_t>(size_);
    Node& parent = nodes_[node];
    const State& state = states_data_[node];
    const auto depth = static_cast<std::uint16_t>(parent.depth + 1);
    const std::size_t count = detail::legal_children(domain, state, actions, legal_mask_.get(),
                                                     legal_actions_, node, parent.depth);
    std::uint8_t mover = 0;
    if constexpr (HasPlayer<D>) mover = detail::checked_player(domain, state, node);
    for (std::size_t i = 0; i < count; ++i) {
      Action a = static_cast<Action>(i);
      if constexpr (HasLegalActions<D>) a = legal_actions_[i];
      State next = domain.step(state, a);  // before push_back: `state` may live in states_
      states_.push_back(std::move(next));
      Node& child = nodes_[first + i];
      child.parent = node;
      child.action = a;
      child.depth = depth;
      child.terminal = domain.is_terminal(states_.back()) ? 1 : 0;
      child.mover = mover;
    }
    size_ += count;
    if (depth > max_depth_) max_depth_ = depth;
    std::span<const Action> legal;
    if constexpr (HasLegalActions<D>) legal = legal_actions_;
    const ExpansionRequest<State> request{states_data_[node],
                                          parent.depth,
                                          path,
                                          node,
                                          std::span<const State>(states_data_ + first, count),
                                          first,
                                          legal};
    std::span<float> out(scratch_priors_);
    prior.priors(request, out);
    detail::set_child_priors<HasLegalActions<D>>(
        out, legal, node, parent.depth, config_.prior_mix,
        [&](std::size_t i, float p) { nodes_[first + i].prior = p; });
    parent.first_child = first;
    parent.child_count.store(static_cast<std::uint16_t>(count), std::memory_order_release);
  }

  /// Selection's view of a node's children (tree_ops.hpp), on the atomics (relaxed loads).
  struct ChildView {
    const Node* children;  // the first child
    const Node& parent;
    std::uint32_t n;
    std::uint32_t parent_n;  // the parent's visits, read once
    std::uint32_t count() const noexcept { return n; }
    std::uint32_t visits(std::uint32_t i) const noexcept {
      return children[i].visits.load(std::memory_order_relaxed);
    }
    float prior(std::uint32_t i) const noexcept { return children[i].prior; }
    double mean(std::uint32_t i, std::uint32_t visits) const noexcept {
      return children[i].value_sum.load(std::memory_order_relaxed) / static_cast<double>(visits);
    }
    std::uint32_t parent_visits() const noexcept { return parent_n; }
    double parent_mean() const noexcept {
      double q = parent.value_sum.load(std::memory_order_relaxed) / static_cast<double>(parent_n);
      if constexpr (HasPlayer<D>)
        if (parent.mover != children[0].mover) q = -q;
      return q;
    }
    double visited_prior() const noexcept {
      double mass = 0.0;
      for (std::uint32_t i = 0; i < n; ++i)
        if (visits(i) != 0) mass += static_cast<double>(prior(i));
      return mass;
    }
  };

  /// Search's selection (tree_ops.hpp) on the shared tree; no normalize_q.
  std::uint32_t select_child(std::uint32_t node) const {
    const Node& parent = nodes_[node];
    const std::uint32_t first = parent.first_child;
    const std::uint32_t count = parent.child_count.load(std::memory_order_relaxed);
    // The parent's visits, read once for the widening rule and the scores.
    const ChildView view{nodes_.get() + first, parent, count,
                         parent.visits.load(std::memory_order_relaxed)};
    if (detail::unvisited_first_at(fpu_, config_, view.parent_n)) {
      const std::uint32_t i = detail::unvisited_by_prior(view);
      if (i != count) return first + i;
    }
    const double fpu = fpu_.mode() == FpuMode::unvisited_first
                           ? 0.0
                           : detail::first_play_value(view, fpu_, detail::SameQ{});
    SelectionStats s;
    s.parent_visits = view.parent_n;
    s.log_parent_visits = detail::log_visits(view.parent_n);
    return first + detail::argmax_score(view, policy_, fpu, detail::SameQ{}, s);
  }

  void fill_result(std::size_t actions, std::uint64_t done, StopReason reason,
                   std::chrono::steady_clock::time_point started) {
    const NodeStats root = snapshot(0);
    const std::uint64_t total = detail::fill_root_children<HasLegalActions<D>>(
        result_, actions, root.child_count,
        [&](std::uint32_t i) { return snapshot(root.first_child + i); });
    detail::finish_result<HasPlayer<D>>(result_, root, total, config_.root_action, done, size_,
                                        max_depth_, reason, started);
  }

  static constexpr int stop_time = 1, stop_node_cap = 2, stop_error = 3;

  SearchConfig config_;
  Fpu fpu_{};  // config_.effective_fpu()
  P policy_;
  std::size_t threads_;
  double virtual_loss_;
  std::unique_ptr<Node[]> nodes_;
  std::size_t capacity_ = 0;      // nodes allocated
  std::size_t run_capacity_ = 0;  // nodes this run may use (its node cap)
  std::size_t size_ = 0;          // nodes in use; written under the mutex
  std::vector<State> states_;
  const State* states_data_ = nullptr;  // states_.data(), stable during a run
  std::size_t max_depth_ = 0;
  std::vector<float> scratch_priors_;
  std::unique_ptr<bool[]> legal_mask_;  // legal_actions() output (HasLegalActions domains)
  std::size_t mask_capacity_ = 0;
  std::vector<Action> legal_actions_;
  std::mutex mutex_;
  std::atomic<std::uint64_t> claimed_{0};
  std::atomic<std::uint64_t> completed_{0};
  std::atomic<int> stop_{0};
  std::vector<std::exception_ptr> errors_;
  SearchResult result_;
  // Kept between runs (fork_join.hpp); by pointer, so that a move leaves the threads' target.
  std::unique_ptr<detail::ForkJoinTeam> team_ = std::make_unique<detail::ForkJoinTeam>(threads_);
};

}  // namespace lfmcts
