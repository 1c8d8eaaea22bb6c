// Beyond the straight road (issue 33): roads whose boundaries vary, entrances besides the main
// one, and the shipped scenarios (examples/scenarios/on_ramp.json, narrowing.json). Scenes
// built so that the planner must act: a narrowing ahead of a vehicle on the side that closes,
// ramp vehicles that must merge before the acceleration area ends. And bad geometry refused.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <string>
#include <vector>

#include "helpers.hpp"

using namespace hwtest;

namespace {

/// A shipped scenario with overrides ("key=value", as --set), resolved.
hw::HighwayConfig scenario(const std::string& name, const std::vector<std::string>& overrides) {
  nlohmann::ordered_json j =
      hw::load_config_json(std::string(LFMCTS_SOURCE_DIR) + "/examples/scenarios/" + name);
  for (const std::string& o : overrides) hw::apply_override(j, o);
  hw::HighwayConfig c = hw::parse_config(j);
  hw::resolve(c, hw::planner_registry());
  return c;
}

hw::Simulator::PlannerMaker planner_of(const hw::HighwayConfig& c) {
  return hw::planner_maker(hw::planner_registry(), c.planner);
}

const char* const narrowing_road = R"("road": {"length_m": 500, "profile": [
    {"x_m": 0, "right_m": 0, "left_m": 10.2}, {"x_m": 200, "right_m": 0, "left_m": 10.2},
    {"x_m": 250, "right_m": 0, "left_m": 6.8}, {"x_m": 350, "right_m": 0, "left_m": 6.8},
    {"x_m": 400, "right_m": 0, "left_m": 10.2}]})";

/// The narrowing with one vehicle at x = 120 on the side that closes (y = 9), 25 m/s, for
/// 17 s: it reaches the narrowest part after about 5 s and leaves the road at about 15 s.
hw::HighwayConfig lone_car_at_narrowing(const std::string& controller) {
  return resolved(std::string("{") + narrowing_road + R"(,
    "demand": {"flow_veh_per_h": 0}, "simulation": {"duration_s": 17},
    "planner": {"kind": "mcts-nudging", "iterations": 200},
    "vehicles": [{"id": 1, "x_m": 120, "y_m": 9, "vx_mps": 25, "desired_speed_mps": 25,
                  "controller": ")" +
                  controller + R"("}]})");
}

/// The highest y of vehicle 1's left side while it is alongside the narrowest part.
struct LeftSide final : hw::StepObserver {
  double highest_m = -1e9;
  void on_step(const hw::StepView&) override {}
  void on_moved(const hw::StepView& view) override {
    for (std::size_t i = 0; i < view.agents->size(); ++i) {
      const lf::Vehicle& v = (*view.agents)[i].vehicle;
      if (v.id == 1 && v.px_m >= 252.0 && v.px_m <= 348.0)
        highest_m = std::max(highest_m, v.py_m + 0.5 * v.width_m);
    }
  }
};

}  // namespace

TEST_CASE("scenarios: a vehicle heading into a narrowing moves across in time",
          "[highway][scenarios]") {
  // Kept on its line, the car runs into the closing side: the scene requires a move.
  {
    const hw::HighwayConfig c = lone_car_at_narrowing("constant");
    hw::Simulator sim(c.simulation, {});
    sim.run();
    CHECK(sim.metrics().boundary_events >= 1);
  }
  const hw::HighwayConfig c = lone_car_at_narrowing("planner");
  hw::Simulator sim(c.simulation, planner_of(c));
  LeftSide left;
  sim.add_observer(&left);
  sim.run();
  const hw::RunMetrics m = sim.metrics();
  CHECK(m.boundary_events == 0);  // never clamped back onto the road
  CHECK(left.highest_m <= 6.8);   // within the 6.8 m all along the narrow part
  CHECK(left.highest_m > 0.0);    // (it was measured)
  CHECK(m.vehicles_exited == 1);
}

