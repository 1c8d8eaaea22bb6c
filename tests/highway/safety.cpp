// Surrogate safety measures and crash handling (metrics.hpp), on hand-built scenes whose
// numbers are computed by hand in the comments.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <memory>
#include <vector>

#include "helpers.hpp"

using namespace hwtest;

namespace {

const hw::Trip& trip_of(const hw::Simulator& sim, std::uint32_t id) {
  for (const hw::Trip& t : sim.trips())
    if (t.id == id) return t;
  FAIL("no trip for vehicle " << id);
  return sim.trips()[0];
}
}  // namespace

TEST_CASE("safety: two vehicles 1 m apart at equal speed are a gap collision, not a collision",
          "[highway][safety]") {
  // Bumper gap (104.5 - 100) - 3.5 = 1 m < 2.5 m, same lane, both 25 m/s for 2 s.
  hw::Simulator sim(
      scripted({{vehicle(1, 100.0, 5.0, 25.0), constant}, {vehicle(2, 104.5, 5.0, 25.0), constant}},
               2.0),
      {});
  sim.run();
  const hw::RunMetrics m = sim.metrics();
  CHECK(m.collisions == 0);
  CHECK(m.safety.collision_pair_steps == 0);
  CHECK(m.safety.gap_collisions == 1);
  CHECK(m.safety.ttc_events == 0);
  CHECK(m.safety.min_ttc_s == inf);  // nobody closes in
  CHECK(m.safety.tet_s == 0.0);
  CHECK(m.safety.min_gap_m == Approx(1.0));
  // One gap sample per measured state (t = 0 and after each of 8 steps), all 1 m.
  CHECK(m.safety.gaps.count() == 9);
  CHECK(m.safety.gaps.quantile_m(0.01) == Approx(1.0).margin(0.01));
  CHECK(trip_of(sim, 1).gap_collisions == 1);
  CHECK(trip_of(sim, 2).gap_collisions == 1);
  CHECK(trip_of(sim, 1).min_gap_m == Approx(1.0));
}

TEST_CASE("safety: the threshold is the configured gap", "[highway][safety]") {
  hw::SimulationConfig c = scripted(
      {{vehicle(1, 100.0, 5.0, 25.0), constant}, {vehicle(2, 104.5, 5.0, 25.0), constant}}, 2.0);
  c.metrics.collision_gap_m = 0.5;  // 1 m is no longer below it
  hw::Simulator sim(c, {});
  sim.run();
  CHECK(sim.metrics().safety.gap_collisions == 0);
  CHECK(sim.metrics().safety.min_gap_m == Approx(1.0));
}

TEST_CASE("safety: a follower 5 m/s faster at a 5 m gap has TTC 1 s, one event",
          "[highway][safety][ttc]") {
  // Follower 1 at x 100, 30 m/s; leader 2 at 108.5, 25 m/s: gap 8.5 - 3.5 = 5 m, TTC 5 / 5 = 1 s.
  hw::Simulator sim(
      scripted({{vehicle(1, 100.0, 5.0, 30.0), constant}, {vehicle(2, 108.5, 5.0, 25.0), constant}},
               4.0),
      {});
  // The state at t = 0 is measured at construction.
  CHECK(sim.metrics().safety.min_ttc_s == Approx(1.0));
  CHECK(sim.metrics().safety.ttc_events == 1);
  sim.step();  // gap 3.75 m: TTC 0.75 s, the same event
  CHECK(sim.metrics().safety.min_ttc_s == Approx(0.75));
  CHECK(sim.metrics().safety.ttc_events == 1);
  sim.run();
  const hw::RunMetrics m = sim.metrics();
  // Gaps 5, 3.75, 2.5, 1.25, 0 m in the states at k = 0..4 (TTC 1, .75, .5, .25, 0 s), then the
  // follower drives through the leader: strict overlap for |8.5 - 1.25 k| < 3.5, k = 5..9.
  CHECK(m.safety.ttc_events == 1);
  CHECK(m.safety.min_ttc_s == 0.0);
  CHECK(m.safety.tet_s == Approx(5 * 0.25));
  CHECK(m.safety.tit_s2 == Approx((0.5 + 0.75 + 1.0 + 1.25 + 1.5) * 0.25));
  CHECK(m.collisions == 1);
  CHECK(m.safety.collision_pair_steps == 5);
  // Gap below 2.5 m from k = 3 (1.25 m) while approaching, through the overlap, until the
  // follower is 6 m ahead (k = 12): one continuous gap collision.
  CHECK(m.safety.gap_collisions == 1);
  CHECK(trip_of(sim, 1).min_ttc_s == 0.0);  // it was the follower
  CHECK(trip_of(sim, 2).min_ttc_s == inf);  // the leader never closed in
  CHECK(trip_of(sim, 2).ttc_events == 1);   // but took part in the event
  // Nearest approach of the centres at k = 7: |8.5 - 8.75| = 0.25 m, a gap of -3.25 m.
  CHECK(trip_of(sim, 1).min_gap_m == Approx(-3.25));
}

