#pragma once
/// @file bridge.hpp
/// Drives real SUMO through libtraci with the lane-free planners (docs/sumo.md).
///
/// One Bridge run: start SUMO on a .sumocfg (or on a generated scenario equal to the open
/// highway, scenario.hpp), then every step, for every vehicle under control on the road edge,
/// build its lanefree::Scene from SUMO's state (the vehicle's centre: SUMO's lane position is
/// the front bumper), plan with a registered planner kind, and apply the result:
///   - place (default): integrate the double integrator ourselves (lanefree::integrate) and put
///     the vehicle there with Vehicle::moveToXY(keepRoute = 2) plus setSpeed(vx'), speed mode
///     32 and lane change mode 0, so SUMO's car-following and lane-changing stay out of it;
///   - accel: setAcceleration(ax, T) and changeSublane(vy T + ay T^2 / 2); SUMO integrates and
///     limits the lateral motion (maxSpeedLat, lcAccelLat); the deviation from our integrator's
///     prediction is measured.
/// Vehicles outside the --control filter are SUMO's (its own models), and appear in the Scenes.
///
/// Step order (state time t = k T; SUMO's FCD time): sample speeds, plan (on the thread pool),
/// write trajectory rows, apply, Simulation::step() (SUMO moves its vehicles, inserts, checks
/// collisions), then exits, new vehicles, state updates and collision counts at t + T.
///
/// Collisions: SUMO runs with --collision.action warn --collision.mingap-factor 0 (teleporting
/// would skip vehicles moved by moveToXY, SUMO issue 6327). SUMO's collisions are the records
/// of Simulation::getCollisions(), read from SUMO's --collision-output because libtraci 1.15
/// does not implement that call (it returns an empty list): a pair listed at a step (in either
/// order) that was not listed at the previous step counts once. The same onset count from our
/// own rectangles after every step is `collisions_from_positions`: the two must agree.
///
/// The parts: the run's options (options.hpp), SUMO's process and TraCI connection
/// (connection.hpp), the run's files and their commit (run_files.hpp), the pair measures
/// (highway/safety.hpp's SafetyMonitor), the generated scenario (scenario.hpp), the reading of
/// SUMO's collision output (collision_output.hpp), the result and its summary.json
/// (summary.hpp). This file is the run itself: it tracks the vehicles, plans and applies each
/// step, and gathers the result.
///
/// Thread safety: one Bridge per process at a time (libtraci keeps one current connection).

#include <libsumo/libtraci.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <tuple>
#include <type_traits>
#include <unordered_map>
#include <utility>
#include <vector>

#include "../highway/config.hpp"
#include "../highway/metrics.hpp"
#include "../highway/planners.hpp"
#include "../highway/safety.hpp"
#include "../highway/thread_pool.hpp"
#include "../highway/writers.hpp"
#include "../lanefree/geometry.hpp"
#include "../lanefree/kinematics.hpp"
#include "collision_output.hpp"
#include "connection.hpp"
#include "options.hpp"
#include "process.hpp"
#include "run_files.hpp"
#include "scenario.hpp"
#include "summary.hpp"

namespace lfmcts::sumo {

namespace fs = std::filesystem;

/// One vehicle the bridge knows (departed, not yet arrived).
struct TrackedVehicle {
  std::string sumo_id;
  std::string type;
  highway::AgentState state{};  ///< road frame, centre; accelerations of the current step
  Driver driver = Driver::sumo;
  bool on_road = false;    ///< on the road edge with its centre before L
  bool finished = false;   ///< its trip on the road has ended
  bool predicted = false;  ///< `prediction` holds where it must be after this step
  bool off_road = false;   ///< partly off the road's cross-section after the last step
  bool merging = false;    ///< from an entrance with merge_by_m, its merge not yet decided
  lanefree::Kinematics prediction{};
  int speed_mode = 31, lane_change_mode = 1621;  ///< SUMO's, restored on release
  // Raw SUMO state of the last step.
  std::string road_id;
  double front_x = 0.0, front_y = 0.0;  ///< SUMO's position: the front bumper's centre
  double speed_mps = 0.0, lat_speed_mps = 0.0;
};

namespace detail {
inline double us_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start)
      .count();
}
using lfmcts::detail::num;  // core/detail/format.hpp
}  // namespace detail

/// One run of SUMO under lfmcts control. Construct, then run() once.
class Bridge {
 public:
  /// `config` must be resolved (highway::resolve); throws BadInput for what SUMO cannot run.
  Bridge(highway::HighwayConfig config, BridgeOptions options,
         const highway::PlannerRegistry& registry)
      : c_(std::move(config)),
        o_(std::move(options)),
        files_(o_.out_dir, c_.output.fcd, c_.output.trajectories, !o_.sumocfg),
        pool_(c_.simulation.threads),
        view_(c_.simulation.capacity),
        T_(c_.simulation.time_step_s),
        steps_(total_steps(c_.simulation)),
        monitor_(c_.simulation.metrics, c_.simulation.view_range_m, T_) {
    if (o_.actuation == Actuation::accel) o_.scenario.ballistic = true;
    monitor_.reserve(c_.simulation.capacity);
    metrics_.safety.measured = c_.simulation.metrics.safety;
    metrics_.safety.entrance_zone_m = c_.simulation.metrics.entrance_zone_m;
    validate_for_sumo(c_, o_.scenario);
    if (o_.sumocfg && !c_.simulation.vehicles.empty())
      throw BadInput(
          "vehicles: scripted vehicles need the generated highway; allowed none with --sumocfg "
          "(put them in the .sumocfg's routes)");
    if (o_.sumocfg && o_.scenario.sumo_share > 0.0)
      throw BadInput(
          "--sumo-share: allowed only for the generated highway (a .sumocfg has "
          "its own vehicle types; use --control)");
    if (o_.sumocfg && !fs::is_regular_file(*o_.sumocfg))
      throw BadInput("--sumocfg = " + o_.sumocfg->string() +
                     ": no such file; allowed a SUMO configuration file (.sumocfg)");
    if (o_.sumo_binary.empty()) o_.sumo_binary = o_.gui ? "sumo-gui" : "sumo";
    sumo_.set_binary(find_executable(o_.sumo_binary, "--sumo-binary"));
    if (!o_.control)
      o_.control =
          o_.sumocfg ? ControlFilter{} : ControlFilter{ControlFilter::Kind::type, planner_type_id};
    const highway::PlannerEntry& entry = registry.at(c_.planner.kind);
    for (std::size_t w = 0; w < pool_.size(); ++w) planners_.push_back(entry.make(c_.planner));
    scratch_.resize(pool_.size());
    histograms_.resize(pool_.size());
    if (!o_.sumocfg) {
      sumo_road_ = sumo_road(c_, o_.scenario);
      departures_ = entrance_departures(c_, sumo_road_);
      demand_ = demand_vehicles(c_, o_.scenario, sumo_road_, departures_);
    }
    set_up_entrances();
  }

