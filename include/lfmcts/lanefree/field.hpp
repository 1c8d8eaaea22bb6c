#pragma once
/// @file field.hpp
/// The artificial potential field f_ij between the ego i and a neighbour j (ours).
///
/// The paper (section 3.4, after Karalakou et al. 2023) asks of f_ij only: f_ij = 0 when i and
/// j keep proper distances, f_ij < 0 when i should react, and isotropic (a faster vehicle
/// behind repels too, which gives nudging). Ours is an ellipse around j:
///
///   dx = px_j - px_i,  dy = py_j - py_i
///   the follower is i if dx >= 0 (j ahead), else j; the leader is the other one
///   L  = (l_i + l_j)/2 + s0 + h * vx_follower + tc * max(0, vx_follower - vx_leader)
///   W  = (w_i + w_j)/2 + m
///   f_ij = -max(0, 1 - (dx/L)^2 - (dy/W)^2)          in [-1, 0]
///
/// So f = -1 when the centres coincide, f = 0 outside the ellipse (a safe gap); the
/// longitudinal reach grows with the follower's speed (a time headway h) and with the closing
/// speed (a time to close tc), and the field is the same function of the pair whichever of the
/// two is the ego. Parameters s0, h, tc, m are MdpParams fields; defaults in docs/mdp.md.

#include <algorithm>

#include "params.hpp"
#include "vehicle.hpp"

namespace lfmcts::lanefree {

/// The longitudinal half-axis L of the field ellipse, for j ahead of i (dx >= 0) or behind.
constexpr double field_half_length_m(bool j_ahead, double vx_i_mps, double vx_j_mps,
                                     double half_length_sum_m, const MdpParams& p) noexcept {
  const double follower = j_ahead ? vx_i_mps : vx_j_mps;
  const double leader = j_ahead ? vx_j_mps : vx_i_mps;
  return half_length_sum_m + p.field_standstill_gap_m + p.field_time_headway_s * follower +
         p.field_closing_time_s * std::max(0.0, follower - leader);
}

/// The lateral half-axis W of the field ellipse.
constexpr double field_half_width_m(double half_width_sum_m, const MdpParams& p) noexcept {
  return half_width_sum_m + p.field_lateral_margin_m;
}

/// f for an ellipse of half-axes (L, W) at offset (dx, dy): -max(0, 1 - (dx/L)^2 - (dy/W)^2).
/// A degenerate ellipse (L or W not positive) gives 0.
constexpr double ellipse_field(double dx_m, double dy_m, double half_length_m,
                               double half_width_m) noexcept {
  if (!(half_length_m > 0.0) || !(half_width_m > 0.0)) return 0.0;
  const double u = dx_m / half_length_m;
  const double w = dy_m / half_width_m;
  return -std::max(0.0, 1.0 - u * u - w * w);
}

/// f_ij from relative position, both speeds and the half sums of the sizes.
constexpr double potential_field(double dx_m, double dy_m, double vx_i_mps, double vx_j_mps,
                                 double half_length_sum_m, double half_width_sum_m,
                                 const MdpParams& p) noexcept {
  return ellipse_field(dx_m, dy_m,
                       field_half_length_m(dx_m >= 0.0, vx_i_mps, vx_j_mps, half_length_sum_m, p),
                       field_half_width_m(half_width_sum_m, p));
}

/// f_ij of ego i and neighbour j, in [-1, 0] (isotropic; the nudging flag is applied by r_f).
constexpr double potential_field(const Vehicle& i, const Vehicle& j, const MdpParams& p) noexcept {
  return potential_field(j.px_m - i.px_m, j.py_m - i.py_m, i.vx_mps, j.vx_mps,
                         0.5 * (i.length_m + j.length_m), 0.5 * (i.width_m + j.width_m), p);
}

}  // namespace lfmcts::lanefree
