// Roads whose width varies (vehicle.hpp: RoadProfile) and how the MDP sees them (domain.hpp):
// the boundaries against hand computations, road exits where the road narrows, the road's
// field, and a profile that is the constant road giving the constant road's MDP.
#include <catch2/catch.hpp>
#include <lfmcts/core/random.hpp>
#include <lfmcts/lanefree/domain.hpp>
#include <memory>
#include <vector>

using namespace lfmcts::lanefree;

namespace {
Vehicle car(double px, double py, double vx, std::uint32_t id = 1) {
  return Vehicle{.px_m = px, .py_m = py, .vx_mps = vx, .id = id};
}

/// The shipped narrowing: 10.2 m, losing 3.4 m on the left over x = 200 .. 250, 6.8 m up to
/// 350, open again by 400.
Road narrowing() {
  return Road{
      .length_m = 500.0,
      .profile = std::make_shared<const RoadProfile>(std::vector<RoadPoint>{{0.0, 0.0, 10.2},
                                                                            {200.0, 0.0, 10.2},
                                                                            {250.0, 0.0, 6.8},
                                                                            {350.0, 0.0, 6.8},
                                                                            {400.0, 0.0, 10.2}})};
}

/// The shipped on-ramp: a 3.4 m acceleration area on the right from x = 125, tapering from
/// 300 to 380.
Road ramp() {
  return Road{
      .length_m = 500.0,
      .profile = std::make_shared<const RoadProfile>(std::vector<RoadPoint>{{0.0, 0.0, 10.2},
                                                                            {120.0, 0.0, 10.2},
                                                                            {125.0, -3.4, 10.2},
                                                                            {300.0, -3.4, 10.2},
                                                                            {380.0, 0.0, 10.2}})};
}
}  // namespace

TEST_CASE("road profile: boundaries are piecewise linear and constant beyond the points",
          "[lanefree][road]") {
  const Road r = narrowing();
  CHECK(r.at(225.0).hi_m == Approx(8.5));  // half way down the taper: 10.2 - 1.7
  CHECK(r.at(225.0).lo_m == 0.0);
  CHECK(r.at(300.0).hi_m == 6.8);
  CHECK(r.at(375.0).hi_m == Approx(8.5));
  CHECK(r.at(-10.0).hi_m == 10.2);   // before the first point: the first point's
  CHECK(r.at(1000.0).hi_m == 10.2);  // after the last: the last's
  CHECK(r.min_width_m() == Approx(6.8));
  CHECK(r.extent().lo_m == 0.0);
  CHECK(r.extent().hi_m == 10.2);
  // The narrowest cross-section over an interval: its ends or a point inside it.
  CHECK(r.over(240.0, 260.0).hi_m == 6.8);                       // the point at 250
  CHECK(r.over(190.0, 210.0).hi_m == Approx(10.2 - 0.2 * 3.4));  // the end at 210
  CHECK(r.over(190.0, 195.0).hi_m == 10.2);
  CHECK(r.over(250.0, 350.0).hi_m == 6.8);  // both ends on points
  CHECK(r.over(350.0, 350.0).hi_m == 6.8);  // an empty stretch on a point: that point
  CHECK(r.over(375.0, 375.0).hi_m == Approx(8.5));
  CHECK(r.over(-50.0, 1000.0).hi_m == 6.8);         // beyond both ends: every point inside
  CHECK(r.over(1000.0, 1100.0).hi_m == 10.2);       // past the last point
  CHECK(r.over(-100.0, -50.0).hi_m == 10.2);        // before the first
  CHECK(r.over(100.0, 225.0).hi_m == Approx(8.5));  // the end half way down the taper
  const Road a = ramp();
  CHECK(a.at(340.0).lo_m == Approx(-1.7));
  CHECK(a.over(338.25, 341.75).lo_m == Approx(-3.4 + 41.75 / 80.0 * 3.4));
  CHECK(a.extent().lo_m == -3.4);
  CHECK(a.min_width_m() == Approx(10.2));
  // The constant road answers the same questions with its width.
  const Road c{};
  CHECK(c.at(123.0).lo_m == 0.0);
  CHECK(c.over(0.0, 500.0).hi_m == 10.2);
  CHECK(c.min_width_m() == 10.2);
}

