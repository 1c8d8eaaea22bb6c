// A step in two halves (Simulator::begin_step, set_action, finish_step), placing a vehicle
// between steps (Simulator::place), and the multi-agent Environment over them
// (environment.hpp): what the Python environments are made of.
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <lfmcts/lanefree/field.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "helpers.hpp"

using namespace hwtest;
using Catch::Matchers::Contains;

namespace {

const char* const busy_road = R"({"demand": {"flow_veh_per_h": 9400},
    "simulation": {"duration_s": 12, "seed": 4},
    "planner": {"kind": "mcts-nudging", "iterations": 20}})";

/// Every vehicle's id and state after each step.
std::vector<double> states_of(const hw::Simulator& sim) {
  std::vector<double> out;
  for (std::size_t i = 0; i < sim.agents().size(); ++i) {
    const auto& a = sim.agents()[i];
    out.insert(out.end(), {double(a.vehicle.id), a.vehicle.px_m, a.vehicle.py_m, a.vehicle.vx_mps,
                           a.vehicle.vy_mps, double(a.action)});
  }
  return out;
}

hw::Simulator simulator(const hw::HighwayConfig& c) {
  return hw::Simulator(c.simulation, hw::planner_maker(hw::planner_registry(), c.planner));
}

}  // namespace

TEST_CASE("step halves: begin_step and finish_step without actions are step()",
          "[highway][environment]") {
  const hw::HighwayConfig c = resolved(busy_road);
  hw::Simulator whole = simulator(c), halves = simulator(c);
  std::size_t steps = 0;
  while (!whole.done()) {
    whole.step();
    halves.begin_step();
    halves.begin_step();  // again: no effect
    halves.finish_step();
    REQUIRE(states_of(halves) == states_of(whole));
    ++steps;
  }
  CHECK(halves.done());
  CHECK(steps == 48);
  CHECK(whole.metrics().vehicles_entered > 20);
  CHECK(halves.metrics().collisions == whole.metrics().collisions);
  CHECK_THROWS_AS(halves.begin_step(), std::logic_error);
}

TEST_CASE("step halves: a vehicle given an action takes it, the others plan as before",
          "[highway][environment]") {
  const hw::HighwayConfig c = resolved(busy_road);
  hw::Simulator free_run = simulator(c), driven = simulator(c);
  for (int k = 0; k < 20; ++k) {
    free_run.step();
    driven.step();
  }
  driven.begin_step();
  free_run.begin_step();
  REQUIRE(driven.agents().size() > 5);
  const std::size_t target = 3;
  const auto before = driven.agents()[target].vehicle;
  driven.set_action(target, -5.0, 0.0, 1);  // action 1 of action_table: {-5, 0}
  free_run.finish_step();
  driven.finish_step();
  // The driven vehicle braked at -5 m/s^2 for one step (dt = 0.25 s) and kept its lateral speed.
  bool found = false;
  for (std::size_t i = 0; i < driven.agents().size(); ++i) {
    const auto& a = driven.agents()[i];
    if (a.vehicle.id != before.id) continue;
    found = true;
    CHECK(a.vehicle.vx_mps == Approx(before.vx_mps - 1.25).margin(1e-12));
    CHECK(a.vehicle.vy_mps == Approx(before.vy_mps).margin(1e-12));
    CHECK(a.action == 1);
  }
  CHECK(found);
  // Everyone else decided on the same state as in the free run: the same actions.
  REQUIRE(driven.agents().size() == free_run.agents().size());
  std::size_t same = 0;
  for (std::size_t i = 0; i < driven.agents().size(); ++i) {
    const auto& a = driven.agents()[i];
    if (a.vehicle.id == before.id) continue;
    for (std::size_t j = 0; j < free_run.agents().size(); ++j)
      if (free_run.agents()[j].vehicle.id == a.vehicle.id) {
        CHECK(free_run.agents()[j].action == a.action);
        ++same;
      }
  }
  CHECK(same + 1 == driven.agents().size());
}

