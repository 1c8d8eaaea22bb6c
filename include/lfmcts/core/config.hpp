#pragma once
/// @file config.hpp
/// Search configuration: one aggregate with named, defaulted fields and a validate().

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>

#include "detail/format.hpp"

namespace lfmcts {

/// How the root's action is chosen once the budget is spent.
enum class RootActionRule : std::uint8_t {
  most_visits,  ///< the most visited child; ties by higher Q, then by lower action index
  max_q,        ///< the visited child of highest Q; ties by more visits, then lower index
};

/// How selection treats a child with no visits (first-play urgency, FPU): the kind of an Fpu.
enum class FpuMode : std::uint8_t {
  /// Unvisited children are tried before any visited one, highest prior first (lowest action
  /// index among equal priors). The default (Fpu::unvisited_first()).
  unvisited_first,
  /// An unvisited child is scored by the policy's unvisited_score(value, ...) with a fixed
  /// value (Fpu::fixed(value)), and competes with the visited ones.
  fixed,
  /// Relative FPU (lc0, KataGo; Fpu::relative(reduction, floor)): an unvisited child is scored
  /// by the policy's unvisited_score(v, ...) with v = Q(parent) - reduction * sqrt(visited
  /// prior mass), where Q(parent) is the parent's mean value (normalised like the children's Q
  /// when normalize_q is on; 0 for a parent with no visits yet) and the visited prior mass is
  /// the sum of P(s, a) over the parent's children that have visits; v = max(v, floor) when a
  /// floor is set.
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

/// First-play urgency as one value: the rule for a child with no visits and its parameters,
/// made by one of three factories, so that no combination of fields can be inconsistent.
/// `SearchConfig{.fpu = Fpu::relative(0.1, 0.0)}`. SearchConfig::validate() checks that the
/// numbers are finite (and the reduction >= 0).
class Fpu {
 public:
  /// Unvisited children first, in prior order (FpuMode::unvisited_first). The default.
  constexpr Fpu() noexcept = default;
  static constexpr Fpu unvisited_first() noexcept { return Fpu{}; }
  /// A fixed value in reward units (on the [0, 1] scale with normalize_q) that stands in for
  /// an unvisited child's Q (FpuMode::fixed).
  static constexpr Fpu fixed(double value) noexcept {
    Fpu f;
    f.mode_ = FpuMode::fixed;
    f.value_ = value;
    return f;
  }
  /// The parent's Q minus `reduction` times sqrt(visited prior mass) (FpuMode::relative).
  /// lc0 uses a reduction of about 0.3 to 0.5 for values in [-1, 1]; 0 means "as good as the
  /// parent". `floor`, when set, is the lowest value an unvisited child takes, in reward units
  /// (normalised like Q with normalize_q): with it the first-play value cannot sink with a
  /// collapsing parent, so when the prior's favourite leads into a collision and drags the
  /// parent's Q below the floor, the other children are tried.
  static constexpr Fpu relative(double reduction,
                                std::optional<double> floor = std::nullopt) noexcept {
    Fpu f;
    f.mode_ = FpuMode::relative;
    f.value_ = reduction;
    f.floor_ = floor;
    return f;
  }

  constexpr FpuMode mode() const noexcept { return mode_; }
  /// FpuMode::fixed: the value; otherwise 0.
  constexpr double value() const noexcept { return mode_ == FpuMode::fixed ? value_ : 0.0; }
  /// FpuMode::relative: the reduction; otherwise 0.
  constexpr double reduction() const noexcept { return mode_ == FpuMode::relative ? value_ : 0.0; }
  /// FpuMode::relative: the floor, if set; otherwise unset.
  constexpr std::optional<double> floor() const noexcept { return floor_; }

  friend constexpr bool operator==(const Fpu&, const Fpu&) noexcept = default;

  /// "unvisited_first", "fixed(0.5)", "relative(0.1)", "relative(0.1, floor 0)".
  std::string to_string() const {
    using detail::num;
    switch (mode_) {
      case FpuMode::fixed:
        return "fixed(" + num(value_) + ")";
      case FpuMode::relative:
        return "relative(" + num(value_) + (floor_ ? ", floor " + num(*floor_) : "") + ")";
      default:
        return "unvisited_first";
    }
  }

