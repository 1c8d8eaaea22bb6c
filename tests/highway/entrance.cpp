// The fair entrance (insertion.hpp, "safe") and the zone split of the safety measures
// (metrics.hpp), on hand-built scenes whose numbers are computed by hand in the comments.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <vector>

#include "helpers.hpp"

using namespace hwtest;

namespace {

/// tau 0.5 s, b 5 m/s^2, g_min 2.5 m, T_ttc 1.5 s: the defaults.
const hw::SecureGapParams defaults{};

/// One step at t = 0 with one arrival (3600 veh/h), behind `leaders` (constant controllers).
hw::SimulationConfig one_arrival(std::vector<hw::ScriptedVehicle> leaders) {
  hw::SimulationConfig c;
  c.duration_s = 0.25;
  c.demand.flow_veh_per_h = 3600.0;
  c.vehicles = std::move(leaders);
  return c;
}

/// A leader as wide as the road: it is followed at every lateral position.
hw::ScriptedVehicle wall(double x_m, double vx_mps) {
  hw::ScriptedVehicle w{vehicle(1, x_m, 5.1, vx_mps), constant};
  w.vehicle.width_m = 10.2;
  return w;
}

/// The vehicles inserted by one step of `c` (none when the arrival waited).
std::vector<lf::Vehicle> inserted_by_one_step(const hw::SimulationConfig& c) {
  hw::Simulator sim(c, maker<KeepVelocity>());
  // Insertion happens at the start of the step; read the trip records for the entry state.
  sim.step();
  std::vector<lf::Vehicle> out;
  for (const hw::Trip& t : sim.trips())
    if (t.id >= 2) {
      lf::Vehicle v;
      v.id = t.id;
      v.vx_mps = t.entry_speed_mps;
      out.push_back(v);
    }
  CHECK(sim.metrics().vehicles_entered == out.size());
  return out;
}
}  // namespace

TEST_CASE("entrance: secure gaps against hand computations", "[highway][entrance]") {
  // Equal speeds, 25 and 25 m/s: max(2.5, 25 * 0.5 + 0, 0) = 12.5 m.
  CHECK(hw::secure_gap_m(25.0, 25.0, defaults) == 12.5);
  // A slower leader, 20 m/s: 12.5 + (625 - 400) / 10 = 35 m (TTC term 1.5 * 5 = 7.5 m).
  CHECK(hw::secure_gap_m(25.0, 20.0, defaults) == 35.0);
  // A faster leader, 30 m/s: 12.5 + (625 - 900) / 10 = -15 m, so the floor 2.5 m.
  CHECK(hw::secure_gap_m(25.0, 30.0, defaults) == 2.5);
  // A standing leader: 12.5 + 62.5 = 75 m.
  CHECK(hw::secure_gap_m(25.0, 0.0, defaults) == 75.0);
  // The TTC term decides with no reaction time and a long threshold: 10 behind 5 m/s, tau 0,
  // T 3 s: braking term (100 - 25) / 10 = 7.5 m, TTC term 3 * 5 = 15 m.
  hw::SecureGapParams ttc = defaults;
  ttc.reaction_time_s = 0.0;
  ttc.ttc_threshold_s = 3.0;
  CHECK(hw::secure_gap_m(10.0, 5.0, ttc) == 15.0);
  // The floor is the larger of the entry gap and the gap-collision threshold.
  hw::SecureGapParams floor = defaults;
  floor.min_gap_m = 10.0;
  CHECK(hw::secure_gap_m(25.0, 30.0, floor) == 10.0);
  // The highest safe speed inverts it: behind a standing leader 20 m away,
  // -2.5 + sqrt(6.25 + 200) = 11.861 m/s (TTC bound 20 / 1.5 = 13.3 m/s).
  const double v = hw::highest_safe_speed_mps(20.0, 0.0, defaults);
  CHECK(v == Approx(-2.5 + std::sqrt(206.25)).epsilon(1e-12));
  CHECK(hw::secure_gap_m(v, 0.0, defaults) == Approx(20.0).epsilon(1e-12));
  // The TTC bound decides for a leader at 20 m/s 10 m ahead: 20 + 10 / 1.5 = 26.67 m/s
  // (braking bound -2.5 + sqrt(6.25 + 100 + 400) = 19.99 m/s is lower: it decides).
  CHECK(hw::highest_safe_speed_mps(10.0, 20.0, defaults) ==
        Approx(-2.5 + std::sqrt(506.25)).epsilon(1e-12));
  hw::SecureGapParams short_ttc = defaults;
  short_ttc.reaction_time_s = 0.0;
  short_ttc.ttc_threshold_s = 1.0;
  // tau 0: braking bound sqrt(100 + 400) = 22.36 m/s, TTC bound 20 + 10 = 30 m/s.
  CHECK(hw::highest_safe_speed_mps(10.0, 20.0, short_ttc) == Approx(std::sqrt(500.0)));
  short_ttc.ttc_threshold_s = 5.0;  // TTC bound 20 + 2 = 22 m/s, below 22.36
  CHECK(hw::highest_safe_speed_mps(10.0, 20.0, short_ttc) == Approx(22.0));
  CHECK(hw::highest_safe_speed_mps(2.0, 20.0, defaults) < 0.0);  // below the floor: none
}

