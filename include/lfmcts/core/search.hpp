#pragma once
/// @file search.hpp
/// Monte-Carlo Tree Search over a user domain, with a pluggable selection policy and prior.
///
/// One iteration (Browne et al. 2012; the paper's algorithm 1):
///   1. Selection: from the root, while the node is expanded, move to the child that maximises
///      the policy's score (Uct, PuctVariant4, PuctAlphaZero, or the user's). Unvisited
///      children come first, in descending prior order, unless first-play urgency is on
///      (SearchConfig::fpu = Fpu::fixed or Fpu::relative).
///   2. Expansion: a non-terminal leaf that has been visited at least `expansion_threshold`
///      times gets all its children at once (the legal ones, if the domain has legal_actions):
///      their states computed by domain.step, their priors by one call to the prior provider.
///      Selection moves on to one of them.
///   3. Simulation: domain.evaluate(leaf state, rng), typically a random rollout; or, with a
///      leaf evaluator passed to run(), evaluator.evaluate(leaf state, node id, rng) (for
///      example a value network, AlphaZero's replacement of the rollout).
///   4. Backpropagation: the reward is added to every node on the path (undiscounted mean; the
///      search maximises). In a two-player domain (player()) each node takes it from the view
///      of the player who moved into it: player 1's nodes take its negative. With
///      SearchConfig::normalize_q, the range of the path's new means widens the tree's
///      [Q_min, Q_max], and selection sees Q mapped onto [0, 1] by it.
/// Terminal leaves are evaluated like any other leaf (the domain gives their reward) and are
/// never expanded. The root is always expanded, even when terminal, so a caller always gets an
/// action.
///
/// Stochastic domains (open-loop search): when the domain has `step(state, action, rng)`
/// (HasStochasticStep), a node stands for the action sequence from the root, not for a state
/// (Weinstein and Littman 2012; Perez Liebana et al. 2015). Every iteration samples the states
/// anew along its path, from the root's: selection draws `step(parent's state, action, rng)`
/// for each child it moves to, and the node keeps that sample (so `states()` holds the states
/// of the last iteration that passed through each node). A node whose sample is terminal ends
/// the descent there (it is evaluated, and expanded only while its samples are not terminal).
/// Expansion draws one successor per child, which the prior provider sees as the children's
/// states and which the first visit of each child uses. The legal actions and the player to
/// move are taken from the state sampled when a node is expanded, so they should depend on the
/// action sequence only. Node values are then averages over the outcomes: the search plans an
/// action sequence, not a policy that reacts to each outcome. A deterministic domain whose
/// stochastic step ignores the engine gives the closed-loop tree bit for bit.
///
/// Memory: nodes live in a structure-of-arrays pool (states in one array, 32-byte statistics
/// in another, and selection's cached mean, visit count (as a double), prior and
/// unvisited-children count in four more, and with Uct the cached 1 / sqrt(visits) in a fifth; see
/// bytes_per_node) whose capacity is kept between searches, so once warm a
/// search allocates nothing per iteration. A node's children are contiguous, so a node's edge list
/// is just (first_child, child_count), and each child carries its edge's action, prior, visits and
/// value.
///
/// Determinism: every random number comes from the caller's engine; the same engine state,
/// root and configuration give the same search, bit for bit (with an iteration budget; a time
/// budget depends on the clock).
///
/// Thread safety: a Search object is not thread-safe; use one per thread. The domain is only
/// used through const member functions and may be shared if those are thread-safe.

#include <array>
#include <bit>
#include <chrono>
#include <cmath>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>

#include "detail/lanes.hpp"
#endif

#include "config.hpp"
#include "detail/tree_ops.hpp"
#include "domain.hpp"
#include "policy.hpp"
#include "prior.hpp"
#include "random.hpp"
#include "result.hpp"

namespace lfmcts {

/// The default leaf evaluation of run(): the domain's own evaluate(state, rng).
struct DomainEvaluation {};

/// A leaf evaluator for Search::run: `double evaluate(const State&, std::uint32_t node, Rng&)`,
/// called instead of domain.evaluate; `node` is the leaf's id in the current tree (stable
/// during one run, so an evaluator may cache per node).
template <class E, class State, class Rng>
concept LeafEvaluator = requires(E& e, const State& s, std::uint32_t node, Rng& rng) {
  { e.evaluate(s, node, rng) } -> std::convertible_to<double>;
};

/// What a stepped search (Search::start, Search::step) waits for when step() returns.
enum class SearchStep : std::uint8_t {
  need_priors,  ///< an expansion's priors: read pending_expansion(), write prior_output()
  need_value,   ///< a leaf's value: read pending_leaf(), answer with set_leaf_value()
  done          ///< the budget is spent (or the node cap reached): result()
};

/// Who evaluates the leaves of a stepped search.
enum class LeafValues : std::uint8_t {
  domain,  ///< the search itself, by domain.evaluate(state, rng) (a rollout), as run() does
  caller   ///< the caller, on step()'s SearchStep::need_value
};

/// The search engine for domain D with selection policy P and random engine Rng.
template <class D, class P = Uct, class Rng = DefaultRng>
class Search {
  // check_domain asserts each requirement by name (and stops after a failed State check).
  static constexpr bool domain_checked_ = check_domain<D, Rng>();
  static_assert(!domain_checked_ || SelectionPolicy<P>,
                "lfmcts: the selection policy must have `double score(const SelectionStats&) "
                "const` and `double unvisited_score(double, const SelectionStats&) const`");

 public:
  using State = typename D::State;
  /// The search is open-loop: the domain's step samples (HasStochasticStep; see the file comment).
  static constexpr bool open_loop = HasStochasticStep<D, Rng>;

  /// Validates the configuration (std::invalid_argument on a bad field).
  explicit Search(SearchConfig config = {}, P policy = {})
      : config_(std::move(config)), policy_(std::move(policy)) {
    config_.validate();
    validate_policy(policy_);
    fpu_ = config_.effective_fpu();
    if constexpr (policy_rises_with_prior<P>) sparse_ = fpu_.mode() != FpuMode::unvisited_first;
    avoid_losses_ = config_.avoid_proven_losses;
    if (avoid_losses_ && (HasPlayer<D> || open_loop))
      throw std::invalid_argument(
          std::string("SearchConfig.avoid_proven_losses = true: allowed false for a ") +
          (HasPlayer<D>
               ? "two-player domain (player()), whose terminal states are not all losses"
               : "stochastic domain (open-loop search), whose terminal flags are samples"));
  }

  const SearchConfig& config() const noexcept { return config_; }
  const P& policy() const noexcept { return policy_; }

  /// Pre-allocates room for `nodes` nodes (the pool also grows on demand up to max_nodes).
  void reserve(std::size_t nodes) {
    states_.reserve(nodes);
    stats_.reserve(nodes);
    q_.reserve(nodes);
    n_.reserve(nodes);
    p_.reserve(nodes);
    if constexpr (screened) r_.reserve(nodes);
    unvisited_.reserve(nodes);
    if (fpu_.mode() == FpuMode::relative) visited_prior_.reserve(nodes);
    if (avoid_losses_) {
      lost_.reserve(nodes);
      lost_children_.reserve(nodes);
    }
    if (sparse_) {
      visited_mask_.reserve(nodes);
      prior_order_.reserve(nodes);
    }
  }

  /// Whether selection screens the children with a cached 1 / sqrt(N(s,a)) before it scores
  /// the likely winners exactly (the built-in Uct, with SSE2; the choice is unchanged, bit for
  /// bit: see select_uct_screened).
#if defined(__SSE2__)
  static constexpr bool screened = policy_uct_screening<P>;
#else
  static constexpr bool screened = false;
#endif

  /// Bytes the tree holds per node: its state, its NodeStats, and the selection's cached mean,
  /// visit count as a double, prior and unvisited-children count (and, when `screened`, the
  /// cached 1 / sqrt of the visit count). Relative first-play urgency adds 8 (the visited prior
  /// mass), PUCT variant 4 with first-play urgency 9 more (select_sparse's mask and order), and
  /// avoid_proven_losses 3 more (the proven-lost flag and the count of proven-lost children).
  static constexpr std::size_t bytes_per_node = sizeof(State) + sizeof(NodeStats) +
                                                (screened ? 3 : 2) * sizeof(double) +
                                                sizeof(float) + sizeof(std::uint16_t);