 private:
  FpuMode mode_ = FpuMode::unvisited_first;
  double value_ = 0.0;  // fixed: the value; relative: the reduction
  std::optional<double> floor_ = std::nullopt;
};

namespace detail {

/// The type of SearchConfig's deprecated FPU fields (first_play_urgency, fpu_mode,
/// fpu_reduction, fpu_floor): assigning or reading one warns, default construction and copies
/// do not. Kept for one release.
template <class T>
class DeprecatedFpuField {
 public:
  constexpr DeprecatedFpuField() noexcept = default;
  template <class U>
  requires std::is_convertible_v<U, T>
  [[deprecated(
      "SearchConfig's first_play_urgency, fpu_mode, fpu_reduction and fpu_floor are "
      "deprecated: use SearchConfig::fpu = Fpu::fixed(value), Fpu::relative(reduction, floor) "
      "or Fpu::unvisited_first()")]] constexpr DeprecatedFpuField(U&& v)  // NOLINT: implicit
      : value_(std::forward<U>(v)) {}
  template <class U>
  requires std::is_convertible_v<U, T>
  [[deprecated(
      "use SearchConfig::fpu (an Fpu) instead of this field")]] constexpr DeprecatedFpuField&
  operator=(U&& v) {
    value_ = std::forward<U>(v);
    return *this;
  }
  [[deprecated("use SearchConfig::fpu (an Fpu) instead of this field")]] constexpr
  operator const T&() const noexcept {  // NOLINT: implicit, as the field's old type
    return value_;
  }
  [[deprecated("use SearchConfig::fpu (an Fpu) instead of this field")]] constexpr const auto&
  operator*() const noexcept {
    if constexpr (requires { *value_; })
      return *value_;
    else
      return value_;
  }
  [[deprecated("use SearchConfig::fpu (an Fpu) instead of this field")]] constexpr bool has_value()
      const noexcept {
    if constexpr (requires { value_.has_value(); })
      return value_.has_value();
    else
      return true;
  }
  [[deprecated("use SearchConfig::fpu (an Fpu) instead of this field")]] constexpr explicit
  operator bool() const noexcept {
    if constexpr (requires { value_.has_value(); })
      return value_.has_value();
    else
      return static_cast<bool>(value_);
  }

  /// The value, without a warning: for SearchConfig's own translation.
  constexpr const T& stored() const noexcept { return value_; }

 private:
  T value_{};
};

}  // namespace detail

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
  /// First-play urgency: how selection treats a child with no visits (see Fpu). Default:
  /// unvisited children first, in prior order.
  Fpu fpu = Fpu::unvisited_first();
  /// Deprecated (one release): `fpu = Fpu::fixed(value)`. Set alone (fpu_mode left at
  /// unvisited_first) it meant FpuMode::fixed with this value.
  detail::DeprecatedFpuField<std::optional<double>> first_play_urgency{};
  /// Deprecated (one release): the mode of `fpu` (Fpu::fixed, Fpu::relative).
  detail::DeprecatedFpuField<FpuMode> fpu_mode{};
  /// Deprecated (one release): `fpu = Fpu::relative(reduction)`.
  detail::DeprecatedFpuField<double> fpu_reduction{};
  /// Deprecated (one release): `fpu = Fpu::relative(reduction, floor)`.
  detail::DeprecatedFpuField<std::optional<double>> fpu_floor{};
  /// Full widening: a node with at least this many visits tries each of its unvisited children
  /// once (highest prior first, as unvisited_first does) before it revisits any, whatever the
  /// FPU; so every legal action is visited once a node has this many visits plus one per
  /// action. 0 (the default) turns it off; with Fpu::unvisited_first() it changes nothing.
  std::uint32_t full_widening_visits = 0;
  /// Prior mixing, an epsilon-uniform floor: an expanded node with n children gives child a
  /// the prior (1 - prior_mix) P(s, a) + prior_mix / n (P renormalised over the legal actions
  /// first), so that no action's prior is below prior_mix / n however confident the provider.
  /// 0 (the default) leaves the prior as the provider gives it. In [0, 1].
  double prior_mix = 0.0;
  /// A solver for proven losses, for single-agent domains whose terminal states are failures
  /// (the lane-free domain's collisions and road exits): a node is proven lost when its state
  /// is terminal, or when it is expanded and every child is proven lost (settled when the
  /// children are created, and up the tree from there). Selection never moves to a proven-lost
  /// child while a sibling is not, and the root's action is chosen by root_action among the
  /// root's children that are not proven lost, when there is one. Off by default. Search only:
  /// TreeParallelSearch and RootParallelSearch refuse it, and so does a Search of a two-player
  /// (player()) or stochastic (open-loop) domain (std::invalid_argument).
  bool avoid_proven_losses = false;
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
    if (!(prior_mix >= 0.0 && prior_mix <= 1.0))
      fail("prior_mix", std::to_string(prior_mix), "a number in [0, 1]");
    if (legacy_fpu_set()) {
      if (fpu != Fpu{})
        fail("fpu", fpu.to_string(),
             "Fpu::unvisited_first() when a deprecated field (first_play_urgency, fpu_mode, "
             "fpu_reduction, fpu_floor) is set; set only fpu");
      legacy_fpu();  // throws on a bad combination
    } else {
      validate_fpu(fpu);
    }
  }

  /// The first-play urgency in effect: `fpu`, or what the deprecated fields spell when one of
  /// them is set (validate() refuses both at once; a bad combination of the deprecated fields
  /// throws as validate() does).
  Fpu effective_fpu() const { return legacy_fpu_set() ? legacy_fpu() : fpu; }

