#pragma once
/// @file simulator.hpp
/// The open-highway simulator (paper section 4): a straight road, vehicles inserted at x = 0 at
/// a demand flow, every vehicle an agent that plans from its own local view, all in parallel.
/// The road may have a profile (lanefree::RoadProfile: boundaries that vary with x), and
/// entrances besides the main one (EntranceConfig: an on-ramp), each with its own demand.
///
/// One step of length T at time t = step * T, in this order:
///   1. insertion: at each entrance (the main one first), arrivals due by t join its queue;
///      queued vehicles are placed while a free lateral position exists (insertion.hpp);
///   2. sampling: every vehicle on the road adds its vx to the speed metrics;
///   3. planning: every planner-controlled vehicle decides from its Scene (itself, the vehicles
///      with |dx| <= view_range_m on both sides, the road), with a DefaultRng seeded by
///      derive_seed(seed, id, step), in parallel on the thread pool; constant-controlled ones
///      keep their velocity (a = 0);
///   4. observers see the state at t with the chosen accelerations (trajectory rows);
///   5. motion: all vehicles move at once with lanefree::advance (the planner's own kinematics);
///      a vehicle whose rectangle leaves [0, W] (with a profile: the narrowest cross-section
///      along its length, lanefree::bounds_along) is clamped back (py to [lo + w/2, hi - w/2],
///      vy = 0) and counts a boundary event when it was not clamped in the previous step; a
///      vehicle from an entrance with merge_by_m is then merged once wholly within the road's
///      cross-section at merge_by_m, not merged if its front passes merge_by_m first;
///   6. collisions and safety measures (metrics.hpp) on the state after the motion, including
///      vehicles that are about to exit: every overlapping pair that did not overlap after the
///      previous step counts; with on_collision = remove, both vehicles of such a pair leave;
///   7. exits: vehicles whose centre reached x >= L leave, t_exit interpolated in the step.
/// The state at t = 0 is measured too (scripted vehicles may start close together).
///
/// A step can also be driven in two halves (the Python environments do): begin_step() does
/// step 1 (with the scripted vehicles' appearances and departures), after which set_action()
/// may give some vehicles their accelerations from outside, so that they skip step 3; then
/// finish_step() does steps 2-7. StepObserver::on_moved sees the state right after step 5.
/// Vehicles live in a RingBuffer ordered by x (front first), so neighbour queries and the
/// collision sweep only look at vehicles within range; no allocation per step once warm.
///
/// Thread safety: a Simulator is driven by one thread; it runs planners on its own pool.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "../core/detail/format.hpp"
#include "../core/random.hpp"
#include "../lanefree/geometry.hpp"
#include "../lanefree/kinematics.hpp"
#include "../lanefree/params.hpp"
#include "../lanefree/vehicle.hpp"
#include "agent_planner.hpp"
#include "insertion.hpp"
#include "metrics.hpp"
#include "ring_buffer.hpp"
#include "safety.hpp"
#include "thread_pool.hpp"

namespace lfmcts::highway {

/// A configuration error: names the key, the value and what is allowed.
class ConfigError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// What the abscissa of a profile is.
enum class ProfileAxis : std::uint8_t {
  time,      ///< seconds since the vehicle appeared
  distance,  ///< the vehicle's x (m)
};

/// One point of a scripted vehicle's profile: at `at`, the speed vx and / or the lateral
/// velocity vy. Each channel is piecewise linear through the points that set it, and holds
/// its first and last values before and after them.
struct ProfilePoint {
  double at = 0.0;
  std::optional<double> vx_mps{};
  std::optional<double> vy_mps{};
};

/// When a scripted vehicle is on the road, and (controller "scripted") how it drives.
struct Schedule {
  double appear_s = 0.0;  ///< it appears at its x, y at the first step starting at or after
  /// It leaves the road at the first step starting at or after this (infinity: never).
  double leave_s = std::numeric_limits<double>::infinity();
  ProfileAxis over = ProfileAxis::time;
  std::vector<ProfilePoint> points{};  ///< strictly increasing `at`

  /// The profile's value of one channel at `at`; nullopt when no point sets it.
  [[nodiscard]] std::optional<double> value(
      double at, std::optional<double> ProfilePoint::*channel) const noexcept {
    const ProfilePoint* before = nullptr;
    for (const ProfilePoint& p : points) {
      if (!(p.*channel)) continue;
      if (p.at >= at) {
        if (before == nullptr || p.at == at) return p.*channel;
        const double f = (at - before->at) / (p.at - before->at);
        return *(before->*channel) + f * (*(p.*channel) - *(before->*channel));
      }
      before = &p;
    }
    if (before == nullptr) return std::nullopt;
    return before->*channel;
  }
};

/// A vehicle placed by hand (scripted scenarios): at t = 0, or on its schedule.
struct ScriptedVehicle {
  lanefree::Vehicle vehicle{};
  Controller controller = Controller::planner;
  Schedule schedule{};
};

/// The accelerations that take a "scripted" vehicle to its profile's velocities one step of
/// dt ahead: at time since_appear_s + dt, or at its predicted x + vx dt (ProfileAxis::distance).
/// A channel the profile does not set keeps its velocity (a = 0).
inline std::pair<double, double> scripted_accelerations(const Schedule& schedule,
                                                        const lanefree::Vehicle& v,
                                                        double since_appear_s, double dt) {
  const double at =
      schedule.over == ProfileAxis::time ? since_appear_s + dt : v.px_m + v.vx_mps * dt;
  const auto vx = schedule.value(at, &ProfilePoint::vx_mps);
  const auto vy = schedule.value(at, &ProfilePoint::vy_mps);
  return {vx ? (*vx - v.vx_mps) / dt : 0.0, vy ? (*vy - v.vy_mps) / dt : 0.0};
}

/// An entrance besides the main one (JSON entrances[]): an on-ramp, say. Vehicles enter with
/// their centre at x_m, across y_range_m (default: the road's cross-section there), by the
/// entrance's own demand and insertion rule (insertion.hpp; with traffic behind the entrance,
/// the "safe" rule keeps the secure gap to followers too, the "gap" rule the gaps on both
/// sides). With merge_by_m, its vehicles must be wholly within the road's cross-section at
/// merge_by_m before their front gets there (the end of an acceleration area).
struct EntranceConfig {
  std::string name{};  ///< unique, [a-z0-9_-], not "main" (the main entrance's name)
  double x_m = 0.0;
  std::optional<lanefree::LateralBounds> y_range_m{};
  std::optional<double> merge_by_m{};
  DemandConfig demand{};
};

/// The merge rule (Trip::merge) for vehicle v from an entrance with merge_by_m: merged once
/// wholly within `band`, the road's cross-section at merge_by_m, unless it is off the road or
/// was pushed onto it there (`off`); not merged once its front reaches merge_by_m first;
/// pending until then.
inline MergeState merge_state(const lanefree::Vehicle& v, bool off, lanefree::LateralBounds band,
                              double merge_by_m) noexcept {
  const double half = 0.5 * v.width_m;
  if (!off && v.py_m - half >= band.lo_m && v.py_m + half <= band.hi_m) return MergeState::merged;
  if (v.px_m + 0.5 * v.length_m >= merge_by_m) return MergeState::not_merged;
  return MergeState::pending;
}

/// Sanity limits of every simulation input (docs/highway.md, "Sanity limits"): far beyond any
/// real scenario, they keep a typo from asking for an endless or unbounded run.
struct SimulationLimits {
  static constexpr double min_time_step_s = 1e-3;  ///< at most 1000 steps per simulated s
  static constexpr double max_time_step_s = lanefree::MdpParams::max_time_step_s;
  static constexpr double max_steps = 1e9;             ///< duration / time step
  static constexpr double max_flow_veh_per_h = 1e5;    ///< demand.flow_veh_per_h
  static constexpr double max_vehicles_per_run = 1e7;  ///< flow x duration (trip records)
  static constexpr double max_speed_mps = 1000.0;      ///< every speed, scripted or inserted
  static constexpr double max_road_length_m = 1e6;
  static constexpr double max_road_width_m = 1000.0;
  static constexpr double max_vehicle_size_m = 100.0;            ///< vehicle length and width
  static constexpr double max_gap_m = 1000.0;                    ///< entry safety gaps
  static constexpr double max_reaction_time_s = 10.0;            ///< demand.reaction_time_s
  static constexpr std::uint32_t max_scripted_id = 0x7fff'ffff;  ///< inserted ids never wrap
  static constexpr std::size_t max_profile_points = 1000;        ///< road.profile
  static constexpr std::size_t max_entrances = 16;               ///< entrances[], main excluded
};

/// Everything the simulator needs besides the planner. Field names follow the JSON keys.
struct SimulationConfig {
  lanefree::Road road{};
  double time_step_s = lanefree::MdpParams{}.time_step_s;  ///< T
  double duration_s = 3600.0;                              ///< simulated time
  std::uint64_t seed = 1;                                  ///< run seed
  std::size_t capacity = 1024;                             ///< most vehicles on the road at once
  std::size_t threads = 1;  ///< planning threads (results do not depend on it)
  /// Most vehicles of a step whose decisions one planner makes together (JSON
  /// planner.vehicle_batch): planners that share work between vehicles (AgentPlanner::
  /// plans_in_groups: nn-mcts, nn) batch their network calls across them. 1 plans vehicle by
  /// vehicle. Results do not depend on it; the decision times become amortised ones.
  std::size_t vehicle_batch = 64;
  /// Neighbours with |dx| <= this go into each vehicle's Scene (the planner's visibility).
  double view_range_m = lanefree::MdpParams{}.visibility_m;
  DemandConfig demand{};
  MetricsConfig metrics{};
  /// What happens to two vehicles that collide (JSON simulation.on_collision).
  CollisionAction on_collision = CollisionAction::continue_driving;
  /// What happens when a vehicle is due and `capacity` are on the road (simulation.on_full).
  FullRoadAction on_full = FullRoadAction::stop;
  std::vector<ScriptedVehicle> vehicles{};
  /// Entrances besides the main one (x = 0, `demand`).
  std::vector<EntranceConfig> entrances{};