TEST_CASE("scenarios: a stopped vehicle in the narrowing is passed without a collision",
          "[highway][scenarios]") {
  // A car stopped at x = 300 in the middle of the 6.8 m part (y = 3.4); a planner-driven car
  // comes from x = 100 at 25 m/s behind it: there is room on either side (2.6 m).
  const hw::HighwayConfig c = resolved(std::string("{") + narrowing_road + R"(,
    "demand": {"flow_veh_per_h": 0}, "simulation": {"duration_s": 18},
    "planner": {"kind": "mcts-nudging", "iterations": 200},
    "vehicles": [{"id": 1, "x_m": 100, "y_m": 3.4, "vx_mps": 25, "desired_speed_mps": 25},
                 {"id": 2, "x_m": 300, "y_m": 3.4, "vx_mps": 0, "controller": "constant"}]})");
  hw::Simulator sim(c.simulation, planner_of(c));
  sim.run();
  const hw::RunMetrics m = sim.metrics();
  CHECK(m.collisions == 0);
  CHECK(m.boundary_events == 0);
  CHECK(m.vehicles_exited == 1);  // it got past; the stopped car stays
}

TEST_CASE("scenarios: ramp vehicles merge before the acceleration area ends",
          "[highway][scenarios]") {
  // The shipped on-ramp for 40 s at 100 iterations, main demand 3000 veh/h.
  const hw::HighwayConfig c =
      scenario("on_ramp.json", {"simulation.duration_s=40", "planner.kind=mcts-nudging",
                                "planner.iterations=100", "demand.flow_veh_per_h=3000"});
  REQUIRE(c.simulation.entrances.size() == 1);
  hw::Simulator sim(c.simulation, planner_of(c));
  sim.run();
  const hw::RunMetrics m = sim.metrics();
  REQUIRE(m.entrances.size() == 2);
  const hw::EntranceMetrics& ramp = m.entrances[1];
  CHECK(ramp.name == "ramp");
  CHECK(ramp.vehicles_entered >= 10);  // 1200 veh/h over 40 s: 14 arrivals
  CHECK(ramp.not_merged == 0);
  // Every ramp vehicle whose front got past x = 380 merged before.
  std::uint64_t past = 0;
  for (const hw::Trip& t : sim.trips())
    if (t.entrance == 1) {
      CHECK(t.merge != hw::MergeState::not_merged);
      bool beyond = t.exited();
      for (std::size_t i = 0; i < sim.agents().size(); ++i)
        if (sim.agents()[i].vehicle.id == t.id && sim.agents()[i].vehicle.px_m + 1.75 >= 380.0)
          beyond = true;
      past += beyond ? 1 : 0;
      if (beyond) CHECK(t.merge == hw::MergeState::merged);
    }
  CHECK(past >= 5);
  CHECK(ramp.merged >= past);
  CHECK(ramp.vehicles_exited >= 3);
  CHECK(m.collisions == 0);
  // The totals hold both entrances.
  CHECK(m.vehicles_entered == m.entrances[0].vehicles_entered + ramp.vehicles_entered);
  CHECK(m.arrivals == m.entrances[0].arrivals + ramp.arrivals);
  CHECK(m.vehicles_balance());
  // The safety split by entrance: without scripted vehicles, the entrances add up to the totals.
  REQUIRE(m.safety.by_entrance.size() == 2);
  const hw::EntranceSafety& by_main = m.safety.by_entrance[0];
  const hw::EntranceSafety& by_ramp = m.safety.by_entrance[1];
  CHECK(by_main.all.gap_collisions + by_ramp.all.gap_collisions == m.safety.gap_collisions);
  CHECK(by_main.all.ttc_events + by_ramp.all.ttc_events == m.safety.ttc_events);
  CHECK(by_main.all.gaps.count() + by_ramp.all.gaps.count() == m.safety.gaps.count());
  CHECK(by_ramp.all.gaps.count() > 0);
  CHECK(std::min(by_main.all.min_gap_m, by_ramp.all.min_gap_m) == m.safety.min_gap_m);
  for (const hw::EntranceSafety* es : {&by_main, &by_ramp})
    CHECK(es->zones[0].gaps.count() + es->zones[1].gaps.count() == es->all.gaps.count());
  // summary.json: entrances.<name>.safety, with its zones.
  const nlohmann::ordered_json j = hw::entrances_json(m);
  CHECK(j["ramp"]["safety"]["gap_samples"] == by_ramp.all.gaps.count());
  CHECK(j["ramp"]["safety"]["zones"]["entrance"]["gap_samples"] == by_ramp.zones[0].gaps.count());
  CHECK(j["main"]["safety"]["zones"]["road"]["tet_s"] == by_main.zones[1].tet_s);
}