  /// The Fpu that four flat fields spell, by the rules the deprecated fields always had (a
  /// configuration file's keys of these names use it too): `first_play_urgency` alone (mode
  /// unvisited_first) or with FpuMode::fixed is Fpu::fixed(first_play_urgency); FpuMode::fixed
  /// needs it, FpuMode::relative forbids it and gives Fpu::relative(fpu_reduction, fpu_floor);
  /// a floor belongs to FpuMode::relative only; fpu_reduction is finite and >= 0 whatever the
  /// mode. Throws std::invalid_argument naming the field ("SearchConfig.fpu_floor = 0: ...").
  static Fpu fpu_from_fields(FpuMode fpu_mode, const std::optional<double>& first_play_urgency,
                             double fpu_reduction, const std::optional<double>& fpu_floor) {
    const auto& urgency = first_play_urgency;
    const FpuMode mode = fpu_mode;
    if (urgency && !std::isfinite(*urgency))
      fail("first_play_urgency", std::to_string(*urgency), "a finite number or unset");
    if (mode != FpuMode::unvisited_first && mode != FpuMode::fixed && mode != FpuMode::relative)
      fail("fpu_mode", std::to_string(static_cast<int>(mode)),
           "unvisited_first, fixed or relative");
    if (mode == FpuMode::fixed && !urgency)
      fail("first_play_urgency", "unset",
           "a finite number with fpu_mode = fixed (the fixed mode's value)");
    if (mode == FpuMode::relative && urgency)
      fail("first_play_urgency", std::to_string(*urgency),
           "unset with fpu_mode = relative (which takes fpu_reduction instead)");
    if (!std::isfinite(fpu_reduction) || fpu_reduction < 0.0)
      fail("fpu_reduction", std::to_string(fpu_reduction), "a finite number >= 0");
    if (fpu_floor && !std::isfinite(*fpu_floor))
      fail("fpu_floor", std::to_string(*fpu_floor), "a finite number or unset");
    if (fpu_floor && mode != FpuMode::relative)
      fail("fpu_floor", std::to_string(*fpu_floor),
           "unset unless fpu_mode = relative (the floor of the relative first-play value)");
    if (mode == FpuMode::relative) return Fpu::relative(fpu_reduction, fpu_floor);
    if (urgency) return Fpu::fixed(*urgency);
    return Fpu{};
  }

  /// Deprecated (one release): effective_fpu().mode().
  [[deprecated("use SearchConfig::effective_fpu().mode()")]] FpuMode effective_fpu_mode() const {
    return effective_fpu().mode();
  }

 private:
  constexpr bool legacy_fpu_set() const noexcept {
    return first_play_urgency.stored() || fpu_mode.stored() != FpuMode::unvisited_first ||
           fpu_reduction.stored() != 0.0 || fpu_floor.stored();
  }

  Fpu legacy_fpu() const {
    return fpu_from_fields(fpu_mode.stored(), first_play_urgency.stored(), fpu_reduction.stored(),
                           fpu_floor.stored());
  }

  static void validate_fpu(const Fpu& f) {
    switch (f.mode()) {
      case FpuMode::unvisited_first:
        return;
      case FpuMode::fixed:
        if (!std::isfinite(f.value()))
          fail("fpu", f.to_string(), "Fpu::fixed(value) with a finite value");
        return;
      case FpuMode::relative:
        if (!std::isfinite(f.reduction()) || f.reduction() < 0.0)
          fail("fpu", f.to_string(),
               "Fpu::relative(reduction, floor) with a finite reduction >= 0");
        if (f.floor() && !std::isfinite(*f.floor()))
          fail("fpu", f.to_string(), "Fpu::relative(reduction, floor) with a finite floor or none");
        return;
    }
    fail("fpu", std::to_string(static_cast<int>(f.mode())), "unvisited_first, fixed or relative");
  }

  [[noreturn]] static void fail(const char* field, const std::string& value, const char* allowed) {
    throw std::invalid_argument(std::string("SearchConfig.") + field + " = " + value +
                                ": allowed " + allowed);
  }
};

/// The settings of a parallel search, named: `TreeParallelSearch<D>(config, {.threads = 4,
/// .virtual_loss = -1.0})`, `RootParallelSearch<D>(config, {.threads = 4})`.
struct ParallelConfig {
  /// Threads, 1 .. 4096: the threads on one tree (TreeParallelSearch), or the trees, each on
  /// its own thread (RootParallelSearch). At least 1 iteration each with an iteration budget.
  std::size_t threads = 1;
  /// TreeParallelSearch only: the reward an in-flight visit counts as until its real return
  /// is backed up (one visit and this value added to each node on its path, from the view of
  /// the player who moved into it). The domain's worst reward: 0 for rewards in [0, 1], -1 for
  /// a game of [-1, 1]. Finite. RootParallelSearch's trees are independent, and it refuses any
  /// value but 0.
  double virtual_loss = 0.0;
};

}  // namespace lfmcts