  /// Runs to the end and writes the output files (with out_dir). Throws SumoFailure when SUMO
  /// refuses its input, cannot be started or reached, or ends mid-run; other exceptions for
  /// our own failures. A failed run leaves no output file behind.
  BridgeResult run() {
    const SigpipeBlock no_sigpipe;  // this thread's TraCI writes fail instead of killing us
    files_.prepare();
    std::unique_ptr<highway::TrajectoryCsvWriter> csv;
    try {
      start_sumo();
      if (o_.out_dir && c_.output.trajectories)
        csv = std::make_unique<highway::TrajectoryCsvWriter>(*o_.out_dir);
      const auto wall_start = std::chrono::steady_clock::now();
      guarded(0.0, [&] { setup(); });
      while (step_ < steps_) {
        one_step(csv.get());
        report_progress(wall_start);
      }
      wall_time_s_ =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
      guarded(time_s(), [&] { call([&] { sumo_.close("lfmcts bridge: done"); }); });
      sumo_.wait_for_success(std::chrono::seconds(60));
      // SUMO's own collisions (the trips' counts are our own: count_pairs).
      metrics_.collisions +=
          count_collision_onsets(files_.output_path("collisions.xml"), all_ids_, T_);
    } catch (...) {
      abandon();
      throw;
    }
    BridgeResult r = result();
    if (o_.out_dir) {
      std::vector<const char*> drivers;
      drivers.reserve(r.trip_drivers.size());
      for (const Driver d : r.trip_drivers) drivers.push_back(driver_name(d));
      files_.commit(csv.get(), r.trips, drivers, r.trip_sumo_ids, road_.length_m, r.summary);
    }
    files_.remove_scratch();
    return r;
  }

  const highway::HighwayConfig& config() const noexcept { return c_; }
  const BridgeOptions& options() const noexcept { return o_; }
  /// The SUMO binary that runs (resolved on PATH).
  const std::string& binary_path() const noexcept { return sumo_.binary_path(); }
  double road_length_m() const noexcept { return road_.length_m; }

 private:
  // ---------------------------------------------------------------------------------------
  // SUMO's command line and start (the process and TraCI: connection.hpp; the files:
  // run_files.hpp).
  std::vector<std::string> sumo_arguments(int port) const {
    std::vector<std::string> a;
    if (o_.sumocfg) {
      a = {"-c", fs::absolute(*o_.sumocfg).string()};
      if (o_.lateral_resolution_given)
        a.insert(a.end(), {"--lateral-resolution", detail::num(o_.scenario.lateral_resolution_m)});
      if (o_.scenario.ballistic) a.insert(a.end(), {"--step-method.ballistic", "true"});
    } else {
      a = {"-c", fs::absolute(files_.scratch_dir() / "highway.sumocfg").string()};
    }
    a.insert(a.end(),
             {"--remote-port", std::to_string(port), "--step-length", detail::num(T_), "--begin",
              "0", "--end", detail::num(static_cast<double>(steps_ + 2) * T_), "--collision.action",
              "warn", "--collision.mingap-factor", "0", "--collision.check-junctions", "false",
              "--no-step-log", "true", "--duration-log.disable", "true"});
    if (!o_.sumocfg || o_.seed_given)
      a.insert(a.end(), {"--seed", std::to_string(c_.simulation.seed & 0x7fffffffu)});
    const std::vector<std::string> outputs = files_.sumo_output_arguments();
    a.insert(a.end(), outputs.begin(), outputs.end());
    if (o_.gui) a.insert(a.end(), {"--start", "--quit-on-end"});
    a.insert(a.end(), o_.sumo_args.begin(), o_.sumo_args.end());
    return a;
  }

  void start_sumo() {
    if (!o_.sumocfg) write_scenario(files_.scratch_dir(), c_, o_.scenario, demand_);
    const int port = free_port();
    sumo_.open(sumo_arguments(port), port, files_.scratch_dir() / "sumo.log", o_.connect_timeout_s,
               o_.sumocfg ? "--sumocfg = " + o_.sumocfg->string() : "the generated scenario");
  }

  /// Runs `f` (TraCI calls); a failure becomes a SumoFailure that says what happened to SUMO.
  template <class F>
  void guarded(double t, F&& f) {
    sumo_.guarded(t, std::forward<F>(f));
  }

  /// Counts one libtraci call.
  template <class F>
  std::invoke_result_t<F> call(F&& f) {
    ++stats_.traci_calls;
    return f();
  }

  void abandon() {
    sumo_.abandon();
    files_.remove_partials();
  }

  // ---------------------------------------------------------------------------------------
  // The road: a chain of straight edges along one line (docs/sumo.md, "Scenarios").
  struct RoadFrame {
    double x0 = 0.0, y0 = 0.0;  // the road frame's origin: the first edge's right border start
    double ux = 1.0, uy = 0.0;  // along the road
    double angle_deg = 90.0;    // SUMO heading of the road
  };
  /// One edge of the road in the road frame: its x range, lanes right to left, and SUMO's
  /// lane length per metre of its shape (speeds are in lane lengths).
  struct RoadEdge {
    std::string id;
    double x0 = 0.0, x1 = 0.0;
    std::vector<lanefree::LateralBounds> lanes;
    double scale = 1.0;
  };