TEST_CASE("step halves: set_action outside a begun step or with bad values is an error",
          "[highway][environment]") {
  const hw::HighwayConfig c = resolved(busy_road);
  hw::Simulator sim = simulator(c);
  sim.step();
  CHECK_THROWS_WITH(sim.set_action(0, 0.0, 0.0, 7), Contains("call begin_step() first"));
  sim.begin_step();
  const std::size_t n = sim.agents().size();
  CHECK_THROWS_WITH(sim.set_action(n, 0.0, 0.0, 7), Contains("allowed < " + std::to_string(n)));
  CHECK_THROWS_WITH(sim.set_action(0, std::nan(""), 0.0, 7), Contains("allowed finite numbers"));
  CHECK_THROWS_WITH(sim.place(lf::Vehicle{.px_m = 50, .py_m = 5}, hw::Controller::constant),
                    Contains("not inside a begun step"));
}

TEST_CASE("place: a vehicle put on the road clears the ones in its way and is counted",
          "[highway][environment]") {
  const hw::HighwayConfig c = resolved(R"({"demand": {"flow_veh_per_h": 0},
      "simulation": {"duration_s": 10},
      "vehicles": [{"id": 1, "x_m": 100, "y_m": 5, "vx_mps": 20, "controller": "constant"},
                   {"id": 2, "x_m": 108, "y_m": 5, "vx_mps": 20, "controller": "constant"},
                   {"id": 3, "x_m": 100, "y_m": 8.5, "vx_mps": 20, "controller": "constant"},
                   {"id": 4, "x_m": 200, "y_m": 5, "vx_mps": 20, "controller": "constant"}]})");
  hw::Simulator sim(c.simulation, {});
  // 3.5 x 1.6 m at (104, 5), 2 m clearance: reaches x in (104 - 5.5, 104 + 5.5) against cars
  // of 3.5 m, and y within 1.6 + 1 = 2.6 m: vehicles 1 and 2 go; 3 (3.5 m to the side) stays.
  const lf::Vehicle ego{.px_m = 104.0, .py_m = 5.0, .vx_mps = 22.0, .desired_speed_mps = 30.0};
  const std::uint32_t id = sim.place(ego, hw::Controller::constant, 2.0);
  CHECK(id == 5);  // above every id so far
  std::vector<std::uint32_t> ids;
  for (std::size_t i = 0; i < sim.agents().size(); ++i) ids.push_back(sim.agents()[i].vehicle.id);
  CHECK(ids == std::vector<std::uint32_t>{4, 5, 3});  // ordered by x, front first
  const hw::RunMetrics m = sim.metrics();
  CHECK(m.vehicles_left == 2);
  CHECK(m.vehicles_placed == 1);
  CHECK(m.vehicles_balance());
  CHECK(sim.trips().back().id == 5);
  for (const hw::Trip& t : sim.trips())
    CHECK(std::isnan(t.left_time_s) == (t.id != 1 && t.id != 2));
  sim.step();
  CHECK(sim.agents()[1].vehicle.px_m == Approx(104.0 + 22.0 * 0.25));  // constant: keeps vx
  CHECK_THROWS_WITH(sim.place(lf::Vehicle{.px_m = 50, .py_m = 0.5}, hw::Controller::constant),
                    Contains("py_m = 0.5: allowed w/2 <= y"));
  CHECK_THROWS_WITH(sim.place(lf::Vehicle{.px_m = 600, .py_m = 5}, hw::Controller::constant),
                    Contains("px_m = 600: allowed on the road"));
  CHECK_THROWS_WITH(
      sim.place(lf::Vehicle{.px_m = 50, .py_m = 5, .vx_mps = -1}, hw::Controller::constant),
      Contains("vx_mps = -1: allowed >= 0"));
}

TEST_CASE("environment: with no actions it is the run of the simulator, step for step",
          "[highway][environment]") {
  const hw::HighwayConfig c = resolved(busy_road);
  hw::Environment env(c, hw::planner_registry());
  env.reset(c.simulation.seed);
  env.begin();
  hw::Simulator sim = simulator(c);
  std::size_t acted = 0, ended = 0, appeared = env.agents().size();  // t = 0's newcomers
  for (std::size_t k = 0; k < env.agents().size(); ++k) CHECK(env.is_new(k));
  while (!env.done()) {
    env.step({});
    sim.step();
    if (!sim.done()) sim.begin_step();  // the environment begins the next step at once
    REQUIRE(states_of(env.simulator()) == states_of(sim));
    acted += env.outcomes().size();
    for (const hw::AgentOutcome& o : env.outcomes()) ended += o.terminated;
    for (std::size_t k = 0; k < env.agents().size(); ++k) appeared += env.is_new(k);
  }
  CHECK(acted == sim.metrics().vehicle_steps);  // every vehicle-step is one agent-step
  CHECK(ended == sim.metrics().vehicles_exited);
  CHECK(appeared == sim.metrics().vehicles_entered);
  CHECK(env.agents().empty());
  // The last step truncated everyone still on the road.
  std::size_t truncated = 0;
  for (const hw::AgentOutcome& o : env.outcomes()) truncated += o.truncated;
  CHECK(truncated == sim.metrics().vehicles_on_road);
  CHECK(truncated > 10);
  CHECK_THROWS_WITH(env.step({}), Contains("the run is over"));
}