TEST_CASE(
    "entrance: a slower leader needs more room than an equal one, a faster one less, "
    "each at its exact limit",
    "[highway][entrance]") {
  // Gap = x - (3.5 + 3.5) / 2 = x - 3.5. Each leader at exactly its secure gap lets the arrival
  // in at 25 m/s; 1 cm closer it waits.
  struct Case {
    double leader_mps;
    double secure_m;
  };
  for (const Case k : {Case{20.0, 35.0}, Case{25.0, 12.5}, Case{30.0, 2.5}}) {
    INFO("leader " << k.leader_mps << " m/s, secure gap " << k.secure_m << " m");
    const auto at = inserted_by_one_step(one_arrival({wall(k.secure_m + 3.5, k.leader_mps)}));
    REQUIRE(at.size() == 1);
    CHECK(at[0].vx_mps == 25.0);
    const auto closer = inserted_by_one_step(one_arrival({wall(k.secure_m + 3.49, k.leader_mps)}));
    CHECK(closer.empty());
  }
  // The earlier rule lets it in 2.5 m behind the slower leader, whatever the speeds.
  hw::SimulationConfig gap = one_arrival({wall(2.5 + 3.5, 20.0)});
  gap.demand.insertion = hw::InsertionRule::gap;
  CHECK(inserted_by_one_step(gap).size() == 1);
}

TEST_CASE("entrance: the lateral gap decides who counts as a leader", "[highway][entrance]") {
  // A standing car in mid-road (y = 5.1) 10 m ahead: far inside its secure gap (75 m), so the
  // newcomer may not be behind it. With lateral gap 0.4 m it is "behind" for
  // |y - 5.1| < 1.6 + 0.4 = 2.0; with 0 for |y - 5.1| < 1.6.
  for (double lateral : {0.4, 0.0}) {
    INFO("lateral gap " << lateral);
    int within_2 = 0;
    for (std::uint64_t seed = 1; seed <= 200; ++seed) {
      hw::SimulationConfig c = one_arrival({{vehicle(1, 13.5, 5.1, 0.0), constant}});
      c.demand.lateral_gap_m = lateral;
      c.seed = seed;
      hw::Simulator sim(c, maker<KeepVelocity>());
      sim.step();
      REQUIRE(sim.metrics().vehicles_entered == 1);
      // After one step of 0.25 s at a = 0 the newcomer is at x = 6.25, y unchanged.
      const lf::Vehicle& v = sim.agents()[1].vehicle;
      REQUIRE(v.id == 2);
      CHECK(std::abs(v.py_m - 5.1) >= 1.6 + lateral - 1e-12);
      within_2 += std::abs(v.py_m - 5.1) < 2.0;
    }
    // With no lateral gap the free set is 0.8 .. 3.5 and 6.7 .. 9.4 (5.4 m), and the bands
    // 1.6 .. 2.0 m either side of the car are 0.8 m of it: about 15 %, 30 of 200.
    if (lateral == 0.0)
      CHECK(within_2 > 10);
    else
      CHECK(within_2 == 0);
  }
}