  /// Throws ConfigError naming the first bad key (JSON path), its value and what is allowed.
  void validate() const;

 private:
  void validate_schedule(const ScriptedVehicle& s, const std::string& key) const;
  void validate_demand(const DemandConfig& d, const std::string& key) const;
  void validate_profile() const;
  void validate_entrance(const EntranceConfig& e, const std::string& key) const;
};

/// The state of one vehicle on the road.
struct AgentState {
  lanefree::Vehicle vehicle{};
  double ax_mps2 = 0.0;  ///< accelerations chosen for the current step
  double ay_mps2 = 0.0;
  double exit_time_s = 0.0;       ///< set in the step in which the centre passes x = L
  std::uint32_t trip = 0;         ///< index into Simulator::trips()
  std::int32_t action = -1;       ///< the planner's action index, -1 if none
  float last_decision_us = 0.0f;  ///< duration of its last decision (scheduling only)
  Controller controller = Controller::planner;
  bool clamped = false;      ///< was clamped back onto the road in the last step
  bool external = false;     ///< its accelerations this step came from set_action()
  std::int32_t script = -1;  ///< index into SimulationConfig::vehicles, -1 if inserted
  bool merging = false;      ///< from an entrance with merge_by_m, merge not yet decided
};

/// What observers see at every step: the state at time_s and the accelerations chosen.
struct StepView {
  double time_s = 0.0;
  std::uint64_t step = 0;
  const RingBuffer<AgentState>* agents = nullptr;
};

/// Receives every step (e.g. the trajectory writers).
class StepObserver {
 public:
  virtual ~StepObserver() = default;
  /// The state at time_s and the accelerations chosen for the step (before the motion).
  virtual void on_step(const StepView& view) = 0;
  /// The state after the motion (clamped back onto the road, ordered by x), before collisions
  /// are measured and before vehicles exit; view.time_s is the step's start.
  virtual void on_moved(const StepView& /*view*/) {}
};

namespace detail {
/// Concatenates string pieces (avoids g++ 12's false -Wrestrict on "literal" + std::string).
template <class... Parts>
std::string cat(const Parts&... parts) {
  std::string s;
  (s.append(std::string_view(parts)), ...);
  return s;
}
using lfmcts::detail::num;  // core/detail/format.hpp

/// Vehicle i's Scene: itself and the vehicles within `range` of it on both sides (in `view`).
/// `agents` (a RingBuffer or vector of AgentState) is ordered by x, front first, so the scan
/// goes outwards from i while in range.
template <class Agents>
lanefree::Scene scene_at(const Agents& agents, std::size_t i, double range,
                         const lanefree::Road& road, std::vector<lanefree::Vehicle>& view) {
  view.clear();
  const double x = agents[i].vehicle.px_m;
  for (std::size_t j = i; j-- > 0;) {
    if (agents[j].vehicle.px_m - x > range) break;
    view.push_back(agents[j].vehicle);
  }
  for (std::size_t j = i + 1; j < agents.size(); ++j) {
    if (x - agents[j].vehicle.px_m > range) break;
    view.push_back(agents[j].vehicle);
  }
  return lanefree::Scene{agents[i].vehicle, std::span<const lanefree::Vehicle>(view), road};
}
[[noreturn]] inline void config_fail(const std::string& key, const std::string& value,
                                     const std::string& allowed) {
  throw ConfigError(cat(key, " = ", value, ": allowed ", allowed));
}
inline void require_positive(const std::string& key, double v, const char* unit) {
  if (!(std::isfinite(v) && v > 0.0)) config_fail(key, num(v), cat("a finite number > 0", unit));
}
inline void require_non_negative(const std::string& key, double v, const char* unit) {
  if (!(std::isfinite(v) && v >= 0.0)) config_fail(key, num(v), cat("a finite number >= 0", unit));
}
inline void require_at_most(const std::string& key, double v, double limit, const char* unit) {
  if (v > limit) config_fail(key, num(v), cat("at most ", num(limit), unit));
}
/// Fails unless the road fits a vehicle `width_m` wide everywhere; `width_key` names the
/// vehicle's key (vehicles[i].width_m, demand.vehicle_width_m, ...).
inline void require_road_fits(const lanefree::Road& road, const std::string& width_key,
                              double width_m) {
  if (width_m <= road.min_width_m()) return;
  config_fail(road.profile ? "road.profile" : "road.width_m",
              road.profile ? cat("(narrowest ", num(road.min_width_m()), " m)") : num(road.width_m),
              cat(">= ", width_key, " = ", num(width_m),
                  " m everywhere (the road must be wider than a vehicle)"));
}
// Stream tags for derive_seed, above every 32-bit vehicle id so they never collide with one.
inline constexpr std::uint64_t insertion_stream = 0x1'0000'0001ull;
inline constexpr std::uint64_t arrival_stream = 0x1'0000'0002ull;
}  // namespace detail

inline void SimulationConfig::validate() const {
  using detail::config_fail;
  using detail::num;
  detail::require_positive("road.length_m", road.length_m, " m");
  detail::require_positive("road.width_m", road.width_m, " m");
  using L = SimulationLimits;
  detail::require_at_most("road.length_m", road.length_m, L::max_road_length_m, " m");
  detail::require_at_most("road.width_m", road.width_m, L::max_road_width_m, " m");
  if (!(time_step_s >= L::min_time_step_s && time_step_s <= L::max_time_step_s))
    config_fail("simulation.time_step_s", num(time_step_s),
                detail::cat(num(L::min_time_step_s), " .. ", num(L::max_time_step_s), " s"));
  detail::require_positive("simulation.duration_s", duration_s, " s");
  if (std::llround(duration_s / time_step_s) < 1)
    config_fail(
        "simulation.duration_s", num(duration_s),
        detail::cat("at least one time step (simulation.time_step_s = ", num(time_step_s), " s)"));
  if (duration_s / time_step_s > L::max_steps)
    config_fail(
        "simulation.duration_s", num(duration_s),
        detail::cat("at most ", num(L::max_steps), " time steps of ", num(time_step_s), " s"));
  if (capacity == 0 || capacity > (std::size_t{1} << 24))
    config_fail("simulation.capacity", std::to_string(capacity), "1 .. 16777216 vehicles");
  if (threads == 0 || threads > 1024)
    config_fail("simulation.threads", std::to_string(threads), "1 .. 1024");
  if (vehicle_batch == 0 || vehicle_batch > 4096)
    config_fail("planner.vehicle_batch", std::to_string(vehicle_batch),
                "1 .. 4096 vehicles (1: every vehicle decides alone)");
  detail::require_positive("planner.visibility_m", view_range_m, " m");
  if (!(std::isfinite(metrics.collision_gap_m) && metrics.collision_gap_m >= 0.0 &&
        metrics.collision_gap_m <= 100.0))
    config_fail("metrics.collision_gap_m", num(metrics.collision_gap_m), "0 .. 100 m");
  if (!(std::isfinite(metrics.ttc_threshold_s) && metrics.ttc_threshold_s > 0.0 &&
        metrics.ttc_threshold_s <= 60.0))
    config_fail("metrics.ttc_threshold_s", num(metrics.ttc_threshold_s), "a number in (0, 60] s");
  if (!(std::isfinite(metrics.entrance_zone_m) && metrics.entrance_zone_m >= 0.0 &&
        metrics.entrance_zone_m <= L::max_road_length_m))
    config_fail("metrics.entrance_zone_m", num(metrics.entrance_zone_m),
                detail::cat("0 .. ", num(L::max_road_length_m),
                            " m (the safety split: x below it is the entrance zone)"));
  if (!detail::enum_named(on_full, detail::full_road_action_names))
    config_fail("simulation.on_full", std::to_string(static_cast<int>(on_full)),
                detail::quoted_names_or(detail::full_road_action_names));
  if (!detail::enum_named(on_collision, detail::collision_action_names))
    config_fail("simulation.on_collision", std::to_string(static_cast<int>(on_collision)),
                detail::quoted_names_or(detail::collision_action_names));
  validate_profile();
  validate_demand(demand, "demand");
  if (entrances.size() > L::max_entrances)
    config_fail("entrances", detail::cat("(", std::to_string(entrances.size()), " entrances)"),
                detail::cat("at most ", std::to_string(L::max_entrances), " besides the main one"));
  for (std::size_t i = 0; i < entrances.size(); ++i)
    validate_entrance(entrances[i], detail::cat("entrances[", std::to_string(i), "]"));
  for (std::size_t i = 0; i < vehicles.size(); ++i) {
    const lanefree::Vehicle& v = vehicles[i].vehicle;
    const std::string key = detail::cat("vehicles[", std::to_string(i), "]");
    detail::require_positive(key + ".length_m", v.length_m, " m");
    detail::require_positive(key + ".width_m", v.width_m, " m");
    detail::require_positive(key + ".desired_speed_mps", v.desired_speed_mps, " m/s");
    detail::require_at_most(key + ".length_m", v.length_m, L::max_vehicle_size_m, " m");
    detail::require_at_most(key + ".width_m", v.width_m, L::max_vehicle_size_m, " m");
    detail::require_at_most(key + ".desired_speed_mps", v.desired_speed_mps, L::max_speed_mps,
                            " m/s");
    detail::require_non_negative(key + ".vx_mps", v.vx_mps, " m/s");
    detail::require_at_most(key + ".vx_mps", v.vx_mps, L::max_speed_mps, " m/s");
    if (!(std::isfinite(v.vy_mps) && std::fabs(v.vy_mps) <= L::max_speed_mps))
      config_fail(key + ".vy_mps", num(v.vy_mps),
                  detail::cat("-", num(L::max_speed_mps), " .. ", num(L::max_speed_mps), " m/s"));
    if (v.id > L::max_scripted_id)
      config_fail(key + ".id", std::to_string(v.id),
                  detail::cat("0 .. ", std::to_string(L::max_scripted_id),
                              " (inserted vehicles are numbered above the largest)"));
    detail::require_road_fits(road, key + ".width_m", v.width_m);
    if (!(std::isfinite(v.px_m) && v.px_m >= 0.0 && v.px_m < road.length_m))
      config_fail(
          key + ".x_m", num(v.px_m),
          detail::cat("0 <= x_m < road.length_m = ", num(road.length_m), " m (on the road)"));
    if (!std::isfinite(v.py_m) || lanefree::leaves_road(v, road)) {
      const lanefree::LateralBounds b = lanefree::bounds_along(v, road);
      config_fail(
          key + ".y_m", num(v.py_m),
          road.profile
              ? detail::cat(num(b.lo_m + 0.5 * v.width_m), " .. ", num(b.hi_m - 0.5 * v.width_m),
                            " m (the whole vehicle on the road, which spans [", num(b.lo_m), ", ",
                            num(b.hi_m), "] m along it)")
              : detail::cat(num(0.5 * v.width_m), " .. ", num(road.width_m - 0.5 * v.width_m),
                            " m (the whole vehicle on a road ", num(road.width_m), " m wide)"));
    }
    validate_schedule(vehicles[i], key);
    for (std::size_t j = 0; j < i; ++j) {
      if (vehicles[j].vehicle.id == v.id)
        config_fail(
            key + ".id", std::to_string(v.id),
            detail::cat("an id no other vehicle has (vehicles[", std::to_string(j), "] has it)"));
      // Vehicles that appear later are placed whatever is there then.
      if (vehicles[i].schedule.appear_s == 0.0 && vehicles[j].schedule.appear_s == 0.0 &&
          lanefree::vehicles_overlap(vehicles[j].vehicle, v))
        config_fail(
            key, detail::cat("{x_m: ", num(v.px_m), ", y_m: ", num(v.py_m), "}"),
            detail::cat("a vehicle that does not overlap another at the start (it "
                        "overlaps vehicles[",
                        std::to_string(j), "], id ", std::to_string(vehicles[j].vehicle.id), ")"));
    }
  }
  if (vehicles.size() > capacity)
    config_fail(
        "simulation.capacity", std::to_string(capacity),
        detail::cat(">= the number of scripted vehicles, ", std::to_string(vehicles.size())));
}

inline void SimulationConfig::validate_demand(const DemandConfig& d, const std::string& key) const {
  using detail::config_fail;
  using detail::num;
  using L = SimulationLimits;
  detail::require_non_negative(key + ".flow_veh_per_h", d.flow_veh_per_h, " veh/h");
  detail::require_at_most(key + ".flow_veh_per_h", d.flow_veh_per_h, L::max_flow_veh_per_h,
                          " veh/h");
  if (d.flow_veh_per_h * duration_s / 3600.0 > L::max_vehicles_per_run)
    config_fail(key + ".flow_veh_per_h", num(d.flow_veh_per_h),
                detail::cat("at most ", num(L::max_vehicles_per_run),
                            " vehicles per run: flow x simulation.duration_s / 3600 = ",
                            num(d.flow_veh_per_h * duration_s / 3600.0)));
  detail::require_non_negative(key + ".departure_speed_mps", d.departure_speed_mps, " m/s");
  detail::require_at_most(key + ".departure_speed_mps", d.departure_speed_mps, L::max_speed_mps,
                          " m/s");
  detail::require_positive(key + ".desired_speed_range_mps[0]", d.desired_speed_min_mps, " m/s");
  detail::require_positive(key + ".desired_speed_range_mps[1]", d.desired_speed_max_mps, " m/s");
  detail::require_at_most(key + ".desired_speed_range_mps[1]", d.desired_speed_max_mps,
                          L::max_speed_mps, " m/s");
  if (d.desired_speed_max_mps < d.desired_speed_min_mps)
    config_fail(
        key + ".desired_speed_range_mps",
        detail::cat("[", num(d.desired_speed_min_mps), ", ", num(d.desired_speed_max_mps), "]"),
        "[lo, hi] with 0 < lo <= hi (m/s)");
  detail::require_non_negative(key + ".longitudinal_gap_m", d.longitudinal_gap_m, " m");
  detail::require_non_negative(key + ".lateral_gap_m", d.lateral_gap_m, " m");
  detail::require_at_most(key + ".longitudinal_gap_m", d.longitudinal_gap_m, L::max_gap_m, " m");
  detail::require_at_most(key + ".lateral_gap_m", d.lateral_gap_m, L::max_gap_m, " m");
  if (!detail::enum_named(d.insertion, detail::insertion_rule_names))
    config_fail(key + ".insertion", std::to_string(static_cast<int>(d.insertion)),
                detail::quoted_names_or(detail::insertion_rule_names));
  if (!detail::enum_named(d.entry_speed, detail::entry_speed_names))
    config_fail(key + ".entry_speed", std::to_string(static_cast<int>(d.entry_speed)),
                detail::quoted_names_or(detail::entry_speed_names));
  if (!detail::enum_named(d.lateral_choice, detail::lateral_choice_names))
    config_fail(key + ".lateral_choice", std::to_string(static_cast<int>(d.lateral_choice)),
                detail::quoted_names_or(detail::lateral_choice_names));
  if (!(std::isfinite(d.reaction_time_s) && d.reaction_time_s >= 0.0 &&
        d.reaction_time_s <= L::max_reaction_time_s))
    config_fail(key + ".reaction_time_s", num(d.reaction_time_s),
                detail::cat("0 .. ", num(L::max_reaction_time_s), " s"));
  detail::require_positive(key + ".vehicle_length_m", d.vehicle_length_m, " m");
  detail::require_positive(key + ".vehicle_width_m", d.vehicle_width_m, " m");
  detail::require_at_most(key + ".vehicle_length_m", d.vehicle_length_m, L::max_vehicle_size_m,
                          " m");
  detail::require_at_most(key + ".vehicle_width_m", d.vehicle_width_m, L::max_vehicle_size_m, " m");
  if (d.flow_veh_per_h > 0.0)
    detail::require_road_fits(road, key + ".vehicle_width_m", d.vehicle_width_m);
}

inline void SimulationConfig::validate_profile() const {
  using detail::config_fail;
  using detail::num;
  using L = SimulationLimits;
  if (!road.profile) return;
  const auto points = road.profile->points();
  if (points.size() < 2 || points.size() > L::max_profile_points)
    config_fail("road.profile", detail::cat("(", std::to_string(points.size()), " points)"),
                detail::cat("2 .. ", std::to_string(L::max_profile_points),
                            " points {x_m, right_m, left_m} (a road of constant width is "
                            "road.width_m)"));
  for (std::size_t k = 0; k < points.size(); ++k) {
    const lanefree::RoadPoint& p = points[k];
    const std::string pk = detail::cat("road.profile[", std::to_string(k), "]");
    if (!(std::isfinite(p.x_m) && std::fabs(p.x_m) <= L::max_road_length_m))
      config_fail(pk + ".x_m", num(p.x_m),
                  detail::cat("a finite x, |x| <= ", num(L::max_road_length_m), " m"));
    if (k > 0 && !(p.x_m > points[k - 1].x_m))
      config_fail(pk + ".x_m", num(p.x_m),
                  detail::cat("more than the previous point's ", num(points[k - 1].x_m),
                              " m (points in increasing x)"));
    for (const auto& [name, y] : {std::pair{".right_m", p.right_m}, std::pair{".left_m", p.left_m}})
      if (!(std::isfinite(y) && std::fabs(y) <= L::max_road_width_m))
        config_fail(pk + name, num(y),
                    detail::cat("a finite y, |y| <= ", num(L::max_road_width_m), " m"));
    if (!(p.left_m > p.right_m))
      config_fail(pk + ".left_m", num(p.left_m),
                  detail::cat("more than right_m = ", num(p.right_m),
                              " m (the boundaries must not cross)"));
  }
}

inline void SimulationConfig::validate_entrance(const EntranceConfig& e,
                                                const std::string& key) const {
  using detail::config_fail;
  using detail::num;
  const bool name_ok =
      !e.name.empty() && e.name.size() <= 32 && e.name != "main" &&
      std::all_of(e.name.begin(), e.name.end(), [](char ch) {
        return (ch >= 'a' && ch <= 'z') || (ch >= '0' && ch <= '9') || ch == '_' || ch == '-';
      });
  if (!name_ok)
    config_fail(key + ".name", detail::cat("\"", e.name, "\""),
                "1 .. 32 characters of a-z, 0-9, _ and -, not \"main\" (the main entrance)");
  for (const EntranceConfig& o : entrances) {
    if (&o == &e) break;
    if (o.name == e.name)
      config_fail(key + ".name", detail::cat("\"", e.name, "\""), "a name no other entrance has");
  }
  if (!(std::isfinite(e.x_m) && e.x_m >= 0.0 && e.x_m < road.length_m))
    config_fail(key + ".x_m", num(e.x_m),
                detail::cat("0 <= x_m < road.length_m = ", num(road.length_m), " m (on the road)"));
  validate_demand(e.demand, key + ".demand");
  const double half_l = 0.5 * e.demand.vehicle_length_m;
  const lanefree::LateralBounds road_there = road.over(e.x_m - half_l, e.x_m + half_l);
  if (e.y_range_m) {
    const lanefree::LateralBounds r = *e.y_range_m;
    const std::string value = detail::cat("[", num(r.lo_m), ", ", num(r.hi_m), "]");
    if (!(std::isfinite(r.lo_m) && std::isfinite(r.hi_m) &&
          r.hi_m - r.lo_m >= e.demand.vehicle_width_m))
      config_fail(key + ".y_range_m", value,
                  detail::cat("[lo, hi] with hi - lo >= ", key,
                              ".demand.vehicle_width_m = ", num(e.demand.vehicle_width_m), " m"));
    if (r.lo_m < road_there.lo_m || r.hi_m > road_there.hi_m)
      config_fail(key + ".y_range_m", value,
                  detail::cat("a range within the road at x_m = ", num(e.x_m), " m: [",
                              num(road_there.lo_m), ", ", num(road_there.hi_m), "]"));
  } else if (road_there.hi_m - road_there.lo_m < e.demand.vehicle_width_m) {
    config_fail(
        key + ".x_m", num(e.x_m),
        detail::cat("a place where the road is at least ", key,
                    ".demand.vehicle_width_m = ", num(e.demand.vehicle_width_m), " m wide"));
  }
  if (e.merge_by_m &&
      !(std::isfinite(*e.merge_by_m) && *e.merge_by_m > e.x_m && *e.merge_by_m <= road.length_m))
    config_fail(key + ".merge_by_m", num(*e.merge_by_m),
                detail::cat("x_m = ", num(e.x_m), " < merge_by_m <= road.length_m = ",
                            num(road.length_m), " m, or null"));
}

inline void SimulationConfig::validate_schedule(const ScriptedVehicle& s,
                                                const std::string& key) const {
  using detail::config_fail;
  using detail::num;
  using L = SimulationLimits;
  const Schedule& sc = s.schedule;
  // The last step starts at (steps - 1) T: a vehicle due later would never appear.
  const double last_start_s =
      static_cast<double>(std::max<long long>(0, std::llround(duration_s / time_step_s) - 1)) *
      time_step_s;
  if (!(std::isfinite(sc.appear_s) && sc.appear_s >= 0.0 &&
        sc.appear_s <= last_start_s + 1e-6 * time_step_s))
    config_fail(key + ".appear_s", num(sc.appear_s),
                detail::cat("0 .. ", num(last_start_s),
                            " s (the start of the run's last step: when the vehicle appears)"));
  if (!(sc.leave_s > sc.appear_s) || std::isnan(sc.leave_s))
    config_fail(key + ".leave_s", num(sc.leave_s),
                detail::cat("a time after appear_s = ", num(sc.appear_s), " s, or null (never)"));
  const bool scripted = s.controller == Controller::scripted;
  if (scripted && sc.points.empty())
    config_fail(key + ".profile", "(missing)",
                "a profile with at least one point for controller \"scripted\"");
  if (!scripted && !sc.points.empty())
    config_fail(key + ".controller", detail::enum_name(s.controller, detail::controller_names),
                "\"scripted\" for a vehicle with a profile");
  for (std::size_t k = 0; k < sc.points.size(); ++k) {
    const ProfilePoint& p = sc.points[k];
    const std::string pk = detail::cat(key, ".profile.points[", std::to_string(k), "]");
    const bool time = sc.over == ProfileAxis::time;
    if (!std::isfinite(p.at) || (time && p.at < 0.0))
      config_fail(pk + ".at", num(p.at),
                  time ? "a finite time >= 0 s since the vehicle appeared" : "a finite x (m)");
    if (k > 0 && !(p.at > sc.points[k - 1].at))
      config_fail(pk + ".at", num(p.at),
                  detail::cat("more than the previous point's ", num(sc.points[k - 1].at),
                              " (points in increasing order)"));
    if (!p.vx_mps && !p.vy_mps) config_fail(pk, "{}", "a point that sets vx_mps, vy_mps or both");
    if (p.vx_mps &&
        !(std::isfinite(*p.vx_mps) && *p.vx_mps >= 0.0 && *p.vx_mps <= L::max_speed_mps))
      config_fail(pk + ".vx_mps", num(*p.vx_mps),
                  detail::cat("0 .. ", num(L::max_speed_mps), " m/s"));
    if (p.vy_mps && !(std::isfinite(*p.vy_mps) && std::fabs(*p.vy_mps) <= L::max_speed_mps))
      config_fail(pk + ".vy_mps", num(*p.vy_mps),
                  detail::cat("-", num(L::max_speed_mps), " .. ", num(L::max_speed_mps), " m/s"));
  }
}

/// The simulator. Construct, then call step() until done(), or run().
class Simulator {
 public:
  /// Makes one planner; called once per worker thread.
  using PlannerMaker = std::function<std::unique_ptr<AgentPlanner>()>;