TEST_CASE("environment: the reward is the MDP's at the state after the step",
          "[highway][environment]") {
  // Two constant cars, no demand: A at 24 m/s (desired 30) 12 m behind B, in lateral overlap.
  const hw::HighwayConfig c = resolved(R"({"demand": {"flow_veh_per_h": 0},
      "simulation": {"duration_s": 2},
      "vehicles": [
        {"id": 1, "x_m": 100, "y_m": 5, "vx_mps": 24, "desired_speed_mps": 30, "controller": "constant"},
        {"id": 2, "x_m": 112, "y_m": 5.5, "vx_mps": 20, "desired_speed_mps": 20, "controller": "constant"},
        {"id": 3, "x_m": 300, "y_m": 5, "vx_mps": 10, "desired_speed_mps": 10, "controller": "constant"},
        {"id": 4, "x_m": 303.8, "y_m": 5.2, "vx_mps": 0, "desired_speed_mps": 10, "controller": "constant"}]})");
  hw::Environment env(c, hw::planner_registry());
  env.reset(1);
  env.begin();
  REQUIRE(env.agents().size() == 4);
  CHECK(env.observations().size() == 4 * lf::feature_count);
  // Vehicle 1 (last in road order) accelerates at 2 m/s^2 (action 10: {2, 0}).
  const std::vector<std::int32_t> actions{-1, -1, -1, 10};
  env.step(actions);
  REQUIRE(env.outcomes().size() == 4);
  const lf::MdpParams& p = c.planner.config.mdp;
  for (const hw::AgentOutcome& o : env.outcomes()) {
    INFO("vehicle " << o.id);
    CHECK_FALSE(o.terminated);
    CHECK_FALSE(o.truncated);
    if (o.id == 1) {
      // After the step: A at x = 100 + 24 (0.25) + 0.5 (2) 0.25^2 = 106.0625, vx = 24.5; B at
      // 117, vx = 20, dy = 0.5. Field of B ahead of A (field.hpp's ellipse, as the domain's):
      const double dx = 117.0 - 106.0625, dy = 0.5, vx = 24.5;
      const double half_length = 3.5 + p.field_standstill_gap_m + p.field_time_headway_s * vx +
                                 p.field_closing_time_s * (vx - 20.0);
      const double half_width = lf::field_half_width_m(1.6, p);
      const double f = -std::max(
          0.0, 1.0 - dx * dx / (half_length * half_length) - dy * dy / (half_width * half_width));
      CHECK(o.terms.field == Approx(f).epsilon(1e-12));
      CHECK(o.terms.collision == 0.0);
      CHECK(o.terms.speed == Approx(1.0 / (5.5 + 1.0)).epsilon(1e-12));
      CHECK(o.reward == Approx(f + 1.0 / 6.5).epsilon(1e-12));
      CHECK(o.action == 10);
    }
    if (o.id == 3 || o.id == 4) {
      // C (10 m/s) runs into the stopped D: 3.8 m apart, 2.5 m after the step, cars 3.5 m long.
      CHECK(o.terms.collision == -p.collision_constant_d);
      CHECK(o.reward == Approx(o.terms.field - p.collision_constant_d).epsilon(1e-12));
    }
    if (o.id == 2) CHECK(o.terms.speed == 1.0);  // at its desired speed
  }
}