  /// run() and resume() with a seed in place of the engine, as the parallel searches take it:
  /// the search's engine is then Rng(seed), made for this call (the same result as passing
  /// `Rng rng(seed);` yourself). One call family across Search, RootParallelSearch and
  /// TreeParallelSearch: `search.run(domain, root, seed, prior, evaluator)`.
  template <class Prior = UniformPrior, class Evaluator = DomainEvaluation>
  requires std::constructible_from<Rng, std::uint64_t>
  const SearchResult& run(const D& domain, const State& root, std::uint64_t seed,
                          Prior&& prior = {}, Evaluator&& evaluator = {}) {
    Rng rng(seed);
    return run(domain, root, rng, std::forward<Prior>(prior), std::forward<Evaluator>(evaluator));
  }
  /// See run(domain, root, seed, ...).
  template <class Prior = UniformPrior, class Evaluator = DomainEvaluation>
  requires std::constructible_from<Rng, std::uint64_t>
  const SearchResult& resume(const D& domain, std::uint64_t seed, Prior&& prior = {},
                             Evaluator&& evaluator = {}) {
    Rng rng(seed);
    return resume(domain, rng, std::forward<Prior>(prior), std::forward<Evaluator>(evaluator));
  }

  /// Runs one search from `root`, in a new tree, and returns its result. The result is owned by
  /// this Search and overwritten by its next run() or resume(): copy what you keep.
  /// `prior` gives P(s, a) at each expansion; `evaluator`, if given, evaluates the leaves
  /// instead of domain.evaluate (LeafEvaluator).
  template <class Prior = UniformPrior, class Evaluator = DomainEvaluation>
  const SearchResult& run(const D& domain, const State& root, Rng& rng, Prior&& prior = {},
                          Evaluator&& evaluator = {}) {
    if constexpr (!domain_checked_) {
      return result_;  // check_domain has reported the error; nothing more to say here
    } else {
      static_assert(std::is_same_v<std::remove_cvref_t<Evaluator>, DomainEvaluation> ||
                        LeafEvaluator<std::remove_cvref_t<Evaluator>, State, Rng>,
                    "lfmcts: the leaf evaluator (the fifth argument of run) must have "
                    "`double evaluate(const State&, std::uint32_t node, Rng&)`");
      return run_checked(domain, root, rng, prior, evaluator);
    }
  }

  /// Tree reuse: makes the root's child under `action` the new root, keeping its subtree with
  /// all its statistics (visits, values, priors, terminal flags; ids, parents and depths are
  /// renumbered, the kept root first). The rest of the tree is dropped. Follow with resume() to
  /// search on from there. When the root was never expanded (a leaf kept by an earlier
  /// advance, such as the opponent's reply in a game), the tree restarts at the state `action`
  /// leads to, with no statistics: resume() steps the root's state with the domain first (and
  /// throws std::invalid_argument there if the action is out of range, illegal, or the root is
  /// terminal; several such advances in a row are stepped in order). Throws std::logic_error
  /// before the first run(), and std::invalid_argument if the expanded root has no child under
  /// `action` (an illegal action).
  /// Open-loop searches (stochastic domains) must say what state the action led to: use
  /// advance(action, observed_state).
  void advance(Action action) {
    static_assert(!open_loop,
                  "lfmcts::Search::advance(action): the domain is stochastic (open-loop search), "
                  "so the new root's state is not known to the tree: call advance(action, "
                  "observed_state) with the state the action really led to");
    advance_subtree(action);
  }

  /// Tree reuse in an open-loop search (a stochastic domain): as advance(action), and the kept
  /// subtree's root takes `observed`, the state the action really led to. The statistics below
  /// it are kept: in an open-loop tree they belong to action sequences, not to states.
  void advance(Action action, const State& observed) {
    static_assert(open_loop,
                  "lfmcts::Search::advance(action, observed_state) is for stochastic domains "
                  "(open-loop search); a deterministic domain's tree keeps its predicted states: "
                  "call advance(action)");
    advance_subtree(action);
    states_[0] = observed;
  }

  /// Tree reuse after a new observation, for a deterministic domain whose model the caller
  /// changed between two decisions (a driving domain reset() with the scene seen one step
  /// later): as advance(action), then the kept root takes `observed`, and every kept node's
  /// state is derived again from its parent's with domain.step(parent, action), parents first;
  /// its terminal flag (and, with player(), its mover) is taken again from the new state. The
  /// statistics are kept as they are. They were gathered under the old model, so reuse a tree
  /// this way only when the observation is close to what the tree predicted: lanefree::Planner's
  /// tree reuse checks that within tolerances (docs/highway.md, "Tree reuse"). A kept node that
  /// is terminal now becomes a leaf, and its subtree is dropped (terminal nodes have no
  /// children); one that is no longer terminal is a leaf that can be expanded. Costs one step()
  /// per kept node. Not for domains with legal_actions() (a compile-time error: their kept
  /// children were chosen by the old states). Throws as advance(action) does.
  void advance(const D& domain, Action action, const State& observed) {
    static_assert(!open_loop,
                  "lfmcts::Search::advance(domain, action, observed): an open-loop tree "
                  "(stochastic domain) simulates its states again on every iteration; call "
                  "advance(action, observed_state)");
    static_assert(!HasLegalActions<D>,
                  "lfmcts::Search::advance(domain, action, observed): the kept nodes' children "
                  "were expanded under the old states' legal actions; with legal_actions() use "
                  "advance(action) when the state is the predicted one, or run() afresh");
    advance_subtree(action, &domain, &observed);
  }

  /// Tree reuse: searches on from the current tree (after advance(), from the kept subtree)
  /// for this configuration's budget, so the root gains exactly `iterations` visits (with an
  /// iteration budget). The prior provider's begin() is called with the root's state. A root
  /// that was never expanded is expanded first. Throws std::logic_error before the first run().
  template <class Prior = UniformPrior, class Evaluator = DomainEvaluation>
  const SearchResult& resume(const D& domain, Rng& rng, Prior&& prior = {},
                             Evaluator&& evaluator = {}) {
    if constexpr (!domain_checked_) {
      return result_;
    } else {
      static_assert(PriorProvider<std::remove_cvref_t<Prior>, D>,
                    "lfmcts: the prior provider (the third argument of resume) must have "
                    "`begin(domain, root_state)` and `priors(const ExpansionRequest<State>&, "
                    "std::span<float>)`; wrap a predictor in lfmcts::CallablePrior(f)");
      refuse_while_stepping("resume");
      const auto started = std::chrono::steady_clock::now();
      const std::size_t actions = prepare_resume(domain, "resume");
      prior.begin(domain, states_[0]);
      if (stats_[0].child_count == 0) {
        if (states_.size() + actions > config_.max_nodes) {
          fill_result(actions, 0, StopReason::node_cap, started);
          return result_;
        }
        expand(domain, 0, actions, prior, rng);
      }
      return iterate(domain, actions, rng, prior, evaluator, started);
    }
  }

  // ---------------------------------------------------------------------------------------
  // Stepped search: run() and resume() cut where they need an evaluation, for a caller who
  // answers the evaluations itself, for example a driver that gathers the requests of many
  // searches into one batch for a network (Interleaved, core/interleaved.hpp). The search is
  // the same, bit for bit: the same engine, root, configuration and answers build the tree
  // run() builds with a prior provider (and a leaf evaluator) that gives those answers.
  //
  //   search.start(domain, root);            // or start_resume(domain) after advance()
  //   for (;;) {
  //     const SearchStep need = search.step(domain, rng);
  //     if (need == SearchStep::done) break;
  //     if (need == SearchStep::need_priors)
  //       my_prior(search.pending_expansion(), search.prior_output());
  //     else
  //       search.set_leaf_value(my_value(search.pending_leaf()));
  //   }
  //   const SearchResult& r = search.result();
  //
  // The engine must be the same object from start to done. The prior provider's begin() has
  // no counterpart: a caller that needs it calls it itself. A time budget counts from start(),
  // the waits for answers included.

  /// Starts a stepped search from `root`, in a new tree (the stepped run()). The first step()
  /// asks for the root's priors. Throws as run() does.
  void start(const D& domain, const State& root, LeafValues leaves = LeafValues::domain) {
    if constexpr (domain_checked_) {  // else check_domain has reported the error
      phase_ = Phase::idle;
      step_started_ = std::chrono::steady_clock::now();
      step_actions_ = prepare(domain);
      new_tree(domain, root);
      begin_steps(leaves, Phase::root);
    }
  }

  /// Starts a stepped search on from the current tree (the stepped resume(), after advance()
  /// for tree reuse): the root gains `iterations` more visits. Throws std::logic_error before
  /// the first search.
  void start_resume(const D& domain, LeafValues leaves = LeafValues::domain) {
    if constexpr (domain_checked_) {
      refuse_while_stepping("start_resume");
      step_started_ = std::chrono::steady_clock::now();
      step_actions_ = prepare_resume(domain, "start_resume");
      begin_steps(leaves, stats_[0].child_count == 0 ? Phase::root : Phase::iterating);
    }
  }

