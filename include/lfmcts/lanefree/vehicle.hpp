#pragma once
/// @file vehicle.hpp
/// Vehicles, the road and the scene one vehicle sees (paper section 3.2, table 1).
///
/// Coordinates: x along the road (m, increasing in the direction of travel), y across it
/// (m, 0 at the right edge, road.width_m at the left edge of a road of constant width). A
/// vehicle's (px, py) is its centre. Positive vy moves left.
///
/// A road may instead have a profile (RoadProfile): its right and left boundaries are
/// piecewise-linear functions of x through the profile's points, constant before the first
/// and after the last. y keeps its meaning: the main carriageway of the shipped scenarios is
/// [0, 10.2], an on-ramp's acceleration area lies at y < 0.

#include <algorithm>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

namespace lfmcts::lanefree {

/// One vehicle's attributes c = {px, py, vx, vy, l, w, vd} (paper table 1), plus an id.
struct Vehicle {
  double px_m = 0.0;                ///< longitudinal position of the centre
  double py_m = 0.0;                ///< lateral position of the centre
  double vx_mps = 0.0;              ///< longitudinal speed (never negative)
  double vy_mps = 0.0;              ///< lateral speed (positive = leftward)
  double length_m = 3.5;            ///< l
  double width_m = 1.6;             ///< w
  double desired_speed_mps = 30.0;  ///< v_d
  std::uint32_t id = 0;             ///< identifier in the simulation (logs, trajectories)

  friend constexpr bool operator==(const Vehicle&, const Vehicle&) = default;
};

/// Lateral bounds [lo, hi] of the road (m): lo the right boundary, hi the left one.
struct LateralBounds {
  double lo_m = 0.0;
  double hi_m = 0.0;
};

/// One point of a road profile: at x, the right and left boundaries' y.
struct RoadPoint {
  double x_m = 0.0;
  double right_m = 0.0;  ///< y of the right boundary (the lower y)
  double left_m = 0.0;   ///< y of the left boundary (the higher y)
  friend constexpr bool operator==(const RoadPoint&, const RoadPoint&) = default;
};

/// The boundaries of a road whose width varies: piecewise linear through `points` (strictly
/// increasing x), constant before the first point and after the last. Immutable once built;
/// roads share it (Road::profile).
class RoadProfile {
 public:
  /// Takes the points as given; the simulator's configuration checks them (increasing x,
  /// right < left everywhere). At least one point.
  explicit RoadProfile(std::vector<RoadPoint> points) : points_(std::move(points)) {}

  std::span<const RoadPoint> points() const noexcept { return points_; }

  /// The boundaries at x.
  LateralBounds at(double x_m) const noexcept { return at(after(x_m), x_m); }

  /// The narrowest cross-section over [x0, x1] (x0 <= x1): the highest right boundary and the
  /// lowest left one there (each a maximum or minimum at x0, x1 or a point in between). One
  /// search, then a walk to x1 (the rollouts call it at every step on a profile road).
  LateralBounds over(double x0_m, double x1_m) const noexcept {
    auto it = after(x0_m);
    LateralBounds b = at(it, x0_m);
    for (; it != points_.end() && it->x_m <= x1_m; ++it) {
      b.lo_m = std::max(b.lo_m, it->right_m);
      b.hi_m = std::min(b.hi_m, it->left_m);
    }
    const LateralBounds e = at(it, x1_m);  // it: the first point beyond x1
    b.lo_m = std::max(b.lo_m, e.lo_m);
    b.hi_m = std::min(b.hi_m, e.hi_m);
    return b;
  }

  /// The lowest right boundary and the highest left one anywhere (the drawing's extent).
  LateralBounds extent() const noexcept {
    LateralBounds b{points_.front().right_m, points_.front().left_m};
    for (const RoadPoint& p : points_) {
      b.lo_m = std::min(b.lo_m, p.right_m);
      b.hi_m = std::max(b.hi_m, p.left_m);
    }
    return b;
  }

  /// The smallest width left - right anywhere (at a point: both are linear in between).
  double min_width_m() const noexcept {
    double w = points_.front().left_m - points_.front().right_m;
    for (const RoadPoint& p : points_) w = std::min(w, p.left_m - p.right_m);
    return w;
  }

  friend bool operator==(const RoadProfile& a, const RoadProfile& b) {
    return a.points_ == b.points_;
  }

 private:
  using Iter = std::vector<RoadPoint>::const_iterator;
  /// The first point whose x is above x.
  Iter after(double x_m) const noexcept {
    return std::upper_bound(points_.begin(), points_.end(), x_m,
                            [](double x, const RoadPoint& p) { return x < p.x_m; });
  }
  /// The boundaries at x, given `it` = the first point whose x is above x.
  LateralBounds at(Iter it, double x_m) const noexcept {
    if (it == points_.begin()) return {points_.front().right_m, points_.front().left_m};
    if (it == points_.end()) return {points_.back().right_m, points_.back().left_m};
    const RoadPoint& a = *(it - 1);
    const RoadPoint& b = *it;
    const double f = (x_m - a.x_m) / (b.x_m - a.x_m);
    return {a.right_m + f * (b.right_m - a.right_m), a.left_m + f * (b.left_m - a.left_m)};
  }

  std::vector<RoadPoint> points_;
};

/// The road: x in [0, length_m]; y in [0, width_m] (constant width), or between the
/// boundaries of `profile` when it is set (then width_m is not used for geometry).
struct Road {
  double length_m = 500.0;
  double width_m = 10.2;
  /// The boundaries of a road whose width varies; null for the constant case.
  std::shared_ptr<const RoadProfile> profile{};

  /// The boundaries at x.
  LateralBounds at(double x_m) const noexcept {
    return profile ? profile->at(x_m) : LateralBounds{0.0, width_m};
  }
  /// The narrowest cross-section over [x0, x1] (RoadProfile::over).
  LateralBounds over(double x0_m, double x1_m) const noexcept {
    return profile ? profile->over(x0_m, x1_m) : LateralBounds{0.0, width_m};
  }
  /// The lowest right and highest left boundary anywhere.
  LateralBounds extent() const noexcept {
    return profile ? profile->extent() : LateralBounds{0.0, width_m};
  }
  /// The smallest width anywhere.
  double min_width_m() const noexcept { return profile ? profile->min_width_m() : width_m; }

  /// Same length, width and boundaries (profiles compared by value).
  friend bool operator==(const Road& a, const Road& b) {
    return a.length_m == b.length_m && a.width_m == b.width_m &&
           (a.profile == b.profile || (a.profile && b.profile && *a.profile == *b.profile));
  }
};

/// What one vehicle sees when it plans: itself, the other vehicles around it and the road.
/// A view: `neighbours` points into storage owned by the caller (for example the simulator's
/// vehicle buffer) and must outlive the call that takes the scene. It may hold vehicles beyond
/// the visibility distance; the domain keeps the ones it observes.
struct Scene {
  Vehicle ego;
  std::span<const Vehicle> neighbours;
  Road road;
};

}  // namespace lfmcts::lanefree
