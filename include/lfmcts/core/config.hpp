#pragma once
/// @file config.hpp
/// Search configuration: one aggregate with named, defaulted fields and a validate().

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

namespace lfmcts {

/// How the root's action is chosen once the budget is spent.
enum class RootActionRule : std::uint8_t {
  most_visits,  ///< the most visited child; ties by higher Q, then by lower action index
  max_q,        ///< the visited child of highest Q; ties by more visits, then lower index
};

/// How selection treats a child with no visits (first-play urgency, FPU).
enum class FpuMode : std::uint8_t {
  /// Unvisited children are tried before any visited one, highest prior first (lowest action
  /// index among equal priors). The default, and the core's behaviour before FpuMode existed.
  /// If first_play_urgency is set, the mode is `fixed` instead (its meaning before FpuMode).
  unvisited_first,
  /// An unvisited child is scored by the policy's unvisited_score(first_play_urgency, ...), with
  /// the fixed value first_play_urgency (which must be set), and competes with the visited ones.
  fixed,
  /// Relative FPU (lc0, KataGo): an unvisited child is scored by the policy's
  /// unvisited_score(v, ...) with v = Q(parent) - fpu_reduction * sqrt(visited prior mass),
  /// where Q(parent) is the parent's mean value (normalised like the children's Q when
  /// normalize_q is on; 0 for a parent with no visits yet) and the visited prior mass is the
  /// sum of P(s, a) over the parent's children that have visits; v = max(v, fpu_floor) when
  /// fpu_floor is set.
  relative,
};

/// The FpuMode names, as in the enumeration: the one table every reader and writer of a name
/// uses (fpu_mode_name, the highway's configuration files).
inline constexpr std::pair<const char*, FpuMode> fpu_mode_names[] = {
    {"unvisited_first", FpuMode::unvisited_first},
    {"fixed", FpuMode::fixed},
    {"relative", FpuMode::relative}};

/// The name of an FpuMode ("unvisited_first", "fixed", "relative"; "?" for a value outside).
constexpr const char* fpu_mode_name(FpuMode m) noexcept {
  for (const auto& [name, mode] : fpu_mode_names)
    if (mode == m) return name;
  return "?";
}

/// All parameters of one search. Use designated initialisers:
/// `SearchConfig{.iterations = 500, .expansion_threshold = 5}`.
struct SearchConfig {
  /// Iterations (selection, expansion, simulation, backpropagation) per search; 0 means no
  /// iteration limit, and then time_budget_s must be positive.
  std::uint64_t iterations = 1000;
  /// Wall-clock budget per search in seconds; 0 means none. With both limits set, the search
  /// stops at whichever comes first.
  double time_budget_s = 0.0;
  /// Visits a leaf takes before it is expanded (the paper's "Min Visits", 5). 0 expands a leaf
  /// on its first visit. The root is always expanded.
  std::uint32_t expansion_threshold = 5;
  /// Upper bound on nodes in the tree; the search stops when an expansion would pass it.
  std::size_t max_nodes = std::size_t{1} << 20;
  /// Root action rule.
  RootActionRule root_action = RootActionRule::most_visits;
  /// First-play urgency, the fixed value: when set, unvisited children are scored by the
  /// policy's unvisited_score(value) instead of being tried first in prior order. Setting it
  /// with fpu_mode left at unvisited_first selects FpuMode::fixed (its meaning before fpu_mode
  /// existed); FpuMode::fixed requires it, FpuMode::relative forbids it.
  std::optional<double> first_play_urgency = std::nullopt;
  /// How unvisited children are treated (see FpuMode). Default: tried first.
  FpuMode fpu_mode = FpuMode::unvisited_first;
  /// FpuMode::relative only: the reduction below the parent's Q, before the sqrt(visited prior
  /// mass) factor. lc0 uses about 0.3 to 0.5 for values in [-1, 1]; 0 means "as good as the
  /// parent". Finite, >= 0.
  double fpu_reduction = 0.0;
  /// FpuMode::relative only: the lowest value an unvisited child takes, in reward units (on
  /// the [0, 1] scale with normalize_q, it is normalised like Q). Unset: no floor. With a floor
  /// the first-play value cannot sink with a collapsing parent: when the prior's favourite
  /// leads into a collision and drags the parent's Q below the floor, the other children are
  /// tried. Finite when set.
  std::optional<double> fpu_floor = std::nullopt;
  /// Full widening: a node with at least this many visits tries each of its unvisited children
  /// once (highest prior first, as unvisited_first does) before it revisits any, whatever the
  /// FPU mode; so every legal action is visited once a node has this many visits plus one per
  /// action. 0 (the default) turns it off; with fpu_mode = unvisited_first it changes nothing.
  std::uint32_t full_widening_visits = 0;
  /// Prior mixing, an epsilon-uniform floor: an expanded node with n children gives child a
  /// the prior (1 - prior_mix) P(s, a) + prior_mix / n (P renormalised over the legal actions
  /// first), so that no action's prior is below prior_mix / n however confident the provider.
  /// 0 (the default) leaves the prior as the provider gives it. In [0, 1].
  double prior_mix = 0.0;
  /// Normalised Q (as MuZero does): selection sees (Q - Q_min) / (Q_max - Q_min), with Q_min and
  /// Q_max the smallest and largest mean value of any non-root node of the current tree, so
  /// that the exploration constant is relative to the spread of values, whatever the reward's
  /// scale. Off by default (Q as backed up). With it, a first-play urgency is on the [0, 1]
  /// scale too. Until two different values were seen, Q is passed unchanged.
  bool normalize_q = false;