TEST_CASE("safety: vehicles side by side are not in lateral overlap", "[highway][safety]") {
  // |dy| = 1.75 m > (w_i + w_j) / 2 = 1.6 m: one passes the other, no gap or TTC pair.
  hw::Simulator sim(scripted({{vehicle(1, 100.0, 3.0, 30.0), constant},
                              {vehicle(2, 103.0, 4.75, 25.0), constant}},
                             3.0),
                    {});
  sim.run();
  CHECK(sim.metrics().collisions == 0);
  CHECK(sim.metrics().safety.gap_collisions == 0);
  CHECK(sim.metrics().safety.ttc_events == 0);
  CHECK(sim.metrics().safety.gaps.count() == 0);
}

TEST_CASE("safety: a pair that opens and closes again counts twice", "[highway][safety]") {
  // Vehicle 1 (planner) swings laterally around y = 3 between about 2 and 4 m (bang-bang
  // +-1 m/s^2); vehicle 2 drives alongside 1 m ahead at y = 5.2. They overlap laterally while
  // y_1 > 3.6. Count the onsets independently from the positions after each step.
  hw::SimulationConfig c = scripted(
      {{vehicle(1, 100.0, 2.0, 25.0), planner}, {vehicle(2, 104.5, 5.2, 25.0), constant}}, 12.0);
  hw::Simulator sim(c, [] { return std::make_unique<LateralOscillator>(3.0); });
  int onsets = 0;
  bool inside = false;  // at t = 0: |dy| = 3.2, not in lateral overlap
  while (!sim.done()) {
    sim.step();
    const auto& agents = sim.agents();
    REQUIRE(agents.size() == 2);
    const lf::Vehicle& a = agents[0].vehicle;
    const lf::Vehicle& b = agents[1].vehicle;
    const bool now = std::abs(a.py_m - b.py_m) < 1.6 && std::abs(a.px_m - b.px_m) - 3.5 < 2.5;
    onsets += (now && !inside) ? 1 : 0;
    inside = now;
  }
  CHECK(onsets == 2);
  CHECK(sim.metrics().safety.gap_collisions == 2);
  CHECK(sim.metrics().collisions == 0);
}

TEST_CASE("safety: a collision in a vehicle's exit step is counted", "[highway][safety][exit]") {
  // Leader 1 at 499 m, 20 m/s; follower 2 at 495 m, 40 m/s: dx 4 m at t = 0 (no overlap).
  // After one step 1 is at 504, 2 at 505: overlapping, and both past the end of the road.
  hw::Simulator sim(
      scripted({{vehicle(1, 499.0, 5.0, 20.0), constant}, {vehicle(2, 495.0, 5.0, 40.0), constant}},
               1.0),
      {});
  sim.step();
  CHECK(sim.agents().empty());
  CHECK(sim.metrics().vehicles_exited == 2);
  CHECK(sim.metrics().collisions == 1);
  CHECK(trip_of(sim, 1).collisions == 1);
  CHECK(trip_of(sim, 2).collisions == 1);
}

TEST_CASE("safety: on_collision = remove takes both vehicles off and keeps the balance",
          "[highway][safety][remove]") {
  // The TTC scene (overlap from step 5, t = 1.25 s) plus a vehicle far ahead that exits.
  hw::SimulationConfig c = scripted({{vehicle(1, 100.0, 5.0, 30.0), constant},
                                     {vehicle(2, 108.5, 5.0, 25.0), constant},
                                     {vehicle(3, 400.0, 2.0, 30.0), constant}},
                                    6.0);
  c.on_collision = hw::CollisionAction::remove;
  hw::Simulator sim(c, {});
  while (!sim.done()) {
    sim.step();
    CHECK(sim.metrics().vehicles_balance());
  }
  const hw::RunMetrics m = sim.metrics();
  CHECK(m.collisions == 1);
  CHECK(m.safety.collision_pair_steps == 1);  // removed at once: no further overlapping steps
  CHECK(m.vehicles_removed == 2);
  CHECK(m.vehicles_exited == 1);
  CHECK(m.vehicles_on_road == 0);
  CHECK(trip_of(sim, 1).removed());
  CHECK(trip_of(sim, 1).removed_time_s == Approx(1.25));
  CHECK(trip_of(sim, 2).removed_time_s == Approx(1.25));
  CHECK_FALSE(trip_of(sim, 1).exited());
  CHECK_FALSE(trip_of(sim, 3).removed());
  CHECK(trip_of(sim, 3).exited());
}