  /// Runs the stepped search on until it needs an answer or its budget is spent. Each call
  /// after need_priors or need_value first takes the answer (the priors written into
  /// prior_output(), or set_leaf_value()); an expansion's priors are checked against the prior
  /// contract then (std::invalid_argument, as run() throws). After an exception the stepped
  /// search is over (start again). Throws std::logic_error without start().
  SearchStep step(const D& domain, Rng& rng) {
    const Phase phase = phase_;
    phase_ = Phase::idle;  // until this step ends normally
    switch (phase) {
      case Phase::idle:
        throw std::logic_error(
            "lfmcts::Search::step: no stepped search in progress (call start() or "
            "start_resume() first; a step that threw ends the search)");
      case Phase::done:
        phase_ = Phase::done;
        return SearchStep::done;
      case Phase::root:  // the root is always expanded first, even when terminal
        if (states_.size() + step_actions_ > config_.max_nodes) return finish(StopReason::node_cap);
        add_children(domain, 0, step_actions_, rng);
        return ask_priors(0);
      case Phase::priors: {
        set_priors(pending_node_);
        if (root_expansion_) break;  // the root's priors: on to the iterations
        const std::uint32_t node = select_child(pending_node_);
        path_.push_back(stats_[node].action);
        if (caller_values_) return ask_value(node);
        backup(node, evaluate_leaf(domain, node, rng, domain_evaluation_));
        ++step_done_;
        break;
      }
      case Phase::value:
        if (!value_given_)
          throw std::logic_error(
              "lfmcts::Search::step: the leaf's value was not given (call set_leaf_value() "
              "after step() returned SearchStep::need_value)");
        backup(pending_node_, leaf_value_);
        ++step_done_;
        break;
      case Phase::iterating:
        break;
    }
    root_expansion_ = false;
    while (step_done_ < step_budget_.limit) {
      if (step_budget_.expired(step_done_)) return finish(StopReason::time_budget);
      const std::uint32_t node = descend(domain, rng);
      if (wants_expansion(node)) {
        if (states_.size() + step_actions_ > config_.max_nodes) return finish(StopReason::node_cap);
        add_children(domain, node, step_actions_, rng);
        return ask_priors(node);
      }
      if (caller_values_) return ask_value(node);
      backup(node, evaluate_leaf(domain, node, rng, domain_evaluation_));
      ++step_done_;
    }
    return finish(StopReason::iterations);
  }

  /// After step() returned need_priors: the expansion that waits (its node, state, path and
  /// children, as a prior provider sees them). Valid until the next step().
  ExpansionRequest<State> pending_expansion() const {
    expect_phase(Phase::priors, "pending_expansion", "need_priors");
    return expansion_request(pending_node_);
  }
  /// After step() returned need_priors: where the answer goes, one value per action (the
  /// action count; filled with NaN until written, so a row left out fails the prior contract).
  std::span<float> prior_output() {
    expect_phase(Phase::priors, "prior_output", "need_priors");
    return scratch_priors_;
  }
  /// After step() returned need_value: the leaf's state, and its node id in this tree.
  const State& pending_leaf() const {
    expect_phase(Phase::value, "pending_leaf", "need_value");
    return states_[pending_node_];
  }
  std::uint32_t pending_leaf_node() const {
    expect_phase(Phase::value, "pending_leaf_node", "need_value");
    return pending_node_;
  }
  /// After step() returned need_value: the leaf's value (what a leaf evaluator would return).
  void set_leaf_value(double value) {
    expect_phase(Phase::value, "set_leaf_value", "need_value");
    leaf_value_ = value;
    value_given_ = true;
  }
  /// Whether a stepped search waits for an answer (step() returned need_priors or need_value).
  bool stepping() const noexcept {
    return phase_ == Phase::priors || phase_ == Phase::value || phase_ == Phase::root ||
           phase_ == Phase::iterating;
  }
  /// The last search's result: run()'s and resume()'s return value, or a stepped search's once
  /// step() has returned done.
  const SearchResult& result() const noexcept {
    return result_;
  }

  /// Read-only view of the last tree (node 0 is the root), for inspection and tests.
  std::span<const NodeStats> nodes() const noexcept {
    return stats_;
  }
  /// Open-loop searches: each node's state sampled by the last iteration through it.
  std::span<const State> states() const noexcept {
    return states_;
  }

 private:
  // ---------------------------------------------------------------------------------------
  // The stepped search's state (start, step).
  enum class Phase : std::uint8_t { idle, root, priors, value, iterating, done };

  void begin_steps(LeafValues leaves, Phase first) {
    caller_values_ = leaves == LeafValues::caller;
    step_budget_ = Budget(config_, step_started_);
    step_done_ = 0;
    root_expansion_ = first == Phase::root;
    value_given_ = false;
    phase_ = first;
  }
  SearchStep ask_priors(std::uint32_t node) {
    std::fill(scratch_priors_.begin(), scratch_priors_.end(),
              std::numeric_limits<float>::quiet_NaN());
    pending_node_ = node;
    phase_ = Phase::priors;
    return SearchStep::need_priors;
  }
  SearchStep ask_value(std::uint32_t node) {
    pending_node_ = node;
    value_given_ = false;
    phase_ = Phase::value;
    return SearchStep::need_value;
  }
  SearchStep finish(StopReason reason) {
    fill_result(step_actions_, step_done_, reason, step_started_);
    phase_ = Phase::done;
    return SearchStep::done;
  }
  void expect_phase(Phase phase, const char* what, const char* after) const {
    if (phase_ != phase)
      throw std::logic_error(std::string("lfmcts::Search::") + what +
                             ": only after step() returned SearchStep::" + after);
  }
  void refuse_while_stepping(const char* what) const {
    if (stepping())
      throw std::logic_error(std::string("lfmcts::Search::") + what +
                             ": a stepped search is in progress (step() until it returns "
                             "SearchStep::done, or start() a new one)");
  }

  /// advance(): the subtree under the root's child `action` becomes the tree. With `domain`
  /// and `observed` (advance(domain, action, observed)), the kept root takes `observed` and
  /// every kept node's state is stepped again from its parent's new one, breadth first; a node
  /// that is terminal then keeps no children.
  void advance_subtree(Action action, const D* domain = nullptr, const State* observed = nullptr) {
    if (stats_.empty()) throw std::logic_error("lfmcts::Search::advance: no tree yet (call run())");
    refuse_while_stepping("advance");
    const NodeStats& root = stats_[0];
    if (root.child_count == 0) {
      fresh_root(action, domain, observed);
      return;
    }
    std::uint32_t kept = 0;
    for (std::uint32_t c = root.first_child; c < root.first_child + root.child_count; ++c)
      if (stats_[c].action == action) kept = c;
    if (kept == 0)
      throw std::invalid_argument("lfmcts::Search::advance: the root has no child under action " +
                                  std::to_string(action) + " (illegal, or out of range)");
    // Breadth first from the kept child: each node's children stay contiguous.
    const std::uint16_t base_depth = stats_[kept].depth;
    reuse_states_.clear();
    reuse_stats_.clear();
    reuse_order_.clear();
    reuse_order_.push_back(kept);
    reuse_states_.push_back(observed ? *observed : states_[kept]);
    reuse_stats_.push_back(stats_[kept]);
    reuse_stats_[0].parent = 0;
    if (domain) {
      reuse_stats_[0].terminal = domain->is_terminal(*observed) ? 1 : 0;
      if constexpr (HasPlayer<D>)
        reuse_stats_[0].mover = detail::checked_player(*domain, *observed, 0) == 0 ? 1 : 0;
    }
    std::size_t max_depth = 0;
    for (std::size_t i = 0; i < reuse_order_.size(); ++i) {
      const NodeStats& old = stats_[reuse_order_[i]];
      reuse_stats_[i].depth = static_cast<std::uint16_t>(old.depth - base_depth);
      if (reuse_stats_[i].depth > max_depth) max_depth = reuse_stats_[i].depth;
      // A re-derived node that is terminal now keeps no children (i > 0: the root is always
      // expanded, even when terminal).
      const bool cut = domain && i > 0 && reuse_stats_[i].terminal != 0;
      if (old.child_count == 0 || cut) {
        reuse_stats_[i].first_child = 0;
        reuse_stats_[i].child_count = 0;
        continue;
      }
      reuse_stats_[i].first_child = static_cast<std::uint32_t>(reuse_stats_.size());
      std::uint8_t mover = 0;
      if constexpr (HasPlayer<D>)
        if (domain) mover = detail::checked_player(*domain, reuse_states_[i], 0);
      for (std::uint32_t c = old.first_child; c < old.first_child + old.child_count; ++c) {
        reuse_order_.push_back(c);
        NodeStats child = stats_[c];
        child.parent = static_cast<std::uint32_t>(i);
        bool derived = false;
        if constexpr (!open_loop) {  // advance(domain, action, observed) is closed-loop only
          if (domain) {
            // The successor is computed before push_back runs: a reallocation cannot touch it.
            const State next = domain->step(reuse_states_[i], child.action);
            reuse_states_.push_back(next);
            child.terminal = domain->is_terminal(next) ? 1 : 0;
            if constexpr (HasPlayer<D>) child.mover = mover;
            derived = true;
          }
        }
        if (!derived) reuse_states_.push_back(states_[c]);
        reuse_stats_.push_back(child);
      }
    }
    states_.swap(reuse_states_);
    stats_.swap(reuse_stats_);
    rebuild_selection_cache();
    max_depth_ = max_depth;
    // normalize_q: the value range of the kept non-root nodes' current means.
    q_min_ = std::numeric_limits<double>::infinity();
    q_max_ = -std::numeric_limits<double>::infinity();
    for (std::size_t i = 1; i < stats_.size(); ++i)
      if (stats_[i].visits > 0) {
        const double q = stats_[i].value_sum / static_cast<double>(stats_[i].visits);
        if (q < q_min_) q_min_ = q;
        if (q > q_max_) q_max_ = q;
      }
  }