TEST_CASE("entrance: with no safe position the arrival waits, or enters slowed",
          "[highway][entrance]") {
  // A road-wide standing leader 20 m ahead (x = 23.5): the secure gap at 25 m/s is 75 m.
  hw::SimulationConfig c = one_arrival({wall(23.5, 0.0)});
  c.duration_s = 2.0;  // 8 steps, arrivals at t = 0 and 1 s
  {
    hw::Simulator sim(c, maker<KeepVelocity>());
    sim.run();
    const hw::RunMetrics m = sim.metrics();
    CHECK(m.vehicles_entered == 0);
    CHECK(m.arrivals == 2);
    CHECK(m.insertion_backlog == 2);
    CHECK(m.served_share() == 0.0);
  }
  // highest_safe: the first enters at -2.5 + sqrt(6.25 + 2 * 5 * 20) = 11.861 m/s, less the
  // 1e-9 m/s margin; its secure gap is then just below 20 m.
  c.demand.entry_speed = hw::EntrySpeed::highest_safe;
  c.duration_s = 0.25;
  hw::Simulator sim(c, maker<KeepVelocity>());
  sim.step();
  REQUIRE(sim.metrics().vehicles_entered == 1);
  const hw::Trip& t = sim.trips().back();
  CHECK(t.entry_speed_mps == Approx(-2.5 + std::sqrt(206.25)).margin(1e-8));
  CHECK(hw::secure_gap_m(t.entry_speed_mps, 0.0, defaults) <= 20.0);
  CHECK(sim.metrics().slowed_entries == 1);
  CHECK_FALSE(t.conflict_at_birth);
  // Closer than the floor (2.5 m) no speed is safe: it waits.
  hw::SimulationConfig tight = one_arrival({wall(2.4 + 3.5, 0.0)});
  tight.demand.entry_speed = hw::EntrySpeed::highest_safe;
  CHECK(inserted_by_one_step(tight).empty());
}

TEST_CASE("entrance: first come, first served behind a leader that draws away",
          "[highway][entrance]") {
  // A road 2 m wide holds one vehicle across (any newcomer blocks all of it), arrivals every
  // 0.25 s (14400 veh/h), everyone at 25 m/s with a = 0. The leader starts at x = 5 (gap 1.5 m)
  // and gains 6.25 m a step on the entrance: at step k the gap is 1.5 + 6.25 k, first >= 12.5 m
  // (the secure gap at equal speeds) at k = 2. Each newcomer is then the next one's leader: its
  // gap at x = 6.25 j - 3.5 is first >= 12.5 m 3 steps later. So entries at steps 2 and 5
  // (t = 0.5 and 1.25 s), in order of arrival, and 8 - 2 = 6 waiting after 8 steps.
  hw::SimulationConfig c;
  c.duration_s = 2.0;
  c.demand.flow_veh_per_h = 14400.0;
  c.road.width_m = 2.0;
  hw::ScriptedVehicle leader{vehicle(1, 5.0, 1.0, 25.0), constant};
  leader.vehicle.width_m = 2.0;
  c.vehicles = {leader};
  c.demand.desired_speed_min_mps = c.demand.desired_speed_max_mps = 25.0;
  hw::Simulator sim(c, maker<KeepVelocity>());
  sim.run();
  const hw::RunMetrics m = sim.metrics();
  CHECK(m.arrivals == 8);
  CHECK(m.vehicles_entered == 2);
  CHECK(m.insertion_backlog == 6);
  REQUIRE(sim.trips().size() == 3);
  CHECK(sim.trips()[1].id == 2);
  CHECK(sim.trips()[1].entry_time_s == 0.5);
  CHECK(sim.trips()[2].id == 3);
  CHECK(sim.trips()[2].entry_time_s == 1.25);
  CHECK(m.safety.conflicts_at_birth == 0);
  // The earlier rule lets one in every step from step 1 on (gap 7.75 >= 2.5; each newcomer
  // 6.25 - 3.5 = 2.75 m ahead of the next): 7 of 8.
  c.demand.insertion = hw::InsertionRule::gap;
  hw::Simulator gap(c, maker<KeepVelocity>());
  gap.run();
  CHECK(gap.metrics().vehicles_entered == 7);
}

