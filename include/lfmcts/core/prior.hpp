#pragma once
/// @file prior.hpp
/// Prior providers: where P(s, a) comes from.
///
/// The search asks a provider for a node's priors exactly once, when it expands the node, and
/// keeps them on the node's children (so every provider is memoized per node: the paper's first
/// speed-up, appendix B.2). The provider contract, written once here:
///
///   template <class D> void begin(const D& domain, const typename D::State& root);
///       called once at the start of every search (a provider may precompute here);
///   template <class State> void priors(const ExpansionRequest<State>& request,
///                                      std::span<float> out);
///       writes one probability per action of `request.state` into `out` (out.size() ==
///       action count). The request also carries the node's depth, its action path from the
///       root, its node id and the already computed states of its children, so a provider can
///       batch, cache or look up by path.
///
/// Providers here, all behind that one interface:
///   - UniformPrior: 1/|A| everywhere.
///   - CallablePrior(f): f(state, out) or f(state) -> range, one single prediction per expanded
///     node.
///   - BatchedChildPrior(g): at each expansion, one call g(child_states, out) for all children
///     of the node, whose results serve when those children are expanded in turn (paper
///     appendix B.3); the root takes one single call.
///   - PrecomputedPrior(g, f, K): at begin(), one call g(states, out) for every state of the
///     full tree of depth below K (1 + |A| + ... + |A|^(K-1) states; 241 for |A| = 15, K = 3),
///     looked up by action path; single calls f past depth K (paper appendix C.2).
/// Batch callables take `std::span<const State>` and a row-major `std::span<float>` of
/// states.size() * |A| values (row i holds the probabilities of state i).

#include <algorithm>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <iterator>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "domain.hpp"

namespace lfmcts {

/// What the search tells a prior provider about the node it expands.
template <class State>
struct ExpansionRequest {
  const State& state;            ///< the node's state (open-loop: its current sample)
  std::size_t depth;             ///< the node's depth (root = 0)
  std::span<const Action> path;  ///< actions from the root to the node (size == depth)
  std::uint32_t node;            ///< the node's id in this search
  /// Its children's states, in action order (see legal); open-loop: one sample each.
  std::span<const State> children;
  std::uint32_t first_child;  ///< id of the first child; child i has id first_child + i
  /// The legal actions, ascending, for a domain with legal_actions(): child i is the successor
  /// under legal[i]. Empty for other domains: then child a is the successor under action a.
  /// Either way `out` takes one prior per action (the search renormalises over legal ones).
  std::span<const Action> legal = {};
};

/// A type that fulfils the prior-provider contract for domain D.
template <class P, class D>
concept PriorProvider = HasStateType<D> &&
    requires(P& p, const D& d, const typename D::State& s,
             const ExpansionRequest<typename D::State>& r, std::span<float> out) {
  p.begin(d, s);
  p.priors(r, out);
};

/// P(s, a) = 1/|A|.
struct UniformPrior {
  template <class D>
  void begin(const D&, const typename D::State&) noexcept {}
  template <class State>
  void priors(const ExpansionRequest<State>&, std::span<float> out) const noexcept {
    std::fill(out.begin(), out.end(), 1.0f / static_cast<float>(out.size()));
  }
};

namespace detail {
/// Calls a single-state predictor in either form: f(state, out) or f(state) -> range.
template <class F, class State>
void call_single(F& f, const State& state, std::span<float> out) {
  if constexpr (std::invocable<F&, const State&, std::span<float>>) {
    f(state, out);
  } else {
    const auto& probabilities = f(state);
    if (static_cast<std::size_t>(std::size(probabilities)) != out.size())
      throw std::length_error("lfmcts prior: the predictor returned " +
                              std::to_string(std::size(probabilities)) + " probabilities for " +
                              std::to_string(out.size()) + " actions");
    std::copy(std::begin(probabilities), std::end(probabilities), out.begin());
  }
}
}  // namespace detail

/// Any callable, one prediction per expanded node.
template <class F>
class CallablePrior {
 public:
  explicit CallablePrior(F f) : f_(std::move(f)) {}
  template <class D>
  void begin(const D&, const typename D::State&) noexcept {}
  template <class State>
  void priors(const ExpansionRequest<State>& request, std::span<float> out) {
    ++calls_;
    detail::call_single(f_, request.state, out);
  }
  /// Number of single predictions made since construction.
  std::uint64_t calls() const noexcept { return calls_; }

 private:
  F f_;
  std::uint64_t calls_ = 0;
};

/// One batch call for all children at each expansion; each child's row is kept until that child
/// is expanded. The root, having no parent batch, takes one single call.
template <class Batch, class Single>
class BatchedChildPrior {
 public:
  BatchedChildPrior(Batch batch, Single single)
      : batch_(std::move(batch)), single_(std::move(single)) {}

