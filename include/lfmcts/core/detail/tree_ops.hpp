#pragma once
/// @file tree_ops.hpp
/// The parts of one MCTS iteration that every search shares, written once: Search
/// (search.hpp) and TreeParallelSearch (tree_parallel.hpp) call them on their own node storage,
/// and RootParallelSearch owns Search objects. A fix here reaches all of them.
///
/// - legal_children: the children a node gets (every action, or the legal ones), with the
///   domain's contract checked;
/// - set_child_priors: the prior provider's contract (finite, >= 0) and the renormalisation
///   over the legal actions;
/// - selection over a view of one node's children (plain or atomic statistics):
///   unvisited_by_prior (the unvisited-first rule and full widening), first_play_value (FPU),
///   argmax_score (the policy's score, scanned in index order);
/// - fill_root_children and finish_result: the SearchResult of a root.
/// Search's SSE2 kernels and sparse PUCT selection are fast paths over the same formulas; their
/// choices equal argmax_score's bit for bit (tests/core/golden.cpp, screening and sparse tests).

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "../config.hpp"
#include "../domain.hpp"
#include "../policy.hpp"
#include "../result.hpp"

namespace lfmcts::detail {

/// domain.player(state), checked to be 0 or 1 (Search and TreeParallelSearch).
template <class D, class State>
std::uint8_t checked_player(const D& domain, const State& state, std::uint32_t node) {
  const int p = static_cast<int>(domain.player(state));
  if (p != 0 && p != 1)
    throw std::logic_error("lfmcts domain: player() returned " + std::to_string(p) + " at node " +
                           std::to_string(node) + "; allowed 0 or 1");
  return static_cast<std::uint8_t>(p);
}

/// f(visits) for a visit count: looked up in a table of f(1 .. 1023) made once by calling f (so
/// the same values), f called for larger counts; 0 for no visits.
template <double (*F)(std::uint32_t)>
inline double tabled_visits(std::uint32_t visits) noexcept {
  constexpr std::uint32_t table_size = 1024;
  static const auto table = [] {
    std::array<double, table_size> t{};
    for (std::uint32_t i = 1; i < table_size; ++i) t[i] = F(i);
    return t;
  }();
  return visits < table_size ? table[visits] : F(visits);  // table[0] is 0
}

inline double ln_of(std::uint32_t n) noexcept {
  return std::log(static_cast<double>(n));
}
inline double inverse_sqrt_of(std::uint32_t n) noexcept {
  return 1.0 / std::sqrt(static_cast<double>(n));
}
inline double sqrt_ln_of(std::uint32_t n) noexcept {
  return std::sqrt(ln_of(n));
}

/// ln(N), 0 for no visits (tabled).
inline double log_visits(std::uint32_t visits) noexcept {
  return tabled_visits<ln_of>(visits);
}
/// 1 / sqrt(N), 0 for no visits (tabled).
inline double inverse_sqrt_visits(std::uint32_t visits) noexcept {
  return tabled_visits<inverse_sqrt_of>(visits);
}
/// sqrt(ln N), 0 for no visits (tabled).
inline double sqrt_log_visits(std::uint32_t visits) noexcept {
  return tabled_visits<sqrt_ln_of>(visits);
}

/// The error for a negative or non-finite prior (Search and TreeParallelSearch).
[[noreturn, gnu::cold, gnu::noinline]] inline void bad_prior(std::uint32_t node, std::size_t depth,
                                                             Action a, float value) {
  char text[48];
  std::snprintf(text, sizeof text, "%g", static_cast<double>(value));
  throw std::invalid_argument("lfmcts prior: P(s, a = " + std::to_string(a) + ") = " + text +
                              " at node " + std::to_string(node) + " (depth " +
                              std::to_string(depth) +
                              "); priors must be finite and >= 0 (they need not sum to 1)");
}

/// The children of a node at `state` (id `node`, depth `depth`): with legal_actions, the legal
/// ones into `legal` (via `mask`, room for `actions`), and their count; without, `actions`.
/// A non-terminal node with no legal action is the domain's error (std::logic_error).
template <class D, class State>
std::size_t legal_children([[maybe_unused]] const D& domain, [[maybe_unused]] const State& state,
                           std::size_t actions, [[maybe_unused]] bool* mask,
                           [[maybe_unused]] std::vector<Action>& legal,
                           [[maybe_unused]] std::uint32_t node,
                           [[maybe_unused]] std::uint16_t depth) {
  if constexpr (HasLegalActions<D>) {
    std::fill_n(mask, actions, true);
    domain.legal_actions(state, std::span<bool>(mask, actions));
    legal.clear();
    for (std::size_t a = 0; a < actions; ++a)
      if (mask[a]) legal.push_back(static_cast<Action>(a));
    if (legal.empty())
      throw std::logic_error("lfmcts domain: legal_actions marks no action legal at node " +
                             std::to_string(node) + " (depth " + std::to_string(depth) +
                             "), which is not terminal (or is the root)");
    return legal.size();
  } else {
    return actions;
  }
}

/// Checks the prior provider's output `out` (one value per action; finite and >= 0, not
/// necessarily summing to 1: anything else is bad_prior) and gives child i its prior through
/// set(i, p): out[a] for every action, or, with legal actions `legal`, out renormalised over
/// them (uniform over them when they have no mass at all). With `mix` > 0
/// (SearchConfig::prior_mix) each of the n children then gets (1 - mix) p + mix / n.
template <bool Legal, class Set>
void set_child_priors(std::span<const float> out, std::span<const Action> legal, std::uint32_t node,
                      std::uint16_t depth, double mix, Set&& set) {
  for (std::size_t a = 0; a < out.size(); ++a)
    if (!(out[a] >= 0.0f && out[a] <= std::numeric_limits<float>::max()))
      bad_prior(node, depth, static_cast<Action>(a), out[a]);
  const std::size_t count = Legal ? legal.size() : out.size();
  auto give = [&](std::size_t i, float p) {
    if (mix > 0.0)
      p = static_cast<float>((1.0 - mix) * static_cast<double>(p) +
                             mix / static_cast<double>(count));
    set(i, p);
  };
  if constexpr (Legal) {
    double mass = 0.0;
    for (const Action a : legal) mass += static_cast<double>(out[a]);
    for (std::size_t i = 0; i < count; ++i)
      give(i, mass > 0.0 ? static_cast<float>(static_cast<double>(out[legal[i]]) / mass)
                         : 1.0f / static_cast<float>(count));
  } else {
    for (std::size_t a = 0; a < count; ++a) give(a, out[a]);
  }
}

/// A view of one node's children for selection, as Search's plain arrays and
/// TreeParallelSearch's atomics provide it:
///   count(), visits(i), prior(i), mean(i, visits) (the child's value_sum / visits, read with
///   the visits just read), parent_visits(), parent_mean() (the parent's value_sum / visits,
///   for the player to move at the parent; only called with parent_visits() > 0),
///   visited_prior() (the prior mass of the visited children, summed in index order).

/// Selection's default: no child is left out.
struct KeepAll {
  constexpr bool operator()(std::uint32_t) const noexcept { return false; }
};

/// The unvisited child of highest prior (the lowest index among equals), or count() when every
/// child has visits: the paper's unvisited-first rule, and full widening. Children for which
/// `skip(i)` is true are left out (SearchConfig::avoid_proven_losses).
template <class View, class Skip = KeepAll>
std::uint32_t unvisited_by_prior(const View& v, Skip skip = {}) {
  const std::uint32_t count = v.count();
  std::uint32_t best = count;
  float best_prior = -1.0f;  // priors are finite and >= 0: any unvisited child beats it
  for (std::uint32_t i = 0; i < count; ++i)
    if (v.visits(i) == 0 && !skip(i) && v.prior(i) > best_prior) {
      best = i;
      best_prior = v.prior(i);
    }
  return best;
}

/// Whether selection takes the unvisited children first at a node with `parent_visits` visits:
/// always under FpuMode::unvisited_first, and once full_widening_visits is reached.
inline bool unvisited_first_at(const Fpu& fpu, const SearchConfig& config,
                               std::uint32_t parent_visits) noexcept {
  return fpu.mode() == FpuMode::unvisited_first ||
         (config.full_widening_visits != 0 && parent_visits >= config.full_widening_visits);
}

/// How selection sees a mean: as it is (a search without normalize_q) ...
struct SameQ {
  double operator()(double q) const noexcept { return q; }
};
/// ... or mapped onto [0, 1] by the tree's value range, q * scale + offset (normalize_q).
struct ScaledQ {
  double scale = 1.0;
  double offset = 0.0;
  double operator()(double q) const noexcept { return q * scale + offset; }
};

/// The value that stands in for an unvisited child's Q (FpuMode fixed or relative; Q as `map`
/// shows it to selection): fixed, the fixed value; relative, the parent's mean minus the
/// reduction times sqrt(visited prior mass), at least the floor.
template <class View, class QMap>
double first_play_value(const View& v, const Fpu& fpu, QMap map) {
  if (fpu.mode() == FpuMode::fixed) return fpu.value();
  const double visited_prior = v.visited_prior();
  double parent_q = 0.0;
  if (v.parent_visits() > 0) parent_q = map(v.parent_mean());
  const double value = parent_q - fpu.reduction() * std::sqrt(visited_prior);
  return fpu.floor() ? std::max(value, map(*fpu.floor())) : value;
}

/// The child of highest score under `policy` (the first among equals): visited children score
/// policy.score with Q = map(mean), unvisited ones policy.unvisited_score(fpu). `s` carries the
/// parent's visits and their logarithm. Children for which `skip(i)` is true are left out (at
/// least one must not be).
template <class View, class P, class QMap, class Skip = KeepAll>
std::uint32_t argmax_score(const View& v, const P& policy, double fpu, QMap map, SelectionStats s,
                           Skip skip = {}) {
  const std::uint32_t count = v.count();
  std::uint32_t best = 0;
  while (best + 1 < count && skip(best)) ++best;  // the first child not left out
  double best_score = -std::numeric_limits<double>::infinity();
  for (std::uint32_t i = 0; i < count; ++i) {
    if (skip(i)) continue;
    const std::uint32_t visits = v.visits(i);
    s.child_visits = visits;
    s.prior = v.prior(i);
    double score;
    if (visits == 0) {
      s.q = 0.0;
      score = static_cast<double>(policy.unvisited_score(fpu, s));
    } else {
      s.q = map(v.mean(i, visits));
      score = static_cast<double>(policy.score(s));
    }
    if (score > best_score) {
      best_score = score;
      best = i;
    }
  }
  return best;
}

/// The result's per-action statistics and visit distribution from the root's `child_count`
/// children, child(i) giving child i's NodeStats; returns the root children's total visits.
/// With legal actions the actions without a child are marked illegal.
template <bool Legal, class Child>
std::uint64_t fill_root_children(SearchResult& r, std::size_t actions, std::uint32_t child_count,
                                 Child&& child) {
  r.children.resize(actions);
  r.visit_distribution.resize(actions);
  for (std::size_t a = 0; a < actions; ++a)
    r.children[a] = ChildStatistics{static_cast<Action>(a), 0, 0.0, 0.0f, !Legal};
  std::uint64_t total = 0;
  for (std::uint32_t i = 0; i < child_count; ++i) {
    const NodeStats c = child(i);
    r.children[c.action] =
        ChildStatistics{c.action, c.visits, c.visits ? c.value_sum / c.visits : 0.0, c.prior};
    total += c.visits;
  }
  for (std::size_t a = 0; a < actions; ++a)
    r.visit_distribution[a] = total ? static_cast<float>(static_cast<double>(r.children[a].visits) /
                                                         static_cast<double>(total))
                                    : 0.0f;
  return total;
}

/// The rest of a root's SearchResult: its value for the player to move (two players: the
/// root's sum is kept for the player who moved into it, so it is negated), the action by
/// `rule`, and the run's counts.
template <bool TwoPlayers>
void finish_result(SearchResult& r, const NodeStats& root, std::uint64_t total_visits,
                   RootActionRule rule, std::uint64_t iterations, std::size_t nodes,
                   std::size_t max_depth, StopReason reason,
                   std::chrono::steady_clock::time_point started) {
  r.root_value = root.visits ? root.value_sum / root.visits : 0.0;
  if constexpr (TwoPlayers) r.root_value = -r.root_value;
  r.action = choose_root_action(r.children, total_visits, rule);
  r.iterations = iterations;
  r.nodes = nodes;
  r.max_depth = max_depth;
  r.stop_reason = reason;
  r.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
}

}  // namespace lfmcts::detail