  /// advance() from a root that was never expanded (a leaf kept by an earlier advance, say):
  /// the tree restarts with one node, the state `action` leads to. With `observed`, that is the
  /// state; otherwise resume() computes it as domain.step(root, action), after checking that
  /// the action is in range and legal and the root is not terminal (pending_actions_).
  void fresh_root(Action action, const D* domain, const State* observed) {
    states_.erase(states_.begin() + 1, states_.end());
    stats_.assign(1, NodeStats{});
    if (observed) {
      states_[0] = *observed;
      if (domain) {
        stats_[0].terminal = domain->is_terminal(*observed) ? 1 : 0;
        if constexpr (HasPlayer<D>)
          stats_[0].mover = detail::checked_player(*domain, *observed, 0) == 0 ? 1 : 0;
      }
    } else if constexpr (!open_loop) {
      // (An open-loop advance(action, observed) gives the state right after this returns.)
      pending_actions_.push_back(action);
    }
    rebuild_selection_cache();
    max_depth_ = 0;
    q_min_ = std::numeric_limits<double>::infinity();
    q_max_ = -std::numeric_limits<double>::infinity();
  }

  /// resume(): the root's state after fresh_root()s without an observed state, one step per
  /// advance, in order.
  void step_pending_root(const D& domain, std::size_t actions) {
    while (!pending_actions_.empty()) {
      step_pending(domain, actions, pending_actions_.front());
      pending_actions_.erase(pending_actions_.begin());
    }
  }

  void step_pending(const D& domain, std::size_t actions, Action a) {
    auto fail = [a](const std::string& why) {
      throw std::invalid_argument("lfmcts::Search::advance(" + std::to_string(a) +
                                  ") into an unexpanded node: " + why);
    };
    if (a >= actions)
      fail("the action is out of range; allowed 0 .. " + std::to_string(actions - 1));
    if (domain.is_terminal(states_[0])) fail("the node is terminal, so no action is legal there");
    if constexpr (HasLegalActions<D>) {
      std::fill_n(legal_mask_.get(), actions, true);
      domain.legal_actions(states_[0], std::span<bool>(legal_mask_.get(), actions));
      if (!legal_mask_[a]) fail("the action is illegal there (legal_actions)");
    }
    State next = domain.step(states_[0], a);
    states_[0] = std::move(next);
    stats_[0].terminal = domain.is_terminal(states_[0]) ? 1 : 0;
    if constexpr (HasPlayer<D>)
      stats_[0].mover = detail::checked_player(domain, states_[0], 0) == 0 ? 1 : 0;
  }

  template <class Prior, class Evaluator>
  const SearchResult& run_checked(const D& domain, const State& root, Rng& rng, Prior& prior,
                                  Evaluator& evaluator) {
    static_assert(!domain_checked_ || PriorProvider<std::remove_cvref_t<Prior>, D>,
                  "lfmcts: the prior provider (the fourth argument of run) must have "
                  "`begin(domain, root_state)` and `priors(const ExpansionRequest<State>&, "
                  "std::span<float>)`; wrap a predictor `f(state, std::span<float>)` or "
                  "`f(state) -> range` in lfmcts::CallablePrior(f)");
    const auto started = std::chrono::steady_clock::now();
    phase_ = Phase::idle;  // a stepped search in progress is abandoned
    const std::size_t actions = prepare(domain);
    new_tree(domain, root);
    prior.begin(domain, root);
    expand(domain, 0, actions, prior, rng);
    return iterate(domain, actions, rng, prior, evaluator, started);
  }

  /// A new tree: the root alone, unexpanded.
  void new_tree(const D& domain, const State& root) {
    pending_actions_.clear();
    states_.clear();
    stats_.clear();
    q_.clear();
    n_.clear();
    p_.clear();
    r_.clear();
    unvisited_.clear();
    visited_prior_.clear();
    visited_mask_.clear();
    prior_order_.clear();
    lost_.clear();
    lost_children_.clear();
    path_.clear();
    max_depth_ = 0;
    q_min_ = std::numeric_limits<double>::infinity();
    q_max_ = -std::numeric_limits<double>::infinity();

    states_.push_back(root);
    NodeStats root_stats;
    root_stats.terminal = domain.is_terminal(root) ? 1 : 0;
    if constexpr (HasPlayer<D>)
      root_stats.mover = detail::checked_player(domain, root, 0) == 0 ? 1 : 0;
    stats_.push_back(root_stats);
    q_.push_back(0.0);
    n_.push_back(0.0);
    p_.push_back(root_stats.prior);
    if constexpr (screened) r_.push_back(0.0);
    unvisited_.push_back(0);
    if (fpu_.mode() == FpuMode::relative) visited_prior_.push_back(0.0);
    if (sparse_) {
      visited_mask_.push_back(0);
      prior_order_.push_back(0);
    }
    if (avoid_losses_) {
      lost_.push_back(0);
      lost_children_.push_back(0);
    }
  }

  /// resume()'s start: the kept root's pending steps (advance from an unexpanded root) and,
  /// open-loop, its terminal flag and mover from its new state. Returns the action count.
  std::size_t prepare_resume(const D& domain, const char* caller) {
    if (stats_.empty())
      throw std::logic_error(std::string("lfmcts::Search::") + caller +
                             ": no tree yet (call run())");
    const std::size_t actions = prepare(domain);
    path_.clear();
    if constexpr (!open_loop) step_pending_root(domain, actions);
    if constexpr (open_loop) {  // the root's state may be a new observation (advance)
      stats_[0].terminal = domain.is_terminal(states_[0]) ? 1 : 0;
      if constexpr (HasPlayer<D>)
        stats_[0].mover = detail::checked_player(domain, states_[0], 0) == 0 ? 1 : 0;
    }
    return actions;
  }

  /// Checks the action count against the domain and the node cap; sizes the scratch buffers.
  std::size_t prepare(const D& domain) {
    const std::size_t actions = action_count_of(domain);
    if (actions == 0 || actions > 0xFFFF)
      throw std::invalid_argument("lfmcts::Search: the domain's action count is " +
                                  std::to_string(actions) + "; allowed 1 .. 65535");
    if (config_.max_nodes < 1 + actions)
      throw std::invalid_argument("SearchConfig.max_nodes = " + std::to_string(config_.max_nodes) +
                                  ": allowed >= 1 + action count (" + std::to_string(1 + actions) +
                                  ") so that the root can be expanded");
    scratch_priors_.resize(actions);
    if constexpr (screened) scratch_scores_.resize(actions);
    if constexpr (HasLegalActions<D>) {
      if (legal_capacity_ < actions) {
        legal_mask_ = std::make_unique<bool[]>(actions);
        legal_actions_.reserve(actions);
        legal_capacity_ = actions;
      }
    }
    return actions;
  }