  /// Validates the configuration (ConfigError), creates the pool and one planner per worker,
  /// and places the scripted vehicles. `make_planner` may be empty when no vehicle plans
  /// (every scripted vehicle "constant" and no demand).
  Simulator(SimulationConfig config, const PlannerMaker& make_planner)
      : config_((config.validate(), std::move(config))),
        pool_(config_.threads),
        agents_(config_.capacity),
        monitor_(config_.metrics, config_.view_range_m, config_.time_step_s),
        total_steps_(
            static_cast<std::uint64_t>(std::llround(config_.duration_s / config_.time_step_s))) {
    set_up_entrances();
    bool needs_planner = false;
    for (const Entrance& e : entrances_)
      needs_planner = needs_planner || e.demand->flow_veh_per_h > 0.0;
    for (const ScriptedVehicle& s : config_.vehicles)
      needs_planner = needs_planner || s.controller == Controller::planner;
    if (needs_planner) {
      if (!make_planner) throw std::invalid_argument("Simulator: vehicles plan but no planner");
      for (std::size_t w = 0; w < pool_.size(); ++w) planners_.push_back(make_planner());
      uses_memory_ = planners_.front()->uses_memory();
      grouped_ = config_.vehicle_batch > 1 && !uses_memory_ && planners_.front()->plans_in_groups();
    }
    if (grouped_) groups_.resize(pool_.size());
    scratch_.resize(pool_.size());
    for (auto& s : scratch_) s.reserve(config_.capacity);
    worker_metrics_.resize(pool_.size());
    blocked_.reserve(config_.capacity);
    order_.reserve(config_.capacity);
    free_.reserve(config_.capacity + 1);
    leaders_.reserve(config_.capacity);
    followers_.reserve(config_.capacity);
    placement_.reserve(config_.capacity);
    removed_.reserve(config_.capacity);
    monitor_.reserve(config_.capacity);
    double expected = 0.0;
    for (const Entrance& e : entrances_)
      expected += e.demand->flow_veh_per_h * config_.duration_s / 3600.0;
    // Reserved for the expected trips, up to 2^20 of them (then amortised doubling), so that a
    // long run does not reserve gigabytes up front.
    trips_.reserve(config_.vehicles.size() +
                   std::min<std::size_t>(static_cast<std::size_t>(expected * 1.05) + 16,
                                         std::size_t{1} << 20));

    // Scripted vehicles, front first; inserted vehicles get ids above every scripted one.
    // Those that appear later wait in pending_, in order of appearance.
    std::vector<std::int32_t> scripted(config_.vehicles.size());
    for (std::size_t i = 0; i < scripted.size(); ++i) scripted[i] = static_cast<std::int32_t>(i);
    std::stable_sort(scripted.begin(), scripted.end(), [this](std::int32_t a, std::int32_t b) {
      return config_.vehicles[a].vehicle.px_m > config_.vehicles[b].vehicle.px_m;
    });
    for (const std::int32_t i : scripted) {
      const ScriptedVehicle& s = config_.vehicles[static_cast<std::size_t>(i)];
      next_id_ = std::max<std::uint64_t>(next_id_, std::uint64_t{s.vehicle.id} + 1);
      if (s.schedule.appear_s > 0.0)
        pending_.push_back(i);
      else
        add_vehicle(s.vehicle, s.controller, 0.0, i);
    }
    std::stable_sort(pending_.begin(), pending_.end(), [this](std::int32_t a, std::int32_t b) {
      return config_.vehicles[a].schedule.appear_s < config_.vehicles[b].schedule.appear_s;
    });
    metrics_.scripted_vehicles = scripted.size();
    metrics_.vehicles_pending = pending_.size();
    for (const ScriptedVehicle& s : config_.vehicles)
      has_leave_times_ = has_leave_times_ || std::isfinite(s.schedule.leave_s);
    metrics_.safety.measured = config_.metrics.safety;
    metrics_.safety.entrance_zone_m = config_.metrics.entrance_zone_m;
    measure_pairs(0.0);  // the state at t = 0 (no overlaps: validate() rejects them)
    metrics_.vehicles_on_road = agents_.size();
  }

