#pragma once
/// @file vehicle.hpp
/// Vehicles, the road and the scene one vehicle sees (paper section 3.2, table 1).
///
/// Coordinates: x along the road (m, increasing in the direction of travel), y across it
/// (m, 0 at the right edge, road.width_m at the left edge). A vehicle's (px, py) is its centre.
/// Positive vy moves left.

#include <cstdint>
#include <span>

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

/// A straight road: x in [0, length_m], y in [0, width_m].
struct Road {
  double length_m = 500.0;
  double width_m = 10.2;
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
