#pragma once
/// @file scenario.hpp
/// SUMO input files equal to the open highway of a HighwayConfig (docs/sumo.md).
///
/// One edge "highway" from (0, 0) to (L + runout, 0) with one lane W wide whose centre line is
/// y = W/2, so that SUMO's x and y are the highway's road frame (x along the road, y = 0 at the
/// right edge; SUMO reports the front bumper's centre, the highway the vehicle's centre). The
/// run-out beyond L only keeps SUMO's sublane drivers from treating the whole road as "near the
/// end of the route" (SL2015 avoids moves to the right then); every vehicle leaves at x = L:
/// arrivalPos = L + l/2 puts SUMO's arrival (front past arrivalPos) where the centre passes L.
///
/// Demand: the highway's own arrival schedule with the same seed, so each vehicle departs in
/// the very step in which the highway's entrance queue receives it; SUMO then inserts it with
/// its front at l/2 (centre at x = 0) at the departure speed, at a lateral position SUMO finds
/// free ("random_free"). Desired speeds: uniform [lo, hi) per vehicle, as the highway draws
/// them, given to SUMO as the vehicle's speedFactor on a lane whose speed limit is hi. A share
/// of the vehicles may be of the "sumo" type, driven by SUMO's own models (Krauss, SL2015).
///
/// A road whose width varies (road.profile) becomes a chain of edges "highway_0",
/// "highway_1", ... whose lanes lie within the road (sumo_road): one core lane over the band
/// every cross-section has, [max right, min left], and, where the road is wider, a lane on its
/// right and / or left whose width follows the profile in steps of at most taper_step_m
/// (conservative: a step's lane is the narrowest cross-section over the step). An extra lane
/// that ends is a lane drop in SUMO's terms: SUMO's drivers must leave it before its end, as
/// ramp vehicles must merge before the end of the acceleration area. Further entrances
/// (entrances[]) get a route that starts on the edge at their x and a lane within their
/// y_range.
///
/// Everything here is plain text generation (no libtraci): it is tested without SUMO.

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "../core/random.hpp"
#include "../highway/config.hpp"
#include "../highway/insertion.hpp"

namespace lfmcts::sumo {

/// Bad input of the bridge (a flag, a configuration key, a SUMO file): one line naming what is
/// wrong and what is allowed. The bridge exits with status 2.
class BadInput : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

inline constexpr const char* road_edge_id = "highway";
inline constexpr const char* route_id = "highway";
inline constexpr const char* planner_type_id = "lfmcts";  ///< vehicles lfmcts drives
inline constexpr const char* sumo_type_id = "sumo";       ///< vehicles SUMO's models drive

/// Which SUMO vehicles lfmcts drives: all, none, those of a vehicle type, or an id prefix.
struct ControlFilter {
  enum class Kind : std::uint8_t { all, none, type, prefix };
  Kind kind = Kind::all;
  std::string value{};

  /// "all", "none", "type:ID" or "prefix:TEXT"; BadInput otherwise.
  static ControlFilter parse(const std::string& text) {
    auto bad = [&]() -> BadInput {
      return BadInput("--control = \"" + text +
                      "\": allowed all, none, type:VTYPE_ID or prefix:VEHICLE_ID_PREFIX");
    };
    if (text == "all") return {Kind::all, ""};
    if (text == "none") return {Kind::none, ""};
    if (text.rfind("type:", 0) == 0 && text.size() > 5) return {Kind::type, text.substr(5)};
    if (text.rfind("prefix:", 0) == 0 && text.size() > 7) return {Kind::prefix, text.substr(7)};
    throw bad();
  }
  bool matches(const std::string& id, const std::string& type) const {
    switch (kind) {
      case Kind::all:
        return true;
      case Kind::none:
        return false;
      case Kind::type:
        return type == value;
      case Kind::prefix:
        return id.rfind(value, 0) == 0;
    }
    return false;
  }
  std::string str() const {
    switch (kind) {
      case Kind::all:
        return "all";
      case Kind::none:
        return "none";
      case Kind::type:
        return "type:" + value;
      case Kind::prefix:
        return "prefix:" + value;
    }
    return "";
  }
};

/// How the generated scenario differs from a plain translation of the HighwayConfig.
struct ScenarioOptions {
  double lateral_resolution_m = 0.8;  ///< SUMO's sublane width (--lateral-resolution)
  double runout_m = 1000.0;           ///< edge length beyond the road's end L
  double sumo_share = 0.0;            ///< fraction of inserted vehicles of the "sumo" type
  bool ballistic = false;             ///< --step-method.ballistic (the accel actuation)
  /// A road profile's tapers become steps of at most this length (--taper-step; the default
  /// makes each taper of the shipped scenarios one step: docs/sumo.md, "Roads whose width
  /// varies").
  double taper_step_m = 100.0;
};

/// What a lane of the generated network is, on a road whose width varies (sumo_road).
enum class LaneRole : std::uint8_t {
  right,  ///< where the road is wider on the right than its narrowest band (a ramp's area)
  core,   ///< the band every cross-section of the road has
  left,   ///< where it is wider on the left
};

/// One lane of a piece: its boundaries in the road frame (y, m).
struct LaneBand {
  double right_m = 0.0;
  double left_m = 0.0;
  LaneRole role = LaneRole::core;
  [[nodiscard]] double width_m() const noexcept { return left_m - right_m; }
  [[nodiscard]] double centre_m() const noexcept { return 0.5 * (right_m + left_m); }
};

/// One edge of the generated network: [x0, x1] of the road frame, its lanes right to left
/// (SUMO's lane index order).
struct RoadPiece {
  double x0_m = 0.0;
  double x1_m = 0.0;
  std::vector<LaneBand> lanes{};
};

/// The generated network's road: one edge "highway" (a road of constant width) or a chain of
/// edges "highway_<k>" (a road.profile).
struct SumoRoad {
  bool chain = false;
  std::vector<RoadPiece> pieces{};