TEST_CASE("scenarios: ramp vehicles that keep their line do not merge", "[highway][scenarios]") {
  // The measure can fail: vehicles that keep their velocity stay in the acceleration area
  // and are pushed along the taper (boundary events), not merged.
  hw::HighwayConfig c =
      scenario("on_ramp.json", {"simulation.duration_s=30", "demand.flow_veh_per_h=0"});
  hw::Simulator sim(c.simulation, maker<KeepVelocity>());
  sim.run();
  const hw::RunMetrics m = sim.metrics();
  const hw::EntranceMetrics& ramp = m.entrances[1];
  CHECK(ramp.vehicles_entered >= 5);
  CHECK(ramp.merged == 0);
  CHECK(ramp.not_merged >= 4);  // those whose front passed x = 380 within the 30 s
  CHECK(m.boundary_events >= ramp.not_merged);
}

TEST_CASE("scenarios: the safe entrance keeps the secure gap to traffic behind a ramp",
          "[highway][scenarios]") {
  // The acceleration area begins at x = 100 here; a car at 30 m/s at x = 115 in the middle of
  // the ramp's cross-section is 11.5 m behind a newcomer at x = 130, well short of the secure
  // gap s(30, 20) = 0.5 * 30 + (30^2 - 20^2) / (2 * 5) = 65 m: no ramp position is safe, so
  // the arrival waits.
  const std::string earlier_area =
      R"(road.profile=[{"x_m": 0, "right_m": 0, "left_m": 10.2},
      {"x_m": 95, "right_m": 0, "left_m": 10.2}, {"x_m": 100, "right_m": -3.4, "left_m": 10.2},
      {"x_m": 300, "right_m": -3.4, "left_m": 10.2}, {"x_m": 380, "right_m": 0, "left_m": 10.2}])";
  hw::HighwayConfig c = scenario(
      "on_ramp.json", {"simulation.duration_s=2", "demand.flow_veh_per_h=0", earlier_area});
  c.simulation.vehicles.push_back(
      {vehicle(1, 115.0, -1.7, 30.0), hw::Controller::constant, hw::Schedule{}});
  hw::Simulator sim(c.simulation, maker<KeepVelocity>());
  sim.step();
  CHECK(sim.metrics().entrances[1].arrivals == 1);
  CHECK(sim.metrics().entrances[1].vehicles_entered == 0);
  CHECK(sim.metrics().entrances[1].insertion_backlog == 1);
  // Without it, the ramp vehicle enters at once, within the ramp's cross-section.
  hw::HighwayConfig free_ramp = scenario(
      "on_ramp.json", {"simulation.duration_s=2", "demand.flow_veh_per_h=0", earlier_area});
  hw::Simulator open(free_ramp.simulation, maker<KeepVelocity>());
  open.step();
  REQUIRE(open.metrics().entrances[1].vehicles_entered == 1);
  const lf::Vehicle& v = open.agents()[0].vehicle;
  CHECK(v.px_m == Approx(130.0 + 20.0 * 0.25));
  CHECK(v.py_m >= -3.4 + 0.8);
  CHECK(v.py_m <= 0.0 - 0.8);
}