TEST_CASE("road profile: a vehicle leaves the road where its rectangle crosses a boundary",
          "[lanefree][road]") {
  const Road a = ramp();
  // At x = 340 (3.5 m long, 1.6 m wide) the right boundary along the car is highest at its
  // front, x = 341.75: -1.625625 m.
  CHECK_FALSE(leaves_road(car(340.0, -0.8, 25.0), a));  // right side at -1.6
  CHECK(leaves_road(car(340.0, -0.85, 25.0), a));       // right side at -1.65
  CHECK_FALSE(leaves_road(car(200.0, -2.5, 25.0), a));  // in the acceleration area
  CHECK(leaves_road(car(100.0, -0.1, 25.0), a));        // no area yet at x = 100
  const Road n = narrowing();
  CHECK_FALSE(leaves_road(car(300.0, 6.0, 25.0), n));  // left side at 6.8: on the edge
  CHECK(leaves_road(car(300.0, 6.01, 25.0), n));
  CHECK_FALSE(leaves_road(car(450.0, 9.3, 25.0), n));  // open again
}

TEST_CASE("road profile: the MDP meets a narrowing where it is", "[lanefree][road]") {
  // The ego at x = 150, y = 9 (left side at 9.8), 25 m/s, on the narrowing. Going straight,
  // x = 150 + 6.25 k after k steps; the left boundary at its front, x + 1.75, falls below 9.8
  // once x + 1.75 > 200 + 50 * 0.4 / 3.4 = 205.88, i.e. x > 204.13: first at k = 9.
  LaneFreeDomain d(MdpParams{.boundary_lookahead_s = 0.0});
  const std::vector<Vehicle> none;
  NodeState s = d.reset(Scene{car(150.0, 9.0, 25.0, 0), none, narrowing()});
  REQUIRE(s.outcome == Outcome::none);
  for (int k = 1; k <= 8; ++k) {
    s = d.step(s, neutral_action);
    INFO("k = " << k << ", x = " << s.px_m);
    CHECK(s.outcome == Outcome::none);
  }
  s = d.step(s, neutral_action);
  CHECK(s.px_m == Approx(206.25));
  CHECK(s.outcome == Outcome::road_exit);
  // On the constant road the same path stays on the road.
  NodeState c = d.reset(Scene{car(150.0, 9.0, 25.0, 0), none, Road{}});
  for (int k = 1; k <= 9; ++k) c = d.step(c, neutral_action);
  CHECK(c.outcome == Outcome::none);
}

TEST_CASE("road profile: the road's field looks ahead for the narrowest cross-section",
          "[lanefree][road]") {
  // boundary_lookahead_s = 3 (the default): at x = 150, 25 m/s the window is
  // [148.25, 151.75 + 75] = [148.25, 226.75]; the left boundary there falls to
  // 10.2 - 26.75 / 50 * 3.4 = 8.381, 1.419 m below the ego's left side (9.8):
  // f_road = -1.419 / 1.6 = -0.886875.
  LaneFreeDomain d;
  REQUIRE(d.params().boundary_lookahead_s == 3.0);
  const std::vector<Vehicle> none;
  const NodeState root = d.reset(Scene{car(150.0, 9.0, 25.0, 0), none, narrowing()});
  CHECK(d.road_field(root) == Approx(-0.886875));
  CHECK(d.field_sum(root) == Approx(-0.886875));  // no neighbours
  // Where the whole window is wide enough, or further right, no field; at most -1.
  CHECK(d.road_field(d.reset(Scene{car(150.0, 7.0, 25.0, 0), none, narrowing()})) == 0.0);
  CHECK(d.road_field(d.reset(Scene{car(100.0, 9.0, 25.0, 0), none, narrowing()})) == 0.0);
  CHECK(d.road_field(d.reset(Scene{car(240.0, 9.4, 25.0, 0), none, narrowing()})) == -1.0);
  // A ramp vehicle in the acceleration area is pushed left before the taper: at x = 250,
  // 25 m/s, y = -1.7 (right side at -2.5) the window reaches 326.75, where the right
  // boundary is -3.4 + 26.75 / 80 * 3.4 = -2.263125: f = -(2.5 - 2.263125) / 1.6.
  const NodeState r = d.reset(Scene{car(250.0, -1.7, 25.0, 0), none, ramp()});
  CHECK(r.outcome == Outcome::none);
  CHECK(d.road_field(r) == Approx(-(2.5 - 2.263125) / 1.6));
  // None on the constant road, whatever the position.
  CHECK(d.road_field(d.reset(Scene{car(150.0, 9.4, 25.0, 0), none, Road{}})) == 0.0);
}