  [[nodiscard]] std::string edge_id(std::size_t k) const {
    return chain ? std::string(road_edge_id) + "_" + std::to_string(k) : std::string(road_edge_id);
  }
  /// The piece that holds x (the last one whose x0 <= x; the first for x < 0).
  [[nodiscard]] std::size_t piece_at(double x_m) const noexcept {
    std::size_t k = 0;
    while (k + 1 < pieces.size() && pieces[k + 1].x0_m <= x_m) ++k;
    return k;
  }
};

/// One inserted vehicle of the generated demand.
struct DemandVehicle {
  std::uint32_t id = 0;
  std::uint64_t depart_step = 0;  ///< the step whose start time is its departure
  double desired_speed_mps = 0.0;
  bool sumo_driven = false;
  std::uint32_t entrance = 0;  ///< 0 the main one, k > 0 entrances[k - 1]
  std::size_t piece = 0;       ///< the edge it departs on (SumoRoad::pieces)
  int lane = -1;               ///< its departLane; -1: none given (the edge has one lane)
  /// departPosLat in m from the lane's centre; NaN: "random_free" (anywhere free in the lane)
  double pos_lat_m = std::numeric_limits<double>::quiet_NaN();
};

namespace detail {
inline constexpr std::uint64_t demand_stream = 0x1'0000'0010ull;  // above every vehicle id

using lfmcts::detail::num;  // core/detail/format.hpp
/// The band every cross-section of a profile road has: [highest right, lowest left] (the
/// extremes of a piecewise linear profile are at its points).
inline lanefree::LateralBounds common_band(const lanefree::RoadProfile& p) {
  lanefree::LateralBounds b{-std::numeric_limits<double>::infinity(),
                            std::numeric_limits<double>::infinity()};
  for (const lanefree::RoadPoint& q : p.points()) {
    b.lo_m = std::max(b.lo_m, q.right_m);
    b.hi_m = std::min(b.hi_m, q.left_m);
  }
  return b;
}

inline std::string fmt_time(double seconds) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.3f", seconds);
  return buf;
}
}  // namespace detail

/// Steps of the run: round(duration / T), as the highway simulator counts them.
inline std::uint64_t total_steps(const highway::SimulationConfig& s) {
  return static_cast<std::uint64_t>(std::llround(s.duration_s / s.time_step_s));
}