TEST_CASE("scenarios: a profile that is the constant road runs as the constant road",
          "[highway][scenarios]") {
  // The road's field off (it is the only part of the MDP that a profile adds), the paper's
  // road as a two-point profile gives the same run, vehicle for vehicle, as road.width_m.
  const std::string common = R"("demand": {"flow_veh_per_h": 9400},
    "simulation": {"duration_s": 8, "seed": 3}, "reward": {"boundary_lookahead_s": 0},
    "planner": {"kind": "mcts-nudging", "iterations": 40})";
  const hw::HighwayConfig a = resolved("{" + common + R"(, "road": {"width_m": 10.2}})");
  const hw::HighwayConfig b = resolved("{" + common + R"(, "road": {"profile": [
      {"x_m": 0, "right_m": 0, "left_m": 10.2}, {"x_m": 500, "right_m": 0, "left_m": 10.2}]}})");
  hw::Simulator sa(a.simulation, planner_of(a));
  hw::Simulator sb(b.simulation, planner_of(b));
  while (!sa.done()) {
    sa.step();
    sb.step();
    REQUIRE(sa.agents().size() == sb.agents().size());
    for (std::size_t i = 0; i < sa.agents().size(); ++i)
      REQUIRE(sa.agents()[i].vehicle == sb.agents()[i].vehicle);
  }
  CHECK(sa.metrics().vehicles_entered > 10);
}

TEST_CASE("scenarios: the paper's road, with its one entrance, has no split by entrance",
          "[highway][scenarios]") {
  const hw::HighwayConfig c = resolved(R"({"demand": {"flow_veh_per_h": 5400},
    "simulation": {"duration_s": 5}, "planner": {"kind": "mcts-nudging", "iterations": 10}})");
  hw::Simulator sim(c.simulation, planner_of(c));
  sim.run();
  const hw::RunMetrics m = sim.metrics();
  CHECK(m.vehicles_entered > 0);
  CHECK(m.safety.by_entrance.empty());
  const nlohmann::ordered_json j = hw::entrances_json(m);
  REQUIRE(j.contains("main"));
  CHECK_FALSE(j["main"].contains("safety"));  // summary.json as before entrances[] existed
}

TEST_CASE("scenarios: the entrance zones follow every entrance", "[highway][scenarios]") {
  hw::SafetyMonitor monitor(hw::MetricsConfig{}, 50.0, 0.25);
  monitor.set_entrance_zones({0.0, 130.0});
  CHECK(monitor.in_entrance_zone(0.0));
  CHECK(monitor.in_entrance_zone(49.9));
  CHECK_FALSE(monitor.in_entrance_zone(50.0));
  CHECK_FALSE(monitor.in_entrance_zone(129.9));
  CHECK(monitor.in_entrance_zone(130.0));
  CHECK(monitor.in_entrance_zone(179.9));
  CHECK_FALSE(monitor.in_entrance_zone(180.0));
}

TEST_CASE("scenarios: the configuration reads and writes a profile and entrances",
          "[highway][scenarios][config]") {
  const hw::HighwayConfig c = scenario("on_ramp.json", {});
  REQUIRE(c.simulation.road.profile);
  CHECK(c.simulation.road.profile->points().size() == 5);
  REQUIRE(c.simulation.entrances.size() == 1);
  const hw::EntranceConfig& e = c.simulation.entrances[0];
  CHECK(e.name == "ramp");
  CHECK(e.x_m == 130.0);
  REQUIRE(e.y_range_m);
  CHECK(e.y_range_m->lo_m == -3.4);
  CHECK(e.merge_by_m == 380.0);
  CHECK(e.demand.flow_veh_per_h == 1200.0);
  CHECK(e.demand.departure_speed_mps == 20.0);
  CHECK(e.demand.longitudinal_gap_m == hw::DemandConfig{}.longitudinal_gap_m);  // default
  // The printed configuration reads back to itself; no road.width_m beside the profile.
  const nlohmann::ordered_json printed = hw::to_json(c);
  CHECK_FALSE(printed["road"].contains("width_m"));
  hw::HighwayConfig again = hw::parse_config(printed);
  hw::resolve(again, hw::planner_registry());
  CHECK(hw::to_json(again) == printed);
  // The paper's configuration prints no profile and no entrances.
  const nlohmann::ordered_json plain = hw::to_json(resolved("{}"));
  CHECK(plain["road"]["width_m"] == 10.2);
  CHECK_FALSE(plain["road"].contains("profile"));
  CHECK_FALSE(plain.contains("entrances"));
}

