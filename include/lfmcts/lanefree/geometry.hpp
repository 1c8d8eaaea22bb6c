#pragma once
/// @file geometry.hpp
/// Terminal-state geometry (paper section 3.2): vehicle overlap and leaving the road.
///
///   collision:  |dx| < (l_i + l_j)/2  and  |dy| < (w_i + w_j)/2   (axis-aligned rectangles)
///   road exit:  py - w/2 < 0  or  py + w/2 > W       (constant width W)
///               py - w/2 < lo  or  py + w/2 > hi      (a profile: [lo, hi] the narrowest
///                                                      cross-section over [px - l/2, px + l/2])
/// Strict inequalities: rectangles that touch (share an edge or a corner) do not overlap, and a
/// vehicle whose side lies exactly on the road edge is still on the road.

#include <cmath>

#include "vehicle.hpp"

namespace lfmcts::lanefree {

/// Overlap of two rectangles whose centres are (dx, dy) apart; half sums of their sizes given.
constexpr bool rectangles_overlap(double dx_m, double dy_m, double half_length_sum_m,
                                  double half_width_sum_m) noexcept {
  return (dx_m < half_length_sum_m && -dx_m < half_length_sum_m) &
         (dy_m < half_width_sum_m && -dy_m < half_width_sum_m);
}

/// Whether vehicles a and b overlap (a collision).
constexpr bool vehicles_overlap(const Vehicle& a, const Vehicle& b) noexcept {
  return rectangles_overlap(b.px_m - a.px_m, b.py_m - a.py_m, 0.5 * (a.length_m + b.length_m),
                            0.5 * (a.width_m + b.width_m));
}

/// Whether a vehicle of width `width_m` centred at `py_m` is (partly) off a road of width
/// `road_width_m`.
constexpr bool leaves_road(double py_m, double width_m, double road_width_m) noexcept {
  const double half = 0.5 * width_m;
  return (py_m - half < 0.0) | (py_m + half > road_width_m);
}

/// The road's narrowest cross-section along vehicle v's length (the bounds its rectangle must
/// keep within).
inline LateralBounds bounds_along(const Vehicle& v, const Road& road) noexcept {
  const double half = 0.5 * v.length_m;
  return road.over(v.px_m - half, v.px_m + half);
}

/// Whether vehicle v is (partly) off the road.
inline bool leaves_road(const Vehicle& v, const Road& road) noexcept {
  if (!road.profile) return leaves_road(v.py_m, v.width_m, road.width_m);
  const LateralBounds b = bounds_along(v, road);
  const double half = 0.5 * v.width_m;
  return (v.py_m - half < b.lo_m) | (v.py_m + half > b.hi_m);
}

}  // namespace lfmcts::lanefree
