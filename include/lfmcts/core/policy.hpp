#pragma once
/// @file policy.hpp
/// Selection policies: the score the tree policy maximises over a node's children.
///
///   UCT (Kocsis & Szepesvari 2006):
///     score(s,a) = Q(s,a) + C * sqrt(ln N(s) / N(s,a))
///   PUCT variant 4 (Kemmerling et al. 2023; the paper's equation 1):
///     score(s,a) = Q(s,a) + C_b * sqrt(ln N(s) / N(s,a)) + C_pb * P(s,a) / (N(s,a) + 1)
///   PUCT as in AlphaZero (Silver et al. 2018):
///     score(s,a) = Q(s,a) + C * P(s,a) * sqrt(max(N(s), 1)) / (1 + N(s,a))
///
/// Q(s,a) is the mean backed-up reward of the child, N(s) the parent's visit count, N(s,a) the
/// child's, P(s,a) the child's prior probability.
///
/// The policy contract (written once, here): a policy is a copyable type with
///   - `double score(const SelectionStats&) const` for a visited child (child_visits >= 1), and
///   - `double unvisited_score(double fpu, const SelectionStats&) const` for a child with no
///     visits, used only when first-play urgency is on (SearchConfig::fpu = Fpu::fixed or
///     Fpu::relative); `fpu` is the value that stands in for the child's Q (the fixed value,
///     or the parent's Q minus the reduction).
/// With FpuMode::unvisited_first (the default) the search never scores unvisited children: it
/// tries them first, in descending prior order (lowest action index among equal priors).
/// Ties between equal scores go to the lowest action index.
///
/// A policy may also have `void validate() const`, which the searches call on construction:
/// the built-in ones refuse a constant that is not finite and >= 0 (std::invalid_argument naming
/// the field), since a NaN or infinite constant would collapse the search onto one child.
///
/// Optional properties let the search take a faster path to the same choice, bit for bit; the
/// built-in policies declare them, a user's policy may:
///   - `template <class V> V visited_score(V q, V log_parent_visits, V child_visits, V prior)
///     const`: the visited score as a formula over a number type, with score(s) equal to it
///     over doubles. Selection then evaluates the formula two children at a time (over SSE2
///     lanes, detail/lanes.hpp) when every child has visits: the fast path is the formula
///     itself, written once. Write `using std::sqrt;` and call `sqrt` unqualified.
///   - `static constexpr bool unvisited_score_rises_with_prior = true`: unvisited_score(fpu, s)
///     depends on s.prior alone (for a given fpu) and does not decrease as it grows (PUCT
///     variant 4's fpu + C_pb P with C_pb >= 0). Selection may then take the unvisited children
///     by decreasing prior and stop at the first lower score (policy_rises_with_prior).
///   - `static constexpr bool uct_screening = true`, for the score Q + c sqrt(ln N(s) /
///     N(s,a)) with a member `c`: selection may screen the children with a cached 1 /
///     sqrt(N(s,a)) before it scores the likely winners exactly (policy_uct_screening).

#include <cmath>
#include <concepts>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace lfmcts {

namespace detail {
inline void check_policy_constant(const char* field, double v) {
  if (!(std::isfinite(v) && v >= 0.0))
    throw std::invalid_argument(std::string("lfmcts::") + field + " = " + std::to_string(v) +
                                ": allowed a finite number >= 0");
}
}  // namespace detail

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

  /// Q + C sqrt(ln N(s) / N(s,a)), over a number type (see the file comment).
  template <class V>
  V visited_score(V q, V log_parent_visits, V child_visits, V /*prior*/) const noexcept {
    using std::sqrt;
    return q + c * sqrt(log_parent_visits / child_visits);
  }
  double score(const SelectionStats& s) const noexcept {
    return visited_score(s.q, s.log_parent_visits, static_cast<double>(s.child_visits),
                         static_cast<double>(s.prior));
  }
  static constexpr bool uct_screening = true;
  /// First-play urgency: the unvisited child scores the given constant (Gelly & Wang 2006).
  double unvisited_score(double fpu, const SelectionStats&) const noexcept { return fpu; }
  /// Throws std::invalid_argument unless c is finite and >= 0.
  void validate() const { detail::check_policy_constant("Uct.c", c); }
};

