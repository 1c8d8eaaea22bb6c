#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "helpers.hpp"

using namespace hwtest;
using hw::Interval;

TEST_CASE("insertion: free intervals remove open blocked intervals", "[highway][insertion]") {
  std::vector<Interval> out;
  out.reserve(8);
  std::vector<Interval> none;
  hw::free_intervals(0.8, 9.4, none, out);
  REQUIRE(out.size() == 1);
  CHECK(out[0].lo == 0.8);
  CHECK(out[0].hi == 9.4);

  std::vector<Interval> blocked{{5.0, 7.0}, {0.0, 2.0}, {6.0, 8.0}};
  hw::free_intervals(0.8, 9.4, blocked, out);
  REQUIRE(out.size() == 2);
  CHECK(out[0].lo == 2.0);
  CHECK(out[0].hi == 5.0);
  CHECK(out[1].lo == 8.0);
  CHECK(out[1].hi == 9.4);

  // Touching open intervals leave their common end point free; covering everything leaves none.
  std::vector<Interval> touching{{0.0, 3.0}, {3.0, 10.0}};
  hw::free_intervals(0.8, 9.4, touching, out);
  REQUIRE(out.size() == 1);
  CHECK(out[0].lo == 3.0);
  CHECK(out[0].hi == 3.0);
  std::vector<Interval> all{{0.0, 10.0}};
  hw::free_intervals(0.8, 9.4, all, out);
  CHECK(out.empty());
  hw::free_intervals(5.0, 4.0, none, out);  // road narrower than the vehicle
  CHECK(out.empty());
}

TEST_CASE("insertion: positions are uniform over the free set", "[highway][insertion]") {
  const std::vector<Interval> free{{1.0, 2.0}, {5.0, 8.0}};
  lfmcts::DefaultRng rng(7);
  int in_first = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const auto y = hw::pick_position(std::span<const Interval>(free), rng);
    REQUIRE(y);
    const bool first = *y >= 1.0 && *y <= 2.0;
    REQUIRE((first || (*y >= 5.0 && *y <= 8.0)));
    in_first += first;
  }
  CHECK(std::abs(in_first / double(n) - 0.25) < 0.02);  // length 1 of 4
  const std::vector<Interval> point{{3.0, 3.0}};
  CHECK(hw::pick_position(std::span<const Interval>(point), rng) == 3.0);
  CHECK_FALSE(hw::pick_position(std::span<const Interval>(), rng));
}

TEST_CASE("insertion: equally spaced and Poisson arrival counts", "[highway][insertion]") {
  hw::DemandConfig d;
  d.flow_veh_per_h = 3600.0;  // one per second, the first at t = 0
  hw::ArrivalSchedule equal(d, 1);
  CHECK(equal.arrivals_until(-1.0) == 0);
  CHECK(equal.arrivals_until(0.0) == 1);
  CHECK(equal.arrivals_until(0.99) == 1);
  CHECK(equal.arrivals_until(1.0) == 2);
  CHECK(equal.arrivals_until(3599.75) == 3600);
  d.flow_veh_per_h = 0.0;
  hw::ArrivalSchedule zero(d, 1);
  CHECK(zero.arrivals_until(1e6) == 0);
  d.flow_veh_per_h = 9400.0;
  d.arrival = hw::ArrivalProcess::poisson;
  hw::ArrivalSchedule poisson(d, 3);
  const auto n = poisson.arrivals_until(3600.0);
  CHECK(std::abs(static_cast<double>(n) - 9400.0) < 4.0 * std::sqrt(9400.0));
}

namespace {
/// Checks after every step that no two vehicles overlap and that inserted ones sit on the road.
hw::RunMetrics run_and_check_no_overlap(hw::SimulationConfig c) {
  hw::Simulator sim(c, maker<KeepVelocity>());
  while (!sim.done()) {
    sim.step();
    const auto& agents = sim.agents();
    for (std::size_t i = 0; i < agents.size(); ++i) {
      REQUIRE_FALSE(lf::leaves_road(agents[i].vehicle, c.road));
      for (std::size_t j = i + 1; j < agents.size() && j < i + 40; ++j)
        REQUIRE_FALSE(lf::vehicles_overlap(agents[i].vehicle, agents[j].vehicle));
    }
  }
  return sim.metrics();
}
}  // namespace

TEST_CASE("insertion: achieved flow matches the demand, nothing inserted overlapping",
          "[highway][insertion]") {
  for (double flow : {5400.0, 9400.0, 12000.0}) {
    hw::SimulationConfig c;
    c.duration_s = 3600.0;
    c.demand.flow_veh_per_h = flow;
    // All at the departure speed, so the road ahead of the entrance clears at a steady rate.
    c.demand.desired_speed_min_mps = c.demand.desired_speed_max_mps = 25.0;
    const hw::RunMetrics m = run_and_check_no_overlap(c);
    INFO("flow " << flow << " entered " << m.vehicles_entered);
    // Within 1 vehicle of flow * duration (arrivals at t = 0, h, 2h, ... < 3600 s).
    CHECK(std::abs(static_cast<double>(m.vehicles_entered) - flow) <= 1.0);
    CHECK(m.max_insertion_backlog <= 1);
    CHECK(m.collisions == 0);
    CHECK(m.vehicles_exited + m.vehicles_on_road == m.vehicles_entered);
  }
}

TEST_CASE("insertion: a blocked entrance builds a backlog, reported", "[highway][insertion]") {
  hw::SimulationConfig c;
  c.duration_s = 10.0;
  c.demand.flow_veh_per_h = 3600.0;
  // A standing vehicle as wide as the road blocks every lateral position at x = 0.
  hw::ScriptedVehicle wall{vehicle(1, 2.0, 5.1, 0.0), hw::Controller::constant};
  wall.vehicle.width_m = 10.2;
  c.vehicles = {wall};
  hw::Simulator sim(c, maker<KeepVelocity>());
  sim.run();
  const hw::RunMetrics m = sim.metrics();
  CHECK(m.vehicles_entered == 0);
  CHECK(m.arrivals == 10);
  CHECK(m.insertion_backlog == 10);
  CHECK(m.max_insertion_backlog == 10);
}

TEST_CASE("insertion: the entry gap is respected", "[highway][insertion]") {
  hw::SimulationConfig c;
  c.duration_s = 0.25;  // one step: one insertion at t = 0
  c.demand.flow_veh_per_h = 3600.0;
  c.demand.lateral_gap_m = 0.5;
  // A vehicle near the entrance in the middle: the new one must keep 0.5 m beside it.
  c.vehicles = {{vehicle(1, 3.0, 5.1, 25.0), hw::Controller::constant}};
  for (std::uint64_t seed = 1; seed <= 30; ++seed) {
    c.seed = seed;
    hw::Simulator sim(c, maker<KeepVelocity>());
    sim.step();
    const auto& agents = sim.agents();
    REQUIRE(agents.size() == 2);
    const lf::Vehicle& inserted = agents[1].vehicle;
    CHECK(inserted.id == 2);  // ids above every scripted one
    CHECK(std::abs(inserted.py_m - 5.1) >= 1.6 + 0.5 - 1e-12);
    CHECK(inserted.desired_speed_mps >= 25.0);
    CHECK(inserted.desired_speed_mps < 35.0);
  }
}
