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
hw::HighwayConfig shipped(const std::string& name) {
  return resolved(
      hw::load_config_file(std::string(LFMCTS_SOURCE_DIR) + "/examples/scenarios/" + name));
}
hw::HighwayConfig on_ramp() {
  return shipped("on_ramp.json");
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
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
  const std::string routes = ls::routes_xml(c, {}, demand);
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
                    Catch::Contains("--lateral-resolution = 0: allowed 0 < m <= the road's "
                                    "narrowest width 10.2 m"));
  CHECK_THROWS_WITH(ls::validate_for_sumo(c, {.sumo_share = 1.5}),
                    Catch::Contains("--sumo-share = 1.5: allowed 0 .. 1"));
  c.simulation.vehicles.push_back({.vehicle = {.px_m = 100, .py_m = 5, .vx_mps = 20, .vy_mps = 0.5},
                                   .controller = hw::Controller::constant});
  CHECK_THROWS_WITH(ls::validate_for_sumo(c, {}),
                    Catch::Contains("vehicles[0].vy_mps = 0.5: allowed 0 for a constant vehicle"));
  // A profile with no band that every cross-section shares, wide enough for a vehicle.
  c = resolved(hw::HighwayConfig());
  c.simulation.road.profile = std::make_shared<const lfmcts::lanefree::RoadProfile>(
      std::vector<lfmcts::lanefree::RoadPoint>{{0.0, 0.0, 4.0}, {500.0, 3.0, 7.0}});
  CHECK_THROWS_WITH(ls::validate_for_sumo(c, {}),
                    Catch::Contains("road.profile: its narrowest boundaries (highest right 3 m, "
                                    "lowest left 4 m) leave no common band"));
  CHECK_THROWS_WITH(ls::validate_for_sumo(on_ramp(), {.taper_step_m = 0.1}),
                    Catch::Contains("--taper-step = 0.1: allowed 0.5 .. 100000 m"));
  // Every entrance's vehicles are of one SUMO type.
  c = on_ramp();
  c.simulation.entrances[0].demand.vehicle_length_m = 4.0;
  CHECK_THROWS_WITH(ls::validate_for_sumo(c, {}),
                    Catch::Contains("entrances[0].demand.vehicle_length_m = 4: allowed "
                                    "demand.vehicle_length_m = 3.5"));
  c = on_ramp();
  c.simulation.entrances[0].demand.insertion = hw::InsertionRule::gap;
  CHECK_THROWS_WITH(ls::validate_for_sumo(c, {}),
                    Catch::Contains("entrances[0].demand.insertion = \"gap\": allowed \"safe\""));
  // A ramp range that no lane of the network holds a vehicle in (it straddles the right lane
  // [-3.4, 0] and the core lane [0, 10.2], 1 m and 0.8 m of each).
  c = on_ramp();
  c.simulation.entrances[0].y_range_m = lfmcts::lanefree::LateralBounds{-1.0, 0.8};
  CHECK_THROWS_WITH(ls::demand_vehicles(c, {}),
                    Catch::Contains("entrances[0]: no lane of the generated network at x = 130 m "
                                    "has room for a vehicle within [-1, 0.8] m"));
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

TEST_CASE("a road profile becomes a chain of edges whose lanes lie within the road", "[sumo]") {
  // The on-ramp: [0, 120] 10.2 m, a 5 m taper to the 3.4 m acceleration area on the right
  // (right = -3.4 m from 125 to 300), its taper back to 0 from 300 to 380; L = 500, run-out 1000.
  const hw::HighwayConfig ramp = on_ramp();
  {
    // One step per taper (the default 100 m): the narrowest cross-section over each step, so
    // the widening [120, 125] adds no lane and the acceleration lane ends at the taper's start.
    const ls::SumoRoad r = ls::sumo_road(ramp, {});
    REQUIRE(r.chain);
    REQUIRE(r.pieces.size() == 3);
    CHECK(r.pieces[0].x0_m == 0.0);
    CHECK(r.pieces[0].x1_m == 125.0);
    CHECK(r.pieces[1].x1_m == 300.0);
    CHECK(r.pieces[2].x1_m == 1500.0);
    REQUIRE(r.pieces[1].lanes.size() == 2);
    CHECK(r.pieces[1].lanes[0].role == ls::LaneRole::right);
    CHECK(r.pieces[1].lanes[0].right_m == -3.4);
    CHECK(r.pieces[1].lanes[0].left_m == 0.0);
    CHECK(r.pieces[1].lanes[1].right_m == 0.0);
    CHECK(r.pieces[1].lanes[1].left_m == 10.2);
    CHECK(r.pieces[0].lanes.size() == 1);
    CHECK(r.pieces[2].lanes.size() == 1);
    CHECK(r.edge_id(1) == "highway_1");
    CHECK(r.piece_at(131.75) == 1);
  }
  {
    // 5 m steps: the taper [300, 380] is 16 steps, the acceleration lane in the first 15 as
    // wide as the road at the step's end (-3.4 + 3.4 (x - 300) / 80 to 0), none in the last.
    const ls::SumoRoad r = ls::sumo_road(ramp, {.taper_step_m = 5.0});
    REQUIRE(r.pieces.size() == 18);
    for (std::size_t j = 0; j < 15; ++j) {
      const ls::RoadPiece& p = r.pieces[2 + j];
      CHECK(p.x0_m == Approx(300.0 + 5.0 * static_cast<double>(j)));
      REQUIRE(p.lanes.size() == 2);
      CHECK(p.lanes[0].right_m == Approx(-3.4 + 3.4 * (5.0 * static_cast<double>(j) + 5.0) / 80.0));
    }
    CHECK(r.pieces[17].x0_m == Approx(375.0));
    CHECK(r.pieces[17].lanes.size() == 1);
  }
  // The narrowing closes from the left (10.2 to 6.8 m over [200, 250], open again over
  // [350, 400]): a core lane [0, 6.8] throughout and a left lane [6.8, 10.2] before and after.
  const ls::SumoRoad n = ls::sumo_road(shipped("narrowing.json"), {});
  REQUIRE(n.pieces.size() == 3);
  CHECK(n.pieces[0].x1_m == 200.0);
  CHECK(n.pieces[1].x1_m == 400.0);
  REQUIRE(n.pieces[0].lanes.size() == 2);
  CHECK(n.pieces[0].lanes[1].role == ls::LaneRole::left);
  CHECK(n.pieces[0].lanes[1].right_m == 6.8);
  CHECK(n.pieces[0].lanes[1].left_m == 10.2);
  CHECK(n.pieces[1].lanes.size() == 1);
  CHECK(n.pieces[1].lanes[0].left_m == 6.8);
  // The road of constant width stays one edge, "highway".
  const ls::SumoRoad flat = ls::sumo_road(resolved(hw::HighwayConfig()), {});
  CHECK_FALSE(flat.chain);
  CHECK(flat.pieces.size() == 1);
  CHECK(flat.edge_id(0) == "highway");
}