  const SimulationConfig& config() const noexcept { return config_; }
  /// Simulated time at the start of the next step (s).
  double time_s() const noexcept { return static_cast<double>(step_) * config_.time_step_s; }
  std::uint64_t steps_done() const noexcept { return step_; }
  std::uint64_t total_steps() const noexcept { return total_steps_; }
  /// The run is over: every step done, or the road full (on_full = stop).
  bool done() const noexcept { return step_ >= total_steps_ || road_full(); }
  /// The road was full when a vehicle was due (on_full = stop), which ended the run.
  bool road_full() const noexcept { return !std::isnan(metrics_.road_full_at_s); }
  const RingBuffer<AgentState>& agents() const noexcept { return agents_; }
  /// Every trip so far, in order of entry (scripted vehicles first).
  std::span<const Trip> trips() const noexcept { return trips_; }

  /// Adds an observer (not owned; must outlive the simulator's steps).
  void add_observer(StepObserver* observer) { observers_.push_back(observer); }
  /// Sets the decision observer (not owned; null for none). It is called from the worker
  /// threads during planning; StepObservers run afterwards on the calling thread.
  void set_decision_observer(DecisionObserver* observer) { decision_observer_ = observer; }
  /// Number of worker threads (and of planners).
  std::size_t workers() const noexcept { return pool_.size(); }

