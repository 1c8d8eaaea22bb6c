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
///   - `State step(const State&, lfmcts::Action) const`: the successor state;
///   - `bool is_terminal(const State&) const`: no further actions from this state;
///   - `double evaluate(const State&, Rng&) const`: the reward of a leaf, typically a rollout
///     from it with the caller's random engine `Rng`.
/// All member functions are called on a `const D&`; the search never modifies the domain.
///
/// Each requirement is its own concept, and `lfmcts::check_domain<D, Rng>()` asserts them one by
/// one, so a missing member is reported by name.

#include <concepts>
#include <cstddef>
#include <cstdint>
#include <type_traits>

#include "random.hpp"

namespace lfmcts {

/// An action: an index in [0, action_count).
using Action = std::uint32_t;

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

/// Everything lfmcts::Search needs of a domain, with random engine `Rng`.
template <class D, class Rng = DefaultRng>
concept Domain =
    HasStateType<D> && HasActionCount<D> && HasStep<D> && HasTerminalTest<D> && HasEvaluate<D, Rng>;

/// Asserts each requirement of `Domain<D, Rng>` separately, so that the compiler names the one
/// that is missing. Called by lfmcts::Search; call it yourself to check a new domain early.
template <class D, class Rng = DefaultRng>
consteval bool check_domain() {
  static_assert(HasStateType<D>,
                "lfmcts domain: D must have a copyable member type `State` (D::State)");
  static_assert(HasActionCount<D>,
                "lfmcts domain: D must give its action count, as `static constexpr std::size_t "
                "action_count` or as `std::size_t action_count() const`");
  static_assert(HasStep<D>,
                "lfmcts domain: D must have `State step(const State&, lfmcts::Action) const`");
  static_assert(HasTerminalTest<D>,
                "lfmcts domain: D must have `bool is_terminal(const State&) const`");
  static_assert(HasEvaluate<D, Rng>,
                "lfmcts domain: D must have `double evaluate(const State&, Rng&) const` for the "
                "search's random engine type Rng");
  return true;
}

/// The action count of a domain, whichever way it is given.
template <class D>
requires HasActionCount<D>
constexpr std::size_t action_count_of(const D& domain) {
  if constexpr (HasStaticActionCount<D>) {
    (void)domain;
    return D::action_count;
  } else {
    return static_cast<std::size_t>(domain.action_count());
  }
}

}  // namespace lfmcts
