#pragma once
/// @file summary.hpp
/// A bridge run's result (bridge.hpp): what it measures besides the highway's RunMetrics
/// (BridgeStats), the trips and who drove them (BridgeResult), and its summary.json
/// (summary_json, docs/sumo.md).

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "../highway/config.hpp"
#include "../highway/metrics.hpp"
#include "../highway/writers.hpp"
#include "../lanefree/kinematics.hpp"
#include "../version.hpp"
#include "options.hpp"

namespace lfmcts::sumo {

/// Who drives a vehicle on the road.
enum class Driver : std::uint8_t {
  planner,   ///< lfmcts (matches --control)
  constant,  ///< a scripted vehicle at fixed speed (SUMO drives it, its safety checks off)
  sumo,      ///< SUMO's own car-following and lane-changing models
};

inline const char* driver_name(Driver d) {
  return d == Driver::planner ? "planner" : d == Driver::constant ? "constant" : "sumo";
}

/// What a bridge run measures besides the highway's RunMetrics.
struct BridgeStats {
  /// Onsets of strict overlaps of our own rectangles (the safety monitor's collisions; SUMO's
  /// are RunMetrics::collisions). The other safety measures are RunMetrics::safety.
  std::uint64_t collisions_from_positions = 0;
  /// Generated lfmcts vehicles SUMO inserted partly off the road or their entrance's range,
  /// moved inside (Bridge::move_inside).
  std::uint64_t moved_inside = 0;
  std::uint64_t left_outside = 0;  ///< lfmcts ones left where SUMO put them (no room inside)
  std::uint64_t sumo_outside = 0;  ///< SUMO-driven ones (never moved)
  std::uint64_t controlled_vehicles = 0;
  std::uint64_t sumo_vehicles = 0;  ///< SUMO-driven vehicles seen on the road (and constant)
  // Deviation of SUMO's position after a step from our integrator's prediction.
  std::uint64_t predictions = 0;
  double dx_abs_sum_m = 0.0, dy_abs_sum_m = 0.0, dx_abs_max_m = 0.0, dy_abs_max_m = 0.0;
  double dvx_abs_max_mps = 0.0, dvy_abs_max_mps = 0.0;
  // Cost per step (us): SUMO's step call (its simulation and the subscribed state), the
  // bridge (every other TraCI call and its bookkeeping), planning, the whole step.
  highway::LatencyHistogram sumo_step_us, bridge_us, plan_us, step_us;
  std::uint64_t traci_calls = 0;  ///< every libtraci call (a round trip each)
  std::uint64_t measured_steps = 0, measured_traci_calls = 0, measured_vehicle_steps = 0,
                measured_decisions = 0;
  std::uint64_t vehicle_steps_controlled = 0;
  double vx_sum_controlled = 0.0, vx_sum_sumo = 0.0;
  std::uint64_t vehicle_steps_sumo = 0;

