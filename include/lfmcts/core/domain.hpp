#pragma once
/// @file domain.hpp
/// The contract a planning domain fulfils to be searched by lfmcts::Search.
///
/// A domain `D` is a class with
///   - `typename D::State`, copyable: one node's state;
///   - an action count: either `static constexpr std::size_t action_count` (fixed at compile
///     time, as the 15 accelerations of the lane-free domain) or a member function
///     `std::size_t action_count() const` (given at run time); actions are the indices
///     0 .. action_count-1;
///   - `State step(const State&, lfmcts::Action) const`: the successor state; or, for a
///     stochastic domain, `State step(const State&, lfmcts::Action, Rng&) const`: one sampled
///     successor (HasStochasticStep), which makes the search open-loop (see search.hpp);
///   - `bool is_terminal(const State&) const`: no further actions from this state;
///   - `double evaluate(const State&, Rng&) const`: the reward of a leaf, typically a rollout
///     from it with the caller's random engine `Rng`;
///   - optionally `void legal_actions(const State&, std::span<bool>) const` (HasLegalActions)
///     and `int player(const State&) const` for two-player zero-sum games (HasPlayer).
/// All member functions are called on a `const D&`; the search never modifies the domain.
///
/// Each requirement is its own concept, and `lfmcts::check_domain<D, Rng>()` asserts them one by
/// one, so a missing member is reported by name.

#include <concepts>
#include <cstddef>
#include <cstdint>
#include <random>
#include <span>
#include <type_traits>

#include "random.hpp"