  /// The run's metrics so far (wall time: the time spent inside step()).
  RunMetrics metrics() const {
    RunMetrics m = metrics_;
    for (const WorkerMetrics& w : worker_metrics_) {  // in worker order
      m.decision_us.merge(w.decision_us);
      m.reused_decisions += w.reused_decisions;
      m.overruled_decisions += w.overruled_decisions;
      m.trees.merge(w.trees);
    }
    m.wall_time_s = wall_time_s_;
    m.amortised_decision_times = grouped_;
    add_trip_sums(m.entrances, trips_);  // the entrances' sums over their vehicles' trips
    return m;
  }

  /// Advances by one time step (formulas in the file comment): begin_step(), finish_step().
  void step() {
    begin_step();
    finish_step();
  }

  /// The first half of a step: scripted vehicles leave and appear, due vehicles enter. After
  /// it, agents() are the vehicles that act in this step. Does nothing when called again before
  /// finish_step(); throws std::logic_error once done().
  void begin_step() {
    if (begun_) return;
    if (done()) throw std::logic_error("Simulator::begin_step: the run is over (done())");
    const auto wall_start = std::chrono::steady_clock::now();
    const double t = time_s();
    follow_schedules(t);
    insert(t);
    begun_ = true;
    add_wall_time(wall_start);
  }

  /// Between begin_step() and finish_step(): vehicle agents()[index] takes the accelerations
  /// (ax, ay) (m/s^2) in this step instead of its controller's (planner or script), and records
  /// `action` (an index of lanefree::action_table, or -1). Throws std::out_of_range for an
  /// index past agents().size(), std::invalid_argument for a non-finite acceleration and
  /// std::logic_error outside a begun step.
  void set_action(std::size_t index, double ax_mps2, double ay_mps2, std::int32_t action) {
    if (!begun_) throw std::logic_error("Simulator::set_action: call begin_step() first");
    if (index >= agents_.size())
      throw std::out_of_range(detail::cat("Simulator::set_action: index ", std::to_string(index),
                                          ", allowed < ", std::to_string(agents_.size()),
                                          " (the vehicles on the road)"));
    if (!std::isfinite(ax_mps2) || !std::isfinite(ay_mps2))
      throw std::invalid_argument(detail::cat("Simulator::set_action: accelerations (",
                                              detail::num(ax_mps2), ", ", detail::num(ay_mps2),
                                              "): allowed finite numbers (m/s^2)"));
    AgentState& a = agents_[index];
    a.ax_mps2 = ax_mps2;
    a.ay_mps2 = ay_mps2;
    a.action = action;
    a.external = true;
  }

  /// The rest of a step (begin_step() first if it was not called): the others plan, the
  /// observers see the step, everyone moves, collisions are measured, vehicles exit.
  void finish_step() {
    begin_step();
    const auto wall_start = std::chrono::steady_clock::now();
    const double t = time_s();
    sample_speeds();
    plan();
    const StepView view{t, step_, &agents_};
    for (StepObserver* o : observers_) o->on_step(view);
    move(t);
    for (StepObserver* o : observers_) o->on_moved(view);
    measure_pairs(t + config_.time_step_s);
    exit_vehicles();
    ++step_;
    begun_ = false;
    metrics_.steps = step_;
    metrics_.simulated_time_s = time_s();
    metrics_.vehicles_on_road = agents_.size();
    add_wall_time(wall_start);
  }

  /// Puts a vehicle on the road between steps (not inside a begun one), with a new id (the
  /// next free one, returned) and `controller` (constant: it keeps its velocity unless
  /// set_action() drives it). Vehicles whose rectangles, grown by `clearance_m` at each end
  /// and by half of it at each side, overlap v's are taken off the road first, as if they had
  /// left (Trip::left_time_s, vehicles_left). Throws std::invalid_argument for a vehicle that
  /// is not on the road or has a non-finite or negative field, std::logic_error inside a begun
  /// step, and CapacityError or false (on_full) as an entering vehicle would.
  std::uint32_t place(lanefree::Vehicle v, Controller controller, double clearance_m = 0.0) {
    if (begun_) throw std::logic_error("Simulator::place: not inside a begun step");
    const double half_w = 0.5 * v.width_m;
    const auto bad = [](const char* field, double value, const char* allowed) {
      throw std::invalid_argument(detail::cat("Simulator::place: ", field, " = ",
                                              detail::num(value), ": allowed ", allowed));
    };
    if (!(v.length_m > 0.0 && std::isfinite(v.length_m))) bad("length_m", v.length_m, "> 0");
    if (!(v.width_m > 0.0 && v.width_m <= config_.road.min_width_m()))
      bad("width_m", v.width_m, "> 0 and at most the road's (narrowest) width");
    if (!(v.px_m >= 0.0 && v.px_m < config_.road.length_m))
      bad("px_m", v.px_m, "on the road, 0 <= x < road.length_m");
    if (!(v.length_m <= SimulationLimits::max_vehicle_size_m))
      bad("length_m", v.length_m, "at most 100 m");
    const lanefree::LateralBounds along = lanefree::bounds_along(v, config_.road);
    if (!(v.py_m >= along.lo_m + half_w && v.py_m <= along.hi_m - half_w))
      bad("py_m", v.py_m,
          config_.road.profile
              ? "lo + w/2 <= y <= hi - w/2, [lo, hi] the road along the vehicle (the whole "
                "vehicle on the road)"
              : "w/2 <= y <= road.width_m - w/2 (the whole vehicle on the road)");
    if (!(v.vx_mps >= 0.0 && std::isfinite(v.vx_mps))) bad("vx_mps", v.vx_mps, ">= 0");
    if (!std::isfinite(v.vy_mps)) bad("vy_mps", v.vy_mps, "a finite number");
    if (!(v.desired_speed_mps >= 0.0 && std::isfinite(v.desired_speed_mps)))
      bad("desired_speed_mps", v.desired_speed_mps, ">= 0");
    if (!(clearance_m >= 0.0 && std::isfinite(clearance_m)))
      bad("clearance_m", clearance_m, ">= 0");
    if (next_id_ > std::numeric_limits<std::uint32_t>::max())
      throw std::runtime_error("vehicle ids exhausted (2^32 vehicles in one run)");
    v.id = static_cast<std::uint32_t>(next_id_++);
    const double t = time_s();
    take_off_if(t, [&](const AgentState& a) {
      const lanefree::Vehicle& o = a.vehicle;
      return lanefree::rectangles_overlap(o.px_m - v.px_m, o.py_m - v.py_m,
                                          0.5 * (o.length_m + v.length_m) + clearance_m,
                                          0.5 * (o.width_m + v.width_m + clearance_m));
    });
    if (!add_vehicle(v, controller, t)) return v.id;  // full, on_full = stop: the run ends
    ++metrics_.vehicles_placed;
    agents_.sort_by(
        [](const AgentState& p, const AgentState& q) { return p.vehicle.px_m > q.vehicle.px_m; });
    metrics_.vehicles_on_road = agents_.size();
    return v.id;
  }

