// Scripted vehicles on a schedule (simulator.hpp: Schedule, controller "scripted"): appear and
// leave times, and piecewise-linear profiles of speed and lateral velocity, against hand
// computations.
#include <catch2/catch.hpp>
#include <cmath>
#include <string>
#include <vector>

#include "helpers.hpp"

using namespace hwtest;

namespace {
constexpr auto scripted_kind = hw::Controller::scripted;

/// The state of vehicle `id` at the start of each step (empty rows when it is not on the road).
struct Track {
  std::vector<bool> on_road;
  std::vector<lf::Vehicle> state;
};

Track track(hw::SimulationConfig c, std::uint32_t id) {
  hw::Simulator sim(c, maker<KeepVelocity>());
  Track t;
  auto record = [&] {
    bool found = false;
    lf::Vehicle v;
    for (std::size_t i = 0; i < sim.agents().size(); ++i)
      if (sim.agents()[i].vehicle.id == id) {
        found = true;
        v = sim.agents()[i].vehicle;
      }
    t.on_road.push_back(found);
    t.state.push_back(v);
  };
  while (!sim.done()) {
    sim.step();
    record();  // the state after step k: at t = (k + 1) T
  }
  return t;
}

hw::ScriptedVehicle braking_car() {
  // Appears at t = 2 s at x = 100, 30 m/s; keeps 30 m/s for 1 s, then brakes to 0 over 4 s
  // (-7.5 m/s^2), and leaves at t = 9 s.
  hw::ScriptedVehicle s{vehicle(1, 100.0, 5.1, 30.0), scripted_kind};
  s.schedule.appear_s = 2.0;
  s.schedule.leave_s = 9.0;
  s.schedule.points = {{0.0, 30.0, {}}, {1.0, 30.0, {}}, {5.0, 0.0, {}}};
  return s;
}
}  // namespace

TEST_CASE("schedule: a profile is piecewise linear through the points that set a channel",
          "[highway][schedule]") {
  hw::Schedule s;
  s.points = {{0.0, 30.0, {}}, {2.0, {}, 1.0}, {4.0, 10.0, {}}, {6.0, {}, 0.0}};
  const auto vx = [&](double at) { return *s.value(at, &hw::ProfilePoint::vx_mps); };
  const auto vy = [&](double at) { return *s.value(at, &hw::ProfilePoint::vy_mps); };
  CHECK(vx(0.0) == 30.0);
  CHECK(vx(1.0) == 25.0);  // between (0, 30) and (4, 10): the point at 2 sets no vx
  CHECK(vx(3.0) == 15.0);
  CHECK(vx(4.0) == 10.0);
  CHECK(vx(9.0) == 10.0);  // held after the last point
  CHECK(vy(0.0) == 1.0);   // held before the first point that sets vy
  CHECK(vy(4.0) == 0.5);
  CHECK(vy(6.0) == 0.0);
  hw::Schedule none;
  CHECK_FALSE(none.value(1.0, &hw::ProfilePoint::vx_mps));
  // The accelerations reach the profile one step ahead: at t = 1 (vx 25 there), dt 0.5:
  // the target is vx(1.5) = 22.5, so ax = (22.5 - 26) / 0.5 = -7 from a speed of 26.
  lf::Vehicle v = vehicle(1, 0.0, 5.0, 26.0);
  v.vy_mps = 0.2;
  const auto [ax, ay] = hw::scripted_accelerations(s, v, 1.0, 0.5);
  CHECK(ax == Approx(-7.0));
  CHECK(ay == Approx((1.0 - 0.2) / 0.5));  // vy(1.5) = 1 (held before its first point)
  // Over distance: the profile is read at the predicted x, x + vx dt = 10 + 20 * 0.5 = 20.
  hw::Schedule d;
  d.over = hw::ProfileAxis::distance;
  d.points = {{0.0, 20.0, {}}, {40.0, 0.0, {}}};
  const auto [dax, day] = hw::scripted_accelerations(d, vehicle(1, 10.0, 5.0, 20.0), 0.0, 0.5);
  CHECK(dax == Approx((10.0 - 20.0) / 0.5));  // vx(20) = 10
  CHECK(day == 0.0);                          // vy not set: kept
}