/// Throws BadInput when the configuration cannot be run in SUMO.
inline void validate_for_sumo(const highway::HighwayConfig& c, const ScenarioOptions& o) {
  const highway::SimulationConfig& s = c.simulation;
  const double ms = s.time_step_s * 1000.0;
  if (std::abs(ms - std::round(ms)) > 1e-9 * std::max(1.0, ms))
    throw BadInput("simulation.time_step_s = " + detail::num(s.time_step_s) +
                   ": allowed a multiple of 0.001 s (SUMO counts time in milliseconds)");
  if (!(std::isfinite(o.lateral_resolution_m) && o.lateral_resolution_m > 0.0 &&
        o.lateral_resolution_m <= s.road.min_width_m()))
    throw BadInput("--lateral-resolution = " + detail::num(o.lateral_resolution_m) +
                   ": allowed 0 < m <= the road's narrowest width " +
                   detail::num(s.road.min_width_m()) +
                   " m (lane-free driving needs SUMO's sublane model)");
  if (!(std::isfinite(o.runout_m) && o.runout_m >= 10.0 && o.runout_m <= 1e5))
    throw BadInput("--runout = " + detail::num(o.runout_m) + ": allowed 10 .. 100000 m");
  if (!(o.sumo_share >= 0.0 && o.sumo_share <= 1.0))
    throw BadInput("--sumo-share = " + detail::num(o.sumo_share) + ": allowed 0 .. 1");
  if (c.output.every != 1)
    throw BadInput("output.every = " + std::to_string(c.output.every) +
                   ": allowed 1 in sumo_bridge (SUMO writes fcd.xml at every step itself)");
  if (c.output.dataset)
    throw BadInput(
        "output.dataset = true: allowed false in sumo_bridge (it records no training data; "
        "record with highway --record)");
  if (c.output.compress != highway::Compression::none)
    throw BadInput(
        "output.compress = \"gzip\": allowed \"none\" in sumo_bridge (SUMO writes fcd.xml "
        "itself; compress the files after the run)");
  // Insertion is SUMO's own, which is already safe (docs/sumo.md, "Insertion"): "safe" means
  // SUMO's secure-gap check with the planner type's tau = demand.reaction_time_s, at the
  // departure speed, departPosLat="random_free"; the simulator's other rules have no SUMO
  // counterpart.
  if (s.road.profile) {
    if (!(std::isfinite(o.taper_step_m) && o.taper_step_m >= 0.5 && o.taper_step_m <= 1e5))
      throw BadInput("--taper-step = " + detail::num(o.taper_step_m) + ": allowed 0.5 .. 100000 m");
    const lanefree::LateralBounds band = detail::common_band(*s.road.profile);
    if (band.hi_m - band.lo_m < s.demand.vehicle_width_m)
      throw BadInput("road.profile: its narrowest boundaries (highest right " +
                     detail::num(band.lo_m) + " m, lowest left " + detail::num(band.hi_m) +
                     " m) leave no common band a vehicle fits in; allowed in sumo_bridge a "
                     "profile whose cross-sections all share one at least "
                     "demand.vehicle_width_m = " +
                     detail::num(s.demand.vehicle_width_m) +
                     " m wide (the generated network's core lane)");
  }
  for (std::size_t e = 0; e <= s.entrances.size(); ++e) {
    const highway::DemandConfig& d = e == 0 ? s.demand : s.entrances[e - 1].demand;
    const std::string key = e == 0 ? "demand" : "entrances[" + std::to_string(e - 1) + "].demand";
    if (d.insertion != highway::InsertionRule::safe)
      throw BadInput(key +
                     ".insertion = \"gap\": allowed \"safe\" in sumo_bridge (SUMO inserts "
                     "vehicles itself, only where they can follow their leader safely)");
    if (d.entry_speed != highway::EntrySpeed::departure)
      throw BadInput(key +
                     ".entry_speed = \"highest_safe\": allowed \"departure\" in sumo_bridge "
                     "(SUMO delays an arrival that cannot enter safely at departSpeed)");
    if (d.lateral_choice != highway::LateralChoice::uniform)
      throw BadInput(key +
                     ".lateral_choice = \"safest\": allowed \"uniform\" in sumo_bridge (SUMO "
                     "draws departPosLat=\"random_free\")");
    if (e == 0) continue;
    // One vehicle type for every entrance: the same size, gaps and tau as the main demand.
    const highway::DemandConfig& m = s.demand;
    for (const auto& [name, field] :
         {std::pair{"vehicle_length_m", &highway::DemandConfig::vehicle_length_m},
          std::pair{"vehicle_width_m", &highway::DemandConfig::vehicle_width_m},
          std::pair{"longitudinal_gap_m", &highway::DemandConfig::longitudinal_gap_m},
          std::pair{"lateral_gap_m", &highway::DemandConfig::lateral_gap_m},
          std::pair{"reaction_time_s", &highway::DemandConfig::reaction_time_s}})
      if (d.*field != m.*field)
        throw BadInput(key + "." + name + " = " + detail::num(d.*field) + ": allowed demand." +
                       name + " = " + detail::num(m.*field) +
                       " in sumo_bridge (every entrance's vehicles are of one SUMO type)");
  }
  for (std::size_t i = 0; i < s.vehicles.size(); ++i) {
    const highway::ScriptedVehicle& v = s.vehicles[i];
    const std::string key = "vehicles[" + std::to_string(i) + "]";
    if (v.controller == highway::Controller::scripted)
      throw BadInput(key +
                     ".controller = \"scripted\": allowed \"planner\" or \"constant\" in "
                     "sumo_bridge (profiles are the highway simulator's)");
    if (v.schedule.appear_s != 0.0 || std::isfinite(v.schedule.leave_s))
      throw BadInput(key + (v.schedule.appear_s != 0.0 ? ".appear_s" : ".leave_s") +
                     ": allowed none in sumo_bridge (its scripted vehicles are on the road from "
                     "t = 0 to the end)");
    if (v.controller == highway::Controller::constant && v.vehicle.vy_mps != 0.0)
      throw BadInput("vehicles[" + std::to_string(i) +
                     "].vy_mps = " + detail::num(v.vehicle.vy_mps) +
                     ": allowed 0 for a constant vehicle in SUMO (SUMO drives it along the lane "
                     "at its fixed speed)");
  }
}