TEST_CASE("environment: agents end at the end of the road and when the run ends",
          "[highway][environment]") {
  const hw::HighwayConfig c = resolved(R"({"demand": {"flow_veh_per_h": 0},
      "simulation": {"duration_s": 1},
      "vehicles": [{"id": 1, "x_m": 495, "y_m": 5, "vx_mps": 30, "controller": "constant"},
                   {"id": 2, "x_m": 100, "y_m": 5, "vx_mps": 30, "controller": "constant"},
                   {"id": 3, "x_m": 50, "y_m": 5, "vx_mps": 30, "controller": "constant",
                    "leave_s": 0.5}]})");
  hw::Environment env(c, hw::planner_registry());
  env.reset(1);
  env.begin();
  REQUIRE(env.agents().size() == 3);
  env.step({});  // vehicle 1 passes x = 500
  REQUIRE(env.outcomes().size() == 3);
  CHECK(env.outcomes()[0].id == 1);
  CHECK(env.outcomes()[0].end == hw::AgentEnd::exited);
  CHECK(env.outcomes()[0].terminated);
  CHECK(env.outcomes()[0].row == 0);  // its final observation
  CHECK(env.final_observations().size() == lf::feature_count);
  CHECK(env.agents().size() == 2);
  env.step({});  // t = 0.5 begins: vehicle 3 leaves on its schedule
  REQUIRE(env.outcomes().size() == 2);
  CHECK(env.outcomes()[1].id == 3);
  CHECK(env.outcomes()[1].end == hw::AgentEnd::left);
  CHECK(env.outcomes()[0].end == hw::AgentEnd::none);
  CHECK(env.agents().size() == 1);
  env.step({});
  env.step({});  // t = 1 s: the run is over
  REQUIRE(env.outcomes().size() == 1);
  CHECK(env.outcomes()[0].truncated);
  CHECK_FALSE(env.outcomes()[0].terminated);
  CHECK(env.done());
  const std::vector<std::int32_t> bad{15};
  env.reset(2);
  env.begin();
  CHECK_THROWS_WITH(env.step(bad), Contains("action 15 for vehicle 1: allowed 0 .. 14"));
}

namespace {
std::string file_text(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}
std::filesystem::path empty_dir(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() /
                 ("lfmcts_environment_" + std::to_string(getpid()) + "_" + name);
  std::filesystem::remove_all(d);
  return d;
}
}  // namespace

TEST_CASE("environment: with outputs a run writes run_highway's files, and a cut run says so",
          "[highway][environment]") {
  const hw::HighwayConfig c = resolved(busy_road);
  const auto binary_dir = empty_dir("run"), env_dir = empty_dir("env");
  const hw::RunResult r = hw::run_highway(c, hw::planner_registry(), {.out_dir = binary_dir});
  hw::Environment env(c, hw::planner_registry());
  env.reset(c.simulation.seed, hw::RunOptions{.out_dir = env_dir});
  env.begin();
  CHECK_FALSE(std::filesystem::exists(env_dir / "summary.json"));  // not before the end
  while (!env.done()) env.step({});
  for (const char* name : {"trajectories.csv", "fcd.xml", "trips.csv"}) {
    INFO(name);
    CHECK(file_text(env_dir / name) == file_text(binary_dir / name));
  }
  const auto summary = nlohmann::json::parse(file_text(env_dir / "summary.json"));
  CHECK(summary["complete"] == true);
  CHECK(summary["collisions"] == r.metrics.collisions);
  CHECK(summary["vehicles_exited"] == r.metrics.vehicles_exited);

  // A run cut short by the next reset: only an incomplete summary.json.
  const auto cut_dir = empty_dir("cut");
  env.reset(5, hw::RunOptions{.out_dir = cut_dir});
  env.begin();
  for (int k = 0; k < 10; ++k) env.step({});
  env.reset(6);
  const auto cut = nlohmann::json::parse(file_text(cut_dir / "summary.json"));
  CHECK(cut["complete"] == false);
  CHECK_THAT(cut["reason"].get<std::string>(), Contains("after 10 of 48 steps"));
  CHECK(cut["config"]["simulation"]["seed"] == 5);
  CHECK_FALSE(std::filesystem::exists(cut_dir / "trajectories.csv"));
  CHECK_FALSE(std::filesystem::exists(cut_dir / "trips.csv"));
  // Outputs the configuration cannot make are refused before anything is written.
  hw::HighwayConfig dataset = c;
  dataset.output.dataset = true;
  hw::Environment needs_folder(dataset, hw::planner_registry());
  CHECK_THROWS_WITH(needs_folder.reset(1, hw::RunOptions{}), Contains("needs an output folder"));
  for (const auto& d : {binary_dir, env_dir, cut_dir}) std::filesystem::remove_all(d);
}