TEST_CASE("entrance: a conflict at birth under the gap rule, none under safe",
          "[highway][entrance]") {
  // A road-wide leader at 20 m/s with a 3 m gap: the gap rule lets the newcomer in (3 >= 2.5)
  // at 25 m/s, with TTC 3 / 5 = 0.6 s < 1.5 s: a conflict at birth. Safe makes it wait (35 m).
  hw::SimulationConfig c = one_arrival({wall(3.0 + 3.5, 20.0)});
  c.demand.insertion = hw::InsertionRule::gap;
  {
    hw::Simulator sim(c, maker<KeepVelocity>());
    sim.step();
    CHECK(sim.metrics().vehicles_entered == 1);
    CHECK(sim.metrics().safety.conflicts_at_birth == 1);
    CHECK(sim.trips().back().conflict_at_birth);
    CHECK_FALSE(sim.trips().front().conflict_at_birth);  // the scripted leader
  }
  // With a faster leader (30 m/s) the same gap is no conflict: TTC undefined, gap 3 >= 2.5.
  {
    hw::SimulationConfig f = one_arrival({wall(3.0 + 3.5, 30.0)});
    f.demand.insertion = hw::InsertionRule::gap;
    hw::Simulator sim(f, maker<KeepVelocity>());
    sim.step();
    CHECK(sim.metrics().vehicles_entered == 1);
    CHECK(sim.metrics().safety.conflicts_at_birth == 0);
  }
  // A larger gap-collision threshold makes the 3 m gap itself a conflict under "gap"...
  {
    hw::SimulationConfig g = one_arrival({wall(3.0 + 3.5, 30.0)});
    g.demand.insertion = hw::InsertionRule::gap;
    g.metrics.collision_gap_m = 4.0;
    hw::Simulator sim(g, maker<KeepVelocity>());
    sim.step();
    CHECK(sim.metrics().safety.conflicts_at_birth == 1);
    // ...and raises the safe rule's floor to 4 m: it waits.
    g.demand.insertion = hw::InsertionRule::safe;
    CHECK(inserted_by_one_step(g).empty());
  }
  c.demand.insertion = hw::InsertionRule::safe;
  hw::Simulator sim(c, maker<KeepVelocity>());
  sim.step();
  CHECK(sim.metrics().vehicles_entered == 0);
  CHECK(sim.metrics().safety.conflicts_at_birth == 0);
}

TEST_CASE("entrance: busy runs under safe have no conflict at birth, and serve the demand",
          "[highway][entrance]") {
  // Random actions make the traffic ahead of the entrance brake, swerve and accelerate.
  for (const auto speed : {hw::EntrySpeed::departure, hw::EntrySpeed::highest_safe})
    for (const auto lateral : {hw::LateralChoice::uniform, hw::LateralChoice::safest}) {
      hw::SimulationConfig c;
      c.duration_s = 60.0;
      c.demand.flow_veh_per_h = 12000.0;
      c.demand.entry_speed = speed;
      c.demand.lateral_choice = lateral;
      hw::Simulator sim(c, maker<RandomAction>());
      sim.run();
      const hw::RunMetrics m = sim.metrics();
      INFO("entry speed " << static_cast<int>(speed) << ", lateral " << static_cast<int>(lateral)
                          << ": " << m.vehicles_entered << " of " << m.arrivals);
      CHECK(m.safety.conflicts_at_birth == 0);
      CHECK(m.arrivals == 200);
      CHECK(m.served_share() > 0.9);
      if (speed == hw::EntrySpeed::departure) CHECK(m.slowed_entries == 0);
      for (const hw::Trip& t : sim.trips()) CHECK_FALSE(t.conflict_at_birth);
    }
}