  /// The iterations of one search, from the expanded root, until the budget is spent.
  template <class Prior, class Evaluator>
  const SearchResult& iterate(const D& domain, std::size_t actions, Rng& rng, Prior& prior,
                              Evaluator& evaluator, std::chrono::steady_clock::time_point started) {
    const Budget budget(config_, started);
    StopReason reason = StopReason::iterations;
    std::uint64_t done = 0;
    while (done < budget.limit) {
      if (budget.expired(done)) {
        reason = StopReason::time_budget;
        break;
      }
      // 1. Selection.
      std::uint32_t node = descend(domain, rng);
      // 2. Expansion.
      if (wants_expansion(node)) {
        if (states_.size() + actions > config_.max_nodes) {
          reason = StopReason::node_cap;
          break;
        }
        expand(domain, node, actions, prior, rng);
        node = select_child(node);
        path_.push_back(stats_[node].action);
      }
      // 3. Simulation. 4. Backpropagation.
      backup(node, evaluate_leaf(domain, node, rng, evaluator));
      ++done;
    }
    if (done >= budget.limit) reason = StopReason::iterations;

    fill_result(actions, done, reason, started);
    return result_;
  }

  /// A search's budget: its iteration limit and, with a time budget, its deadline.
  struct Budget {
    Budget() = default;
    Budget(const SearchConfig& config, std::chrono::steady_clock::time_point started)
        : limit(config.iterations == 0 ? std::numeric_limits<std::uint64_t>::max()
                                       : config.iterations),
          timed(config.time_budget_s > 0.0),
          deadline(started + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                 std::chrono::duration<double>(config.time_budget_s))) {}
    /// With a time budget, whether it is spent (read before every 8th iteration).
    bool expired(std::uint64_t done) const {
      return timed && (done & 7u) == 0 && std::chrono::steady_clock::now() >= deadline;
    }
    std::uint64_t limit = 0;
    bool timed = false;
    std::chrono::steady_clock::time_point deadline{};
  };

  /// Selection: from the root down to a leaf (a node without children), along path_. Open-loop:
  /// each child's state is sampled from its parent's, and a terminal sample ends the descent
  /// (the root is always descended from).
  std::uint32_t descend([[maybe_unused]] const D& domain, [[maybe_unused]] Rng& rng) {
    std::uint32_t node = 0;
    path_.clear();
    if constexpr (open_loop) {
      while (stats_[node].child_count != 0 && (node == 0 || stats_[node].terminal == 0)) {
        const std::uint32_t child = select_child(node);
        states_[child] = domain.step(states_[node], stats_[child].action, rng);
        stats_[child].terminal = domain.is_terminal(states_[child]) ? 1 : 0;
        node = child;
        path_.push_back(stats_[node].action);
      }
    } else {
      while (stats_[node].child_count != 0) {
        node = select_child(node);
        path_.push_back(stats_[node].action);
      }
    }
    return node;
  }

  /// Whether the leaf that selection reached is expanded now.
  bool wants_expansion(std::uint32_t node) const {
    const NodeStats& leaf = stats_[node];
    return leaf.terminal == 0 && leaf.visits >= config_.expansion_threshold;
  }

  /// Simulation: the leaf's value, by the domain or the caller's leaf evaluator.
  template <class Evaluator>
  double evaluate_leaf(const D& domain, std::uint32_t node, Rng& rng,
                       [[maybe_unused]] Evaluator& evaluator) {
    if constexpr (std::is_same_v<std::remove_cvref_t<Evaluator>, DomainEvaluation>) {
      return static_cast<double>(domain.evaluate(states_[node], rng));
    } else {
      return static_cast<double>(evaluator.evaluate(states_[node], node, rng));
    }
  }

  /// Backpropagation: `reward` added to every node from `node` up to the root.
  void backup(std::uint32_t node, double reward) {
    for (;;) {
      NodeStats& s = stats_[node];
      s.visits += 1;
      if constexpr (HasPlayer<D>) {
        s.value_sum += s.mover == 0 ? reward : -reward;  // zero-sum: player 1 gets -reward
      } else {
        s.value_sum += reward;
      }
      if (node == 0) break;
      const double q = s.value_sum / static_cast<double>(s.visits);
      q_[node] = q;  // the mean selection reads, computed once here
      n_[node] = static_cast<double>(s.visits);
      if constexpr (screened) r_[node] = detail::inverse_sqrt_visits(s.visits);
      if (s.visits == 1) {
        --unvisited_[s.parent];
        // The parent's visited prior mass changes only here, when a child gets its first
        // visit: summed again in index order, it is the sum first_play_value used to compute
        // on every descent, bit for bit.
        if (fpu_.mode() == FpuMode::relative)
          visited_prior_[s.parent] = sum_visited_prior(s.parent);
        if (sparse_ && stats_[s.parent].child_count <= sparse_max_children)
          visited_mask_[s.parent] |= std::uint64_t{1} << (node - stats_[s.parent].first_child);
      }
      if (config_.normalize_q) {
        if (q < q_min_) q_min_ = q;
        if (q > q_max_) q_max_ = q;
      }
      node = s.parent;
    }
  }

  /// Creates node's children (the legal ones) with their states (open-loop: one sample each)
  /// and priors: add_children, one call to the prior provider, set_priors.
  template <class Prior>
  void expand(const D& domain, std::uint32_t node, std::size_t actions, Prior& prior, Rng& rng) {
    add_children(domain, node, actions, rng);
    prior.priors(expansion_request(node), std::span<float>(scratch_priors_));
    set_priors(node);
  }

  /// The first half of an expansion: node's children (the legal ones) with their states
  /// (open-loop: one sample each) and zero priors; expansion_request(node) then says what the
  /// prior provider must answer, into scratch_priors_, and set_priors(node) takes the answer.
  void add_children(const D& domain, std::uint32_t node, std::size_t actions, Rng& rng) {
    const auto first = static_cast<std::uint32_t>(states_.size());
    const std::uint16_t depth = static_cast<std::uint16_t>(stats_[node].depth + 1);
    // Children: every action, or the legal ones.
    const std::size_t count =
        detail::legal_children(domain, states_[node], actions, legal_mask_.get(), legal_actions_,
                               node, stats_[node].depth);
    std::uint8_t mover = 0;
    if constexpr (HasPlayer<D>) mover = detail::checked_player(domain, states_[node], node);
    for (std::size_t i = 0; i < count; ++i) {
      Action a = static_cast<Action>(i);
      if constexpr (HasLegalActions<D>) a = legal_actions_[i];
      // The successor is computed before push_back runs, so a reallocation cannot touch it.
      if constexpr (open_loop)
        states_.push_back(domain.step(states_[node], a, rng));
      else
        states_.push_back(domain.step(states_[node], a));
      NodeStats child;
      child.parent = node;
      child.action = a;
      child.depth = depth;
      child.terminal = domain.is_terminal(states_.back()) ? 1 : 0;
      child.mover = mover;
      stats_.push_back(child);
    }
    // The selection caches of the new children, all zero (p_ takes the priors in set_priors):
    // one resize each, within the capacity the pool keeps.
    const std::size_t size = stats_.size();
    q_.resize(size, 0.0);
    n_.resize(size, 0.0);
    p_.resize(size, 0.0f);
    if constexpr (screened) r_.resize(size, 0.0);
    unvisited_.resize(size, 0);
    if (fpu_.mode() == FpuMode::relative) visited_prior_.resize(size, 0.0);
    if (sparse_) {
      visited_mask_.resize(size, 0);
      prior_order_.resize(size, 0);
      // Action order until the priors are in (sort_by_prior in set_priors): the order of the
      // zero priors left behind should the provider throw.
      if (count <= sparse_max_children)
        for (std::size_t i = 0; i < count; ++i)
          prior_order_[first + i] = static_cast<std::uint8_t>(i);
    }
    unvisited_[node] = static_cast<std::uint16_t>(count);
    stats_[node].first_child = first;
    stats_[node].child_count = static_cast<std::uint16_t>(count);
    if (depth > max_depth_) max_depth_ = depth;
    if (avoid_losses_) {
      // A terminal child is proven lost; a node all of whose children are is proven lost too,
      // and so on up the tree.
      lost_.resize(size, 0);
      lost_children_.resize(size, 0);
      std::uint16_t lost = 0;
      for (std::size_t i = 0; i < count; ++i)
        if (stats_[first + i].terminal != 0) {
          lost_[first + i] = 1;
          ++lost;
        }
      lost_children_[node] = lost;
      if (count != 0 && lost == count) mark_lost(node);
    }
  }

  /// avoid_proven_losses: `node`, every child of which is proven lost, is proven lost; so is
  /// each ancestor that then has only proven-lost children.
  void mark_lost(std::uint32_t node) {
    for (;;) {
      lost_[node] = 1;
      if (node == 0) return;
      const std::uint32_t parent = stats_[node].parent;
      if (++lost_children_[parent] < stats_[parent].child_count) return;
      node = parent;
    }
  }