  static std::vector<std::string> split_edges(const std::string& text) {
    std::vector<std::string> out;
    std::size_t start = 0;
    while (start <= text.size()) {
      const std::size_t comma = text.find(',', start);
      const std::size_t end = comma == std::string::npos ? text.size() : comma;
      out.push_back(text.substr(start, end - start));
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
    return out;
  }

  void read_road() {
    const std::vector<std::string> all = call([] { return libtraci::Edge::getIDList(); });
    std::vector<std::string> ids;
    if (!o_.sumocfg) {
      for (std::size_t k = 0; k < sumo_road_.pieces.size(); ++k)
        ids.push_back(sumo_road_.edge_id(k));
    } else if (o_.edge.empty()) {
      std::vector<std::string> edges;
      for (const std::string& e : all)
        if (!e.empty() && e[0] != ':') edges.push_back(e);
      if (edges.size() != 1) {
        std::string list;
        for (std::size_t i = 0; i < edges.size() && i < 10; ++i) list += (i ? ", " : "") + edges[i];
        if (edges.size() > 10) list += ", ...";
        throw BadInput("--edge: required, the network has " + std::to_string(edges.size()) +
                       " edges (" + list +
                       "); allowed the ids of its lane-free road's edges in driving order, "
                       "comma-separated");
      }
      ids = edges;
    } else {
      ids = split_edges(o_.edge);
    }
    const std::string flag = "--edge = " + (o_.edge.empty() ? ids.front() : o_.edge);
    for (const std::string& id : ids) {
      if (std::find(all.begin(), all.end(), id) == all.end() || id.empty() || id[0] == ':')
        throw BadInput(flag + ": \"" + id +
                       "\" is not an edge of the network; allowed edge ids in driving order, "
                       "comma-separated");
      if (std::count(ids.begin(), ids.end(), id) > 1)
        throw BadInput(flag + ": \"" + id + "\" is given twice; allowed each edge once");
    }
    road_edges_.clear();
    for (std::size_t k = 0; k < ids.size(); ++k) {
      const std::string& id = ids[k];
      const int lanes = call([&] { return libtraci::Edge::getLaneNumber(id); });
      RoadEdge edge{id, 0.0, 0.0, {}, 1.0};
      for (int i = 0; i < lanes; ++i) {
        const std::string lane = id + "_" + std::to_string(i);
        const auto shape = call([&] { return libtraci::Lane::getShape(lane); }).value;
        const double width = call([&] { return libtraci::Lane::getWidth(lane); });
        const double length = call([&] { return libtraci::Lane::getLength(lane); });
        if (shape.size() < 2) throw BadInput(flag + ": lane " + lane + " has no shape");
        if (k == 0 && i == 0) {
          const double dx = shape.back().x - shape.front().x, dy = shape.back().y - shape.front().y;
          const double len = std::hypot(dx, dy);
          frame_.ux = dx / len;
          frame_.uy = dy / len;
          frame_.angle_deg = 90.0 - std::atan2(dy, dx) * 180.0 / 3.14159265358979323846;
          // The right border of the first lane: its centre line moved by half its width.
          frame_.x0 = shape.front().x + 0.5 * width * frame_.uy;
          frame_.y0 = shape.front().y - 0.5 * width * frame_.ux;
          if (!o_.sumocfg) frame_ = {0.0, 0.0, 1.0, 0.0, 90.0};  // the network is the frame
        }
        double a0 = along(shape.front().x, shape.front().y);
        double a1 = along(shape.back().x, shape.back().y);
        const double c = across(shape.front().x, shape.front().y);
        for (const auto& p : shape) {
          const double off = std::abs(across(p.x, p.y) - c);
          if (off > 0.01)
            throw BadInput(flag + ": lane " + lane + " is not straight along the road (a point " +
                           detail::num(off) +
                           " m off its line); allowed straight edges along one line");
        }
        if (!(a1 > a0))
          throw BadInput(flag + ": lane " + lane +
                         " runs against the road's direction; allowed edges in driving order");
        if (i == 0) {
          edge.x0 = a0;
          edge.x1 = a1;
          edge.scale = length / (a1 - a0);
        }
        a0 = std::min(a0, edge.x0);
        a1 = std::max(a1, edge.x1);
        edge.x0 = a0;
        edge.x1 = a1;
        edge.lanes.push_back({c - 0.5 * width, c + 0.5 * width});
      }
      if (k > 0) {
        const RoadEdge& prev = road_edges_.back();
        if (edge.x0 < prev.x1 - 0.01 || edge.x0 > prev.x1 + 100.0)
          throw BadInput(flag + ": " + id + " does not follow " + prev.id +
                         " along the road (it starts at " + detail::num(edge.x0 - prev.x1) +
                         " m from its end); allowed edges in driving order, each starting "
                         "where the one before ends (up to a junction of 100 m)");
      }
      road_edges_.push_back(std::move(edge));
    }
    edge_ = road_edges_.front().id;
    for (std::size_t k = 0; k < road_edges_.size(); ++k) edge_index_[road_edges_[k].id] = k;
    if (!o_.sumocfg) {
      road_ = c_.simulation.road;  // the network's lanes lie within it (scenario.hpp)
    } else {
      road_ = road_of(road_edges_);
    }
    const double lateral =
        std::stod(call([] { return libtraci::Simulation::getOption("lateral-resolution"); }));
    if (!(lateral > 0.0))
      throw BadInput("--sumocfg = " + (o_.sumocfg ? o_.sumocfg->string() : std::string()) +
                     ": SUMO runs without the sublane model (lateral-resolution unset); "
                     "allowed a scenario with it, or pass --lateral-resolution M");
    lateral_resolution_m_ = lateral;
    ballistic_ =
        call([] { return libtraci::Simulation::getOption("step-method.ballistic"); }) == "true";
  }

  double along(double x, double y) const noexcept {
    return (x - frame_.x0) * frame_.ux + (y - frame_.y0) * frame_.uy;
  }
  double across(double x, double y) const noexcept {
    return -(x - frame_.x0) * frame_.uy + (y - frame_.y0) * frame_.ux;
  }

  /// A .sumocfg's road: from x = 0 (the first edge's start) to the last edge's end, within
  /// each edge's lanes; at a join the narrower of the two edges' cross-sections, reached
  /// within 0.5 m on the wider one's side (so the road never holds more than SUMO's lanes),
  /// and that narrower one across a junction between them. Constant width when every edge
  /// spans [0, W].
  static lanefree::Road road_of(const std::vector<RoadEdge>& edges) {
    auto band = [](const RoadEdge& e) {
      lanefree::LateralBounds b{e.lanes.front().lo_m, e.lanes.front().hi_m};
      for (const lanefree::LateralBounds& l : e.lanes) {
        b.lo_m = std::min(b.lo_m, l.lo_m);
        b.hi_m = std::max(b.hi_m, l.hi_m);
      }
      return b;
    };
    lanefree::Road road;
    road.length_m = edges.back().x1;
    const lanefree::LateralBounds first = band(edges.front());
    bool constant = std::abs(first.lo_m) < 1e-6;
    for (const RoadEdge& e : edges) {
      const lanefree::LateralBounds b = band(e);
      constant =
          constant && std::abs(b.lo_m - first.lo_m) < 1e-6 && std::abs(b.hi_m - first.hi_m) < 1e-6;
    }
    if (constant) {
      road.width_m = first.hi_m;
      return road;
    }
    std::vector<lanefree::RoadPoint> pts;
    auto put = [&](double x, lanefree::LateralBounds b) {
      if (!pts.empty() && x <= pts.back().x_m + 1e-9) return;
      pts.push_back({x, b.lo_m, b.hi_m});
    };
    for (std::size_t k = 0; k < edges.size(); ++k) {
      const RoadEdge& e = edges[k];
      const lanefree::LateralBounds b = band(e);
      const double ramp = std::min(0.5, 0.25 * (e.x1 - e.x0));
      if (k == 0)
        put(e.x0, b);
      else
        put(e.x0 + ramp, b);
      if (k + 1 == edges.size()) {
        put(e.x1, b);
        break;
      }
      put(e.x1 - ramp, b);
      const lanefree::LateralBounds n = band(edges[k + 1]);
      const lanefree::LateralBounds both{std::max(b.lo_m, n.lo_m), std::min(b.hi_m, n.hi_m)};
      put(e.x1, both);
      put(edges[k + 1].x0, both);
    }
    road.width_m = std::numeric_limits<double>::infinity();
    for (const lanefree::RoadPoint& p : pts)
      road.width_m = std::min(road.width_m, p.left_m - p.right_m);
    road.profile = std::make_shared<const lanefree::RoadProfile>(std::move(pts));
    return road;
  }

  /// The road edge and lane that hold road position (x, y), as moveToXY's hint.
  std::pair<const std::string*, int> hint(double x, double y) const {
    std::size_t k = 0;
    while (k + 1 < road_edges_.size() && road_edges_[k + 1].x0 <= x) ++k;
    const RoadEdge& e = road_edges_[k];
    int lane = 0;
    while (lane + 1 < static_cast<int>(e.lanes.size()) &&
           e.lanes[static_cast<std::size_t>(lane)].hi_m <= y)
      ++lane;
    return {&e.id, lane};
  }

  // ---------------------------------------------------------------------------------------
  // Setup: road, subscriptions, scripted vehicles, the first step (state at t = 0).
  void setup() {
    read_road();
    call([] {
      libtraci::Simulation::subscribe(std::vector<int>{libsumo::VAR_DEPARTED_VEHICLES_IDS,
                                                       libsumo::VAR_ARRIVED_VEHICLES_IDS,
                                                       libsumo::VAR_PENDING_VEHICLES});
    });
    for (const highway::ScriptedVehicle& s : c_.simulation.vehicles) {
      const lanefree::Vehicle& v = s.vehicle;
      const std::string id = std::to_string(v.id);
      const std::string type = s.controller == highway::Controller::planner
                                   ? std::string(planner_type_id)
                                   : std::string(sumo_type_id);
      call([&] {
        libtraci::Vehicle::add(
            id, route_id, type, "now", "first", "base", detail::num(v.vx_mps), "current",
            detail::num(arrival_pos_m(c_, v.length_m) - sumo_road_.pieces.back().x0_m));
      });
      call([&] { libtraci::Vehicle::setLength(id, v.length_m); });
      call([&] { libtraci::Vehicle::setWidth(id, v.width_m); });
      place(id, v.px_m, v.py_m, v.length_m, v.vx_mps, v.vy_mps);
      scripted_[id] = s;
    }
    sumo_step();
    after_step();
  }

  // ---------------------------------------------------------------------------------------
  // One step.
  double time_s() const noexcept { return static_cast<double>(step_) * T_; }

  void sumo_step() {
    const auto start = std::chrono::steady_clock::now();
    call([] { libtraci::Simulation::step(); });
    last_sumo_step_us_ = detail::us_since(start);
  }

  void one_step(highway::TrajectoryCsvWriter* csv) {
    const auto step_start = std::chrono::steady_clock::now();
    const double t = time_s();
    const std::uint64_t calls_before = stats_.traci_calls;
    const std::size_t on_road = road_order_.size();
    bridge_us_ = 0.0;
    sample_speeds();
    const auto plan_start = std::chrono::steady_clock::now();
    plan();
    const double plan_us = detail::us_since(plan_start);
    if (csv) write_rows(*csv, t);
    guarded(t, [&] {
      const auto apply_start = std::chrono::steady_clock::now();
      apply(t);
      bridge_us_ += detail::us_since(apply_start);
      sumo_step();
      ++step_;
      const auto read_start = std::chrono::steady_clock::now();
      after_step();
      bridge_us_ += detail::us_since(read_start);
    });
    if (t + 1e-9 < o_.cost_from_s) return;
    stats_.sumo_step_us.add(last_sumo_step_us_);
    stats_.bridge_us.add(bridge_us_);
    stats_.plan_us.add(plan_us);
    stats_.step_us.add(detail::us_since(step_start));
    ++stats_.measured_steps;
    stats_.measured_traci_calls += stats_.traci_calls - calls_before;
    stats_.measured_vehicle_steps += on_road;
    stats_.measured_decisions += order_.size();
  }

  void sample_speeds() {
    for (TrackedVehicle* tv : road_order_) {
      const double vx = tv->state.vehicle.vx_mps;
      highway::Trip& trip = trips_[tv->state.trip];
      trip.vx_sum_mps += vx;
      ++trip.speed_samples;
      metrics_.vx_sum_mps += vx;
      ++metrics_.vehicle_steps;
      if (tv->driver == Driver::planner) {
        stats_.vx_sum_controlled += vx;
        ++stats_.vehicle_steps_controlled;
      } else {
        stats_.vx_sum_sumo += vx;
        ++stats_.vehicle_steps_sumo;
      }
    }
  }

  void plan() {
    const std::size_t n = road_order_.size();
    order_.clear();
    for (std::size_t i = 0; i < n; ++i)
      if (road_order_[i]->driver == Driver::planner) order_.push_back(i);
    if (pool_.size() > 1)
      std::sort(order_.begin(), order_.end(), [this](std::size_t a, std::size_t b) {
        return road_order_[a]->state.last_decision_us > road_order_[b]->state.last_decision_us;
      });
    pool_.parallel_for(order_.size(),
                       [this](std::size_t worker, std::size_t k) { plan_one(worker, order_[k]); });
  }

  void plan_one(std::size_t worker, std::size_t i) {
    highway::AgentState& a = road_order_[i]->state;
    std::vector<lanefree::Vehicle>& view = scratch_[worker];
    view.clear();
    const double x = a.vehicle.px_m;
    const double range = c_.simulation.view_range_m;
    for (std::size_t j = i; j-- > 0;) {  // ahead, nearest first (the highway's order)
      if (road_order_[j]->state.vehicle.px_m - x > range) break;
      view.push_back(road_order_[j]->state.vehicle);
    }
    for (std::size_t j = i + 1; j < road_order_.size(); ++j) {  // behind
      if (x - road_order_[j]->state.vehicle.px_m > range) break;
      view.push_back(road_order_[j]->state.vehicle);
    }
    const lanefree::Scene scene{a.vehicle, std::span<const lanefree::Vehicle>(view), road_};
    DefaultRng rng(derive_seed(c_.simulation.seed, a.vehicle.id, step_));
    const auto start = std::chrono::steady_clock::now();
    const highway::AgentDecision d = planners_[worker]->decide(scene, rng);
    const double us = detail::us_since(start);
    histograms_[worker].add(us);
    a.last_decision_us = static_cast<float>(us);
    a.ax_mps2 = d.ax_mps2;
    a.ay_mps2 = d.ay_mps2;
    a.action = d.action;
  }

  void write_rows(highway::TrajectoryCsvWriter& csv, double t) {
    view_.clear();
    for (TrackedVehicle* tv : road_order_) {
      highway::AgentState s = tv->state;
      if (tv->driver != Driver::planner) {  // SUMO's accelerations are not known ahead
        s.ax_mps2 = s.ay_mps2 = std::numeric_limits<double>::quiet_NaN();
        s.action = -1;
      }
      view_.push_back(s);
    }
    csv.on_step({t, step_, &view_});
  }

  /// Network coordinates of road position (x, y).
  std::pair<double, double> to_network(double x, double y) const noexcept {
    return {frame_.x0 + x * frame_.ux - y * frame_.uy, frame_.y0 + x * frame_.uy + y * frame_.ux};
  }

  /// Puts a vehicle's centre at road (x, y) with speed vx, heading along (vx, vy) (moveToXY +
  /// setSpeed).
  void place(const std::string& id, double x, double y, double length, double vx, double vy) {
    const double front = x + 0.5 * length;
    const auto [nx, ny] = to_network(front, y);
    const double heading =
        vx > 0.0 || vy != 0.0 ? std::atan2(vy, vx) * 180.0 / 3.14159265358979323846 : 0.0;
    const auto [edge, lane] = hint(front, y);
    call([&] {
      libtraci::Vehicle::moveToXY(id, *edge, lane, nx, ny, frame_.angle_deg - heading, 2);
    });
    call([&] { libtraci::Vehicle::setSpeed(id, vx); });
  }

  void apply(double t) {
    for (TrackedVehicle* tv : road_order_) {
      if (tv->driver != Driver::planner) continue;
      highway::AgentState& a = tv->state;
      const lanefree::Vehicle& v = a.vehicle;
      const lanefree::Kinematics next =
          lanefree::integrate(lanefree::kinematics_of(v), a.ax_mps2, a.ay_mps2, T_);
      if (next.px_m >= road_.length_m) {  // leaves in this step: the highway's exit rule
        a.exit_time_s = t + T_ * (road_.length_m - v.px_m) / (next.px_m - v.px_m);
        end_trip(*tv, a.exit_time_s);
        release(*tv);
        continue;
      }
      tv->predicted = true;
      tv->prediction = next;
      if (o_.actuation == Actuation::place) {
        place(tv->sumo_id, next.px_m, next.py_m, v.length_m, next.vx_mps, next.vy_mps);
      } else {
        call([&] { libtraci::Vehicle::setAcceleration(tv->sumo_id, a.ax_mps2, T_); });
        call([&] { libtraci::Vehicle::changeSublane(tv->sumo_id, next.py_m - v.py_m); });
      }
    }
  }

  /// A controlled vehicle's trip has ended: remove it (generated highway: it has arrived) or
  /// give it back to SUMO (a .sumocfg: its route may go on).
  void release(TrackedVehicle& tv) {
    if (!o_.sumocfg) {
      // Unsubscribe first: SUMO 1.15 answers the step's subscription of a vehicle removed in
      // that step with an error ("Vehicle is not known").
      call([&] { libtraci::Vehicle::unsubscribe(tv.sumo_id); });
      call([&] { libtraci::Vehicle::remove(tv.sumo_id, libsumo::REMOVE_ARRIVED); });
      removed_.push_back(tv.sumo_id);
      return;
    }
    call([&] { libtraci::Vehicle::setSpeedMode(tv.sumo_id, tv.speed_mode); });
    call([&] { libtraci::Vehicle::setLaneChangeMode(tv.sumo_id, tv.lane_change_mode); });
    call([&] { libtraci::Vehicle::setSpeed(tv.sumo_id, -1.0); });
  }

  void end_trip(TrackedVehicle& tv, double exit_time_s) {
    tv.on_road = false;
    tv.finished = true;
    highway::Trip& trip = trips_[tv.state.trip];
    trip.exit_time_s = exit_time_s;
    metrics_.delay_sum_s += trip.delay_s(road_.length_m);
    ++metrics_.vehicles_exited;
    if (trip.entrance >= 0) {
      highway::EntranceMetrics& em = metrics_.entrances[static_cast<std::size_t>(trip.entrance)];
      ++em.vehicles_exited;
      em.delay_sum_s += trip.delay_s(road_.length_m);
    }
  }

  /// The entrance a departed vehicle came in by: the generated demand's, 0 (the main one) for
  /// a .sumocfg's vehicles.
  std::size_t entrance_of(std::uint32_t numeric) const {
    if (o_.sumocfg) return 0;
    const auto d =
        std::lower_bound(demand_.begin(), demand_.end(), numeric,
                         [](const DemandVehicle& v, std::uint32_t n) { return v.id < n; });
    return d != demand_.end() && d->id == numeric ? d->entrance : 0;
  }

  /// metrics_.entrances (the main one, then entrances[]) and the safety monitor's zones, as
  /// the highway sets them up.
  void set_up_entrances() {
    std::vector<double> starts{0.0};
    highway::EntranceMetrics main;
    main.name = "main";
    metrics_.entrances.push_back(main);
    merge_bands_.assign(1, lanefree::LateralBounds{});
    for (const highway::EntranceConfig& e : c_.simulation.entrances) {
      // The road's cross-section at merge_by_m (the generated road is the configuration's).
      merge_bands_.push_back(e.merge_by_m ? c_.simulation.road.at(*e.merge_by_m)
                                          : lanefree::LateralBounds{});
      highway::EntranceMetrics m;
      m.name = e.name;
      m.x_m = e.x_m;
      m.merges = e.merge_by_m.has_value();
      if (e.merge_by_m) m.merge_by_m = *e.merge_by_m;
      metrics_.entrances.push_back(m);
      starts.push_back(e.x_m);
    }
    monitor_.set_entrance_zones(std::move(starts));
    if (metrics_.entrances.size() > 1)
      metrics_.safety.by_entrance.resize(metrics_.entrances.size());
  }

  // ---------------------------------------------------------------------------------------
  // After SUMO's step: arrivals, departures, states, collisions.
  static const std::vector<std::string>& strings(const libsumo::TraCIResults& r, int var) {
    static const std::vector<std::string> empty;
    const auto it = r.find(var);
    if (it == r.end()) return empty;
    return static_cast<const libsumo::TraCIStringList&>(*it->second).value;
  }

  void after_step() {
    const double t = time_s();
    const libsumo::TraCIResults sim = libtraci::Simulation::getSubscriptionResults();
    for (const std::string& id : strings(sim, libsumo::VAR_ARRIVED_VEHICLES_IDS)) arrive(id, t);
    for (const std::string& id : removed_) vehicles_.erase(id);
    removed_.clear();
    pending_ = strings(sim, libsumo::VAR_PENDING_VEHICLES).size();
    const libsumo::SubscriptionResults all = libtraci::Vehicle::getAllSubscriptionResults();
    for (auto& [id, tv] : vehicles_) {
      const auto it = all.find(id);
      if (it == all.end()) continue;
      const libsumo::TraCIResults& r = it->second;
      auto number = [&](int var) {
        return static_cast<const libsumo::TraCIDouble&>(*r.at(var)).value;
      };
      tv.road_id = static_cast<const libsumo::TraCIString&>(*r.at(libsumo::VAR_ROAD_ID)).value;
      const auto& pos = static_cast<const libsumo::TraCIPosition&>(*r.at(libsumo::VAR_POSITION));
      tv.front_x = pos.x;
      tv.front_y = pos.y;
      tv.speed_mps = number(libsumo::VAR_SPEED);
      tv.lat_speed_mps = number(libsumo::VAR_SPEED_LAT);
      update(tv, t);
    }
    for (const std::string& id : strings(sim, libsumo::VAR_DEPARTED_VEHICLES_IDS)) depart(id, t);
    order_road();
    count_pairs();
    if (!o_.sumocfg) {
      std::uint64_t due = 0;
      for (highway::EntranceMetrics& em : metrics_.entrances) em.arrivals = 0;
      while (due < demand_.size() && demand_[due].depart_step <= std::min(step_, steps_ - 1))
        ++metrics_.entrances[demand_[due++].entrance].arrivals;
      metrics_.arrivals = due;
      metrics_.insertion_backlog = due - metrics_.vehicles_entered;
      for (highway::EntranceMetrics& em : metrics_.entrances) {
        em.insertion_backlog = em.arrivals - em.vehicles_entered;
        em.max_insertion_backlog = std::max(em.max_insertion_backlog, em.insertion_backlog);
      }
    } else {
      metrics_.arrivals = metrics_.vehicles_entered + pending_;
      metrics_.insertion_backlog = pending_;
      highway::EntranceMetrics& em = metrics_.entrances.front();
      em.arrivals = metrics_.arrivals;
      em.insertion_backlog = pending_;
      em.max_insertion_backlog = std::max(em.max_insertion_backlog, pending_);
    }
    metrics_.max_insertion_backlog =
        std::max(metrics_.max_insertion_backlog, metrics_.insertion_backlog);
  }

  void arrive(const std::string& id, double t) {
    const auto it = vehicles_.find(id);
    if (it == vehicles_.end()) return;
    TrackedVehicle& tv = it->second;
    if (tv.on_road) {  // SUMO's arrival: the centre passed L within the step
      const lanefree::Vehicle& v = tv.state.vehicle;
      const double t0 = t - T_;
      const double reach = v.vx_mps > 0.0 ? (road_.length_m - v.px_m) / v.vx_mps : T_;
      end_trip(tv, t0 + std::clamp(reach, 0.0, T_));
    }
    vehicles_.erase(it);
  }

  /// The road-frame state of a tracked vehicle from its SUMO lane coordinates.
  void update(TrackedVehicle& tv, double t) {
    lanefree::Vehicle& v = tv.state.vehicle;
    const double x_prev = v.px_m;
    const bool was_on_road = tv.on_road;
    // On the road: on one of its edges, or (a .sumocfg's) in a junction between two of them.
    const auto edge = edge_index_.find(tv.road_id);
    const bool on_edge =
        edge != edge_index_.end() || (tv.on_road && !tv.road_id.empty() && tv.road_id[0] == ':');
    if (on_edge) {
      v.px_m = along(tv.front_x, tv.front_y) - 0.5 * v.length_m;
      v.py_m = across(tv.front_x, tv.front_y);
    }
    // SUMO's speeds are in lane lengths per second; ours in metres of the road.
    const double scale = edge != edge_index_.end() ? road_edges_[edge->second].scale : 1.0;
    const bool placed = tv.predicted && o_.actuation == Actuation::place;
    if (tv.predicted) {
      tv.predicted = false;
      stats_.record_prediction(tv.prediction, v.px_m, v.py_m, tv.speed_mps,
                               placed ? std::nullopt : std::optional<double>(tv.lat_speed_mps));
    }
    // SUMO reports no lateral speed for moved vehicles: theirs are our integrator's.
    v.vx_mps = placed ? tv.prediction.vx_mps : tv.speed_mps / scale;
    v.vy_mps = placed ? tv.prediction.vy_mps : tv.lat_speed_mps;
    if (tv.finished) return;
    if (was_on_road && (!on_edge || v.px_m >= road_.length_m)) {  // left the road
      const double exit = on_edge && v.px_m > x_prev
                              ? t - T_ + T_ * (road_.length_m - x_prev) / (v.px_m - x_prev)
                              : t;
      end_trip(tv, exit);
      if (tv.driver == Driver::planner) release(tv);
      return;
    }
    if (!was_on_road && on_edge && v.px_m < road_.length_m) enter(tv, t);
    if (!tv.on_road) return;
    // Boundary events: a vehicle partly off the road's cross-section (onsets, as the highway's).
    const bool off = lanefree::leaves_road(v, road_);
    if (off && !tv.off_road) {
      ++metrics_.boundary_events;
      ++trips_[tv.state.trip].boundary_events;
    }
    tv.off_road = off;
    if (tv.merging) decide_merge(tv);
  }

  /// Whether a vehicle from an entrance with merge_by_m has merged (wholly within the road's
  /// cross-section at merge_by_m, front not past it), or can no longer (the highway's rule).
  void decide_merge(TrackedVehicle& tv) {
    highway::Trip& trip = trips_[tv.state.trip];
    const auto e = static_cast<std::size_t>(trip.entrance);
    trip.merge = highway::merge_state(tv.state.vehicle, tv.off_road, merge_bands_[e],
                                      metrics_.entrances[e].merge_by_m);
    if (trip.merge == highway::MergeState::pending) return;
    ++(trip.merge == highway::MergeState::merged ? metrics_.entrances[e].merged
                                                 : metrics_.entrances[e].not_merged);
    tv.merging = false;
  }

  void depart(const std::string& id, double t) {
    TrackedVehicle tv;
    tv.sumo_id = id;
    tv.type = call([&] { return libtraci::Vehicle::getTypeID(id); });
    tv.type = tv.type.substr(0, tv.type.find('@'));  // SUMO's per-vehicle copy "type@id"
    lanefree::Vehicle& v = tv.state.vehicle;
    v.length_m = call([&] { return libtraci::Vehicle::getLength(id); });
    v.width_m = call([&] { return libtraci::Vehicle::getWidth(id); });
    v.id = numeric_id(id);
    all_ids_[id] = v.id;
    v.desired_speed_mps = desired_speed(id, v.id);
    tv.road_id = call([&] { return libtraci::Vehicle::getRoadID(id); });
    const libsumo::TraCIPosition pos = call([&] { return libtraci::Vehicle::getPosition(id); });
    tv.front_x = pos.x;
    tv.front_y = pos.y;
    tv.speed_mps = call([&] { return libtraci::Vehicle::getSpeed(id); });
    tv.lat_speed_mps = 0.0;
    const auto scripted = scripted_.find(id);
    if (scripted != scripted_.end()) {
      tv.lat_speed_mps = scripted->second.vehicle.vy_mps;
      if (scripted->second.controller == highway::Controller::constant) {
        tv.driver = Driver::constant;
        call([&] { libtraci::Vehicle::setSpeedMode(id, 32); });
        call([&] { libtraci::Vehicle::setLaneChangeMode(id, 0); });
        call([&] { libtraci::Vehicle::setSpeed(id, scripted->second.vehicle.vx_mps); });
      }
    }
    if (tv.driver != Driver::constant && o_.control->matches(id, tv.type)) {
      tv.driver = Driver::planner;
      tv.speed_mode = call([&] { return libtraci::Vehicle::getSpeedMode(id); });
      tv.lane_change_mode = call([&] { return libtraci::Vehicle::getLaneChangeMode(id); });
    }
    if (!o_.sumocfg && edge_index_.count(tv.road_id) && !scripted_.count(id)) move_inside(tv);
    call([&] {
      libtraci::Vehicle::subscribe(id, {libsumo::VAR_ROAD_ID, libsumo::VAR_POSITION,
                                        libsumo::VAR_SPEED, libsumo::VAR_SPEED_LAT});
    });
    auto [it, inserted] = vehicles_.emplace(id, std::move(tv));
    if (inserted) update(it->second, t);
  }

  /// SUMO's "random_free" puts a vehicle's centre anywhere in its lane, so that it may stick
  /// out of the road, or of its entrance's y range into the next lane, by up to half its
  /// width. A generated vehicle lfmcts drives that was inserted so starts inside: its state is
  /// moved to the nearest place within the range that keeps the entry's lateral gap
  /// (demand.lateral_gap_m) to every vehicle beside it (within its length plus
  /// demand.longitudinal_gap_m), as the highway inserts every vehicle wholly within its
  /// entrance's range, and apply() places it from there before SUMO's next step. It stays
  /// where SUMO put it when there is no such place, and SUMO's own drivers always do (moving
  /// them would put them out of step with SUMO's models). All three are counted.
  void move_inside(TrackedVehicle& tv) {
    lanefree::Vehicle v = tv.state.vehicle;
    v.px_m = along(tv.front_x, tv.front_y) - 0.5 * v.length_m;
    v.py_m = across(tv.front_x, tv.front_y);
    lanefree::LateralBounds b = lanefree::bounds_along(v, road_);
    const lanefree::LateralBounds range = departures_[entrance_of(v.id)].y_range;
    b.lo_m = std::max(b.lo_m, range.lo_m);
    b.hi_m = std::min(b.hi_m, range.hi_m);
    const double half = 0.5 * v.width_m;
    if (v.py_m - half >= b.lo_m && v.py_m + half <= b.hi_m) return;
    // The centres that keep the gaps: [lo, hi] without each neighbour's blocked interval.
    const highway::DemandConfig& d = c_.simulation.demand;
    std::vector<std::pair<double, double>> blocked;
    for (const auto& [id, other] : vehicles_) {
      if (&other == &tv || !other.on_road) continue;
      const lanefree::Vehicle& o = other.state.vehicle;
      if (std::abs(o.px_m - v.px_m) >= 0.5 * (o.length_m + v.length_m) + d.longitudinal_gap_m)
        continue;
      const double reach = 0.5 * (o.width_m + v.width_m) + d.lateral_gap_m;
      blocked.emplace_back(o.py_m - reach, o.py_m + reach);
    }
    const double lo = b.lo_m + half, hi = b.hi_m - half;
    std::vector<double> candidates{std::clamp(v.py_m, lo, std::max(lo, hi))};
    for (const auto& [a, z] : blocked) candidates.insert(candidates.end(), {a, z});
    double best = std::numeric_limits<double>::quiet_NaN();
    for (const double y : candidates) {
      if (y < lo || y > hi) continue;
      const bool free = std::none_of(blocked.begin(), blocked.end(),
                                     [&](const auto& iv) { return y > iv.first && y < iv.second; });
      if (free && (std::isnan(best) || std::abs(y - v.py_m) < std::abs(best - v.py_m))) best = y;
    }
    if (tv.driver != Driver::planner) {
      ++stats_.sumo_outside;
      return;
    }
    if (std::isnan(best)) {
      ++stats_.left_outside;
      return;
    }
    std::tie(tv.front_x, tv.front_y) = to_network(v.px_m + 0.5 * v.length_m, best);
    ++stats_.moved_inside;
  }

  std::uint32_t numeric_id(const std::string& id) {
    if (!o_.sumocfg) return static_cast<std::uint32_t>(std::stoul(id));  // ours, numeric
    const auto [it, inserted] = ids_.emplace(id, static_cast<std::uint32_t>(ids_.size()));
    return it->second;
  }

  double desired_speed(const std::string& id, std::uint32_t numeric) {
    if (!o_.sumocfg) {
      const auto s = scripted_.find(id);
      if (s != scripted_.end()) return s->second.vehicle.desired_speed_mps;
      const auto d =
          std::lower_bound(demand_.begin(), demand_.end(), numeric,
                           [](const DemandVehicle& v, std::uint32_t n) { return v.id < n; });
      if (d != demand_.end() && d->id == numeric) return d->desired_speed_mps;
    }
    // SUMO's own desire: the lane's limit times the speed factor, within the type's maximum.
    const double allowed = call([&] { return libtraci::Vehicle::getAllowedSpeed(id); });
    const double max = call([&] { return libtraci::Vehicle::getMaxSpeed(id); });
    return std::min(allowed, max);
  }

  /// The vehicle enters the road: its trip starts; a controlled one is taken from SUMO.
  void enter(TrackedVehicle& tv, double t) {
    tv.on_road = true;
    highway::Trip trip;
    trip.id = tv.state.vehicle.id;
    trip.controller =
        tv.driver == Driver::planner ? highway::Controller::planner : highway::Controller::constant;
    trip.entry_time_s = t;
    trip.entry_x_m = tv.state.vehicle.px_m;
    trip.entry_speed_mps = tv.state.vehicle.vx_mps;
    trip.desired_speed_mps = tv.state.vehicle.desired_speed_mps;
    const bool scripted = scripted_.count(tv.sumo_id) > 0;
    if (!scripted) {
      trip.entrance = static_cast<std::int32_t>(entrance_of(tv.state.vehicle.id));
      highway::EntranceMetrics& em = metrics_.entrances[static_cast<std::size_t>(trip.entrance)];
      ++em.vehicles_entered;
      if (em.merges) {
        trip.merge = highway::MergeState::pending;
        tv.merging = true;
      }
    }
    tv.state.trip = static_cast<std::uint32_t>(trips_.size());
    tv.state.controller = trip.controller;
    trips_.push_back(trip);
    trip_drivers_.push_back(tv.driver);
    trip_sumo_ids_.push_back(tv.sumo_id);
    if (scripted)
      ++metrics_.scripted_vehicles;
    else
      ++metrics_.vehicles_entered;
    if (tv.driver == Driver::planner) {
      ++stats_.controlled_vehicles;
      call([&] { libtraci::Vehicle::setSpeedMode(tv.sumo_id, 32); });
      call([&] { libtraci::Vehicle::setLaneChangeMode(tv.sumo_id, 0); });
    } else {
      ++stats_.sumo_vehicles;
    }
  }

  /// The vehicles on the road, front first (the planners' neighbour scan needs the order).
  void order_road() {
    road_order_.clear();
    for (auto& [id, tv] : vehicles_)
      if (tv.on_road) road_order_.push_back(&tv);
    if (road_order_.size() > c_.simulation.capacity)
      throw highway::CapacityError(
          "simulation.capacity = " + std::to_string(c_.simulation.capacity) +
          " exceeded at t = " + detail::num(time_s()) + " s (" +
          std::to_string(road_order_.size()) + " vehicles on the road): raise simulation.capacity");
    std::sort(road_order_.begin(), road_order_.end(),
              [](const TrackedVehicle* a, const TrackedVehicle* b) {
                if (a->state.vehicle.px_m != b->state.vehicle.px_m)
                  return a->state.vehicle.px_m > b->state.vehicle.px_m;
                return a->state.vehicle.id < b->state.vehicle.id;
              });
  }

  /// Every safety measure of the state after a step, by the safety monitor (safety.hpp), as
  /// the simulator counts them, with the user's metrics.* thresholds. SUMO's own collisions
  /// are read from its collision output at the end (collision_output.hpp).
  ///
  /// The rectangles measured are 0.5 mm smaller on every side than the vehicles, SUMO's own
  /// tolerance (its collision check ignores overlaps under NUMERICAL_EPS = 1 mm): SUMO's
  /// sublane drivers keep to the lateral-resolution grid and stop half a millimetre short of
  /// it at the road's edge (y = 0.8005 beside y = 2.4 for vehicles 1.6 m wide), or touch at a
  /// zero gap that the frame's rounding turns into an overlap of 1e-16 m; SUMO counts neither
  /// as a collision, and neither do we. Every gap measured moves by 1 mm at most.
  void count_pairs() {
    constexpr double touch_m = 0.5e-3;
    double max_length_m = 0.0;
    measured_.clear();
    for (const TrackedVehicle* tv : road_order_) {
      max_length_m = std::max(max_length_m, tv->state.vehicle.length_m);
      highway::AgentState a = tv->state;
      a.vehicle.length_m -= 2.0 * touch_m;
      a.vehicle.width_m -= 2.0 * touch_m;
      measured_.push_back(a);
    }
    stats_.collisions_from_positions += monitor_.measure(
        measured_.size(),
        [this](std::size_t i) -> const highway::AgentState& { return measured_[i]; }, max_length_m,
        metrics_.safety, std::span<highway::Trip>(trips_));
  }

  // ---------------------------------------------------------------------------------------
  void report_progress(std::chrono::steady_clock::time_point start) {
    if (!o_.progress) return;
    const auto now = std::chrono::steady_clock::now();
    const bool done = step_ >= steps_;
    if (now - last_report_ < std::chrono::milliseconds(500) && !done) return;
    last_report_ = now;
    const double wall_s = std::chrono::duration<double>(now - start).count();
    const double rtf = wall_s > 0.0 ? time_s() / wall_s : 0.0;
    const double eta = rtf > 0.0 ? static_cast<double>(steps_ - step_) * T_ / rtf : 0.0;
    std::fprintf(o_.progress,
                 "\rt = %7.1f / %.0f s  vehicles %4zu  collisions %5llu  RTF %6.2fx  ETA %5.0f s ",
                 time_s(), static_cast<double>(steps_) * T_, road_order_.size(),
                 static_cast<unsigned long long>(stats_.collisions_from_positions), rtf, eta);
    if (done) std::fputc('\n', o_.progress);
    std::fflush(o_.progress);
  }

  BridgeResult result() {
    BridgeResult r;
    r.metrics = metrics_;
    for (const highway::LatencyHistogram& h : histograms_) r.metrics.decision_us.merge(h);
    r.metrics.steps = step_;
    r.metrics.simulated_time_s = time_s();
    r.metrics.vehicles_on_road = road_order_.size();
    r.metrics.wall_time_s = wall_time_s_;
    highway::add_trip_sums(r.metrics.entrances, trips_);
    r.stats = stats_;
    r.trips = trips_;
    r.trip_drivers = trip_drivers_;
    r.trip_sumo_ids = trip_sumo_ids_;
    r.sumo_version = sumo_.version();
    SumoRunFacts facts{sumo_.binary_path(),
                       edge_,
                       {},
                       road_.length_m,
                       road_.min_width_m(),
                       road_.profile
                           ? std::vector<lanefree::RoadPoint>(road_.profile->points().begin(),
                                                              road_.profile->points().end())
                           : std::vector<lanefree::RoadPoint>{},
                       lateral_resolution_m_,
                       ballistic_};
    for (const RoadEdge& e : road_edges_) facts.edges.push_back(e.id);
    r.summary = summary_json(r, c_, o_, facts);
    return r;
  }

  highway::HighwayConfig c_;
  BridgeOptions o_;
  SumoConnection sumo_;  // SUMO's process and TraCI
  RunFiles files_;       // out_dir and the scratch directory
  highway::ThreadPool pool_;
  std::vector<std::unique_ptr<highway::AgentPlanner>> planners_;
  std::vector<std::vector<lanefree::Vehicle>> scratch_;
  std::vector<highway::LatencyHistogram> histograms_;
  highway::RingBuffer<highway::AgentState> view_;
  double T_;
  std::uint64_t steps_;
  std::uint64_t step_ = 0;
  std::vector<DemandVehicle> demand_;
  std::map<std::string, highway::ScriptedVehicle> scripted_;
  SumoRoad sumo_road_{};                              // the generated network's road
  std::vector<EntranceDeparture> departures_;         // and where its entrances' vehicles depart
  std::vector<lanefree::LateralBounds> merge_bands_;  // per entrance: the road at merge_by_m
  std::string edge_;                                  // the road's first edge
  std::vector<RoadEdge> road_edges_;
  std::unordered_map<std::string, std::size_t> edge_index_;
  lanefree::Road road_{};
  RoadFrame frame_{};
  double lateral_resolution_m_ = 0.0;
  bool ballistic_ = false;
  std::map<std::string, TrackedVehicle> vehicles_;
  std::unordered_map<std::string, std::uint32_t> ids_;      // .sumocfg: numbers given
  std::unordered_map<std::string, std::uint32_t> all_ids_;  // every vehicle seen
  std::vector<TrackedVehicle*> road_order_;
  std::vector<highway::AgentState> measured_;  // count_pairs()'s rectangles
  std::vector<std::size_t> order_;
  std::vector<std::string> removed_;
  std::size_t pending_ = 0;
  std::vector<highway::Trip> trips_;
  std::vector<Driver> trip_drivers_;
  std::vector<std::string> trip_sumo_ids_;
  highway::RunMetrics metrics_{};
  BridgeStats stats_{};
  highway::SafetyMonitor monitor_;
  double last_sumo_step_us_ = 0.0, bridge_us_ = 0.0, wall_time_s_ = 0.0;
  std::chrono::steady_clock::time_point last_report_{};
};

}  // namespace lfmcts::sumo
