// The generated SUMO scenario (text only, no SUMO needed): the highway's demand, the road's
// geometry, and what SUMO cannot run.
#include <catch2/catch.hpp>
#include <lfmcts/highway/highway.hpp>
#include <lfmcts/sumo/scenario.hpp>
#include <string>

namespace hw = lfmcts::highway;
namespace ls = lfmcts::sumo;

namespace {
hw::HighwayConfig resolved(hw::HighwayConfig c) {
  hw::resolve(c, hw::planner_registry());
  return c;
}
}  // namespace

TEST_CASE("the generated demand departs in the highway's insertion steps", "[sumo]") {
  hw::HighwayConfig c;
  c.simulation.duration_s = 4.0;  // arrivals at 0, 0.383, ... <= 3.75 s: 10, as in the highway
  c = resolved(c);
  const auto demand = ls::demand_vehicles(c, {});
  REQUIRE(demand.size() == 10);
  // Equally spaced at 9400 veh/h (0.383 s): arrival i joins the queue at step ceil(i*0.383/T).
  for (std::size_t i = 0; i < demand.size(); ++i) {
    const double arrival = static_cast<double>(i) * 3600.0 / 9400.0;
    CHECK(demand[i].id == i);
    CHECK(static_cast<double>(demand[i].depart_step) * 0.25 >= arrival - 1e-9);
    CHECK(static_cast<double>(demand[i].depart_step) * 0.25 < arrival + 0.25);
    CHECK(demand[i].desired_speed_mps >= 25.0);
    CHECK(demand[i].desired_speed_mps < 35.0);
    CHECK_FALSE(demand[i].sumo_driven);
  }
  // The same run of the highway inserts the same number of vehicles.
  hw::Simulator sim(c.simulation, hw::planner_maker(hw::planner_registry(), c.planner));
  sim.run();
  CHECK(sim.metrics().vehicles_entered == demand.size());
}

TEST_CASE("generated ids start above the scripted ones, a share is SUMO-driven", "[sumo]") {
  hw::HighwayConfig c;
  c.simulation.duration_s = 60.0;
  c.simulation.vehicles.push_back({.vehicle = {.px_m = 100, .py_m = 5, .vx_mps = 20, .id = 41},
                                   .controller = hw::Controller::constant});
  c = resolved(c);
  const auto demand = ls::demand_vehicles(c, {.sumo_share = 0.5});
  REQUIRE(demand.size() > 100);
  CHECK(demand.front().id == 42);
  std::size_t sumo = 0;
  for (const auto& v : demand) sumo += v.sumo_driven ? 1 : 0;
  CHECK(sumo > demand.size() / 4);
  CHECK(sumo < demand.size() * 3 / 4);
  const std::string routes = ls::routes_xml(c, demand);
  CHECK(routes.find("<vehicle id=\"42\" type=\"") != std::string::npos);
  CHECK(routes.find("type=\"sumo\"") != std::string::npos);
  CHECK(routes.find("departPos=\"1.75\" departPosLat=\"random_free\" departSpeed=\"25\" "
                    "arrivalPos=\"501.75\"") != std::string::npos);
}

TEST_CASE("the net is one lane W wide centred on y = W/2, L + run-out long", "[sumo]") {
  hw::HighwayConfig c = resolved(hw::HighwayConfig());
  const std::string net = ls::net_xml(c, {.runout_m = 1000.0});
  CHECK(net.find("<lane id=\"highway_0\" index=\"0\" speed=\"35\" length=\"1500\" "
                 "width=\"10.2\" shape=\"0.00,5.1 1500,5.1\"/>") != std::string::npos);
  const std::string cfg = ls::sumocfg_xml(c, {.lateral_resolution_m = 0.8, .ballistic = true});
  CHECK(cfg.find("<step-length value=\"0.25\"/>") != std::string::npos);
  CHECK(cfg.find("<lateral-resolution value=\"0.8\"/>") != std::string::npos);
  CHECK(cfg.find("<step-method.ballistic value=\"true\"/>") != std::string::npos);
  CHECK(cfg.find("<collision.action value=\"warn\"/>") != std::string::npos);
}

TEST_CASE("what SUMO cannot run is bad input naming the key", "[sumo]") {
  hw::HighwayConfig c = resolved(hw::HighwayConfig());
  c.simulation.time_step_s = 0.0005;
  CHECK_THROWS_WITH(ls::validate_for_sumo(c, {}),
                    Catch::Contains("simulation.time_step_s = 0.0005: allowed a multiple of "
                                    "0.001 s"));
  c = resolved(hw::HighwayConfig());
  CHECK_THROWS_WITH(ls::validate_for_sumo(c, {.lateral_resolution_m = 0.0}),
                    Catch::Contains("--lateral-resolution = 0: allowed 0 < m <= road.width_m"));
  CHECK_THROWS_WITH(ls::validate_for_sumo(c, {.sumo_share = 1.5}),
                    Catch::Contains("--sumo-share = 1.5: allowed 0 .. 1"));
  c.simulation.vehicles.push_back({.vehicle = {.px_m = 100, .py_m = 5, .vx_mps = 20, .vy_mps = 0.5},
                                   .controller = hw::Controller::constant});
  CHECK_THROWS_WITH(ls::validate_for_sumo(c, {}),
                    Catch::Contains("vehicles[0].vy_mps = 0.5: allowed 0 for a constant vehicle"));
  c = resolved(hw::HighwayConfig());
  c.simulation.road.profile = std::make_shared<const lfmcts::lanefree::RoadProfile>(
      std::vector<lfmcts::lanefree::RoadPoint>{{0.0, 0.0, 10.2}, {500.0, 0.0, 8.0}});
  CHECK_THROWS_WITH(ls::validate_for_sumo(c, {}),
                    Catch::Contains("road.profile: allowed none in sumo_bridge"));
  c = resolved(hw::HighwayConfig());
  c.simulation.entrances.push_back({.name = "ramp", .x_m = 100.0});
  CHECK_THROWS_WITH(ls::validate_for_sumo(c, {}),
                    Catch::Contains("entrances: allowed none in sumo_bridge"));
}

TEST_CASE("the control filter: all, none, type:, prefix:", "[sumo]") {
  CHECK(ls::ControlFilter::parse("all").matches("x", "t"));
  CHECK_FALSE(ls::ControlFilter::parse("none").matches("x", "t"));
  CHECK(ls::ControlFilter::parse("type:lfmcts").matches("7", "lfmcts"));
  CHECK_FALSE(ls::ControlFilter::parse("type:lfmcts").matches("7", "sumo"));
  CHECK(ls::ControlFilter::parse("prefix:av_").matches("av_3", "passenger"));
  CHECK_FALSE(ls::ControlFilter::parse("prefix:av_").matches("hv_3", "passenger"));
  CHECK(ls::ControlFilter::parse("prefix:av_").str() == "prefix:av_");
  CHECK_THROWS_WITH(ls::ControlFilter::parse("type:"),
                    "--control = \"type:\": allowed all, none, type:VTYPE_ID or "
                    "prefix:VEHICLE_ID_PREFIX");
}
