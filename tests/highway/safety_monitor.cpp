// The safety monitor (safety.hpp) on its own: the pair rule against hand computations, the
// onset tracker, every measure of hand-built states, and the replay's events against the
// monitor's counts on the same states (the two must judge a pair alike).
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "helpers.hpp"
#include "lfmcts/replay/replay.hpp"

using namespace hwtest;

namespace {

struct Agent {
  lf::Vehicle vehicle;
  std::uint32_t trip = 0;
};

Agent agent(std::uint32_t id, double x, double y, double vx, std::uint32_t trip) {
  Agent a;
  a.vehicle.id = id;
  a.vehicle.px_m = x;
  a.vehicle.py_m = y;
  a.vehicle.vx_mps = vx;
  a.trip = trip;
  return a;
}

/// Measures `agents` (front first) with `monitor`; returns the new overlaps.
std::size_t measure(hw::SafetyMonitor& monitor, const std::vector<Agent>& agents,
                    hw::SafetyMetrics& sm, std::vector<hw::Trip>& trips) {
  return monitor.measure(
      agents.size(), [&](std::size_t i) -> const Agent& { return agents[i]; }, 3.5, sm,
      std::span<hw::Trip>(trips));
}

}  // namespace

TEST_CASE("safety monitor: the pair rule's formulas", "[highway][safety]") {
  namespace s = hw::safety;
  CHECK(s::lateral_overlap(1.5, 1.6, 1.6));         // |dy| 1.5 < (1.6 + 1.6) / 2 = 1.6
  CHECK_FALSE(s::lateral_overlap(-1.6, 1.6, 1.6));  // strict
  CHECK(s::lateral_overlap(-1.9, 1.6, 2.5));        // a truck: (1.6 + 2.5) / 2 = 2.05
  CHECK(s::bumper_gap(10.0, 3.5, 12.0) == 10.0 - 7.75);
  CHECK(s::bumper_gap(2.0, 3.5, 3.5) == -1.5);           // overlapping longitudinally
  CHECK(s::time_to_collision(6.0, 20.0, 23.0) == 2.0);   // 6 m closed at 3 m/s
  CHECK(s::time_to_collision(6.0, 23.0, 20.0) == inf);   // the follower falls back
  CHECK(s::time_to_collision(-0.1, 20.0, 23.0) == inf);  // overlapping: no TTC
  const hw::MetricsConfig m{.collision_gap_m = 4.0, .ttc_threshold_s = 2.0};
  CHECK(s::gap_collision(3.9, m));
  CHECK_FALSE(s::gap_collision(4.0, m));
  CHECK(s::ttc_event(1.99, m));
  CHECK_FALSE(s::ttc_event(2.0, m));
  // conflict: a leader 10 m ahead (gap 6.5 m), the follower 4 m/s faster: TTC 1.625 s.
  lf::Vehicle leader, follower;
  leader.px_m = 110.0;
  leader.vx_mps = 20.0;
  follower.px_m = 100.0;
  follower.vx_mps = 24.0;
  CHECK(s::conflict(leader, follower, m));                          // 1.625 < 2
  CHECK_FALSE(s::conflict(leader, follower, hw::MetricsConfig{}));  // 1.625 >= 1.5, 6.5 >= 2.5
  follower.py_m = 1.6;  // side by side: no lateral overlap
  CHECK_FALSE(s::conflict(leader, follower, m));
  CHECK(s::pair_key(7, 3) == s::pair_key(3, 7));
  CHECK(s::pair_key(3, 7) == ((std::uint64_t{3} << 32) | 7));
  // The entrance zones: x < 50 behind the main entrance, [300, 350) behind one at x = 300.
  const std::vector<double> ramp{300.0};
  CHECK(s::in_entrance_zone(49.9, 50.0, {}));
  CHECK_FALSE(s::in_entrance_zone(50.0, 50.0, {}));
  CHECK_FALSE(s::in_entrance_zone(299.9, 50.0, ramp));
  CHECK(s::in_entrance_zone(300.0, 50.0, ramp));
  CHECK(s::in_entrance_zone(349.9, 50.0, ramp));
  CHECK_FALSE(s::in_entrance_zone(350.0, 50.0, ramp));
  CHECK_FALSE(s::in_entrance_zone(320.0, 50.0, {}));  // no further entrance
  // The monitor and the replay use that rule: the monitor is told every entrance (the main
  // one first), the replay the further ones.
  hw::SafetyMonitor monitor(hw::MetricsConfig{.entrance_zone_m = 50.0}, 100.0, 0.25);
  monitor.set_entrance_zones({0.0, 300.0});
  const hw::ReplayOptions replay{.entrance_zone_m = 50.0, .entrance_x_m = ramp};
  for (const double x : {10.0, 49.9, 50.0, 299.9, 300.0, 349.9, 350.0, 900.0}) {
    CAPTURE(x);
    CHECK(monitor.in_entrance_zone(x) == s::in_entrance_zone(x, 50.0, ramp));
    CHECK((replay.zone_at(x) == hw::Zone::entrance) == s::in_entrance_zone(x, 50.0, ramp));
  }
}