  /// What the prior provider is asked for node, whose children add_children made.
  ExpansionRequest<State> expansion_request(std::uint32_t node) const {
    const NodeStats& s = stats_[node];
    std::span<const Action> legal;
    if constexpr (HasLegalActions<D>) legal = legal_actions_;
    return ExpansionRequest<State>{
        states_[node],
        s.depth,
        path_,
        node,
        std::span<const State>(states_.data() + s.first_child, s.child_count),
        s.first_child,
        legal};
  }

  /// The second half of an expansion: the provider's answer in scratch_priors_, checked
  /// against the prior contract (finite and >= 0) before selection could act on it, and
  /// renormalised over the legal actions, onto node's children.
  void set_priors(std::uint32_t node) {
    const std::uint32_t first = stats_[node].first_child;
    const std::size_t count = stats_[node].child_count;
    std::span<const Action> legal;
    if constexpr (HasLegalActions<D>) legal = legal_actions_;
    detail::set_child_priors<HasLegalActions<D>>(
        std::span<float>(scratch_priors_), legal, node, stats_[node].depth, config_.prior_mix,
        [&](std::size_t i, float p) { stats_[first + i].prior = p; });
    for (std::size_t i = 0; i < count; ++i) p_[first + i] = stats_[first + i].prior;
    if (sparse_) sort_by_prior(first, count);
  }

  /// prior_order_[first .. first + count): the children's indices (0 .. count - 1) by
  /// decreasing prior, the lower index first among equal priors (at most 64 children).
  void sort_by_prior(std::uint32_t first, std::size_t count) {
    if (count > sparse_max_children) return;
    std::uint8_t* order = prior_order_.data() + first;
    const float* prior = p_.data() + first;
    for (std::size_t i = 0; i < count; ++i) {  // insertion sort: stable, and count is small
      std::size_t j = i;
      while (j > 0 && prior[order[j - 1]] < prior[i]) {
        order[j] = order[j - 1];
        --j;
      }
      order[j] = static_cast<std::uint8_t>(i);
    }
  }

  /// The prior mass of node's visited children, summed in index order (FpuMode::relative keeps
  /// it per node in visited_prior_).
  double sum_visited_prior(std::uint32_t node) const {
    const NodeStats& parent = stats_[node];
    const std::uint32_t first = parent.first_child;
    const std::uint32_t end = first + parent.child_count;
    double visited_prior = 0.0;
    for (std::uint32_t c = first; c < end; ++c)
      if (stats_[c].visits != 0) visited_prior += static_cast<double>(stats_[c].prior);
    return visited_prior;
  }

  /// Selection's view of node's children (tree_ops.hpp): the compact per-node arrays (n_, p_,
  /// q_), not the children's NodeStats, so that a scan reads a few cache lines.
  struct ChildView {
    const double* n;  // the children's visits as doubles (n_ + first)
    const float* p;   // their priors (p_ + first)
    const double* q;  // their means (q_ + first)
    const NodeStats& parent;
    std::uint8_t child_mover;  // the mover of the children (two players)
    double visited_mass;       // visited_prior_[node], with FpuMode::relative
    std::uint32_t children;
    std::uint32_t count() const noexcept { return children; }
    std::uint32_t visits(std::uint32_t i) const noexcept {
      return static_cast<std::uint32_t>(n[i]);  // exact: n_ holds the visit count
    }
    float prior(std::uint32_t i) const noexcept { return p[i]; }
    double mean(std::uint32_t i, std::uint32_t) const noexcept { return q[i]; }
    std::uint32_t parent_visits() const noexcept { return parent.visits; }
    double parent_mean() const noexcept {
      double raw = parent.value_sum / static_cast<double>(parent.visits);
      // Two players: the parent's value is kept for the player who moved into it; the
      // children's (and the FPU) are for the player to move at the parent.
      if constexpr (HasPlayer<D>)
        if (parent.mover != child_mover) raw = -raw;
      return raw;
    }
    double visited_prior() const noexcept { return visited_mass; }
  };

  std::uint32_t select_child(std::uint32_t node) const {
    const NodeStats& parent = stats_[node];
    const std::uint32_t first = parent.first_child;
    const ChildView view{
        n_.data() + first,   p_.data() + first,
        q_.data() + first,   parent,
        stats_[first].mover, fpu_.mode() == FpuMode::relative ? visited_prior_[node] : 0.0,
        parent.child_count};
    // avoid_proven_losses: a node with some proven-lost children, not all, chooses among the
    // others (the general scan below, without the fast paths).
    if (avoid_losses_ && lost_children_[node] != 0 && lost_children_[node] < parent.child_count)
      return select_not_lost(node, view);
    // Unvisited children first (highest prior first, lowest index among equals) under the
    // unvisited-first rule or full widening; unvisited_ counts them, so once all are visited
    // the scan is skipped.
    if (unvisited_[node] != 0 && detail::unvisited_first_at(fpu_, config_, parent.visits)) {
      const std::uint32_t i = detail::unvisited_by_prior(view);
      if (i != view.count()) return first + i;
    }
    const detail::ScaledQ map = q_map();
    const double scale = map.scale, offset = map.offset;
    SelectionStats s = selection_stats(parent);
#if defined(__SSE2__)
    if constexpr (screened) {
      if (unvisited_[node] == 0) {
        const std::uint32_t c = select_uct_screened(first, parent.child_count, scale, offset,
                                                    parent.visits, s.log_parent_visits);
        if (c != no_child) return c;
      }
    }
    if constexpr (detail::LaneScored<P>) {
      if (unvisited_[node] == 0) {
        double best_score = -std::numeric_limits<double>::infinity();
        // Every child visited, a policy with a formula over a number type: the formula two
        // children at a time (detail/lanes.hpp: the same operations in the same order, so the
        // scores and the choice are those of policy_.score).
        using detail::Lanes2;
        const std::size_t count = parent.child_count;
        const double* n = n_.data() + first;  // the children's N as doubles
        const float* prior = p_.data() + first;
        const double* q = q_.data() + first;
        const __m128d vscale = _mm_set1_pd(scale), voffset = _mm_set1_pd(offset);
        const Lanes2 vlog = Lanes2::broadcast(s.log_parent_visits);
        // The argmax two lanes at a time: lane 0 sees the even children, lane 1 the odd ones,
        // each keeping its first maximum (strict >); the lanes are then merged keeping the
        // lower index on equal scores, which is the first maximum of the whole sequential scan.
        __m128d best_v = _mm_set1_pd(-std::numeric_limits<double>::infinity());
        __m128d best_i = _mm_setzero_pd();
        __m128d index = _mm_set_pd(1.0, 0.0);
        const __m128d two = _mm_set1_pd(2.0);
        std::size_t i = 0;
        for (; i + 2 <= count; i += 2) {
          const Lanes2 qi{
              _mm_add_pd(_mm_mul_pd(_mm_loadu_pd(q + i), vscale), voffset)};  // q * scale + offset
          const __m128d score =
              policy_.visited_score(qi, vlog, Lanes2::load(n + i), Lanes2::load_floats(prior + i))
                  .v;
          const __m128d better = _mm_cmpgt_pd(score, best_v);
          best_v = _mm_or_pd(_mm_and_pd(better, score), _mm_andnot_pd(better, best_v));
          best_i = _mm_or_pd(_mm_and_pd(better, index), _mm_andnot_pd(better, best_i));
          index = _mm_add_pd(index, two);
        }
        double lane_v[2], lane_i[2];
        _mm_storeu_pd(lane_v, best_v);
        _mm_storeu_pd(lane_i, best_i);
        std::size_t best_index = 0;
        if (i > 0) {  // at least one pair: the better lane, the lower index on a tie
          const bool odd =
              lane_v[1] > lane_v[0] || (lane_v[1] == lane_v[0] && lane_i[1] < lane_i[0]);
          best_score = odd ? lane_v[1] : lane_v[0];
          best_index = static_cast<std::size_t>(odd ? lane_i[1] : lane_i[0]);
        }
        for (; i < count; ++i) {  // the odd one out, last in index order
          s.child_visits = static_cast<std::uint32_t>(n[i]);
          s.prior = p_[first + i];
          s.q = q[i] * scale + offset;
          const double score = static_cast<double>(policy_.score(s));
          if (score > best_score) {
            best_score = score;
            best_index = i;
          }
        }
        return first + static_cast<std::uint32_t>(best_index);
      }
    }
#endif
    // The value that stands in for an unvisited child's Q (unused with unvisited_first: every
    // child has visits by now).
    const double fpu = fpu_.mode() == FpuMode::unvisited_first
                           ? 0.0
                           : detail::first_play_value(view, fpu_, detail::ScaledQ{scale, offset});
    if constexpr (policy_rises_with_prior<P>)
      if (sparse_ && parent.child_count <= sparse_max_children && std::isfinite(fpu))
        return select_sparse(node, fpu, scale, offset, s);
    return first + detail::argmax_score(view, policy_, fpu, detail::ScaledQ{scale, offset}, s);
  }

