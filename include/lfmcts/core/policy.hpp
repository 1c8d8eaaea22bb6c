#pragma once
/// @file policy.hpp
/// Selection policies: the score the tree policy maximises over a node's children.
///
///   UCT (Kocsis & Szepesvari 2006):
///     score(s,a) = Q(s,a) + C * sqrt(ln N(s) / N(s,a))
///   PUCT variant 4 (Kemmerling et al. 2023; the paper's equation 1):
///     score(s,a) = Q(s,a) + C_b * sqrt(ln N(s) / N(s,a)) + C_pb * P(s,a) / (N(s,a) + 1)
///
/// Q(s,a) is the mean backed-up reward of the child, N(s) the parent's visit count, N(s,a) the
/// child's, P(s,a) the child's prior probability.
///
/// The policy contract (written once, here): a policy is a copyable type with
///   - `double score(const SelectionStats&) const` for a visited child (child_visits >= 1), and
///   - `double unvisited_score(double first_play_urgency, const SelectionStats&) const`, used
///     only when SearchConfig::first_play_urgency is set, for a child with no visits.
/// Without first-play urgency the search never scores unvisited children: it tries them first,
/// in descending prior order (lowest action index among equal priors).
/// Ties between equal scores go to the lowest action index.

#include <cmath>
#include <concepts>
#include <cstdint>

namespace lfmcts {

/// What a selection policy sees of one child.
struct SelectionStats {
  double q = 0.0;                   ///< mean reward of the child, Q(s,a)
  double log_parent_visits = 0.0;   ///< ln N(s), computed once per selection step
  std::uint32_t parent_visits = 0;  ///< N(s)
  std::uint32_t child_visits = 0;   ///< N(s,a)
  float prior = 0.0f;               ///< P(s,a)
};

/// Upper Confidence bound applied to Trees.
struct Uct {
  double c = 1.4142135623730951;  ///< exploration constant C (sqrt 2 for rewards in [0, 1])

  double score(const SelectionStats& s) const noexcept {
    return s.q + c * std::sqrt(s.log_parent_visits / static_cast<double>(s.child_visits));
  }
  /// First-play urgency: the unvisited child scores the given constant (Gelly & Wang 2006).
  double unvisited_score(double fpu, const SelectionStats&) const noexcept { return fpu; }
};

/// PUCT "variant 4": UCT plus a prior bonus that decays with the child's visits.
struct PuctVariant4 {
  double c_b = 1.4142135623730951;  ///< exploration constant C_b
  double c_pb = 1.0;                ///< prior weight C_pb

  double score(const SelectionStats& s) const noexcept {
    const double n = static_cast<double>(s.child_visits);
    return s.q + c_b * std::sqrt(s.log_parent_visits / n) +
           c_pb * static_cast<double>(s.prior) / (n + 1.0);
  }
  /// First-play urgency: the constant in place of Q and the UCT term; the prior bonus stays,
  /// with N(s,a) = 0.
  double unvisited_score(double fpu, const SelectionStats& s) const noexcept {
    return fpu + c_pb * static_cast<double>(s.prior);
  }
};

/// A type that fulfils the selection-policy contract above.
template <class P>
concept SelectionPolicy = std::copyable<P> && requires(const P& p, const SelectionStats& s) {
  { p.score(s) } -> std::convertible_to<double>;
  { p.unvisited_score(0.0, s) } -> std::convertible_to<double>;
};

static_assert(SelectionPolicy<Uct>);
static_assert(SelectionPolicy<PuctVariant4>);

}  // namespace lfmcts