TEST_CASE("safety monitor: an onset counts once while the pair holds, again after it breaks",
          "[highway][safety]") {
  struct P {
    std::uint64_t key;
  };
  hw::OnsetTracker<P> t;
  t.add({5});
  t.add({2});
  std::vector<std::uint64_t> seen;
  CHECK(t.end_state([&](const P& p) { seen.push_back(p.key); }) == 2);
  CHECK(seen == std::vector<std::uint64_t>{2, 5});  // key order
  t.add({5});
  CHECK(t.held_before(5));
  CHECK_FALSE(t.held_before(7));
  CHECK(t.end_state() == 0);  // 5 held before
  CHECK(t.end_state() == 0);  // nothing holds
  t.add({5});
  CHECK(t.end_state() == 1);  // 5 again after a break
}

TEST_CASE("safety monitor: every measure of three hand-built states", "[highway][safety]") {
  // Front first: A (x 120, 20 m/s), B (x 114.5, 25 m/s, 0.5 m to the left), D (x 110, y 1:
  // overlaps nobody laterally), C (x 40, 30 m/s, in the entrance zone). All 3.5 x 1.6 m.
  // State 1: A-B gap 114.5 -> 120 minus 3.5 = 2.0 m < 2.5 (gap collision), B closes at 5 m/s:
  // TTC 0.4 s < 1.5 (TTC event). C's leaders: B (gap 71, TTC 71 / 5 = 14.2 s) and A (gap 76.5,
  // TTC 76.5 / 10 = 7.65 s): its TTC is 7.65 s, its nearest leader's gap 71 m.
  // State 2: B at 117: gap -0.5, an overlap (collision), still a gap collision, no TTC.
  // State 3: as state 1: the gap collision still holds; the TTC event starts again.
  hw::SafetyMonitor monitor(hw::MetricsConfig{}, 100.0, 0.25);
  monitor.reserve(8);
  hw::SafetyMetrics sm;
  std::vector<hw::Trip> trips(4);
  for (std::uint32_t i = 0; i < 4; ++i) trips[i].id = i + 1;
  auto state = [&](double xb) {
    return std::vector<Agent>{agent(1, 120.0, 5.0, 20.0, 0), agent(2, xb, 5.5, 25.0, 1),
                              agent(4, 110.0, 1.0, 20.0, 3), agent(3, 40.0, 5.0, 30.0, 2)};
  };
  CHECK(measure(monitor, state(114.5), sm, trips) == 0);
  CHECK(sm.gap_collisions == 1);
  CHECK(sm.ttc_events == 1);
  CHECK(sm.min_ttc_s == Approx(0.4));
  CHECK(sm.tet_s == 0.25);                         // B alone below 1.5 s
  CHECK(sm.tit_s2 == Approx((1.5 - 0.4) * 0.25));  // 0.275
  CHECK(sm.min_gap_m == Approx(2.0));
  CHECK(sm.gaps.count() == 2);  // B's leader gap (2.0) and C's (71)
  const hw::ZoneSafety& entrance = sm.zones[0];
  const hw::ZoneSafety& road = sm.zones[1];
  CHECK(entrance.min_ttc_s == Approx(7.65));
  CHECK(entrance.min_gap_m == Approx(71.0));
  CHECK(entrance.gap_collisions == 0);
  CHECK(road.gap_collisions == 1);  // the rear vehicle, B, is at 114.5
  CHECK(trips[0].gap_collisions == 1);
  CHECK(trips[1].gap_collisions == 1);
  CHECK(trips[0].min_ttc_s == inf);  // A follows nobody
  CHECK(trips[0].min_gap_m == Approx(2.0));
  CHECK(trips[1].min_ttc_s == Approx(0.4));
  CHECK(trips[2].min_ttc_s == Approx(7.65));
  CHECK(trips[2].min_gap_m == Approx(71.0));
  CHECK(trips[3].min_gap_m == inf);  // D: nobody in lateral overlap
  CHECK(measure(monitor, state(117.0), sm, trips) == 1);
  CHECK(sm.collision_pair_steps == 1);
  CHECK(road.collisions == 1);
  CHECK(trips[0].collisions == 1);
  CHECK(trips[1].collisions == 1);
  CHECK(sm.gap_collisions == 1);  // held since state 1
  CHECK(sm.ttc_events == 1);
  CHECK(measure(monitor, state(114.5), sm, trips) == 0);
  CHECK(sm.collision_pair_steps == 1);
  CHECK(sm.gap_collisions == 1);
  CHECK(sm.ttc_events == 2);  // closing again after the overlap
  CHECK(sm.tet_s == 0.5);
  CHECK(sm.tit_s2 == Approx(0.55));
  CHECK(trips[1].ttc_events == 2);
  CHECK(sm.min_gap_m == Approx(-0.5));
}