  /// avoid_proven_losses: select_child's choice among node's children that are not proven
  /// lost (some are, not all): the same rules (unvisited first or full widening, then the
  /// policy's scores with first-play urgency), the proven-lost children left out.
  std::uint32_t select_not_lost(std::uint32_t node, const ChildView& view) const {
    const NodeStats& parent = stats_[node];
    const std::uint32_t first = parent.first_child;
    const auto lost = [this, first](std::uint32_t i) { return lost_[first + i] != 0; };
    if (detail::unvisited_first_at(fpu_, config_, parent.visits)) {
      const std::uint32_t i = detail::unvisited_by_prior(view, lost);
      if (i != view.count()) return first + i;
    }
    const detail::ScaledQ map = q_map();
    const double fpu =
        fpu_.mode() == FpuMode::unvisited_first ? 0.0 : detail::first_play_value(view, fpu_, map);
    return first + detail::argmax_score(view, policy_, fpu, map, selection_stats(parent), lost);
  }

  /// Normalised Q (config_.normalize_q): q' = (q - q_min) * scale + offset maps onto [0, 1];
  /// the identity otherwise, or before two different values were seen.
  detail::ScaledQ q_map() const noexcept {
    if (!(config_.normalize_q && q_max_ > q_min_)) return detail::ScaledQ{1.0, 0.0};
    const double scale = 1.0 / (q_max_ - q_min_);
    return detail::ScaledQ{scale, -q_min_ * scale};
  }

  /// The parent's share of a selection's statistics: its visits and their logarithm.
  static SelectionStats selection_stats(const NodeStats& parent) noexcept {
    SelectionStats s;
    s.parent_visits = parent.visits;
    s.log_parent_visits = detail::log_visits(parent.visits);
    return s;
  }

  /// PUCT variant 4's choice with first-play urgency (fixed or relative), scoring only the
  /// visited children and the best unvisited ones. An unvisited child's score does not
  /// decrease as P grows (policy_rises_with_prior: for PUCT variant 4, fpu + c_pb P with c_pb
  /// >= 0 and finite, fpu finite, and rounding is monotone), so among the unvisited children taken
  /// by decreasing prior (prior_order_) the first scores highest, and the ones that tie with it
  /// come right after it. The visited children (visited_mask_) are scored in index order. The
  /// winner is the highest score, the lower index on equal scores: the first maximum of the scan
  /// over all children, bit for bit.
  std::uint32_t select_sparse(std::uint32_t node, double fpu, double scale, double offset,
                              SelectionStats& s) const {
    const NodeStats& parent = stats_[node];
    const std::uint32_t first = parent.first_child;
    const std::uint64_t visited = visited_mask_[node];
    std::uint32_t best = first;
    double best_score = -std::numeric_limits<double>::infinity();
    for (std::uint64_t m = visited; m != 0; m &= m - 1) {
      const std::uint32_t c = first + static_cast<std::uint32_t>(std::countr_zero(m));
      s.child_visits = static_cast<std::uint32_t>(n_[c]);
      s.prior = p_[c];
      s.q = q_[c] * scale + offset;
      const double score = static_cast<double>(policy_.score(s));
      if (score > best_score) {
        best_score = score;
        best = c;
      }
    }
    const std::uint8_t* order = prior_order_.data() + first;
    bool found = false;
    double unvisited_best = 0.0;
    std::uint32_t unvisited_child = first;
    for (std::size_t k = 0; k < parent.child_count; ++k) {
      const std::uint32_t i = order[k];
      if ((visited >> i) & 1u) continue;
      s.child_visits = 0;
      s.prior = p_[first + i];
      s.q = 0.0;
      const double score = static_cast<double>(policy_.unvisited_score(fpu, s));
      if (!found) {
        found = true;
        unvisited_best = score;
        unvisited_child = first + i;
      } else if (score == unvisited_best) {
        if (first + i < unvisited_child) unvisited_child = first + i;
      } else {
        break;  // lower, and so is every later one
      }
    }
    if (found &&
        (unvisited_best > best_score || (unvisited_best == best_score && unvisited_child < best)))
      best = unvisited_child;
    return best;
  }

#if defined(__SSE2__)
  static constexpr std::uint32_t no_child = std::numeric_limits<std::uint32_t>::max();

  /// UCT's choice among `count` visited children from `first`, without a division or square
  /// root per child. A screening pass scores each child as q + (c sqrt(ln N)) * r, with the
  /// cached r = 1 / sqrt(N(s,a)), two children at a time. That score and the exact one,
  /// q + c sqrt(ln N / N(s,a)) as Uct::score computes it, each lie within a few units in the
  /// last place of the real value: |exact - screening| < 16 u M, u = 2^-53, with the magnitude
  /// M = |q scale| + |offset| + |exploration|. (With normalised Q, the normalised mean itself
  /// may round differently in the two: a compiler may fuse the scalar q * scale + offset into
  /// one FMA, but not the SSE2 pass. M covers that too.) The pass allows 2^-40 times the
  /// largest M (and 2^-1000 absolute, for subnormals), more than 500 times that bound. Every child
  /// whose screening score is within twice the allowance of the best one is a candidate: a child
  /// left out scores exactly below the winner, and every child that ties with it is kept. A lone
  /// candidate (the usual case) is the choice; two or more are scored exactly, in index order, and
  /// the first maximum wins. So the choice is that of the exact scan, bit for bit. Returns no_child
  /// (the caller then scans exactly) when the scores are not finite.
  std::uint32_t select_uct_screened(std::uint32_t first, std::size_t count, double scale,
                                    double offset, std::uint32_t parent_visits,
                                    double log_parent_visits) const {
    const double* q = q_.data() + first;
    const double* r = r_.data() + first;
    double* a = scratch_scores_.data();
    const double cs = policy_.c * detail::sqrt_log_visits(parent_visits);
    const __m128d vscale = _mm_set1_pd(scale), voffset = _mm_set1_pd(offset);
    const __m128d vcs = _mm_set1_pd(cs), sign = _mm_set1_pd(-0.0);
    __m128d best = _mm_set1_pd(-std::numeric_limits<double>::infinity());
    __m128d magnitude = _mm_setzero_pd();
    std::size_t i = 0;
    const double abs_offset = std::abs(offset);
    const __m128d vabs_offset = _mm_set1_pd(abs_offset);
    for (; i + 2 <= count; i += 2) {
      const __m128d qs = _mm_mul_pd(_mm_loadu_pd(q + i), vscale);
      const __m128d qi = _mm_add_pd(qs, voffset);
      const __m128d xi = _mm_mul_pd(vcs, _mm_loadu_pd(r + i));
      const __m128d ai = _mm_add_pd(qi, xi);
      _mm_storeu_pd(a + i, ai);
      best = _mm_max_pd(ai, best);  // a NaN score keeps the best so far
      magnitude = _mm_max_pd(
          _mm_add_pd(_mm_add_pd(_mm_andnot_pd(sign, qs), vabs_offset), _mm_andnot_pd(sign, xi)),
          magnitude);
    }
    double lanes[2], mags[2];
    _mm_storeu_pd(lanes, best);
    _mm_storeu_pd(mags, magnitude);
    double best_a = lanes[0] > lanes[1] ? lanes[0] : lanes[1];
    double mag = mags[0] > mags[1] ? mags[0] : mags[1];
    for (; i < count; ++i) {
      const double qs = q[i] * scale, xi = cs * r[i];
      a[i] = (qs + offset) + xi;
      if (a[i] > best_a) best_a = a[i];
      const double m = std::abs(qs) + abs_offset + std::abs(xi);
      if (m > mag) mag = m;
    }
    const double allowance = 0x1p-40 * mag + 0x1p-1000;
    const double threshold = best_a - 2.0 * allowance;
    if (!(std::abs(best_a) <= std::numeric_limits<double>::max()) ||
        !(mag <= std::numeric_limits<double>::max()))
      return no_child;
    SelectionStats s;
    s.log_parent_visits = log_parent_visits;
    std::uint32_t chosen = no_child;
    double chosen_score = -std::numeric_limits<double>::infinity();
    const __m128d vthreshold = _mm_set1_pd(threshold);
    // The candidates as bit masks of 64 children (no branch per child), then in index order.
    for (std::size_t base = 0; base < count; base += 64) {
      const std::size_t end = std::min(count, base + 64);
      std::uint64_t mask = 0;
      std::size_t j = base;
      for (; j + 2 <= end; j += 2)
        mask |= static_cast<std::uint64_t>(
                    _mm_movemask_pd(_mm_cmpge_pd(_mm_loadu_pd(a + j), vthreshold)))
                << (j - base);
      for (; j < end; ++j) mask |= static_cast<std::uint64_t>(a[j] >= threshold) << (j - base);
      // A lone candidate is the choice: every other child scores exactly below it.
      if (end == count && base == 0 && mask != 0 && (mask & (mask - 1)) == 0)
        return first + static_cast<std::uint32_t>(std::countr_zero(mask));
      while (mask != 0) {
        const std::size_t c = base + static_cast<std::size_t>(std::countr_zero(mask));
        mask &= mask - 1;
        s.child_visits = stats_[first + c].visits;
        s.q = q[c] * scale + offset;
        const double score = static_cast<double>(policy_.score(s));
        if (score > chosen_score) {
          chosen_score = score;
          chosen = first + static_cast<std::uint32_t>(c);
        }
      }
    }
    return chosen;
  }
#endif

