#pragma once
// Test-only planners and helpers for the highway tests (not shipped: nothing here is MCTS).
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <lfmcts/highway/highway.hpp>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace hwtest {

namespace hw = lfmcts::highway;
namespace lf = lfmcts::lanefree;

inline constexpr auto constant = hw::Controller::constant;
inline constexpr auto planner = hw::Controller::planner;
inline constexpr double inf = std::numeric_limits<double>::infinity();

/// A new, empty directory under the system's temporary one, named for this process and `name`
/// (ctest runs each test case in a process of its own).
inline std::filesystem::path fresh_dir(const std::string& name) {
  const std::filesystem::path d = std::filesystem::temp_directory_path() /
                                  ("lfmcts_highway_" + std::to_string(getpid()) + "_" + name);
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

/// The whole content of a file ("" when it cannot be read).
inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// The configuration of a JSON text, parsed and resolved with the built-in planners.
inline hw::HighwayConfig resolved(const std::string& text) {
  hw::HighwayConfig c = hw::parse_config_text(text, "test.json");
  hw::resolve(c, hw::planner_registry());
  return c;
}

/// Parses and resolves a configuration text; returns the error message ("" when valid).
inline std::string error_of(const std::string& text) {
  try {
    hw::HighwayConfig c = hw::parse_config_text(text, "test.json");
    hw::resolve(c, hw::planner_registry());
  } catch (const hw::ConfigError& e) {
    return e.what();
  }
  return "";
}

/// Keeps the current velocity (a = 0).
class KeepVelocity final : public hw::AgentPlanner {
 public:
  hw::AgentDecision decide(const lf::Scene&, lfmcts::DefaultRng&) override { return {}; }
};

/// A uniformly random action from the engine: exercises the per-agent seeding.
class RandomAction final : public hw::AgentPlanner {
 public:
  hw::AgentDecision decide(const lf::Scene& scene, lfmcts::DefaultRng& rng) override {
    // Depends on the scene too, so a wrong neighbour set would show.
    const auto a = static_cast<lfmcts::Action>(
        (lfmcts::uniform_index(rng, lf::action_count) + scene.neighbours.size()) %
        lf::action_count);
    const lf::Acceleration acc = lf::acceleration(a);
    return {acc.ax_mps2, acc.ay_mps2, static_cast<std::int32_t>(a)};
  }
};

/// Bang-bang lateral control around a target y: oscillates across it.
class LateralOscillator final : public hw::AgentPlanner {
 public:
  explicit LateralOscillator(double target_y_m) : target_y_m_(target_y_m) {}
  hw::AgentDecision decide(const lf::Scene& scene, lfmcts::DefaultRng&) override {
    return {0.0, scene.ego.py_m < target_y_m_ ? 1.0 : -1.0, -1};
  }

 private:
  double target_y_m_;
};

template <class P, class... Args>
hw::Simulator::PlannerMaker maker(Args... args) {
  return [=] { return std::unique_ptr<hw::AgentPlanner>(std::make_unique<P>(args...)); };
}

inline lf::Vehicle vehicle(std::uint32_t id, double x_m, double y_m, double vx_mps,
                           double desired_mps = 30.0) {
  lf::Vehicle v;
  v.id = id;
  v.px_m = x_m;
  v.py_m = y_m;
  v.vx_mps = vx_mps;
  v.desired_speed_mps = desired_mps;
  return v;
}

/// A scripted scene: no demand, these vehicles, this duration.
inline hw::SimulationConfig scripted(std::vector<hw::ScriptedVehicle> vehicles, double duration_s) {
  hw::SimulationConfig c;
  c.duration_s = duration_s;
  c.demand.flow_veh_per_h = 0.0;
  c.vehicles = std::move(vehicles);
  return c;
}

}  // namespace hwtest