  /// Steps until done(); `on_progress` (if any) is called after every step.
  void run(const std::function<void(const Simulator&)>& on_progress = {}) {
    while (!done()) {
      step();
      if (on_progress) on_progress(*this);
    }
  }

 private:
  /// One entrance as the simulator runs it: the main one (x = 0, config_.demand) first.
  struct Entrance {
    const DemandConfig* demand = nullptr;  // into config_
    double x_m = 0.0;
    double lo_m = 0.0;  // the cross-section vehicles enter across
    double hi_m = 0.0;
    std::optional<double> merge_by_m{};
    lanefree::LateralBounds merge_band{};  // the road's cross-section at merge_by_m
    ArrivalSchedule schedule;
  };

  /// Puts v on the road. On a full road: with on_full = stop, marks the road full and returns
  /// false (the run ends after this step); with fail, throws CapacityError.
  bool add_vehicle(const lanefree::Vehicle& v, Controller controller, double entry_time_s,
                   std::int32_t script = -1) {
    if (agents_.full()) {
      if (config_.on_full == FullRoadAction::stop) {
        metrics_.road_full_at_s = entry_time_s;  // road_full(): the run ends
        return false;
      }
      throw CapacityError(detail::cat(
          "simulation.capacity = ", std::to_string(config_.capacity),
          " exceeded at t = ", detail::num(entry_time_s), " s (", std::to_string(agents_.size()),
          " vehicles on the road): raise simulation.capacity, or set simulation.on_full = "
          "\"stop\" to end the run there"));
    }
    AgentState a;
    a.vehicle = v;
    a.controller = controller;
    a.trip = static_cast<std::uint32_t>(trips_.size());
    a.script = script;
    agents_.push_back(a);
    Trip trip;
    trip.id = v.id;
    trip.controller = controller;
    trip.entry_time_s = entry_time_s;
    trip.entry_x_m = v.px_m;
    trip.entry_speed_mps = v.vx_mps;
    trip.desired_speed_mps = v.desired_speed_mps;
    trips_.push_back(trip);
    if (uses_memory_) memories_.emplace_back();  // indexed by trip, like trips_
    max_length_m_ = std::max(max_length_m_, v.length_m);
    return true;
  }

  /// Takes the vehicles for which `leaves` holds off the road at time t, as having left
  /// (Trip::left_time_s, vehicles_left).
  template <class Leaves>
  void take_off_if(double t, Leaves leaves) {
    std::size_t left = 0;
    agents_.remove_if([&](std::size_t, const AgentState& a) {
      if (!leaves(a)) return false;
      trips_[a.trip].left_time_s = t;
      if (uses_memory_) memories_[a.trip].reset();
      ++left;
      return true;
    });
    metrics_.vehicles_left += left;
  }

  /// Scripted vehicles due to leave (leave_s) go, those due to appear (appear_s) are placed,
  /// at the first step starting at or after their time (within a millionth of a step).
  void follow_schedules(double t) {
    const double due = t + 1e-6 * config_.time_step_s;
    if (has_leave_times_)
      take_off_if(t, [&](const AgentState& a) {
        return a.script >= 0 &&
               config_.vehicles[static_cast<std::size_t>(a.script)].schedule.leave_s <= due;
      });
    bool placed = false;
    while (next_pending_ < pending_.size() &&
           config_.vehicles[static_cast<std::size_t>(pending_[next_pending_])].schedule.appear_s <=
               due) {
      const std::int32_t i = pending_[next_pending_++];
      const ScriptedVehicle& s = config_.vehicles[static_cast<std::size_t>(i)];
      if (!add_vehicle(s.vehicle, s.controller, t, i)) break;  // full: the run ends
      --metrics_.vehicles_pending;
      placed = true;
    }
    if (placed)
      agents_.sort_by(
          [](const AgentState& p, const AgentState& q) { return p.vehicle.px_m > q.vehicle.px_m; });
  }

  /// Insertion at every entrance, the main one first.
  void insert(double t) {
    for (std::size_t e = 0; e < entrances_.size(); ++e) insert_at(e, t);
    metrics_.max_insertion_backlog =
        std::max(metrics_.max_insertion_backlog, metrics_.insertion_backlog);
  }

  /// Entrance e's arrivals due by t join its queue; queued vehicles enter while they can.
  void insert_at(std::size_t e, double t) {
    Entrance& en = entrances_[e];
    EntranceMetrics& em = metrics_.entrances[e];
    const std::uint64_t due = en.schedule.arrivals_until(t);
    const std::uint64_t fresh = due - em.arrivals;
    em.arrivals = due;
    em.insertion_backlog += fresh;
    metrics_.arrivals += fresh;
    metrics_.insertion_backlog += fresh;
    if (em.insertion_backlog > 0) {
      const DemandConfig& d = *en.demand;
      // The main entrance's stream is the one of the simulator before entrances existed.
      DefaultRng rng(
          e == 0 ? derive_seed(config_.seed, detail::insertion_stream, step_)
                 : derive_seed(config_.seed, detail::insertion_stream, step_, std::uint64_t{e}));
      while (em.insertion_backlog > 0) {
        const auto placed =
            d.insertion == InsertionRule::gap ? place_by_gap(en, rng) : place_safely(en, rng);
        if (!placed) break;
        lanefree::Vehicle v;
        if (next_id_ > std::numeric_limits<std::uint32_t>::max())
          throw std::runtime_error("vehicle ids exhausted (2^32 vehicles in one run)");
        v.id = static_cast<std::uint32_t>(next_id_++);
        v.px_m = en.x_m;
        v.py_m = placed->y_m;
        v.vx_mps = placed->vx_mps;
        v.vy_mps = 0.0;
        v.length_m = d.vehicle_length_m;
        v.width_m = d.vehicle_width_m;
        v.desired_speed_mps = uniform_real(rng, d.desired_speed_min_mps, d.desired_speed_max_mps);
        const bool conflict = conflict_at_birth(v);
        if (!add_vehicle(v, Controller::planner, t)) break;  // full: it waits, the run ends
        Trip& trip = trips_.back();
        trip.entrance = static_cast<std::int32_t>(e);
        if (en.merge_by_m) {
          trip.merge = MergeState::pending;
          agents_.back().merging = true;
        }
        if (conflict) {
          ++metrics_.safety.conflicts_at_birth;
          ++em.conflicts_at_birth;
          trip.conflict_at_birth = true;
        }
        if (v.vx_mps < d.departure_speed_mps) {
          ++metrics_.slowed_entries;
          ++em.slowed_entries;
        }
        --em.insertion_backlog;
        --metrics_.insertion_backlog;
        ++em.vehicles_entered;
        ++metrics_.vehicles_entered;
        // Inside the road the newcomer is not the last in x: restore the order for the next.
        if (e > 0)
          agents_.sort_by([](const AgentState& p, const AgentState& q) {
            return p.vehicle.px_m > q.vehicle.px_m;
          });
      }
    }
    em.max_insertion_backlog = std::max(em.max_insertion_backlog, em.insertion_backlog);
  }

  /// The "gap" rule (insertion.hpp) at entrance `en`: a free position at the departure speed,
  /// or nullopt. Vehicles on both sides of the entrance's x block.
  std::optional<Placement> place_by_gap(const Entrance& en, DefaultRng& rng) {
    const DemandConfig& d = *en.demand;
    const double half_w = 0.5 * d.vehicle_width_m;
    // Vehicles that can block the main entrance are at the back of the x-ordered buffer.
    blocked_.clear();
    const double reach_m = 0.5 * (d.vehicle_length_m + max_length_m_) + d.longitudinal_gap_m;
    for (std::size_t k = agents_.size(); k-- > 0;) {
      const lanefree::Vehicle& o = agents_[k].vehicle;
      const double dx = o.px_m - en.x_m;
      if (dx >= reach_m) break;
      if (std::abs(dx) >= 0.5 * (d.vehicle_length_m + o.length_m) + d.longitudinal_gap_m) continue;
      const double half = 0.5 * (d.vehicle_width_m + o.width_m) + d.lateral_gap_m;
      blocked_.push_back({o.py_m - half, o.py_m + half});
    }
    free_intervals(en.lo_m + half_w, en.hi_m - half_w, blocked_, free_);
    const auto y = pick_position(std::span<const Interval>(free_), rng);
    if (!y) return std::nullopt;
    return Placement{*y, d.departure_speed_mps};
  }