  /// A controlled vehicle after a step, SUMO's position (x, y) and speeds against our
  /// integrator's `predicted` state; `vy_mps` none where SUMO reports no lateral speed (a
  /// vehicle moved by moveToXY).
  void record_prediction(const lanefree::Kinematics& predicted, double x_m, double y_m,
                         double vx_mps, std::optional<double> vy_mps) {
    const double dx = std::abs(x_m - predicted.px_m);
    const double dy = std::abs(y_m - predicted.py_m);
    ++predictions;
    dx_abs_sum_m += dx;
    dy_abs_sum_m += dy;
    dx_abs_max_m = std::max(dx_abs_max_m, dx);
    dy_abs_max_m = std::max(dy_abs_max_m, dy);
    dvx_abs_max_mps = std::max(dvx_abs_max_mps, std::abs(vx_mps - predicted.vx_mps));
    if (vy_mps) dvy_abs_max_mps = std::max(dvy_abs_max_mps, std::abs(*vy_mps - predicted.vy_mps));
  }
};

/// A bridge run's result.
struct BridgeResult {
  highway::RunMetrics metrics{};
  BridgeStats stats{};
  std::vector<highway::Trip> trips{};
  std::vector<Driver> trip_drivers{};
  std::vector<std::string> trip_sumo_ids{};
  std::string sumo_version{};
  nlohmann::ordered_json summary{};
};

/// What a run learned from SUMO about itself, for the summary: the binary, the road edge and
/// its lane's size (a generated highway's length is the road's, without the run-out), SUMO's
/// sublane width and whether it integrates ballistically.
struct SumoRunFacts {
  std::string binary;
  std::string edge;                                ///< the road's first edge
  std::vector<std::string> edges;                  ///< all of them, in driving order
  double road_length_m = 0.0, road_width_m = 0.0;  ///< width: the narrowest
  std::vector<lanefree::RoadPoint> road_profile;   ///< empty: constant width
  double lateral_resolution_m = 0.0;
  bool ballistic = false;
};

/// summary.json of a bridge run: the highway's metrics (metrics_json) and the bridge's own
/// measures, the run's settings, SUMO's and the effective configuration `c`.
inline nlohmann::ordered_json summary_json(const BridgeResult& r, const highway::HighwayConfig& c,
                                           const BridgeOptions& o, const SumoRunFacts& facts) {
  using json = nlohmann::ordered_json;
  auto number = [](double v) -> json {
    if (std::isfinite(v)) return v;
    return nullptr;
  };
  auto mean = [](double sum, std::uint64_t n) {
    return n == 0 ? std::numeric_limits<double>::quiet_NaN() : sum / static_cast<double>(n);
  };
  const BridgeStats& s = r.stats;
  json j = highway::metrics_json(r.metrics);
  j["collisions_from_positions"] = s.collisions_from_positions;
  j["inserted_outside"] = {{"lfmcts_moved_inside", s.moved_inside},
                           {"lfmcts_left_there", s.left_outside},
                           {"sumo_driven", s.sumo_outside}};
  // The safety measures are the simulator's (metrics_json), SUMO's collisions their
  // "collisions" and ours every other count; SUMO inserts, so conflicts at birth are not
  // measured (null).
  j["safety"]["gap_threshold_m"] = c.simulation.metrics.collision_gap_m;
  j["safety"]["ttc_threshold_s"] = c.simulation.metrics.ttc_threshold_s;
  j["safety"]["conflicts_at_birth"] = nullptr;
  j["mean_speed_controlled_mps"] = number(mean(s.vx_sum_controlled, s.vehicle_steps_controlled));
  j["mean_speed_sumo_mps"] = number(mean(s.vx_sum_sumo, s.vehicle_steps_sumo));
  j["controlled_vehicles"] = s.controlled_vehicles;
  j["sumo_vehicles"] = s.sumo_vehicles;
  j["prediction"] = {{"checked", s.predictions},
                     {"mean_abs_dx_m", number(mean(s.dx_abs_sum_m, s.predictions))},
                     {"max_abs_dx_m", s.dx_abs_max_m},
                     {"mean_abs_dy_m", number(mean(s.dy_abs_sum_m, s.predictions))},
                     {"max_abs_dy_m", s.dy_abs_max_m},
                     {"max_abs_dvx_mps", s.dvx_abs_max_mps},
                     {"max_abs_dvy_mps", s.dvy_abs_max_mps}};
  auto cost = [](const highway::LatencyHistogram& h) {
    return json{{"mean_us", h.mean_us()}, {"median_us", h.quantile_us(0.5)}};
  };
  const double steps = static_cast<double>(std::max<std::uint64_t>(s.measured_steps, 1));
  j["cost_per_step"] = {{"from_s", o.cost_from_s},
                        {"steps", s.measured_steps},
                        {"vehicles_on_road", static_cast<double>(s.measured_vehicle_steps) / steps},
                        {"decisions", static_cast<double>(s.measured_decisions) / steps},
                        {"step", cost(s.step_us)},
                        {"planning", cost(s.plan_us)},
                        {"sumo_step", cost(s.sumo_step_us)},
                        {"bridge", cost(s.bridge_us)},
                        {"traci_calls", static_cast<double>(s.measured_traci_calls) / steps}};
  json profile = nullptr;
  if (!facts.road_profile.empty()) {
    profile = json::array();
    for (const lanefree::RoadPoint& p : facts.road_profile)
      profile.push_back({{"x_m", p.x_m}, {"right_m", p.right_m}, {"left_m", p.left_m}});
  }
  j["planner"] = c.planner.kind;
  j["version"] = lfmcts::version_string;
  j["sumo"] = {{"version", r.sumo_version},
               {"binary", facts.binary},
               {"scenario", o.sumocfg ? o.sumocfg->string() : std::string("generated")},
               {"edge", facts.edge},
               {"edges", facts.edges},
               {"road_length_m", facts.road_length_m},
               {"road_width_m", facts.road_width_m},
               {"road_profile", profile},
               {"lateral_resolution_m", facts.lateral_resolution_m},
               {"ballistic", facts.ballistic},
               {"actuation", actuation_name(o.actuation)},
               {"control", o.control->str()},
               {"runout_m", o.sumocfg ? 0.0 : o.scenario.runout_m},
               {"sumo_share", o.scenario.sumo_share}};
  j["config"] = highway::to_json(c);
  return j;
}

}  // namespace lfmcts::sumo