TEST_CASE("scenarios: bad geometry and bad entrances are refused, naming the key",
          "[highway][scenarios][config]") {
  const std::string two = R"({"x_m": 0, "right_m": 0, "left_m": 10.2}, )";
  struct Case {
    std::string config;
    std::string expected;
  };
  const Case cases[] = {
      {R"({"road": {"width_m": 10.2, "profile": [)" + two +
           R"({"x_m": 500, "right_m": 0, "left_m": 10.2}]}})",
       "road.width_m = 10.2: allowed no width with road.profile"},
      {R"({"road": {"profile": [)" + two + R"({"x_m": 300, "right_m": 5, "left_m": 4}]}})",
       "road.profile[1].left_m = 4: allowed more than right_m = 5 m (the boundaries must not "
       "cross)"},
      {R"({"road": {"profile": [)" + two + R"({"x_m": 300, "right_m": 0, "left_m": 1.2}]}})",
       "road.profile = (narrowest 1.2 m): allowed >= demand.vehicle_width_m = 1.6 m everywhere"},
      {R"({"road": {"profile": [)" + two + R"({"x_m": 0, "right_m": 0, "left_m": 8}]}})",
       "road.profile[1].x_m = 0: allowed more than the previous point's 0 m"},
      {R"({"road": {"profile": [{"x_m": 0, "right_m": 0, "left_m": 10.2}]}})",
       "road.profile = (1 points): allowed 2 .. 1000 points"},
      {R"({"road": {"profile": [{"x_m": 0, "right_m": 0}]}})",
       "road.profile[0].left_m = (missing)"},
      {R"({"road": {"profile": 3}})", "road.profile = 3: allowed an array of points"},
      {R"({"entrances": [{"name": "ramp", "x_m": 130, "y_range_m": [-3.4, 0],
           "demand": {"flow_veh_per_h": 600}}]})",
       "entrances[0].y_range_m = [-3.4, 0]: allowed a range within the road at x_m = 130 m: "
       "[0, 10.2]"},
      {R"({"entrances": [{"name": "ramp", "x_m": 600, "demand": {"flow_veh_per_h": 600}}]})",
       "entrances[0].x_m = 600: allowed 0 <= x_m < road.length_m = 500 m"},
      {R"({"entrances": [{"name": "main", "x_m": 100, "demand": {"flow_veh_per_h": 600}}]})",
       "entrances[0].name = \"main\": allowed 1 .. 32 characters"},
      {R"({"entrances": [{"name": "a", "x_m": 100, "demand": {"flow_veh_per_h": 60}},
                         {"name": "a", "x_m": 200, "demand": {"flow_veh_per_h": 60}}]})",
       "entrances[1].name = \"a\": allowed a name no other entrance has"},
      {R"({"entrances": [{"name": "ramp", "x_m": 100, "merge_by_m": 50,
           "demand": {"flow_veh_per_h": 60}}]})",
       "entrances[0].merge_by_m = 50: allowed x_m = 100 < merge_by_m <= road.length_m = 500 m"},
      {R"({"entrances": [{"name": "ramp", "x_m": 100}]})",
       "entrances[0].demand.flow_veh_per_h = (missing)"},
      {R"({"entrances": [{"name": "ramp", "x_m": 100, "demand": {"flow_veh_per_h": -1}}]})",
       "entrances[0].demand.flow_veh_per_h = -1: allowed a finite number >= 0 veh/h"},
      {R"({"entrances": [{"name": "ramp", "x_m": 100, "demand": {"flow": 1}}]})",
       "entrances[0].demand.flow_veh_per_h = (missing)"},
      {R"({"entrances": [{"name": "ramp", "x_m": 100, "demand": {"flow_veh_per_h": 1,
           "desired_speed_range_mps": 3}}]})",
       "entrances[0].demand.desired_speed_range_mps = 3: allowed [lo, hi]"},
      {R"({"entrances": [{"name": "ramp", "x_m": 100, "door": 1}]})",
       "unknown key entrances[0].door"},
      {R"({"entrances": {}})", "entrances = {}: allowed an array of entrance objects"},
  };
  for (const Case& k : cases) {
    INFO(k.config);
    const std::string error = error_of(k.config);
    CHECK(error.find(k.expected) != std::string::npos);
    CHECK(error.find('\n') == std::string::npos);
    INFO(error);
  }
}