  /// The secure-gap constants of the "safe" rule (insertion.hpp) for demand d.
  SecureGapParams secure_gap_params(const DemandConfig& d) const noexcept {
    return {.reaction_time_s = d.reaction_time_s,
            .braking_mps2 = entry_braking_mps2,
            .min_gap_m = std::max(d.longitudinal_gap_m, config_.metrics.collision_gap_m),
            .ttc_threshold_s = config_.metrics.ttc_threshold_s};
  }

  /// The "safe" rule (insertion.hpp) at entrance `en`: a position and speed, or nullopt.
  std::optional<Placement> place_safely(const Entrance& en, DefaultRng& rng) {
    const DemandConfig& d = *en.demand;
    const SecureGapParams p = secure_gap_params(d);
    const double half_w = 0.5 * d.vehicle_width_m;
    // Every vehicle whose gap could be below the largest secure gap, s(departure, 0): the
    // secure gap grows with the newcomer's speed and falls with the leader's.
    const double reach_gap_m = secure_gap_m(d.departure_speed_mps, 0.0, p);
    leaders_.clear();
    followers_.clear();
    for (std::size_t k = agents_.size(); k-- > 0;) {
      const lanefree::Vehicle& o = agents_[k].vehicle;
      const double dx = o.px_m - en.x_m;
      const double half = 0.5 * (d.vehicle_width_m + o.width_m) + d.lateral_gap_m;
      if (dx < 0.0) {  // behind an entrance inside the road: it would follow the newcomer
        const double gap = -dx - 0.5 * (o.length_m + d.vehicle_length_m);
        if (gap < secure_gap_m(o.vx_mps, 0.0, p))
          followers_.push_back({o.py_m - half, o.py_m + half, gap, o.vx_mps});
        continue;
      }
      if (dx - 0.5 * (d.vehicle_length_m + max_length_m_) >= reach_gap_m) break;
      const double gap = dx - 0.5 * (o.length_m + d.vehicle_length_m);
      if (gap >= reach_gap_m) continue;
      leaders_.push_back({o.py_m - half, o.py_m + half, gap, o.vx_mps});
    }
    return place_safe(en.lo_m + half_w, en.hi_m - half_w, std::span<const EntryLeader>(leaders_),
                      std::span<const EntryLeader>(followers_), d.departure_speed_mps,
                      d.entry_speed, d.lateral_choice, p, placement_, rng);
  }

  /// Whether a vehicle about to enter breaks the gap or TTC threshold as a follower of a
  /// vehicle on the road in lateral overlap, or (at an entrance inside the road) as the leader
  /// of one (metrics.hpp, conflicts_at_birth).
  bool conflict_at_birth(const lanefree::Vehicle& v) const noexcept {
    const double reach_m =
        std::max(config_.metrics.collision_gap_m, config_.metrics.ttc_threshold_s * v.vx_mps);
    for (std::size_t k = agents_.size(); k-- > 0;) {
      const lanefree::Vehicle& o = agents_[k].vehicle;
      if (o.px_m < v.px_m) {
        if (safety::conflict(v, o, config_.metrics)) return true;
        continue;
      }
      // Past both thresholds for any vehicle further ahead: nothing further matters.
      if (o.px_m - v.px_m - 0.5 * (max_length_m_ + v.length_m) >= reach_m) break;
      if (safety::conflict(o, v, config_.metrics)) return true;
    }
    return false;
  }

  void sample_speeds() {
    for (std::size_t i = 0; i < agents_.size(); ++i) {
      const double vx = agents_[i].vehicle.vx_mps;
      Trip& trip = trips_[agents_[i].trip];
      trip.vx_sum_mps += vx;
      ++trip.speed_samples;
      metrics_.vx_sum_mps += vx;
    }
    metrics_.vehicle_steps += agents_.size();
  }

  void plan() {
    if (grouped_) {
      plan_groups();
      return;
    }
    // Longest decisions first (by each vehicle's previous decision time): the step ends when
    // the last worker finishes, so the short ones fill the gaps at the end. Only the order of
    // work changes, never a result.
    const std::size_t n = agents_.size();
    order_.resize(n);
    for (std::size_t i = 0; i < n; ++i) order_[i] = static_cast<std::uint32_t>(i);
    if (pool_.size() > 1)
      std::sort(order_.begin(), order_.end(), [this](std::uint32_t a, std::uint32_t b) {
        return agents_[a].last_decision_us > agents_[b].last_decision_us;
      });
    pool_.parallel_for(n,
                       [this](std::size_t worker, std::size_t k) { plan_one(worker, order_[k]); });
  }

  /// Planning in groups (plans_in_groups): the planner-controlled vehicles, in road order, are
  /// cut into `chunks` groups of consecutive vehicles, at most vehicle_batch each and at least
  /// one per worker; each group is one decide_group() call on a worker. The decisions do not
  /// depend on the grouping (AgentPlanner's contract), so neither does the run. Each decision's
  /// time is the amortised one: the step's planning wall time times the workers, over the
  /// step's decisions.
  void plan_groups() {
    const auto start = std::chrono::steady_clock::now();
    const std::size_t n = agents_.size();
    order_.clear();
    for (std::size_t i = 0; i < n; ++i) {
      if (agents_[i].external) continue;  // set_action() chose for it
      if (agents_[i].controller == Controller::planner)
        order_.push_back(static_cast<std::uint32_t>(i));
      else
        plan_one(0, i);  // scripted: no search
    }
    const std::size_t planned = order_.size();
    if (planned == 0) return;
    const std::size_t batch = config_.vehicle_batch;
    const std::size_t chunks =
        std::max((planned + batch - 1) / batch, std::min(pool_.size(), planned));
    pool_.parallel_for(chunks, [&](std::size_t worker, std::size_t c) {
      plan_group(worker, planned * c / chunks, planned * (c + 1) / chunks);
    });
    const double us =
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start)
            .count() *
        static_cast<double>(pool_.size()) / static_cast<double>(planned);
    for (std::size_t k = 0; k < planned; ++k) worker_metrics_[0].decision_us.add(us);
  }

  /// One group: the vehicles order_[begin .. end) decide together on `worker`.
  void plan_group(std::size_t worker, std::size_t begin, std::size_t end) {
    Group& g = groups_[worker];
    const std::size_t size = end - begin;
    if (g.views.size() < size) g.views.resize(size);
    g.scenes.clear();
    g.rngs.clear();
    for (std::size_t k = 0; k < size; ++k) {
      const std::size_t i = order_[begin + k];
      g.scenes.push_back(scene_of(i, g.views[k]));
      g.rngs.emplace_back(derive_seed(config_.seed, agents_[i].vehicle.id, step_));
    }
    g.decisions.assign(size, AgentDecision{});
    planners_[worker]->decide_group(g.scenes, g.rngs, g.decisions);
    for (std::size_t k = 0; k < size; ++k)
      apply_decision(worker, agents_[order_[begin + k]], g.scenes[k], g.decisions[k]);
  }

  /// Vehicle i's Scene: itself and the vehicles within the view range, in `view`.
  lanefree::Scene scene_of(std::size_t i, std::vector<lanefree::Vehicle>& view) const {
    return detail::scene_at(agents_, i, config_.view_range_m, config_.road, view);
  }

  void plan_one(std::size_t worker, std::size_t i) {
    AgentState& a = agents_[i];
    if (a.external) return;  // set_action() chose for it
    if (a.controller != Controller::planner) {
      a.ax_mps2 = 0.0;
      a.ay_mps2 = 0.0;
      a.action = -1;
      if (a.controller == Controller::scripted) {
        const Schedule& sc = config_.vehicles[static_cast<std::size_t>(a.script)].schedule;
        const auto [ax, ay] = scripted_accelerations(
            sc, a.vehicle, time_s() - trips_[a.trip].entry_time_s, config_.time_step_s);
        a.ax_mps2 = ax;
        a.ay_mps2 = ay;
      }
      return;
    }
    const lanefree::Scene scene = scene_of(i, scratch_[worker]);
    DefaultRng rng(derive_seed(config_.seed, a.vehicle.id, step_));
    const auto start = std::chrono::steady_clock::now();
    const AgentDecision d =
        uses_memory_ ? planners_[worker]->decide_with_memory(scene, rng, memories_[a.trip])
                     : planners_[worker]->decide(scene, rng);
    const auto stop = std::chrono::steady_clock::now();
    const double us = std::chrono::duration<double, std::micro>(stop - start).count();
    worker_metrics_[worker].decision_us.add(us);
    a.last_decision_us = static_cast<float>(us);
    apply_decision(worker, a, scene, d);
  }

  /// Vehicle a takes decision d (made on `worker` for `scene`): its accelerations and action,
  /// the worker's counts of reused and overruled decisions and tree sizes, the observer.
  void apply_decision(std::size_t worker, AgentState& a, const lanefree::Scene& scene,
                      const AgentDecision& d) {
    WorkerMetrics& wm = worker_metrics_[worker];
    wm.reused_decisions += d.reused ? 1 : 0;
    wm.overruled_decisions += d.overruled ? 1 : 0;
    if (d.search) wm.trees.add(d.search->nodes, d.search->max_depth);
    a.ax_mps2 = d.ax_mps2;
    a.ay_mps2 = d.ay_mps2;
    a.action = d.action;
    if (decision_observer_) decision_observer_->on_decision(worker, step_, scene, d);
  }