TEST_CASE("schedule: a car brakes hard from 30 m/s, appears and leaves on time",
          "[highway][schedule]") {
  hw::SimulationConfig c = scripted({braking_car()}, 10.0);
  const Track t = track(c, 1);
  // T = 0.25 s: row k is the state at t = (k + 1) / 4. Not on the road before t = 2 s.
  CHECK_FALSE(t.on_road[0]);
  CHECK_FALSE(t.on_road[7]);  // t = 2.0, the end of the step before it appears
  // It appears at the start of the step at t = 2 (step 8) and moves at 30 m/s:
  // x(2.25) = 107.5.
  REQUIRE(t.on_road[8]);
  CHECK(t.state[8].px_m == Approx(107.5));
  // t = 3 (1 s after it appeared): x = 130, still 30 m/s.
  CHECK(t.state[11].px_m == Approx(130.0));
  CHECK(t.state[11].vx_mps == Approx(30.0));
  // t = 4: 1 s of -7.5 m/s^2: vx = 22.5, x = 130 + 30 - 3.75 = 156.25.
  CHECK(t.state[15].vx_mps == Approx(22.5));
  CHECK(t.state[15].px_m == Approx(156.25));
  // Stopped from t = 7 at 130 + 30^2 / (2 * 7.5) = 190 m, and gone from t = 9.
  CHECK(t.state[27].vx_mps == Approx(0.0).margin(1e-12));  // t = 7
  CHECK(t.state[27].px_m == Approx(190.0));
  CHECK(t.state[34].px_m == Approx(190.0));  // t = 8.75
  CHECK(t.on_road[35]);                      // t = 9.0, the end of step 35
  CHECK_FALSE(t.on_road[36]);                // left at the start of the step at 9 s (step 36)
  hw::Simulator sim(c, maker<KeepVelocity>());
  sim.run();
  const hw::RunMetrics m = sim.metrics();
  CHECK(m.vehicles_left == 1);
  CHECK(m.vehicles_pending == 0);
  CHECK(m.vehicles_on_road == 0);
  CHECK(m.vehicles_balance());
  REQUIRE(sim.trips().size() == 1);
  CHECK(sim.trips()[0].entry_time_s == 2.0);
  CHECK(sim.trips()[0].left_time_s == 9.0);
  CHECK_FALSE(sim.trips()[0].exited());
  // Stepped only part of the way, while it still waits to appear, it is pending.
  hw::Simulator e(c, maker<KeepVelocity>());
  for (int k = 0; k < 4; ++k) e.step();
  CHECK(e.metrics().vehicles_pending == 1);
  CHECK(e.metrics().vehicles_balance());
  CHECK(e.trips().empty());
}

TEST_CASE("schedule: a car cuts across over distance, and others can appear behind it",
          "[highway][schedule]") {
  // 20 m/s from x = 100 at y = 1; between x = 110 and 115 its lateral velocity ramps to
  // 2 m/s, holds to x = 135, ramps down by x = 140. Over distance the profile is read at the
  // predicted x one step ahead.
  hw::ScriptedVehicle cut{vehicle(1, 100.0, 1.0, 20.0), scripted_kind};
  cut.schedule.over = hw::ProfileAxis::distance;
  cut.schedule.points = {{110.0, {}, 0.0}, {115.0, {}, 2.0}, {135.0, {}, 2.0}, {140.0, {}, 0.0}};
  hw::SimulationConfig c = scripted({cut}, 3.0);
  c.road.width_m = 10.2;
  const Track t = track(c, 1);
  // vy follows the ramp: at x = 125 (t = 1.25, row 4) it is 2 m/s.
  CHECK(t.state[4].px_m == Approx(125.0));
  CHECK(t.state[4].vy_mps == Approx(2.0));
  // Past 140 it keeps its lane again, having moved across: vy 0 and y well above 1.
  CHECK(t.state[11].px_m == Approx(160.0));
  CHECK(t.state[11].vy_mps == Approx(0.0).margin(1e-12));
  CHECK(t.state[11].py_m > 3.0);
  CHECK(t.state[11].vx_mps == Approx(20.0));  // vx is not in the profile: kept
}