/// The generated network's road (file comment): its pieces from x = 0 to L + runout.
inline SumoRoad sumo_road(const highway::HighwayConfig& c, const ScenarioOptions& o) {
  const lanefree::Road& road = c.simulation.road;
  const double end = road.length_m + o.runout_m;
  SumoRoad r;
  if (!road.profile) {
    r.pieces.push_back({0.0, end, {{0.0, road.width_m, LaneRole::core}}});
    return r;
  }
  r.chain = true;
  const lanefree::RoadProfile& p = *road.profile;
  const lanefree::LateralBounds core = detail::common_band(p);
  // Breaks: x = 0, every point, steps of at most taper_step_m where a boundary moves, the end.
  std::vector<double> breaks{0.0};
  const auto pts = p.points();
  for (std::size_t k = 0; k < pts.size(); ++k) {
    const double x = pts[k].x_m;
    if (x <= breaks.back() || x >= end) continue;
    if (k > 0 && (pts[k].right_m != pts[k - 1].right_m || pts[k].left_m != pts[k - 1].left_m)) {
      const double x0 = std::max(pts[k - 1].x_m, breaks.back());
      const auto n = static_cast<std::size_t>(std::ceil((x - x0) / o.taper_step_m - 1e-9));
      for (std::size_t j = 1; j < n; ++j)
        breaks.push_back(x0 + (x - x0) * static_cast<double>(j) / static_cast<double>(n));
    }
    breaks.push_back(x);
  }
  breaks.push_back(end);
  constexpr double min_lane_m = 0.01;  // narrower extra lanes are left out
  for (std::size_t k = 0; k + 1 < breaks.size(); ++k) {
    const double x0 = breaks[k], x1 = breaks[k + 1];
    const lanefree::LateralBounds b = p.over(x0, x1);  // the narrowest cross-section there
    RoadPiece piece{x0, x1, {}};
    if (core.lo_m - b.lo_m >= min_lane_m)
      piece.lanes.push_back({b.lo_m, core.lo_m, LaneRole::right});
    piece.lanes.push_back({core.lo_m, core.hi_m, LaneRole::core});
    if (b.hi_m - core.hi_m >= min_lane_m)
      piece.lanes.push_back({core.hi_m, b.hi_m, LaneRole::left});
    if (!r.pieces.empty()) {
      RoadPiece& last = r.pieces.back();
      const bool same =
          last.lanes.size() == piece.lanes.size() &&
          std::equal(last.lanes.begin(), last.lanes.end(), piece.lanes.begin(),
                     [](const LaneBand& a, const LaneBand& q) {
                       return a.role == q.role && a.right_m == q.right_m && a.left_m == q.left_m;
                     });
      if (same) {
        last.x1_m = x1;
        continue;
      }
    }
    r.pieces.push_back(std::move(piece));
  }
  return r;
}

/// Where an entrance's vehicles depart in the generated network.
struct EntranceDeparture {
  std::string name;           ///< "main" or the entrance's name
  std::string route_id;       ///< "highway" (the main one) or "entrance_<name>"
  std::size_t piece = 0;      ///< the edge that holds the front of a vehicle at x_m
  double depart_pos_m = 0.0;  ///< the front's lane position there
  double depart_speed_mps = 0.0;
  lanefree::LateralBounds y_range{};  ///< where the vehicle may be (the road there, or y_range_m)
  /// Lanes of the piece a vehicle fits in within y_range, with the room it has there (m).
  std::vector<std::pair<int, double>> lanes{};
};

