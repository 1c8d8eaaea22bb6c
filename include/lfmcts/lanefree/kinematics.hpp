#pragma once
/// @file kinematics.hpp
/// The double integrator (paper section 3.5), shared by the tree and the simulator.
///
/// One step of length T with accelerations (ax, ay), evaluated exactly in this order:
///   lateral:       vy' = vy + ay*T,   py' = py + vy*T + ay*(0.5*T*T)
///   longitudinal:  vx' = vx + ax*T,   px' = px + vx*T + ax*(0.5*T*T)     if vx + ax*T >= 0
///                  vx' = 0,           px' = px + vx*vx / (-2*ax)         otherwise
/// The second longitudinal case is ours (the paper only says speeds stay non-negative): the
/// vehicle brakes to a stop inside the step, after its exact stopping distance v^2 / (2|a|), and
/// stays there (it never reverses). vx must be >= 0 on entry; if it is not (a caller's error),
/// the clamped case leaves px unchanged.

#include "../core/domain.hpp"
#include "actions.hpp"
#include "vehicle.hpp"

namespace lfmcts::lanefree {

/// The part of a vehicle the double integrator changes.
struct Kinematics {
  double px_m = 0.0;
  double py_m = 0.0;
  double vx_mps = 0.0;
  double vy_mps = 0.0;
  friend constexpr bool operator==(const Kinematics&, const Kinematics&) = default;
};

/// One step of the double integrator (formulas in the file comment).
constexpr Kinematics integrate(const Kinematics& k, double ax_mps2, double ay_mps2,
                               double step_s) noexcept {
  const double half_t2 = 0.5 * step_s * step_s;
  Kinematics next;
  next.vy_mps = k.vy_mps + ay_mps2 * step_s;
  next.py_m = k.py_m + k.vy_mps * step_s + ay_mps2 * half_t2;
  const double vx = k.vx_mps + ax_mps2 * step_s;
  if (vx >= 0.0) {
    next.vx_mps = vx;
    next.px_m = k.px_m + k.vx_mps * step_s + ax_mps2 * half_t2;
  } else {
    next.vx_mps = 0.0;
    next.px_m =
        k.px_m + ((k.vx_mps > 0.0 && ax_mps2 < 0.0) ? k.vx_mps * k.vx_mps / (-2.0 * ax_mps2) : 0.0);
  }
  return next;
}

/// The kinematic part of a vehicle.
constexpr Kinematics kinematics_of(const Vehicle& v) noexcept {
  return {v.px_m, v.py_m, v.vx_mps, v.vy_mps};
}

/// Moves a vehicle by one step of the double integrator with accelerations (ax, ay). The
/// simulator uses this, so that vehicles move exactly as the planner's tree predicts.
constexpr void advance(Vehicle& v, double ax_mps2, double ay_mps2, double step_s) noexcept {
  const Kinematics k = integrate(kinematics_of(v), ax_mps2, ay_mps2, step_s);
  v.px_m = k.px_m;
  v.py_m = k.py_m;
  v.vx_mps = k.vx_mps;
  v.vy_mps = k.vy_mps;
}

/// Moves a vehicle by one step with the accelerations of action `a` (throws unless a < 15).
constexpr void advance(Vehicle& v, Action a, double step_s) {
  const Acceleration acc = acceleration(a);
  advance(v, acc.ax_mps2, acc.ay_mps2, step_s);
}

/// A copy of `v` moved by one step.
constexpr Vehicle advanced(Vehicle v, double ax_mps2, double ay_mps2, double step_s) noexcept {
  advance(v, ax_mps2, ay_mps2, step_s);
  return v;
}

}  // namespace lfmcts::lanefree