TEST_CASE("safety: remove under heavy random traffic keeps the vehicle balance",
          "[highway][safety][remove]") {
  hw::SimulationConfig c;
  c.duration_s = 30.0;
  c.demand.flow_veh_per_h = 12000.0;
  c.on_collision = hw::CollisionAction::remove;
  hw::Simulator sim(c, [] { return std::make_unique<RandomAction>(); });
  while (!sim.done()) {
    sim.step();
    REQUIRE(sim.metrics().vehicles_balance());
    // A removed vehicle is never on the road, and no pair on the road overlaps after a step.
    const auto& agents = sim.agents();
    for (std::size_t i = 0; i < agents.size(); ++i) {
      REQUIRE_FALSE(sim.trips()[agents[i].trip].removed());
      for (std::size_t j = i + 1; j < agents.size(); ++j)
        REQUIRE_FALSE(lf::vehicles_overlap(agents[i].vehicle, agents[j].vehicle));
    }
  }
  CHECK(sim.metrics().vehicles_removed > 0);
  // Every removed vehicle took part in a collision (three at once count 2 or 3 pairs).
  CHECK(sim.metrics().vehicles_removed <= 2 * sim.metrics().collisions);
  for (const hw::Trip& t : sim.trips())
    if (t.removed()) CHECK(t.collisions >= 1);
}

TEST_CASE("safety: with the measures off only overlaps are counted", "[highway][safety]") {
  hw::SimulationConfig c = scripted(
      {{vehicle(1, 100.0, 5.0, 30.0), constant}, {vehicle(2, 108.5, 5.0, 25.0), constant}}, 4.0);
  c.metrics.safety = false;
  hw::Simulator sim(c, {});
  sim.run();
  const hw::RunMetrics m = sim.metrics();
  CHECK(m.collisions == 1);
  CHECK(m.safety.collision_pair_steps == 5);
  CHECK_FALSE(m.safety.measured);
  CHECK(m.safety.gap_collisions == 0);
  CHECK(m.safety.ttc_events == 0);
  CHECK(m.safety.gaps.count() == 0);
}

TEST_CASE("safety: bad metrics values are rejected naming the key", "[highway][safety][config]") {
  hw::SimulationConfig c;
  c.metrics.collision_gap_m = -1.0;
  CHECK_THROWS_WITH(c.validate(), Catch::Contains("metrics.collision_gap_m = -1"));
  c.metrics.collision_gap_m = std::nan("");
  CHECK_THROWS_WITH(c.validate(), Catch::Contains("metrics.collision_gap_m"));
  c.metrics.collision_gap_m = 2.5;
  c.metrics.ttc_threshold_s = 0.0;
  CHECK_THROWS_WITH(c.validate(), Catch::Contains("metrics.ttc_threshold_s = 0"));
  c.metrics.ttc_threshold_s = inf;
  CHECK_THROWS_WITH(c.validate(), Catch::Contains("metrics.ttc_threshold_s"));
}

TEST_CASE("safety: the gap histogram's percentiles", "[highway][safety]") {
  hw::GapHistogram h;
  CHECK(std::isnan(h.quantile_m(0.05)));
  for (int i = 1; i <= 100; ++i) h.add(0.1 * i);  // 0.1 .. 10 m
  CHECK(h.count() == 100);
  CHECK(h.quantile_m(0.01) == Approx(0.1).margin(0.01));
  CHECK(h.quantile_m(0.05) == Approx(0.5).margin(0.01));
  CHECK(h.quantile_m(1.0) == Approx(10.0).margin(0.01));
  h.add(-50.0);  // below the range: the first bin
  CHECK(h.quantile_m(0.001) == Approx(-10.0).margin(0.01));
}