TEST_CASE("entrance: the safest lateral choice prefers a part of the road with no leader",
          "[highway][entrance]") {
  // A car at 25 m/s 20 m ahead in mid-road (gap 20 >= 12.5: safe behind it too). Uniform
  // puts some newcomers behind it (|y - 5.1| < 2.0); safest never does.
  for (const auto lateral : {hw::LateralChoice::uniform, hw::LateralChoice::safest}) {
    int behind = 0;
    for (std::uint64_t seed = 1; seed <= 100; ++seed) {
      hw::SimulationConfig c = one_arrival({{vehicle(1, 23.5, 5.1, 25.0), constant}});
      c.demand.lateral_choice = lateral;
      c.seed = seed;
      hw::Simulator sim(c, maker<KeepVelocity>());
      sim.step();
      REQUIRE(sim.metrics().vehicles_entered == 1);
      behind += std::abs(sim.agents()[1].vehicle.py_m - 5.1) < 2.0;
    }
    if (lateral == hw::LateralChoice::uniform)
      CHECK(behind > 20);  // 4 m of 8.6 m
    else
      CHECK(behind == 0);
  }
  // Two leaders, one on each side of the road: safest picks the one with the larger margin.
  // Right (y = 2): 25 m/s, gap 20 (margin 7.5 m); left (y = 8.2): 25 m/s, gap 14 (margin 1.5).
  // The middle, |y - 2| >= 2 and |y - 8.2| >= 2, is free of both: 4 .. 6.2, margin infinite.
  hw::SimulationConfig c = one_arrival(
      {{vehicle(1, 23.5, 2.0, 25.0), constant}, {vehicle(3, 17.5, 8.2, 25.0), constant}});
  c.demand.lateral_choice = hw::LateralChoice::safest;
  for (std::uint64_t seed = 1; seed <= 30; ++seed) {
    c.seed = seed;
    hw::Simulator sim(c, maker<KeepVelocity>());
    sim.step();
    const lf::Vehicle& v = sim.agents()[sim.agents().size() - 1].vehicle;
    REQUIRE(v.id == 4);
    CHECK(v.py_m >= 4.0);
    CHECK(v.py_m <= 6.2);
  }
  // A third leader in the middle, gap 16 (margin 3.5): the right side wins now, y in
  // [0.8, 4.0) minus the middle leader's band |y - 5.1| < 2: 0.8 .. 3.1.
  c.vehicles.push_back({vehicle(5, 19.5, 5.1, 25.0), constant});
  for (std::uint64_t seed = 1; seed <= 30; ++seed) {
    c.seed = seed;
    hw::Simulator sim(c, maker<KeepVelocity>());
    sim.step();
    const lf::Vehicle& v = sim.agents()[sim.agents().size() - 1].vehicle;
    REQUIRE(v.id == 6);
    CHECK(v.py_m >= 0.8);
    CHECK(v.py_m <= 3.1 + 1e-12);
  }
}