  /// Throws std::invalid_argument naming the first bad field, its value and the allowed range.
  void validate() const {
    if (!std::isfinite(time_budget_s) || time_budget_s < 0.0)
      fail("time_budget_s", std::to_string(time_budget_s), "a finite number >= 0 (seconds)");
    if (iterations == 0 && time_budget_s == 0.0)
      fail("iterations", "0",
           ">= 1, or 0 together with time_budget_s > 0 (the search needs some budget)");
    if (max_nodes < 2 || max_nodes > std::size_t{0xFFFFFFFE})
      fail("max_nodes", std::to_string(max_nodes), "2 .. 4294967294");
    if (first_play_urgency && !std::isfinite(*first_play_urgency))
      fail("first_play_urgency", std::to_string(*first_play_urgency), "a finite number or unset");
    if (fpu_mode != FpuMode::unvisited_first && fpu_mode != FpuMode::fixed &&
        fpu_mode != FpuMode::relative)
      fail("fpu_mode", std::to_string(static_cast<int>(fpu_mode)),
           "unvisited_first, fixed or relative");
    if (fpu_mode == FpuMode::fixed && !first_play_urgency)
      fail("first_play_urgency", "unset",
           "a finite number with fpu_mode = fixed (the fixed mode's value)");
    if (fpu_mode == FpuMode::relative && first_play_urgency)
      fail("first_play_urgency", std::to_string(*first_play_urgency),
           "unset with fpu_mode = relative (which takes fpu_reduction instead)");
    if (!std::isfinite(fpu_reduction) || fpu_reduction < 0.0)
      fail("fpu_reduction", std::to_string(fpu_reduction), "a finite number >= 0");
    if (fpu_floor && !std::isfinite(*fpu_floor))
      fail("fpu_floor", std::to_string(*fpu_floor), "a finite number or unset");
    if (!(prior_mix >= 0.0 && prior_mix <= 1.0))
      fail("prior_mix", std::to_string(prior_mix), "a number in [0, 1]");
    if (fpu_floor && fpu_mode != FpuMode::relative)
      fail("fpu_floor", std::to_string(*fpu_floor),
           "unset unless fpu_mode = relative (the floor of the relative first-play value)");
  }

  /// The mode in effect: `fpu_mode`, except that unvisited_first with first_play_urgency set
  /// is `fixed` (the field's meaning before fpu_mode existed).
  constexpr FpuMode effective_fpu_mode() const noexcept {
    return fpu_mode == FpuMode::unvisited_first && first_play_urgency ? FpuMode::fixed : fpu_mode;
  }

 private:
  [[noreturn]] static void fail(const char* field, const std::string& value, const char* allowed) {
    throw std::invalid_argument(std::string("SearchConfig.") + field + " = " + value +
                                ": allowed " + allowed);
  }
};

}  // namespace lfmcts
