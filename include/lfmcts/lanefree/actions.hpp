#pragma once
/// @file actions.hpp
/// The 15 discrete actions of the lane-free MDP (paper section 3.3).
///
///   ax in {-5, -2, 0, 2, 5} m/s^2 (longitudinal: brake hard .. accelerate hard)
///   ay in {-1, 0, 1} m/s^2        (lateral: -1 = right, +1 = left, since y grows leftward)
///
/// One index order, used everywhere (tree, features, network output, logs):
///   index = 3 * ix + iy,  ix over ax {-5, -2, 0, 2, 5},  iy over ay {-1, 0, 1}.
/// So index 7 = {0, 0} is the neutral action, 0 = brake-hard/right, 14 = accelerate-hard/left.

#include <array>
#include <cstddef>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

#include "../core/domain.hpp"

namespace lfmcts::lanefree {

/// Number of actions, |A| = 5 * 3.
inline constexpr std::size_t action_count = 15;

/// Longitudinal accelerations (m/s^2), in index order ix = 0..4.
inline constexpr std::array<double, 5> longitudinal_accelerations_mps2{-5.0, -2.0, 0.0, 2.0, 5.0};
/// Lateral accelerations (m/s^2), in index order iy = 0..2 (-1 = rightward, +1 = leftward).
inline constexpr std::array<double, 3> lateral_accelerations_mps2{-1.0, 0.0, 1.0};

/// One action's accelerations.
struct Acceleration {
  double ax_mps2 = 0.0;  ///< longitudinal
  double ay_mps2 = 0.0;  ///< lateral (positive = leftward)
  friend constexpr bool operator==(const Acceleration&, const Acceleration&) = default;
};

/// The action of (ix, iy): 3 * ix + iy.
constexpr Action action_index(std::size_t ix, std::size_t iy) noexcept {
  return static_cast<Action>(3 * ix + iy);
}

/// The neutral action {0, 0} (index 7): what the neighbours are assumed to do.
inline constexpr Action neutral_action = action_index(2, 1);

/// Accelerations of every action, in index order.
inline constexpr std::array<Acceleration, action_count> action_table = [] {
  std::array<Acceleration, action_count> table{};
  for (std::size_t ix = 0; ix < 5; ++ix)
    for (std::size_t iy = 0; iy < 3; ++iy)
      table[action_index(ix, iy)] = {longitudinal_accelerations_mps2[ix],
                                     lateral_accelerations_mps2[iy]};
  return table;
}();

/// Log names of every action, "<longitudinal>/<lateral>", in index order.
inline constexpr std::array<std::string_view, action_count> action_names{"brake-hard/right",
                                                                         "brake-hard/straight",
                                                                         "brake-hard/left",
                                                                         "brake/right",
                                                                         "brake/straight",
                                                                         "brake/left",
                                                                         "keep/right",
                                                                         "keep/straight",
                                                                         "keep/left",
                                                                         "accelerate/right",
                                                                         "accelerate/straight",
                                                                         "accelerate/left",
                                                                         "accelerate-hard/right",
                                                                         "accelerate-hard/straight",
                                                                         "accelerate-hard/left"};

namespace detail {
[[noreturn]] inline void bad_action(Action a) {
  throw std::out_of_range("lfmcts::lanefree: action " + std::to_string(a) +
                          " out of range: allowed 0 .. 14");
}
}  // namespace detail

/// Accelerations of action `a`; throws std::out_of_range unless a < 15.
constexpr Acceleration acceleration(Action a) {
  if (a >= action_count) detail::bad_action(a);
  return action_table[a];
}

/// Log name of action `a` (e.g. "keep/straight"); throws std::out_of_range unless a < 15.
constexpr std::string_view action_name(Action a) {
  if (a >= action_count) detail::bad_action(a);
  return action_names[a];
}

/// The action named `name` (as action_name gives it), or nothing.
constexpr std::optional<Action> action_from_name(std::string_view name) noexcept {
  for (std::size_t a = 0; a < action_count; ++a)
    if (action_names[a] == name) return static_cast<Action>(a);
  return std::nullopt;
}

static_assert(action_table[neutral_action] == Acceleration{0.0, 0.0});
static_assert(action_table[0] == Acceleration{-5.0, -1.0});
static_assert(action_table[14] == Acceleration{5.0, 1.0});

}  // namespace lfmcts::lanefree
