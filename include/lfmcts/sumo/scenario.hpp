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
/// Everything here is plain text generation (no libtraci): it is tested without SUMO.

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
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
};

/// One inserted vehicle of the generated demand.
struct DemandVehicle {
  std::uint32_t id = 0;
  std::uint64_t depart_step = 0;  ///< the step whose start time is its departure
  double desired_speed_mps = 0.0;
  bool sumo_driven = false;
};

namespace detail {
inline constexpr std::uint64_t demand_stream = 0x1'0000'0010ull;  // above every vehicle id

using lfmcts::detail::num;  // core/detail/format.hpp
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
        o.lateral_resolution_m <= s.road.width_m))
    throw BadInput("--lateral-resolution = " + detail::num(o.lateral_resolution_m) +
                   ": allowed 0 < m <= road.width_m = " + detail::num(s.road.width_m) +
                   " (lane-free driving needs SUMO's sublane model)");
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
  // Roads whose width varies and further entrances are the highway simulator's for now: the
  // generated network is one edge of constant width with one entrance.
  if (s.road.profile)
    throw BadInput(
        "road.profile: allowed none in sumo_bridge (its generated road is one edge of constant "
        "width road.width_m; roads whose width varies are the highway simulator's)");
  if (!s.entrances.empty())
    throw BadInput(
        "entrances: allowed none in sumo_bridge (its generated road has one entrance, "
        "the main one; further entrances are the highway simulator's)");
  const highway::DemandConfig& d = s.demand;
  if (d.insertion != highway::InsertionRule::safe)
    throw BadInput(
        "demand.insertion = \"gap\": allowed \"safe\" in sumo_bridge (SUMO inserts vehicles "
        "itself, only where they can follow their leader safely)");
  if (d.entry_speed != highway::EntrySpeed::departure)
    throw BadInput(
        "demand.entry_speed = \"highest_safe\": allowed \"departure\" in sumo_bridge (SUMO "
        "delays an arrival that cannot enter safely at departSpeed)");
  if (d.lateral_choice != highway::LateralChoice::uniform)
    throw BadInput(
        "demand.lateral_choice = \"safest\": allowed \"uniform\" in sumo_bridge (SUMO "
        "draws departPosLat=\"random_free\")");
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

/// The inserted vehicles of the run, in departure order: the highway's arrival schedule (same
/// seed and stream), one departure per arrival in the step whose start first covers it. Ids
/// start above the largest scripted id, as in the highway.
inline std::vector<DemandVehicle> demand_vehicles(const highway::HighwayConfig& c,
                                                  const ScenarioOptions& o) {
  const highway::SimulationConfig& s = c.simulation;
  std::uint64_t next_id = 0;
  for (const highway::ScriptedVehicle& v : s.vehicles)
    next_id = std::max<std::uint64_t>(next_id, std::uint64_t{v.vehicle.id} + 1);
  highway::ArrivalSchedule schedule(s.demand, derive_seed(s.seed, highway::detail::arrival_stream));
  std::vector<DemandVehicle> out;
  std::uint64_t arrived = 0;
  const std::uint64_t steps = total_steps(s);
  for (std::uint64_t k = 0; k < steps; ++k) {
    const std::uint64_t due = schedule.arrivals_until(static_cast<double>(k) * s.time_step_s);
    for (; arrived < due; ++arrived) {
      DefaultRng rng(derive_seed(s.seed, detail::demand_stream, arrived));
      DemandVehicle v;
      v.id = static_cast<std::uint32_t>(next_id++);
      v.depart_step = k;
      v.desired_speed_mps =
          uniform_real(rng, s.demand.desired_speed_min_mps, s.demand.desired_speed_max_mps);
      v.sumo_driven = o.sumo_share > 0.0 && uniform_real01(rng) < o.sumo_share;
      out.push_back(v);
    }
  }
  return out;
}

/// The lane's speed limit: every desired speed is a speedFactor <= 1 of it.
inline double lane_speed_mps(const highway::HighwayConfig& c) {
  return std::max(c.simulation.demand.desired_speed_max_mps, 1.0);
}

/// highway.net.xml: one edge, one lane W wide centred on y = W/2, L + runout long.
inline std::string net_xml(const highway::HighwayConfig& c, const ScenarioOptions& o) {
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

/// The front position at which a vehicle of length l leaves: its centre at x = L.
inline double arrival_pos_m(const highway::HighwayConfig& c, double length_m) {
  return c.simulation.road.length_m + 0.5 * length_m;
}

/// highway.rou.xml: the two vehicle types, the route and every inserted vehicle.
inline std::string routes_xml(const highway::HighwayConfig& c,
                              const std::vector<DemandVehicle>& demand) {
  using detail::num;
  const highway::DemandConfig& d = c.simulation.demand;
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
      " latAlignment=\"arbitrary\" lcSpeedGainRight=\"1\" color=\"255,160,0\"/>\n"
      "    <route id=\"" +
      route_id + "\" edges=\"" + road_edge_id + "\"/>\n";
  const double lane_speed = lane_speed_mps(c);
  const std::string depart_pos = num(0.5 * d.vehicle_length_m);
  const std::string arrival_pos = num(arrival_pos_m(c, d.vehicle_length_m));
  for (const DemandVehicle& v : demand) {
    out += "    <vehicle id=\"" + std::to_string(v.id) + "\" type=\"" +
           (v.sumo_driven ? sumo_type_id : planner_type_id) + "\" route=\"" + route_id +
           "\" depart=\"" +
           detail::fmt_time(static_cast<double>(v.depart_step) * c.simulation.time_step_s) +
           "\" departPos=\"" + depart_pos + "\" departPosLat=\"random_free\" departSpeed=\"" +
           num(d.departure_speed_mps) + "\" arrivalPos=\"" + arrival_pos + "\" speedFactor=\"" +
           num(v.desired_speed_mps / lane_speed) + "\"/>\n";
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
  put("highway.rou.xml", routes_xml(c, demand));
  put("highway.sumocfg", sumocfg_xml(c, o));
  return dir / "highway.sumocfg";
}

}  // namespace lfmcts::sumo
