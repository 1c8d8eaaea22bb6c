#pragma once
/// @file reward.hpp
/// The reward at the state s reached after a rollout (paper equations 2-5):
///
///   r_c(s) = -D / n_s on a collision or road exit at step n_s, else 0     (eq. 2)
///   r_f(s) = sum over observed neighbours j with |dx_ij| <= d_max of f_ij  (eq. 3)
///   r_v(s) = eps / (|vx - vd| + eps)                                      (eq. 4)
///   r(s)   = alpha * r_f + beta * r_c   if r_c != 0
///            alpha * r_f + c * r_v      otherwise                         (eq. 5)
///
/// n_s counts the steps from the root of the search (the node's tree depth plus the rollout's
/// steps); it is at least 1, since the root itself is never evaluated after a step. r_f is
/// computed by the domain (it knows the neighbours); the terms and their combination are here.

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "params.hpp"

namespace lfmcts::lanefree {

/// The reward and its terms at one state.
struct RewardTerms {
  double field = 0.0;      ///< r_f, <= 0
  double collision = 0.0;  ///< r_c, <= 0
  double speed = 0.0;      ///< r_v, in (0, 1]
  double total = 0.0;      ///< r
};

/// r_c = -D / n_s for a terminal state at step n_s from the root (n_s taken as >= 1), else 0.
constexpr double collision_term(bool terminal, std::uint32_t steps_from_root,
                                const MdpParams& p) noexcept {
  if (!terminal) return 0.0;
  return -p.collision_constant_d / static_cast<double>(std::max<std::uint32_t>(1, steps_from_root));
}

/// r_v = eps / (|vx - vd| + eps).
constexpr double speed_term(double vx_mps, double desired_speed_mps, const MdpParams& p) noexcept {
  const double gap =
      vx_mps > desired_speed_mps ? vx_mps - desired_speed_mps : desired_speed_mps - vx_mps;
  return p.speed_epsilon_mps / (gap + p.speed_epsilon_mps);
}

/// Equation 5: r from the three terms (r_v ignored when r_c != 0).
constexpr RewardTerms combine_reward(double r_f, double r_c, double r_v,
                                     const MdpParams& p) noexcept {
  RewardTerms t{r_f, r_c, r_v, 0.0};
  t.total = r_c != 0.0 ? p.field_weight_alpha * r_f + p.collision_weight_beta * r_c
                       : p.field_weight_alpha * r_f + p.speed_weight_c * r_v;
  return t;
}

}  // namespace lfmcts::lanefree