  void move(double t) {
    const double dt = config_.time_step_s;
    const double length_m = config_.road.length_m;
    const double width_m = config_.road.width_m;
    for (std::size_t i = 0; i < agents_.size(); ++i) {
      AgentState& a = agents_[i];
      lanefree::Vehicle& v = a.vehicle;
      const double x0 = v.px_m;
      lanefree::advance(v, a.ax_mps2, a.ay_mps2, dt);
      a.external = false;
      if (x0 < length_m && v.px_m >= length_m)
        a.exit_time_s = t + dt * (length_m - x0) / (v.px_m - x0);
      const bool off = lanefree::leaves_road(v, config_.road);
      if (off) {
        const double half = 0.5 * v.width_m;
        if (!config_.road.profile) {
          v.py_m = std::clamp(v.py_m, half, width_m - half);
        } else {
          const lanefree::LateralBounds b = lanefree::bounds_along(v, config_.road);
          const double lo = b.lo_m + half, hi = b.hi_m - half;
          v.py_m = lo <= hi ? std::clamp(v.py_m, lo, hi) : 0.5 * (lo + hi);
        }
        v.vy_mps = 0.0;
        if (!a.clamped) {
          ++metrics_.boundary_events;
          ++trips_[a.trip].boundary_events;
        }
      }
      a.clamped = off;
      if (a.merging) decide_merge(a);
    }
    agents_.sort_by(
        [](const AgentState& p, const AgentState& q) { return p.vehicle.px_m > q.vehicle.px_m; });
  }

  /// Whether vehicle a (from an entrance with merge_by_m) has merged, or can no longer.
  void decide_merge(AgentState& a) {
    Trip& trip = trips_[a.trip];
    const std::size_t e = static_cast<std::size_t>(trip.entrance);
    const Entrance& en = entrances_[e];
    // Pushed onto the road's cross-section by a boundary (clamped) is not merging.
    trip.merge = merge_state(a.vehicle, a.clamped, en.merge_band, *en.merge_by_m);
    if (trip.merge == MergeState::pending) return;
    ++(trip.merge == MergeState::merged ? metrics_.entrances[e].merged
                                        : metrics_.entrances[e].not_merged);
    a.merging = false;
  }

  void exit_vehicles() {
    const double length_m = config_.road.length_m;
    while (!agents_.empty() && agents_.front().vehicle.px_m >= length_m) {
      Trip& trip = trips_[agents_.front().trip];
      trip.exit_time_s = agents_.front().exit_time_s;
      metrics_.delay_sum_s += trip.delay_s(length_m);
      ++metrics_.vehicles_exited;
      if (trip.entrance >= 0) {
        EntranceMetrics& em = metrics_.entrances[static_cast<std::size_t>(trip.entrance)];
        ++em.vehicles_exited;
        em.delay_sum_s += trip.delay_s(length_m);
      }
      if (uses_memory_) memories_[agents_.front().trip].reset();
      agents_.pop_front();
    }
  }

  /// Collisions and the safety measures of the current state (the safety monitor,
  /// safety.hpp); the buffer is ordered by x, front first.
  void measure_pairs(double t) {
    const bool remove = config_.on_collision == CollisionAction::remove;
    if (remove) removed_.clear();
    metrics_.collisions += monitor_.measure(
        agents_.size(), [this](std::size_t i) -> const AgentState& { return agents_[i]; },
        max_length_m_, metrics_.safety, std::span<Trip>(trips_),
        [&](const SafetyPair& p) {
          if (remove) {
            removed_.push_back(p.index_a);
            removed_.push_back(p.index_b);
          }
        });
    if (remove && !removed_.empty()) remove_agents(t);
  }

  /// Takes the vehicles at the indices in removed_ off the road (on_collision = remove).
  void remove_agents(double t) {
    std::sort(removed_.begin(), removed_.end());
    removed_.erase(std::unique(removed_.begin(), removed_.end()), removed_.end());
    for (std::uint32_t i : removed_) {
      Trip& trip = trips_[agents_[i].trip];
      trip.removed_time_s = t;
      ++metrics_.vehicles_removed;
      if (trip.entrance >= 0)
        ++metrics_.entrances[static_cast<std::size_t>(trip.entrance)].vehicles_removed;
      if (uses_memory_) memories_[agents_[i].trip].reset();
    }
    std::size_t k = 0;
    agents_.remove_if([&](std::size_t index, const AgentState&) {
      if (k < removed_.size() && removed_[k] == index) {
        ++k;
        return true;
      }
      return false;
    });
  }

  SimulationConfig config_;
  ThreadPool pool_;
  std::vector<std::unique_ptr<AgentPlanner>> planners_;  // one per worker
  bool uses_memory_ = false;                             // planners_ keep per-vehicle memory
  std::vector<std::unique_ptr<AgentMemory>> memories_;   // per trip, while it is on the road
  std::vector<std::vector<lanefree::Vehicle>> scratch_;  // one Scene buffer per worker
  bool grouped_ = false;                                 // planning in groups (plan_groups)
  /// One worker's group: its vehicles' neighbour buffers, scenes, engines and decisions.
  struct Group {
    std::vector<std::vector<lanefree::Vehicle>> views;
    std::vector<lanefree::Scene> scenes;
    std::vector<DefaultRng> rngs;
    std::vector<AgentDecision> decisions;
  };
  std::vector<Group> groups_;  // one per worker
  /// What one worker's decisions add to the run's metrics; merged by metrics().
  struct WorkerMetrics {
    LatencyHistogram decision_us;           // decision times
    std::uint64_t reused_decisions = 0;     // decisions that went on from a kept tree
    std::uint64_t overruled_decisions = 0;  // dead ends avoided (planner.avoid_dead_ends)
    TreeMetrics trees;                      // the search trees' sizes
  };
  std::vector<WorkerMetrics> worker_metrics_;  // one per worker
  RingBuffer<AgentState> agents_;
  std::vector<Entrance> entrances_;
  std::vector<Trip> trips_;
  std::vector<std::int32_t> pending_;  // scripted vehicles still to appear, by appear_s
  std::size_t next_pending_ = 0;
  bool has_leave_times_ = false;  // some scripted vehicle has a leave time
  std::vector<Interval> blocked_;
  std::vector<Interval> free_;
  std::vector<EntryLeader> leaders_;    // the "safe" rule's candidates to follow
  std::vector<EntryLeader> followers_;  // and those that would follow the newcomer
  PlacementScratch placement_;
  std::vector<std::uint32_t> order_;  // planning order (indices into agents_)
  SafetyMonitor monitor_;             // every pair measure (safety.hpp)
  std::vector<std::uint32_t> removed_;
  std::vector<StepObserver*> observers_;
  DecisionObserver* decision_observer_ = nullptr;
  RunMetrics metrics_;
  std::uint64_t step_ = 0;
  std::uint64_t total_steps_ = 0;
  std::uint64_t next_id_ = 0;
  double max_length_m_ = 0.0;
  double wall_time_s_ = 0.0;
  bool begun_ = false;  // begin_step() done, finish_step() not yet

  /// entrances_ and metrics_.entrances from the configuration; the safety monitor's zones.
  void set_up_entrances() {
    auto add = [&](const std::string& name, const DemandConfig& d, double x,
                   const std::optional<lanefree::LateralBounds>& range,
                   const std::optional<double>& merge_by, std::uint64_t seed) {
      const double half_l = 0.5 * d.vehicle_length_m;
      const lanefree::LateralBounds b = range ? *range : config_.road.over(x - half_l, x + half_l);
      Entrance en{&d, x, b.lo_m, b.hi_m, merge_by, {}, ArrivalSchedule(d, seed)};
      if (merge_by) en.merge_band = config_.road.at(*merge_by);
      entrances_.push_back(std::move(en));
      EntranceMetrics m;
      m.name = name;
      m.x_m = x;
      m.merges = merge_by.has_value();
      if (merge_by) m.merge_by_m = *merge_by;
      metrics_.entrances.push_back(std::move(m));
    };
    entrances_.reserve(config_.entrances.size() + 1);
    add("main", config_.demand, 0.0, std::nullopt, std::nullopt,
        derive_seed(config_.seed, detail::arrival_stream));
    for (std::size_t e = 0; e < config_.entrances.size(); ++e) {
      const EntranceConfig& c = config_.entrances[e];
      add(c.name, c.demand, c.x_m, c.y_range_m, c.merge_by_m,
          derive_seed(config_.seed, detail::arrival_stream, std::uint64_t{e + 1}));
    }
    std::vector<double> starts;
    for (const Entrance& en : entrances_) starts.push_back(en.x_m);
    monitor_.set_entrance_zones(std::move(starts));
    // The safety split by entrance, where there is more than one.
    if (entrances_.size() > 1) metrics_.safety.by_entrance.resize(entrances_.size());
  }

  void add_wall_time(std::chrono::steady_clock::time_point start) {
    wall_time_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
};

}  // namespace lfmcts::highway