TEST_CASE("road profile: the road's field counted from the decision looks no further than it",
          "[lanefree][road]") {
  // The ego at x = 150, y = 9 (left side 9.8), 25 m/s on the narrowing, 3 s of look-ahead.
  // From every state (state): after 4 and 8 neutral steps (x = 175, 200) the window reaches
  // 251.75 and 276.75 m, past the taper's end (left 6.8 from 250 m): f = -min(1, 3 / 1.6) = -1.
  // From the decision (root): a state t = depth T into the search looks 3 - t s ahead, so the
  // window ends at 150 + 1.75 + 75 = 226.75 m from every state: -0.886875, the root's value.
  REQUIRE(MdpParams{}.boundary_lookahead_from == LookaheadAnchor::root);  // the default
  LaneFreeDomain state_from(MdpParams{.boundary_lookahead_from = LookaheadAnchor::state});
  LaneFreeDomain root_from;
  const std::vector<Vehicle> none;
  NodeState a = state_from.reset(Scene{car(150.0, 9.0, 25.0, 0), none, narrowing()});
  NodeState b = root_from.reset(Scene{car(150.0, 9.0, 25.0, 0), none, narrowing()});
  CHECK(state_from.road_field(a) == Approx(-0.886875));
  CHECK(root_from.road_field(b) == Approx(-0.886875));
  for (int k = 1; k <= 8; ++k) {
    a = state_from.step(a, neutral_action);
    b = root_from.step(b, neutral_action);
    REQUIRE(b.outcome == Outcome::none);
    if (k % 4 != 0) continue;
    INFO("k = " << k << ", x = " << b.px_m);
    CHECK(state_from.road_field(a) == -1.0);
    CHECK(root_from.road_field(b) == Approx(-0.886875));
  }
  // From t >= 3 s on no look-ahead at all: the root's own cross-section [148.25, 151.75] is
  // 10.2 m wide, so a state there 20 steps deep has no field; from every state it still has.
  NodeState deep = root_from.reset(Scene{car(150.0, 9.0, 25.0, 0), none, narrowing()});
  deep.depth = 20;
  CHECK(root_from.road_field(deep) == 0.0);
  CHECK(state_from.road_field(deep) == Approx(-0.886875));
  // A bad value is refused, naming the key.
  MdpParams bad;
  bad.boundary_lookahead_from = static_cast<LookaheadAnchor>(7);
  CHECK_THROWS_WITH(bad.validate(), Catch::Contains("boundary_lookahead_from"));
}

TEST_CASE("road profile: a profile that is the constant road gives the constant road's MDP",
          "[lanefree][road]") {
  // With the road's field off, a two-point profile [0, 10.2] must classify, reward and roll
  // out exactly as Road{}: from roots near both edges and off the road, along random paths.
  const Road flat{.profile = std::make_shared<const RoadProfile>(
                      std::vector<RoadPoint>{{0.0, 0.0, 10.2}, {500.0, 0.0, 10.2}})};
  const MdpParams p{.boundary_lookahead_s = 0.0};
  LaneFreeDomain a(p), b(p);
  const std::vector<Vehicle> others{car(130.0, 5.0, 20.0, 7), car(80.0, 9.0, 30.0, 8),
                                    car(110.0, 1.2, 26.0, 9)};
  lfmcts::DefaultRng pick(5);
  for (const double y : {0.9, 5.0, 9.3, 9.9, 0.5}) {  // the last two start off the road
    const Vehicle ego = car(100.0, y, 25.0, 0);
    NodeState s = a.reset(Scene{ego, others, Road{}});
    NodeState t = b.reset(Scene{ego, others, flat});
    REQUIRE(s == t);
    for (int k = 0; k < 30 && !a.is_terminal(s); ++k) {
      const auto act = static_cast<lfmcts::Action>(lfmcts::uniform_index(pick, action_count));
      s = a.step(s, act);
      t = b.step(t, act);
      REQUIRE(s == t);
      CHECK(a.reward(s) == b.reward(t));
      lfmcts::DefaultRng r1(k), r2(k);
      CHECK(a.evaluate(s, r1) == b.evaluate(t, r2));
    }
  }
}
