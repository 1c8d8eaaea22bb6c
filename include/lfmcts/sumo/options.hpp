#pragma once
/// @file options.hpp
/// What a bridge run (bridge.hpp) is told besides its HighwayConfig: the scenario, SUMO's binary
/// and arguments, which vehicles lfmcts drives and how their plans reach SUMO.

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "scenario.hpp"

namespace lfmcts::sumo {

/// How a planned acceleration reaches SUMO.
enum class Actuation : std::uint8_t {
  place,  ///< moveToXY + setSpeed: SUMO's position is our integrator's
  accel,  ///< setAcceleration + changeSublane: SUMO integrates, within its lateral limits
};

inline const char* actuation_name(Actuation a) {
  return a == Actuation::place ? "place" : "accel";
}

/// Everything about a bridge run that the HighwayConfig does not say.
struct BridgeOptions {
  std::optional<std::filesystem::path>
      sumocfg{};              ///< the user's scenario; none = the generated highway
  std::string sumo_binary{};  ///< "" = sumo (sumo-gui with gui)
  bool gui = false;
  std::string edge{};  ///< the road edge of a .sumocfg; "" = its network's only edge
  std::optional<ControlFilter> control{};  ///< default type:lfmcts (generated) or all
  Actuation actuation = Actuation::place;
  ScenarioOptions scenario{};
  bool lateral_resolution_given = false;  ///< pass scenario.lateral_resolution_m to a .sumocfg
  std::optional<std::filesystem::path> out_dir{};
  std::vector<std::string> sumo_args{};  ///< further options for SUMO, passed as they are
  /// Per-step costs are recorded from this simulated time on (the benchmark skips the filling
  /// road); the run's metrics always cover the whole run.
  double cost_from_s = 0.0;
  bool seed_given = false;  ///< pass the run seed to a .sumocfg's SUMO too (--seed)
  double connect_timeout_s = 60.0;
  std::FILE* progress = nullptr;  ///< progress line ("\r"-updated) here every ~0.5 s wall
};

}  // namespace lfmcts::sumo