namespace lfmcts {

/// An action: an index in [0, action_count). The same 16-bit type is used in the API and in
/// the tree's storage (NodeStats::action), so action counts are at most 65535.
using Action = std::uint16_t;

/// `D::State` exists and is copyable.
template <class D>
concept HasStateType = requires {
  typename D::State;
}
&&std::copyable<typename D::State>;

/// `D::action_count` is a compile-time constant.
template <class D>
concept HasStaticActionCount = requires {
  { D::action_count } -> std::convertible_to<std::size_t>;
  typename std::integral_constant<std::size_t, D::action_count>;
};

/// `d.action_count()` gives the action count at run time.
template <class D>
concept HasDynamicActionCount = requires(const D& d) {
  { d.action_count() } -> std::convertible_to<std::size_t>;
};

/// The domain says how many actions there are, one way or the other.
template <class D>
concept HasActionCount = HasStaticActionCount<D> || HasDynamicActionCount<D>;

/// `d.step(state, action)` returns the successor state.
template <class D>
concept HasStep = HasStateType<D> && requires(const D& d, const typename D::State& s, Action a) {
  { d.step(s, a) } -> std::convertible_to<typename D::State>;
};

/// Optional, instead of or beside `step(state, action)`: `d.step(state, action, rng)` samples a
/// successor with the search's random engine: the domain is stochastic. Search then runs
/// open-loop: a node stands for the action sequence from the root, and its state is sampled
/// anew along the path on every iteration (see search.hpp). When a domain has both forms, the
/// stochastic one is used.
template <class D, class Rng>
concept HasStochasticStep = HasStateType<D> &&
    requires(const D& d, const typename D::State& s, Action a, Rng& rng) {
  { d.step(s, a, rng) } -> std::convertible_to<typename D::State>;
};

/// `d.is_terminal(state)` tells whether a state ends the episode.
template <class D>
concept HasTerminalTest = HasStateType<D> && requires(const D& d, const typename D::State& s) {
  { d.is_terminal(s) } -> std::convertible_to<bool>;
};

/// `d.evaluate(state, rng)` returns the reward of a leaf (a rollout from it).
template <class D, class Rng>
concept HasEvaluate = HasStateType<D> &&
    requires(const D& d, const typename D::State& s, Rng& rng) {
  { d.evaluate(s, rng) } -> std::convertible_to<double>;
};

/// Optional: `d.legal_actions(state, mask)` marks the legal actions of a non-terminal state. The
/// mask has one entry per action and arrives filled with `true`; the domain sets the illegal
/// ones to `false`. Illegal actions are never created as children, selected or returned.
template <class D>
concept HasLegalActions = HasStateType<D> &&
    requires(const D& d, const typename D::State& s, std::span<bool> mask) {
  d.legal_actions(s, mask);
};

/// Optional: `d.player(state)` is the player to move in a non-terminal state, 0 or 1: the domain
/// is a two-player zero-sum game. `evaluate` then returns player 0's reward, player 1's is its
/// negative, and every node's value is from the view of the player who moved into it.
template <class D>
concept HasPlayer = HasStateType<D> && requires(const D& d, const typename D::State& s) {
  { d.player(s) } -> std::convertible_to<int>;
};

namespace detail {
/// D has some member called legal_actions / player (to catch a wrong signature, which would
/// otherwise silently leave the feature off).
template <class D>
concept NamesLegalActions = requires {
  &D::legal_actions;
};
template <class D>
concept NamesPlayer = requires {
  &D::player;
};
}  // namespace detail

/// Everything lfmcts::Search needs of a domain, with random engine `Rng`.
template <class D, class Rng = DefaultRng>
concept Domain = HasStateType<D> && HasActionCount<D> &&
    (HasStep<D> || HasStochasticStep<D, Rng>)&&HasTerminalTest<D>&& HasEvaluate<D, Rng>;

/// `Rng` is a random engine: std::uniform_random_bit_generator (as lfmcts::DefaultRng is).
template <class Rng>
concept RandomEngine = std::uniform_random_bit_generator<std::remove_cvref_t<Rng>>;

/// Asserts each requirement of `Domain<D, Rng>` separately, so that the compiler names the one
/// that is missing. A missing or non-copyable State stops the checks there (the others would
/// only repeat it), and so does an engine type that is not a random engine. Called by
/// lfmcts::Search; call it yourself to check a new domain early.
template <class D, class Rng = DefaultRng>
consteval bool check_domain() {
  static_assert(RandomEngine<Rng>,
                "lfmcts: the third template argument of Search<Domain, Policy, Rng> is the random "
                "engine type (a std::uniform_random_bit_generator such as lfmcts::DefaultRng). "
                "A prior provider is not a template argument: pass it to run(domain, root, rng, "
                "prior), e.g. run(d, root, rng, lfmcts::CallablePrior(f))");
  if constexpr (RandomEngine<Rng>) {
    static_assert(HasStateType<D>,
                  "lfmcts domain: D must have a copyable member type `State` (D::State)");
    if constexpr (HasStateType<D>) {
      static_assert(HasActionCount<D>,
                    "lfmcts domain: D must give its action count, as `static constexpr "
                    "std::size_t action_count` or as `std::size_t action_count() const`");
      static_assert(HasStep<D> || HasStochasticStep<D, Rng>,
                    "lfmcts domain: D must have `State step(const State&, lfmcts::Action) const` "
                    "or, for a stochastic domain, `State step(const State&, lfmcts::Action, Rng&) "
                    "const` with the search's random engine type Rng");
      static_assert(HasTerminalTest<D>,
                    "lfmcts domain: D must have `bool is_terminal(const State&) const`");
      static_assert(HasEvaluate<D, Rng>,
                    "lfmcts domain: D must have `double evaluate(const State&, Rng&) const` for "
                    "the search's random engine type Rng");
      static_assert(!detail::NamesLegalActions<D> || HasLegalActions<D>,
                    "lfmcts domain: D's legal_actions must be `void legal_actions(const State&, "
                    "std::span<bool>) const`");
      static_assert(!detail::NamesPlayer<D> || HasPlayer<D>,
                    "lfmcts domain: D's player must be `int player(const State&) const`");
    }
  }
  return RandomEngine<Rng> && Domain<D, Rng>;
}

/// check_domain<D, Rng>() as a statement: `lfmcts::assert_domain<MyDomain>();` checks the
/// domain where it is written, with no value to discard (check_domain's bool is for
/// `static_assert(lfmcts::check_domain<D>())` and `if constexpr`).
template <class D, class Rng = DefaultRng>
consteval void assert_domain() {
  [[maybe_unused]] constexpr bool ok = check_domain<D, Rng>();
}

/// The action count of a domain, whichever way it is given.
template <class D>
requires HasActionCount<D>
constexpr std::size_t action_count_of([[maybe_unused]] const D& domain) {
  if constexpr (HasStaticActionCount<D>) {
    return D::action_count;
  } else {
    return static_cast<std::size_t>(domain.action_count());
  }
}

}  // namespace lfmcts