/// The main entrance (x = 0, the road's cross-section) and entrances[] in order. Throws
/// BadInput for an entrance none of whose lanes a vehicle fits in.
inline std::vector<EntranceDeparture> entrance_departures(const highway::HighwayConfig& c,
                                                          const SumoRoad& road) {
  const highway::SimulationConfig& s = c.simulation;
  std::vector<EntranceDeparture> out;
  for (std::size_t e = 0; e <= s.entrances.size(); ++e) {
    const highway::DemandConfig& d = e == 0 ? s.demand : s.entrances[e - 1].demand;
    const double x = e == 0 ? 0.0 : s.entrances[e - 1].x_m;
    const double half_l = 0.5 * d.vehicle_length_m;
    EntranceDeparture dep;
    dep.name = e == 0 ? std::string("main") : s.entrances[e - 1].name;
    dep.route_id = e == 0 ? std::string(route_id) : "entrance_" + dep.name;
    dep.piece = road.piece_at(x + half_l);
    dep.depart_pos_m = x + half_l - road.pieces[dep.piece].x0_m;
    dep.depart_speed_mps = d.departure_speed_mps;
    dep.y_range = e > 0 && s.entrances[e - 1].y_range_m ? *s.entrances[e - 1].y_range_m
                                                        : s.road.over(x - half_l, x + half_l);
    const std::vector<LaneBand>& lanes = road.pieces[dep.piece].lanes;
    for (std::size_t k = 0; k < lanes.size(); ++k) {
      const double room = std::min(lanes[k].left_m, dep.y_range.hi_m) -
                          std::max(lanes[k].right_m, dep.y_range.lo_m) - d.vehicle_width_m;
      if (room >= 0.0) dep.lanes.emplace_back(static_cast<int>(k), room);
    }
    if (dep.lanes.empty())
      throw BadInput(
          (e == 0 ? std::string("demand") : "entrances[" + std::to_string(e - 1) + "]") +
          ": no lane of the generated network at x = " + detail::num(x) +
          " m has room for a vehicle within [" + detail::num(dep.y_range.lo_m) + ", " +
          detail::num(dep.y_range.hi_m) +
          "] m; allowed an entrance whose range holds demand.vehicle_width_m of one lane");
    out.push_back(std::move(dep));
  }
  return out;
}

/// The inserted vehicles of the run, in departure order: each entrance's arrival schedule as
/// the highway draws it (same seed and streams), one departure per arrival in the step whose
/// start first covers it, the main entrance's first within a step, then entrances[] in order.
/// Ids start above the largest scripted id and follow that order, as in the highway. A
/// vehicle's lane: the only one it fits in at its entrance, or one drawn with probability in
/// proportion to the room it has there; within the lane "random_free", or a position drawn
/// uniformly within the entrance's range where the lane is wider than it.
inline std::vector<DemandVehicle> demand_vehicles(const highway::HighwayConfig& c,
                                                  const ScenarioOptions& o, const SumoRoad& road,
                                                  const std::vector<EntranceDeparture>& deps) {
  const highway::SimulationConfig& s = c.simulation;
  std::uint64_t next_id = 0;
  for (const highway::ScriptedVehicle& v : s.vehicles)
    next_id = std::max<std::uint64_t>(next_id, std::uint64_t{v.vehicle.id} + 1);
  std::vector<highway::ArrivalSchedule> schedules;
  schedules.emplace_back(s.demand, derive_seed(s.seed, highway::detail::arrival_stream));
  for (std::size_t e = 0; e < s.entrances.size(); ++e)
    schedules.emplace_back(
        s.entrances[e].demand,
        derive_seed(s.seed, highway::detail::arrival_stream, std::uint64_t{e + 1}));
  std::vector<std::uint64_t> arrived_at(schedules.size(), 0);
  std::vector<DemandVehicle> out;
  std::uint64_t arrived = 0;
  const std::uint64_t steps = total_steps(s);
  for (std::uint64_t k = 0; k < steps; ++k) {
    for (std::size_t e = 0; e < schedules.size(); ++e) {
      const highway::DemandConfig& d = e == 0 ? s.demand : s.entrances[e - 1].demand;
      const EntranceDeparture& dep = deps[e];
      const std::uint64_t due = schedules[e].arrivals_until(static_cast<double>(k) * s.time_step_s);
      for (; arrived_at[e] < due; ++arrived_at[e], ++arrived) {
        DefaultRng rng(derive_seed(s.seed, detail::demand_stream, arrived));
        DemandVehicle v;
        v.id = static_cast<std::uint32_t>(next_id++);
        v.depart_step = k;
        v.desired_speed_mps = uniform_real(rng, d.desired_speed_min_mps, d.desired_speed_max_mps);
        v.sumo_driven = o.sumo_share > 0.0 && uniform_real01(rng) < o.sumo_share;
        v.entrance = static_cast<std::uint32_t>(e);
        v.piece = dep.piece;
        const std::vector<LaneBand>& lanes = road.pieces[dep.piece].lanes;
        std::size_t pick = 0;
        if (dep.lanes.size() > 1) {
          double total = 0.0;
          for (const auto& [lane, room] : dep.lanes) total += room;
          double u = uniform_real01(rng) * total;
          while (pick + 1 < dep.lanes.size() && u >= dep.lanes[pick].second)
            u -= dep.lanes[pick++].second;
        }
        const int lane = dep.lanes[pick].first;
        if (lanes.size() > 1) v.lane = lane;
        const LaneBand& band = lanes[static_cast<std::size_t>(lane)];
        if (band.right_m < dep.y_range.lo_m || band.left_m > dep.y_range.hi_m) {
          const double half_w = 0.5 * d.vehicle_width_m;
          const double lo = std::max(band.right_m, dep.y_range.lo_m) + half_w;
          const double hi = std::min(band.left_m, dep.y_range.hi_m) - half_w;
          v.pos_lat_m = uniform_real(rng, lo, std::max(lo, hi)) - band.centre_m();
        }
        out.push_back(v);
      }
    }
  }
  return out;
}