TEST_CASE("safety monitor: a pair belongs to the zone of its rear vehicle", "[highway][safety]") {
  // A leader at x 52 and a follower at x 49 in the same line: gap 3 - 3.5 = -0.5, an overlap
  // whose rear vehicle is in the entrance zone (x < 50); with the zone at 40 it is the road's.
  for (const double zone : {50.0, 40.0}) {
    hw::SafetyMonitor monitor(hw::MetricsConfig{.entrance_zone_m = zone}, 100.0, 0.25);
    hw::SafetyMetrics sm;
    std::vector<hw::Trip> trips(2);
    const std::vector<Agent> agents{agent(1, 52.0, 5.0, 20.0, 0), agent(2, 49.0, 5.0, 20.0, 1)};
    CHECK(measure(monitor, agents, sm, trips) == 1);
    const bool in_entrance = zone == 50.0;
    CHECK(sm.zones[0].collisions == (in_entrance ? 1u : 0u));
    CHECK(sm.zones[1].collisions == (in_entrance ? 0u : 1u));
    CHECK(trips[0].entrance_collisions == (in_entrance ? 1u : 0u));
    CHECK(trips[1].entrance_gap_collisions == (in_entrance ? 1u : 0u));
    CHECK(sm.zones[0].gap_collisions + sm.zones[1].gap_collisions == sm.gap_collisions);
  }
}