  template <class D>
  void begin(const D& domain, const typename D::State&) {
    actions_ = action_count_of(domain);
    have_.clear();
  }

  template <class State>
  void priors(const ExpansionRequest<State>& request, std::span<float> out) {
    const std::size_t node = request.node;
    if (node < have_.size() && have_[node]) {
      std::copy_n(rows_.begin() + static_cast<std::ptrdiff_t>(node * actions_), actions_,
                  out.begin());
    } else {
      ++single_calls_;
      detail::call_single(single_, request.state, out);
    }
    // Predict for all children now, in one batch.
    const std::size_t end = std::size_t{request.first_child} + request.children.size();
    if (have_.size() < end) {
      have_.resize(end, 0);
      rows_.resize(end * actions_);
    }
    ++batch_calls_;
    batch_(request.children,
           std::span<float>(rows_.data() + std::size_t{request.first_child} * actions_,
                            request.children.size() * actions_));
    std::fill_n(have_.begin() + request.first_child, request.children.size(), 1);
  }

  std::uint64_t batch_calls() const noexcept { return batch_calls_; }
  std::uint64_t single_calls() const noexcept { return single_calls_; }

 private:
  Batch batch_;
  Single single_;
  std::size_t actions_ = 0;
  std::vector<float> rows_;         // node id -> |A| probabilities
  std::vector<std::uint8_t> have_;  // node id -> row present
  std::uint64_t batch_calls_ = 0;
  std::uint64_t single_calls_ = 0;
};

/// One batch for every state of the tree of depth < K at the start of the search; single calls
/// for nodes at depth >= K.
template <class Batch, class Single>
class PrecomputedPrior {
 public:
  PrecomputedPrior(Batch batch, Single single, std::size_t depth = 3)
      : batch_(std::move(batch)), single_(std::move(single)), depth_(depth) {
    if (depth_ > 8)
      throw std::invalid_argument("PrecomputedPrior depth = " + std::to_string(depth_) +
                                  ": allowed 0 .. 8 (the state count grows as |A|^depth)");
  }

  /// Number of states precomputed for `actions` actions: 1 + A + ... + A^(K-1).
  static std::size_t state_count(std::size_t actions, std::size_t depth) {
    std::size_t total = 0, level = 1;
    for (std::size_t d = 0; d < depth; ++d, level *= actions) total += level;
    return total;
  }

  template <class D>
  void begin(const D& domain, const typename D::State& root) {
    static_assert(!HasLegalActions<D>,
                  "lfmcts: PrecomputedPrior steps every action of the full tree, so it is not for "
                  "domains with legal_actions(); use CallablePrior or BatchedChildPrior");
    static_assert(HasStep<D>,
                  "lfmcts: PrecomputedPrior steps the tree ahead with `step(state, action)`, which "
                  "this domain lacks (it has only the stochastic step(state, action, rng)); use "
                  "CallablePrior or BatchedChildPrior");
    using State = typename D::State;
    actions_ = action_count_of(domain);
    const std::size_t count = state_count(actions_, depth_);
    std::vector<State>& states = scratch<State>();
    states.clear();
    states.reserve(count);
    if (count > 0) states.push_back(root);
    // Breadth first: the children of state i are states A*i+1 .. A*i+A, so the index of a path
    // a_1..a_d is  sum over levels, matching index_of().
    for (std::size_t i = 0; states.size() < count; ++i)
      for (Action a = 0; a < actions_ && states.size() < count; ++a)
        states.push_back(domain.step(states[i], a));
    rows_.resize(count * actions_);
    if (count > 0) {
      ++batch_calls_;
      batch_(std::span<const State>(states), std::span<float>(rows_));
    }
  }

  template <class State>
  void priors(const ExpansionRequest<State>& request, std::span<float> out) {
    if (request.depth < depth_) {
      const std::size_t row = index_of(request.path);
      std::copy_n(rows_.begin() + static_cast<std::ptrdiff_t>(row * actions_), actions_,
                  out.begin());
    } else {
      ++single_calls_;
      detail::call_single(single_, request.state, out);
    }
  }

  /// Row of a path in the precomputed batch (breadth-first order).
  std::size_t index_of(std::span<const Action> path) const noexcept {
    std::size_t index = 0;
    for (const Action a : path) index = index * actions_ + a + 1;
    return index;
  }

  std::size_t depth() const noexcept { return depth_; }
  std::uint64_t batch_calls() const noexcept { return batch_calls_; }
  std::uint64_t single_calls() const noexcept { return single_calls_; }

 private:
  template <class State>
  static std::vector<State>& scratch() {
    thread_local std::vector<State> states;
    return states;
  }

  Batch batch_;
  Single single_;
  std::size_t depth_;
  std::size_t actions_ = 0;
  std::vector<float> rows_;
  std::uint64_t batch_calls_ = 0;
  std::uint64_t single_calls_ = 0;
};

}  // namespace lfmcts