/// demand_vehicles() on the configuration's own network (sumo_road, entrance_departures).
inline std::vector<DemandVehicle> demand_vehicles(const highway::HighwayConfig& c,
                                                  const ScenarioOptions& o) {
  const SumoRoad road = sumo_road(c, o);
  return demand_vehicles(c, o, road, entrance_departures(c, road));
}

/// The lane's speed limit: every desired speed is a speedFactor <= 1 of it.
inline double lane_speed_mps(const highway::HighwayConfig& c) {
  double hi = c.simulation.demand.desired_speed_max_mps;
  for (const highway::EntranceConfig& e : c.simulation.entrances)
    hi = std::max(hi, e.demand.desired_speed_max_mps);
  return std::max(hi, 1.0);
}

/// highway.net.xml of a road of constant width: one edge, one lane W wide centred on y = W/2,
/// L + runout long.
inline std::string constant_net_xml(const highway::HighwayConfig& c, const ScenarioOptions& o) {
  using detail::num;
  const double length = c.simulation.road.length_m + o.runout_m;
  const double w = c.simulation.road.width_m;
  const std::string half = num(0.5 * w);
  const std::string len = num(length);
  return "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
         "<!-- lfmcts open highway: road [0, " +
         num(c.simulation.road.length_m) + "] m x [0, " + num(w) + "] m, run-out " +
         num(o.runout_m) +
         " m -->\n"
         "<net version=\"1.9\" junctionCornerDetail=\"5\" limitTurnSpeed=\"5.50\">\n"
         "    <location netOffset=\"0.00,0.00\" convBoundary=\"0.00," +
         half + "," + len + "," + half + "\" origBoundary=\"0.00," + half + "," + len + "," + half +
         "\" projParameter=\"!\"/>\n"
         "    <edge id=\"" +
         road_edge_id + "\" from=\"entry\" to=\"exit\" priority=\"-1\" spreadType=\"center\">\n" +
         "        <lane id=\"" + road_edge_id + "_0\" index=\"0\" speed=\"" +
         num(lane_speed_mps(c)) + "\" length=\"" + len + "\" width=\"" + num(w) +
         "\" shape=\"0.00," + half + " " + len + "," + half +
         "\"/>\n"
         "    </edge>\n"
         "    <junction id=\"entry\" type=\"dead_end\" x=\"0.00\" y=\"" +
         half + "\" incLanes=\"\" intLanes=\"\" shape=\"0.00," + num(w) +
         " 0.00,0.00\"/>\n"
         "    <junction id=\"exit\" type=\"dead_end\" x=\"" +
         len + "\" y=\"" + half + "\" incLanes=\"" + road_edge_id + "_0\" intLanes=\"\" shape=\"" +
         len + ",0.00 " + len + "," + num(w) +
         "\"/>\n"
         "</net>\n";
}