/// PUCT "variant 4": UCT plus a prior bonus that decays with the child's visits.
struct PuctVariant4 {
  double c_b = 1.4142135623730951;  ///< exploration constant C_b
  double c_pb = 1.0;                ///< prior weight C_pb

  /// Q + C_b sqrt(ln N(s) / N(s,a)) + C_pb P / (N(s,a) + 1), over a number type.
  template <class V>
  V visited_score(V q, V log_parent_visits, V child_visits, V prior) const noexcept {
    using std::sqrt;
    return q + c_b * sqrt(log_parent_visits / child_visits) + c_pb * prior / (child_visits + 1.0);
  }
  double score(const SelectionStats& s) const noexcept {
    return visited_score(s.q, s.log_parent_visits, static_cast<double>(s.child_visits),
                         static_cast<double>(s.prior));
  }
  /// fpu + C_pb P rises with P (C_pb >= 0, which validate() requires).
  static constexpr bool unvisited_score_rises_with_prior = true;
  /// First-play urgency: the constant in place of Q and the UCT term; the prior bonus stays,
  /// with N(s,a) = 0.
  double unvisited_score(double fpu, const SelectionStats& s) const noexcept {
    return fpu + c_pb * static_cast<double>(s.prior);
  }
  /// Throws std::invalid_argument unless c_b and c_pb are finite and >= 0.
  void validate() const {
    detail::check_policy_constant("PuctVariant4.c_b", c_b);
    detail::check_policy_constant("PuctVariant4.c_pb", c_pb);
  }
};

/// PUCT as AlphaZero uses it: the prior spreads the exploration, which grows with sqrt(N(s)).
/// N(s) is the parent's visit count (its visits as a leaf before expansion included), floored at
/// 1 so that the prior still orders the children on the parent's first selection.
struct PuctAlphaZero {
  double c = 1.25;  ///< exploration constant C (c_1 = 1.25 in MuZero; for values in [0, 1])

  double score(const SelectionStats& s) const noexcept {
    return s.q + exploration(s) / (static_cast<double>(s.child_visits) + 1.0);
  }
  /// First-play urgency: the given value in place of Q, with N(s,a) = 0.
  double unvisited_score(double fpu, const SelectionStats& s) const noexcept {
    return fpu + exploration(s);
  }
  /// Throws std::invalid_argument unless c is finite and >= 0.
  void validate() const { detail::check_policy_constant("PuctAlphaZero.c", c); }

 private:
  double exploration(const SelectionStats& s) const noexcept {
    const double n = s.parent_visits > 0 ? static_cast<double>(s.parent_visits) : 1.0;
    return c * static_cast<double>(s.prior) * std::sqrt(n);
  }
};

/// A type that fulfils the selection-policy contract above.
template <class P>
concept SelectionPolicy = std::copyable<P> && requires(const P& p, const SelectionStats& s) {
  { p.score(s) } -> std::convertible_to<double>;
  { p.unvisited_score(0.0, s) } -> std::convertible_to<double>;
};

/// Whether a policy declares unvisited_score_rises_with_prior (see the file comment).
template <class P>
inline constexpr bool policy_rises_with_prior = requires {
  requires P::unvisited_score_rises_with_prior;
};

/// Whether a policy declares uct_screening (see the file comment).
template <class P>
inline constexpr bool policy_uct_screening = requires(const P& p) {
  requires P::uct_screening;
  { p.c } -> std::convertible_to<double>;
};

/// Calls p.validate() when the policy has one (a user's policy need not).
template <class P>
void validate_policy(const P& p) {
  if constexpr (requires { p.validate(); }) p.validate();
}

static_assert(SelectionPolicy<Uct>);
static_assert(SelectionPolicy<PuctVariant4>);
static_assert(SelectionPolicy<PuctAlphaZero>);

}  // namespace lfmcts