  /// Recomputes the selection's caches from stats_ (after advance): means, visit counts, priors,
  /// unvisited counts, and with first-play urgency the visited prior mass, the visited masks
  /// and the prior order.
  void rebuild_selection_cache() {
    q_.resize(stats_.size());
    n_.resize(stats_.size());
    p_.resize(stats_.size());
    if constexpr (screened) r_.resize(stats_.size());
    unvisited_.resize(stats_.size());
    for (std::size_t i = 0; i < stats_.size(); ++i) {
      const NodeStats& n = stats_[i];
      q_[i] = n.visits ? n.value_sum / static_cast<double>(n.visits) : 0.0;
      n_[i] = static_cast<double>(n.visits);
      p_[i] = n.prior;
      if constexpr (screened) r_[i] = n.visits ? detail::inverse_sqrt_visits(n.visits) : 0.0;
      std::uint16_t unvisited = 0;
      for (std::uint32_t c = n.first_child; c < n.first_child + n.child_count; ++c)
        if (stats_[c].visits == 0) ++unvisited;
      unvisited_[i] = unvisited;
    }
    if (sparse_) {
      visited_mask_.assign(stats_.size(), 0);
      prior_order_.resize(stats_.size());
      for (std::size_t i = 0; i < stats_.size(); ++i) {
        const NodeStats& n = stats_[i];
        if (n.child_count == 0 || n.child_count > sparse_max_children) continue;
        for (std::uint32_t k = 0; k < n.child_count; ++k)
          if (stats_[n.first_child + k].visits != 0) visited_mask_[i] |= std::uint64_t{1} << k;
        sort_by_prior(n.first_child, n.child_count);
      }
    }
    if (fpu_.mode() == FpuMode::relative) {
      visited_prior_.resize(stats_.size());
      for (std::size_t i = 0; i < stats_.size(); ++i)
        visited_prior_[i] = sum_visited_prior(static_cast<std::uint32_t>(i));
    } else {
      visited_prior_.clear();
    }
    if (avoid_losses_) {
      // Children come after their parent: from the last node up, each node is settled after
      // all of its children. The root is never counted as lost by a parent.
      lost_.assign(stats_.size(), 0);
      lost_children_.assign(stats_.size(), 0);
      for (std::size_t i = stats_.size(); i-- > 0;) {
        const NodeStats& n = stats_[i];
        const bool lost = (i != 0 && n.terminal != 0) ||
                          (n.child_count != 0 && lost_children_[i] == n.child_count);
        lost_[i] = lost ? 1 : 0;
        if (lost && i != 0) ++lost_children_[n.parent];
      }
    }
  }

  void fill_result(std::size_t actions, std::uint64_t done, StopReason reason,
                   std::chrono::steady_clock::time_point started) {
    const NodeStats& root = stats_[0];
    const std::uint64_t total = detail::fill_root_children<HasLegalActions<D>>(
        result_, actions, root.child_count,
        [&](std::uint32_t i) -> const NodeStats& { return stats_[root.first_child + i]; });
    detail::finish_result<HasPlayer<D>>(result_, root, total, config_.root_action, done,
                                        states_.size(), max_depth_, reason, started);
    if (avoid_losses_ && root.child_count != 0 && lost_children_[0] != 0 &&
        lost_children_[0] < root.child_count)
      choose_not_lost(root);
  }

  /// avoid_proven_losses: when the root's action leads to a proven-lost child and another
  /// child is not proven lost, the action by root_action among those (the proven-lost ones
  /// counted as illegal, with no visits).
  void choose_not_lost(const NodeStats& root) {
    bool chosen_lost = false;
    for (std::uint32_t i = 0; i < root.child_count; ++i)
      if (stats_[root.first_child + i].action == result_.action)
        chosen_lost = lost_[root.first_child + i] != 0;
    if (!chosen_lost) return;
    scratch_children_.assign(result_.children.begin(), result_.children.end());
    std::uint64_t total = 0;
    for (std::uint32_t i = 0; i < root.child_count; ++i) {
      ChildStatistics& c = scratch_children_[stats_[root.first_child + i].action];
      if (lost_[root.first_child + i] != 0) {
        c.legal = false;
        c.visits = 0;
      }
      total += c.visits;
    }
    result_.action = choose_root_action(scratch_children_, total, config_.root_action);
  }

  SearchConfig config_;
  Fpu fpu_{};  // config_.effective_fpu()
  P policy_;
  std::vector<State> states_;
  std::vector<NodeStats> stats_;
  std::vector<Action> path_;
  std::vector<float> scratch_priors_;
  std::vector<double> q_;  // per node: value_sum / visits (0 unvisited), for selection
  std::vector<double> n_;  // per node: visits as a double (0 unvisited), for selection
  std::vector<float> p_;   // per node: its prior (stats_[i].prior), for selection
  std::vector<double> r_;  // per node, when `screened`: 1 / sqrt(visits) (0 unvisited)
  std::vector<std::uint16_t> unvisited_;  // per node: children not yet visited
  // Per node, with FpuMode::relative only: the prior mass of its visited children, in index
  // order (sum_visited_prior), updated when a child gets its first visit.
  std::vector<double> visited_prior_;
  // With PUCT variant 4 and first-play urgency (sparse_, see select_sparse), for nodes of at
  // most 64 children: per node, the mask of its visited children; per child slot, the order of
  // its siblings by decreasing prior (sort_by_prior).
  bool sparse_ = false;
  static constexpr std::size_t sparse_max_children = 64;  // the bits of a visited_mask_ entry
  std::vector<std::uint64_t> visited_mask_;
  std::vector<std::uint8_t> prior_order_;
  // avoid_proven_losses (avoid_losses_): per node, whether it is proven lost, and how many of
  // its children are.
  bool avoid_losses_ = false;
  std::vector<std::uint8_t> lost_;
  std::vector<std::uint16_t> lost_children_;
  std::vector<ChildStatistics> scratch_children_;  // choose_not_lost's copy of the root's
  mutable std::vector<double> scratch_scores_;     // select_uct_screened's screening scores
  std::unique_ptr<bool[]> legal_mask_;  // legal_actions() output (HasLegalActions domains)
  std::vector<Action> legal_actions_;   // the legal actions of the node being expanded
  std::size_t legal_capacity_ = 0;
  std::vector<State> reuse_states_;  // advance(): the kept subtree, swapped in
  std::vector<NodeStats> reuse_stats_;
  std::vector<std::uint32_t> reuse_order_;  // advance(): old ids in the new order
  std::size_t max_depth_ = 0;
  /// advance(action)s from an unexpanded root: the actions whose successors resume() computes.
  std::vector<Action> pending_actions_;
  double q_min_ = 0.0;  // range of non-root node means (normalize_q)
  double q_max_ = 0.0;
  SearchResult result_;
  // The stepped search (start, step).
  Phase phase_ = Phase::idle;
  bool caller_values_ = false;
  bool root_expansion_ = false;  // the pending priors are the root's first expansion
  bool value_given_ = false;
  double leaf_value_ = 0.0;
  std::uint32_t pending_node_ = 0;
  std::uint64_t step_done_ = 0;
  std::size_t step_actions_ = 0;
  std::chrono::steady_clock::time_point step_started_{};
  Budget step_budget_{};
  [[no_unique_address]] DomainEvaluation domain_evaluation_{};
};

}  // namespace lfmcts