/// highway.net.xml of a road.profile: the chain of sumo_road's pieces, one edge each, its lanes
/// right to left with their shapes on their centre lines (spreadType "center"); consecutive
/// edges meet at one x with no internal lanes: a lane goes on in the next edge's lane of the
/// same role, and an extra lane with none there ends (a lane drop).
inline std::string chain_net_xml(const highway::HighwayConfig& c, const SumoRoad& road) {
  using detail::num;
  const lanefree::LateralBounds ext = c.simulation.road.extent();
  const std::string lo = num(ext.lo_m), hi = num(ext.hi_m);
  const std::string end = num(road.pieces.back().x1_m);
  const std::string speed = num(lane_speed_mps(c));
  auto lane_id = [&](std::size_t k, std::size_t i) {
    return road.edge_id(k) + "_" + std::to_string(i);
  };
  std::string out =
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<!-- lfmcts road of varying width: [0, " +
      num(c.simulation.road.length_m) + "] m, " + std::to_string(road.pieces.size()) +
      " edges to x = " + end +
      " m -->\n<net version=\"1.9\" junctionCornerDetail=\"5\" limitTurnSpeed=\"5.50\">\n"
      "    <location netOffset=\"0.00,0.00\" convBoundary=\"0.00," +
      lo + "," + end + "," + hi + "\" origBoundary=\"0.00," + lo + "," + end + "," + hi +
      "\" projParameter=\"!\"/>\n";
  for (std::size_t k = 0; k < road.pieces.size(); ++k) {
    const RoadPiece& p = road.pieces[k];
    out += "    <edge id=\"" + road.edge_id(k) + "\" from=\"n" + std::to_string(k) + "\" to=\"n" +
           std::to_string(k + 1) + "\" priority=\"-1\" spreadType=\"center\">\n";
    for (std::size_t i = 0; i < p.lanes.size(); ++i) {
      const std::string y = num(p.lanes[i].centre_m());
      out += "        <lane id=\"" + lane_id(k, i) + "\" index=\"" + std::to_string(i) +
             "\" speed=\"" + speed + "\" length=\"" + num(p.x1_m - p.x0_m) + "\" width=\"" +
             num(p.lanes[i].width_m()) + "\" shape=\"" + num(p.x0_m) + "," + y + " " + num(p.x1_m) +
             "," + y + "\"/>\n";
    }
    out += "    </edge>\n";
  }
  // Junctions n0 .. nK: the two ends and the joins.
  std::string connections;
  for (std::size_t k = 0; k <= road.pieces.size(); ++k) {
    const bool first = k == 0, last = k == road.pieces.size();
    const double x = first ? road.pieces[0].x0_m : road.pieces[k - 1].x1_m;
    double y0 = std::numeric_limits<double>::infinity(), y1 = -y0;
    for (const std::size_t q : {k == 0 ? 0 : k - 1, std::min(k, road.pieces.size() - 1)}) {
      y0 = std::min(y0, road.pieces[q].lanes.front().right_m);
      y1 = std::max(y1, road.pieces[q].lanes.back().left_m);
    }
    std::string inc;
    if (!first)
      for (std::size_t i = 0; i < road.pieces[k - 1].lanes.size(); ++i) {
        if (i > 0) inc += ' ';
        inc += lane_id(k - 1, i);
      }
    const std::string shape = num(x) + "," + num(y1) + " " + num(x) + "," + num(y0);
    out += "    <junction id=\"n" + std::to_string(k) + "\" type=\"" +
           (first || last ? "dead_end" : "priority") + "\" x=\"" + num(x) + "\" y=\"" +
           num(0.5 * (y0 + y1)) + "\" incLanes=\"" + inc + "\" intLanes=\"\" shape=\"" + shape +
           "\"";
    if (first || last) {
      out += "/>\n";
      continue;
    }
    std::vector<std::pair<std::size_t, std::size_t>> links;
    for (std::size_t i = 0; i < road.pieces[k - 1].lanes.size(); ++i)
      for (std::size_t j = 0; j < road.pieces[k].lanes.size(); ++j)
        if (road.pieces[k - 1].lanes[i].role == road.pieces[k].lanes[j].role)
          links.emplace_back(i, j);
    out += ">\n";
    const std::string none(links.size(), '0');
    for (std::size_t n = 0; n < links.size(); ++n)
      out += "        <request index=\"" + std::to_string(n) + "\" response=\"" + none +
             "\" foes=\"" + none + "\"/>\n";
    out += "    </junction>\n";
    for (const auto& [i, j] : links)
      connections += "    <connection from=\"" + road.edge_id(k - 1) + "\" to=\"" +
                     road.edge_id(k) + "\" fromLane=\"" + std::to_string(i) + "\" toLane=\"" +
                     std::to_string(j) + "\" dir=\"s\" state=\"M\"/>\n";
  }
  out += connections + "</net>\n";
  return out;
}

/// highway.net.xml: constant_net_xml for a road of constant width, chain_net_xml for a profile.
inline std::string net_xml(const highway::HighwayConfig& c, const ScenarioOptions& o) {
  const SumoRoad road = sumo_road(c, o);
  return road.chain ? chain_net_xml(c, road) : constant_net_xml(c, o);
}

/// The front position at which a vehicle of length l leaves: its centre at x = L (on the
/// first edge of a road of constant width; the highway's exit rule).
inline double arrival_pos_m(const highway::HighwayConfig& c, double length_m) {
  return c.simulation.road.length_m + 0.5 * length_m;
}

/// highway.rou.xml: the two vehicle types, a route per entrance and every inserted vehicle.
inline std::string routes_xml(const highway::HighwayConfig& c, const ScenarioOptions& o,
                              const std::vector<DemandVehicle>& demand) {
  using detail::num;
  const highway::DemandConfig& d = c.simulation.demand;
  const SumoRoad road = sumo_road(c, o);
  const std::vector<EntranceDeparture> deps = entrance_departures(c, road);
  const std::string size = "length=\"" + num(d.vehicle_length_m) + "\" width=\"" +
                           num(d.vehicle_width_m) + "\" minGap=\"" + num(d.longitudinal_gap_m) +
                           "\" minGapLat=\"" + num(d.lateral_gap_m) + "\"";
  std::string out =
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<routes>\n"
      "    <!-- driven by lfmcts; the car-following values only matter for SUMO's insertion "
      "check -->\n"
      "    <vType id=\"" +
      std::string(planner_type_id) + "\" " + size +
      " accel=\"5\" decel=\"5\" emergencyDecel=\"9\" sigma=\"0\" tau=\"" + num(d.reaction_time_s) +
      "\" latAlignment=\"arbitrary\" color=\"0,160,255\"/>\n"
      "    <!-- driven by SUMO: Krauss and SL2015 defaults, right moves as eager as left ones "
      "-->\n"
      "    <vType id=\"" +
      sumo_type_id + "\" " + size +
      " latAlignment=\"arbitrary\" lcSpeedGainRight=\"1\" color=\"255,160,0\"/>\n";
  for (const EntranceDeparture& dep : deps) {
    std::string edges;
    for (std::size_t k = dep.piece; k < road.pieces.size(); ++k) {
      if (k > dep.piece) edges += ' ';
      edges += road.edge_id(k);
    }
    out += "    <route id=\"" + dep.route_id + "\" edges=\"" + edges + "\"/>\n";
  }
  const double lane_speed = lane_speed_mps(c);
  // The front where the centre passes L, on the last edge (which holds L: the run-out).
  const std::string arrival_pos =
      num(arrival_pos_m(c, d.vehicle_length_m) - road.pieces.back().x0_m);
  for (const DemandVehicle& v : demand) {
    const EntranceDeparture& dep = deps[v.entrance];
    out += "    <vehicle id=\"" + std::to_string(v.id) + "\" type=\"" +
           (v.sumo_driven ? sumo_type_id : planner_type_id) + "\" route=\"" + dep.route_id +
           "\" depart=\"" +
           detail::fmt_time(static_cast<double>(v.depart_step) * c.simulation.time_step_s) +
           "\" departPos=\"" + num(dep.depart_pos_m) + "\"" +
           (v.lane >= 0 ? " departLane=\"" + std::to_string(v.lane) + "\"" : std::string()) +
           " departPosLat=\"" +
           (std::isnan(v.pos_lat_m) ? std::string("random_free") : num(v.pos_lat_m)) +
           "\" departSpeed=\"" + num(dep.depart_speed_mps) + "\" arrivalPos=\"" + arrival_pos +
           "\" speedFactor=\"" + num(v.desired_speed_mps / lane_speed) + "\"/>\n";
  }
  out += "</routes>\n";
  return out;
}

/// highway.sumocfg: the files above and the processing options the bridge relies on.
inline std::string sumocfg_xml(const highway::HighwayConfig& c, const ScenarioOptions& o) {
  using detail::num;
  return "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<configuration>\n"
         "    <input>\n"
         "        <net-file value=\"highway.net.xml\"/>\n"
         "        <route-files value=\"highway.rou.xml\"/>\n"
         "    </input>\n"
         "    <time>\n"
         "        <begin value=\"0\"/>\n"
         "        <step-length value=\"" +
         num(c.simulation.time_step_s) +
         "\"/>\n"
         "    </time>\n"
         "    <processing>\n"
         "        <lateral-resolution value=\"" +
         num(o.lateral_resolution_m) + "\"/>\n" +
         (o.ballistic ? "        <step-method.ballistic value=\"true\"/>\n" : "") +
         "        <collision.action value=\"warn\"/>\n"
         "        <collision.mingap-factor value=\"0\"/>\n"
         "        <collision.check-junctions value=\"false\"/>\n"
         "    </processing>\n"
         "    <random_number>\n"
         "        <seed value=\"" +
         std::to_string(c.simulation.seed & 0x7fffffffu) +
         "\"/>\n"
         "    </random_number>\n"
         "</configuration>\n";
}

/// Writes highway.net.xml, highway.rou.xml and highway.sumocfg into `dir`; returns the
/// .sumocfg's path. Throws std::runtime_error when a file cannot be written.
inline std::filesystem::path write_scenario(const std::filesystem::path& dir,
                                            const highway::HighwayConfig& c,
                                            const ScenarioOptions& o,
                                            const std::vector<DemandVehicle>& demand) {
  std::filesystem::create_directories(dir);
  auto put = [&](const char* name, const std::string& text) {
    const std::filesystem::path p = dir / name;
    std::ofstream f(p, std::ios::binary);
    f << text;
    f.close();
    if (!f) throw std::runtime_error("cannot write " + p.string());
  };
  put("highway.net.xml", net_xml(c, o));
  put("highway.rou.xml", routes_xml(c, o, demand));
  put("highway.sumocfg", sumocfg_xml(c, o));
  return dir / "highway.sumocfg";
}

}  // namespace lfmcts::sumo