TEST_CASE("safety monitor: the split by entrance follows the vehicle behind", "[highway][safety]") {
  // Front first: A (x 120, 20 m/s, main entrance), B (x 114.5, 25 m/s, 0.5 m to the left, from
  // a ramp at x = 100), C (x 40, 30 m/s, main), D (x 30, 32 m/s, scripted: no entrance) in C's
  // line. The A-B gap collision and TTC event (gap 2.0 m, TTC 0.4 s) belong to B's entrance,
  // the ramp, in its zone ([100, 150)); B's TET and TIT too. C's TTC (7.65 s, behind A) and gap
  // (71 m, behind B) are the main entrance's, in its zone (x < 50). D's gap behind C, 6.5 m, and
  // its TTC, 6.5 / 2 = 3.25 s, are in the totals and the zones only. A follows nobody.
  hw::SafetyMonitor monitor(hw::MetricsConfig{}, 100.0, 0.25);
  monitor.set_entrance_zones({0.0, 100.0});
  hw::SafetyMetrics sm;
  sm.by_entrance.resize(2);
  std::vector<hw::Trip> trips(4);
  trips[0].entrance = 0;
  trips[1].entrance = 1;
  trips[2].entrance = 0;
  trips[3].entrance = -1;
  auto state = [&](double xb) {
    return std::vector<Agent>{agent(1, 120.0, 5.0, 20.0, 0), agent(2, xb, 5.5, 25.0, 1),
                              agent(3, 40.0, 5.0, 30.0, 2), agent(4, 30.0, 5.0, 32.0, 3)};
  };
  CHECK(measure(monitor, state(114.5), sm, trips) == 0);
  const hw::EntranceSafety& main = sm.by_entrance[0];
  const hw::EntranceSafety& ramp = sm.by_entrance[1];
  CHECK(ramp.all.gap_collisions == 1);
  CHECK(ramp.all.ttc_events == 1);
  CHECK(ramp.all.min_ttc_s == Approx(0.4));
  CHECK(ramp.all.tet_s == 0.25);
  CHECK(ramp.all.tit_s2 == Approx(0.275));
  CHECK(ramp.all.min_gap_m == Approx(2.0));
  CHECK(ramp.all.gaps.count() == 1);
  CHECK(ramp.zones[0].gap_collisions == 1);  // B at 114.5: the ramp's zone
  CHECK(ramp.zones[1].gap_collisions == 0);
  CHECK(ramp.zones[0].tet_s == 0.25);
  CHECK(main.all.gap_collisions == 0);
  CHECK(main.all.ttc_events == 0);
  CHECK(main.all.tet_s == 0.0);
  CHECK(main.all.min_ttc_s == Approx(7.65));  // not D's 3.25
  CHECK(main.all.min_gap_m == Approx(71.0));  // not D's 6.5
  CHECK(main.all.gaps.count() == 1);
  CHECK(main.zones[0].min_gap_m == Approx(71.0));  // C at 40
  CHECK(main.zones[1].gaps.count() == 0);
  // D's gap sample: in the totals and the entrance zones (B in the ramp's, C and D in the main
  // one's), in no entrance.
  CHECK(sm.gaps.count() == 3);
  CHECK(sm.zones[0].gaps.count() == 3);
  // The involvement counts still count the pair for both vehicles.
  CHECK(trips[0].gap_collisions == 1);
  CHECK(trips[1].gap_collisions == 1);
  // State 2: the overlap is the ramp's, its pair step too; the zones add up to the entrance.
  CHECK(measure(monitor, state(117.0), sm, trips) == 1);
  CHECK(ramp.all.collisions == 1);
  CHECK(ramp.all.collision_pair_steps == 1);
  CHECK(ramp.zones[0].collisions == 1);
  CHECK(main.all.collisions == 0);
  // The entrances add up to the totals, less the scripted D's samples (one gap a state).
  CHECK(main.all.gap_collisions + ramp.all.gap_collisions == sm.gap_collisions);
  CHECK(main.all.ttc_events + ramp.all.ttc_events == sm.ttc_events);
  CHECK(main.all.gaps.count() + ramp.all.gaps.count() + 2 == sm.gaps.count());
  CHECK(main.all.tet_s + ramp.all.tet_s == sm.tet_s);
}

TEST_CASE("safety monitor: the replay finds the monitor's collisions and gap collisions",
          "[highway][safety][replay]") {
  // 40 vehicles in a 120 m stretch, random walks over 200 states: many pairs start, hold and
  // end. The replay (its own sweep, rear first) and the monitor must count the same onsets.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const std::size_t n = 40;
  std::vector<Agent> agents(n);
  for (std::uint32_t i = 0; i < n; ++i)
    agents[i] = agent(i + 1, 120.0 * u(rng), 1.0 + 8.2 * u(rng), 20.0 + 10.0 * u(rng), i);
  const hw::MetricsConfig rule{.collision_gap_m = 3.0};
  hw::SafetyMonitor monitor(rule, 100.0, 0.25);
  hw::ReplayBuilder replay(hw::ReplayOptions{.gap_threshold_m = 3.0});
  hw::SafetyMetrics sm;
  std::vector<hw::Trip> trips(n);
  std::uint64_t collisions = 0;
  for (std::uint64_t step = 0; step < 200; ++step) {
    for (Agent& a : agents) {
      a.vehicle.px_m += 0.6 * (u(rng) - 0.5);
      a.vehicle.py_m += 0.3 * (u(rng) - 0.5);
    }
    std::vector<Agent> front_first = agents;
    std::sort(front_first.begin(), front_first.end(),
              [](const Agent& a, const Agent& b) { return a.vehicle.px_m > b.vehicle.px_m; });
    collisions += measure(monitor, front_first, sm, trips);
    std::vector<hw::ReplayVehicle> rv;
    for (const Agent& a : agents)
      rv.push_back({.id = a.vehicle.id, .x_m = a.vehicle.px_m, .y_m = a.vehicle.py_m});
    replay.add_step(step, 0.25 * static_cast<double>(step), rv);
  }
  std::uint64_t replay_collisions = 0, replay_gaps = 0;
  for (const hw::ReplayEvent& e : replay.events())
    (e.kind == hw::ReplayEvent::Kind::collision ? replay_collisions : replay_gaps) += 1;
  CHECK(collisions > 20);  // the scene is busy enough to mean something
  CHECK(sm.gap_collisions > collisions);
  CHECK(replay_collisions == collisions);
  CHECK(replay_gaps == sm.gap_collisions);
}