TEST_CASE("zones: events, TET and gaps are split by the rear vehicle's or follower's position",
          "[highway][entrance][safety]") {
  // Pair A in the entrance zone: rear at x = 30 (20 m/s), front 1 m ahead (x = 34.5, 10 m/s),
  // y = 2. At t = 0: gap 1 m < 2.5 (a gap collision), TTC 1 / 10 = 0.1 s (a TTC event, TET
  // 0.25 s, TIT (1.5 - 0.1) * 0.25 = 0.35). After one step the gap is 1 - 10 * 0.25 = -1.5: an
  // overlap, a collision, still in the zone (rear at 35 m).
  // Pair B on the road: rear at x = 200, front at 205.5 (gap 2 m), both 20 m/s, y = 8: one gap
  // collision, no TTC.
  // Pair C on the boundary: rear exactly at x = 50 (road zone: x < 50 is the entrance), front
  // 1 m ahead, y = 5, both 20 m/s: one gap collision in the road zone... which after a step
  // is at 55 m, still the road.
  hw::SimulationConfig c = scripted({{vehicle(1, 30.0, 2.0, 20.0), constant},
                                     {vehicle(2, 34.5, 2.0, 10.0), constant},
                                     {vehicle(3, 200.0, 8.0, 20.0), constant},
                                     {vehicle(4, 205.5, 8.0, 20.0), constant},
                                     {vehicle(5, 50.0, 5.1, 20.0), constant},
                                     {vehicle(6, 54.5, 5.1, 20.0), constant}},
                                    0.25);
  hw::Simulator sim(c, {});
  sim.run();
  const hw::SafetyMetrics& s = sim.metrics().safety;
  const hw::ZoneSafety& e = s.zones[0];
  const hw::ZoneSafety& r = s.zones[1];
  CHECK(s.gap_collisions == 3);
  CHECK(e.gap_collisions == 1);
  CHECK(r.gap_collisions == 2);
  CHECK(e.ttc_events == 1);
  CHECK(r.ttc_events == 0);
  CHECK(sim.metrics().collisions == 1);
  CHECK(e.collisions == 1);
  CHECK(r.collisions == 0);
  CHECK(e.collision_pair_steps == 1);
  CHECK(r.collision_pair_steps == 0);
  CHECK(e.tet_s == 0.25);
  CHECK(r.tet_s == 0.0);
  CHECK(e.tit_s2 == Approx(0.35));
  CHECK(e.min_ttc_s == Approx(0.1));
  CHECK(r.min_ttc_s == std::numeric_limits<double>::infinity());
  CHECK(e.min_gap_m == Approx(-1.5));
  CHECK(r.min_gap_m == Approx(1.0));
  // Gap samples: per follower and state, 2 states: A's follower 2 in the entrance, B's and
  // C's followers 2 each on the road.
  CHECK(e.gaps.count() == 2);
  CHECK(r.gaps.count() == 4);
  // The per-trip split of A's events.
  for (const hw::Trip& t : sim.trips()) {
    if (t.id <= 2) {
      CHECK(t.entrance_gap_collisions == 1);
      CHECK(t.entrance_collisions == 1);
      CHECK(t.entrance_ttc_events == 1);
    } else {
      CHECK(t.entrance_gap_collisions == 0);
      CHECK(t.gap_collisions == 1);
    }
  }
  // A zone of 0 m puts everything on the road; 1000 m everything in the entrance zone.
  for (double zone : {0.0, 1000.0}) {
    c.metrics.entrance_zone_m = zone;
    hw::Simulator z(c, {});
    z.run();
    const auto& zs = z.metrics().safety.zones;
    const std::size_t all = zone == 0.0 ? 1 : 0, none = 1 - all;
    CHECK(zs[all].gap_collisions == 3);
    CHECK(zs[none].gap_collisions == 0);
    CHECK(zs[all].tet_s == 0.25);
  }
}

TEST_CASE("zones: add up to the totals in a busy run", "[highway][entrance][safety]") {
  hw::SimulationConfig c;
  c.duration_s = 60.0;
  c.demand.flow_veh_per_h = 12000.0;
  c.demand.insertion = hw::InsertionRule::gap;  // plenty of events at the entrance
  hw::Simulator sim(c, maker<RandomAction>());
  sim.run();
  const hw::RunMetrics m = sim.metrics();
  const hw::SafetyMetrics& s = m.safety;
  const auto& z = s.zones;
  REQUIRE(s.gap_collisions > 0);
  CHECK(z[0].collisions + z[1].collisions == m.collisions);
  CHECK(z[0].collision_pair_steps + z[1].collision_pair_steps == s.collision_pair_steps);
  CHECK(z[0].gap_collisions + z[1].gap_collisions == s.gap_collisions);
  CHECK(z[0].ttc_events + z[1].ttc_events == s.ttc_events);
  CHECK(z[0].tet_s + z[1].tet_s == Approx(s.tet_s));
  CHECK(z[0].tit_s2 + z[1].tit_s2 == Approx(s.tit_s2));
  CHECK(std::min(z[0].min_gap_m, z[1].min_gap_m) == s.min_gap_m);
  CHECK(std::min(z[0].min_ttc_s, z[1].min_ttc_s) == s.min_ttc_s);
  CHECK(z[0].gaps.count() + z[1].gaps.count() == s.gaps.count());
  std::uint64_t trip_entrance = 0;
  for (const hw::Trip& t : sim.trips()) trip_entrance += t.entrance_gap_collisions;
  CHECK(trip_entrance == 2 * z[0].gap_collisions);  // each event counts for both vehicles
}