TEST_CASE("the chain's net joins lanes of one role and drops the rest", "[sumo]") {
  const std::string net = ls::net_xml(on_ramp(), {});
  CHECK(net.find("<lane id=\"highway_1_0\" index=\"0\" speed=\"35\" length=\"175\" "
                 "width=\"3.4\" shape=\"125,-1.7 300,-1.7\"/>") != std::string::npos);
  CHECK(net.find("<lane id=\"highway_1_1\" index=\"1\" speed=\"35\" length=\"175\" "
                 "width=\"10.2\" shape=\"125,5.1 300,5.1\"/>") != std::string::npos);
  // The main lane goes on; the acceleration lane ends at x = 300 (no connection from it).
  CHECK(net.find("<connection from=\"highway_0\" to=\"highway_1\" fromLane=\"0\" toLane=\"1\"") !=
        std::string::npos);
  CHECK(net.find("<connection from=\"highway_1\" to=\"highway_2\" fromLane=\"1\" toLane=\"0\"") !=
        std::string::npos);
  CHECK(count(net, "<connection ") == 2);
  CHECK(count(net, "<request ") == 2);  // one link through each join
  CHECK(net.find("<junction id=\"n1\" type=\"priority\" x=\"125\"") != std::string::npos);
}

TEST_CASE("each entrance departs on its edge and lane, with the highway's arrivals", "[sumo]") {
  hw::HighwayConfig c = on_ramp();
  c.simulation.duration_s = 60.0;
  const auto demand = ls::demand_vehicles(c, {});
  std::size_t main = 0, ramp = 0;
  for (std::size_t i = 0; i < demand.size(); ++i) {
    CHECK(demand[i].id == i);
    if (demand[i].entrance == 0) {
      ++main;
      CHECK(demand[i].piece == 0);
      CHECK(demand[i].lane == -1);  // the first edge has one lane
    } else {
      ++ramp;
      CHECK(demand[i].piece == 1);
      CHECK(demand[i].lane == 0);                  // the acceleration lane, [-3.4, 0]
      CHECK(std::isnan(demand[i].pos_lat_m));      // it is the whole range: random_free
      CHECK(demand[i].desired_speed_mps >= 25.0);  // the ramp's own demand
    }
  }
  // The highway draws the same arrivals from each entrance's stream.
  hw::Simulator sim(c.simulation, hw::planner_maker(hw::planner_registry(), c.planner));
  sim.run();
  CHECK(main == sim.metrics().entrances[0].arrivals);
  CHECK(ramp == sim.metrics().entrances[1].arrivals);
  CHECK(ramp == 20);  // 1200 veh/h, arrivals at 0, 3, ..., 57 s
  const std::string routes = ls::routes_xml(c, {}, demand);
  CHECK(routes.find("<route id=\"highway\" edges=\"highway_0 highway_1 highway_2\"/>") !=
        std::string::npos);
  CHECK(routes.find("<route id=\"entrance_ramp\" edges=\"highway_1 highway_2\"/>") !=
        std::string::npos);
  // A ramp vehicle's front at 130 + 1.75 - 125 on highway_1, at 20 m/s; it arrives where its
  // centre passes L = 500: 501.75 - 300 on the last edge.
  CHECK(routes.find("route=\"entrance_ramp\" depart=\"0.000\" departPos=\"6.75\" departLane=\"0\" "
                    "departPosLat=\"random_free\" departSpeed=\"20\" arrivalPos=\"201.75\"") !=
        std::string::npos);
  CHECK(routes.find("route=\"highway\" depart=\"0.000\" departPos=\"1.75\" "
                    "departPosLat=\"random_free\" departSpeed=\"25\" arrivalPos=\"201.75\"") !=
        std::string::npos);
  // The narrowing's entrance spans two lanes (room 5.2 m and 1.8 m for a 1.6 m vehicle): each
  // vehicle's lane is drawn in proportion, about 26 % in the left one.
  hw::HighwayConfig nar = shipped("narrowing.json");
  nar.simulation.duration_s = 300.0;
  const auto nd = ls::demand_vehicles(nar, {});
  std::size_t left = 0;
  for (const auto& v : nd) {
    REQUIRE((v.lane == 0 || v.lane == 1));
    left += v.lane == 1 ? 1 : 0;
  }
  REQUIRE(nd.size() == 450);
  CHECK(left > 90);  // 26 % of 450 is 117; 90 and 145 are 3 standard deviations off
  CHECK(left < 145);
}