TEST_CASE("schedule: bad schedules are refused, naming the key", "[highway][schedule]") {
  using Catch::Contains;
  const std::string base = R"({"simulation": {"duration_s": 60}, "vehicles": [)";
  auto err = [&](const std::string& v) { return error_of(base + v + "]}"); };
  const std::string car = R"("id": 1, "x_m": 100, "y_m": 5, "vx_mps": 20)";
  CHECK(err("{" + car + R"(, "appear_s": 5, "leave_s": 30})").empty());
  CHECK_THAT(err("{" + car + R"(, "appear_s": -1})"),
             Contains("vehicles[0].appear_s = -1: allowed 0 .. 59.75 s (the start of the run's "
                      "last step"));
  CHECK(err("{" + car + R"(, "appear_s": 59.75})").empty());
  CHECK_THAT(err("{" + car + R"(, "appear_s": 59.8})"), Contains("vehicles[0].appear_s = 59.8"));
  CHECK_THAT(err("{" + car + R"(, "appear_s": 10, "leave_s": 10})"),
             Contains("vehicles[0].leave_s = 10: allowed a time after appear_s = 10 s"));
  CHECK_THAT(err("{" + car + R"(, "controller": "scripted"})"),
             Contains("vehicles[0].profile = (missing)"));
  CHECK_THAT(err("{" + car + R"(, "profile": {"points": [{"at": 0, "vx_mps": 5}]}})"),
             Contains("vehicles[0].controller = planner: allowed \"scripted\""));
  const std::string s = "{" + car + R"(, "controller": "scripted", "profile": )";
  CHECK(err(s + R"({"points": [{"at": 0, "vx_mps": 5}]}})").empty());
  CHECK_THAT(err(s + R"({"points": [{"at": 2, "vx_mps": 5}, {"at": 1, "vx_mps": 0}]}})"),
             Contains("vehicles[0].profile.points[1].at = 1: allowed more than the previous"));
  CHECK_THAT(err(s + R"({"points": [{"at": 2}]}})"),
             Contains("vehicles[0].profile.points[0] = {}: allowed a point that sets vx_mps"));
  CHECK_THAT(err(s + R"({"points": [{"at": -1, "vx_mps": 5}]}})"),
             Contains("vehicles[0].profile.points[0].at = -1"));
  CHECK(err(s + R"({"over": "distance", "points": [{"at": -1, "vx_mps": 5}]}})").empty());
  CHECK_THAT(err(s + R"({"points": [{"at": 0, "vx_mps": -5}]}})"),
             Contains("vehicles[0].profile.points[0].vx_mps = -5: allowed 0 .. 1000 m/s"));
  CHECK_THAT(
      err(s + R"({"over": "space", "points": [{"at": 0, "vx_mps": 5}]}})"),
      Contains("vehicles[0].profile.over = \"space\": allowed one of \"time\", \"distance\""));
  CHECK_THAT(err(s + R"({"points": [{"at": 0, "ax_mps2": 5}]}})"),
             Contains("unknown key vehicles[0].profile.points[0].ax_mps2"));
  CHECK_THAT(err(s + R"({"points": 3}})"), Contains("vehicles[0].profile.points = 3"));
  // Vehicles that appear later may start where another one is at t = 0.
  CHECK(err("{" + car + R"(}, {"id": 2, "x_m": 101, "y_m": 5, "vx_mps": 20, "appear_s": 5})")
            .empty());
  CHECK_THAT(err("{" + car + R"(}, {"id": 2, "x_m": 101, "y_m": 5, "vx_mps": 20})"),
             Contains("overlaps vehicles[0]"));
  // The effective configuration prints the schedule and reads back to itself.
  hw::HighwayConfig c = hw::parse_config_text(
      base + s + R"({"over": "distance", "points": [{"at": 3, "vy_mps": 1}]}, "leave_s": 20}]})",
      "t.json");
  hw::resolve(c, hw::planner_registry());
  const auto j = hw::to_json(c);
  CHECK(j["vehicles"][0]["profile"]["over"] == "distance");
  CHECK(j["vehicles"][0]["leave_s"] == 20.0);
  CHECK_FALSE(j["vehicles"][0].contains("appear_s"));  // the default is not printed
  hw::HighwayConfig back = hw::parse_config(j);
  hw::resolve(back, hw::planner_registry());
  CHECK(hw::to_json(back) == j);
  (void)constant;
}
