// Tests of lanefree/field.hpp and lanefree/reward.hpp, and of the domain's r_f and r.
#include <catch2/catch.hpp>
#include <lfmcts/lanefree/domain.hpp>
#include <vector>

using namespace lfmcts::lanefree;

namespace {
Vehicle car(double px, double py, double vx, double vd = 30.0, std::uint32_t id = 1) {
  return Vehicle{.px_m = px, .py_m = py, .vx_mps = vx, .desired_speed_mps = vd, .id = id};
}
}  // namespace

TEST_CASE("field: the ellipse by hand", "[lanefree][field]") {
  const MdpParams p{.field_standstill_gap_m = 2.0,
                    .field_time_headway_s = 0.5,
                    .field_closing_time_s = 1.0,
                    .field_lateral_margin_m = 0.5};
  // j ahead, ego faster: L = 3.5 + 2 + 0.5*30 + 1*(30-20) = 30.5, W = 1.6 + 0.5 = 2.1.
  CHECK(field_half_length_m(true, 30.0, 20.0, 3.5, p) == 30.5);
  CHECK(field_half_width_m(1.6, p) == 2.1);
  const double f = potential_field(15.25, 0.0, 30.0, 20.0, 3.5, 1.6, p);
  CHECK(f == -(1.0 - 0.25));  // (15.25/30.5)^2 = 1/4
  // j behind, j faster: follower is j; L = 3.5 + 2 + 0.5*36 + 1*(36-30) = 29.5.
  CHECK(field_half_length_m(false, 30.0, 36.0, 3.5, p) == 29.5);
  CHECK(potential_field(-29.5, 0.0, 30.0, 36.0, 3.5, 1.6, p) == 0.0);
  // Isotropic: the same pair seen from either vehicle gives the same value.
  const Vehicle i = car(100.0, 5.0, 30.0), j = car(80.0, 5.5, 36.0);
  CHECK(potential_field(i, j, p) == Approx(potential_field(j, i, p)));
  CHECK(potential_field(i, j, p) < 0.0);
}

TEST_CASE("field: zero at safe gaps, negative inside, bounded to -1 .. 0", "[lanefree][field]") {
  const MdpParams p{};
  const Vehicle ego = car(100.0, 5.0, 30.0);
  CHECK(potential_field(ego, car(100.0, 5.0, 30.0), p) == -1.0);  // centres coincide
  CHECK(potential_field(ego, car(160.0, 5.0, 30.0), p) == 0.0);   // far ahead
  CHECK(potential_field(ego, car(40.0, 5.0, 30.0), p) == 0.0);    // far behind
  CHECK(potential_field(ego, car(100.0, 8.0, 30.0), p) == 0.0);   // well aside
  CHECK(potential_field(ego, car(110.0, 5.0, 30.0), p) < 0.0);    // close ahead
  CHECK(potential_field(ego, car(90.0, 5.0, 30.0), p) < 0.0);     // close behind
  for (double dx = -60.0; dx <= 60.0; dx += 0.5)
    for (double dy = -6.0; dy <= 6.0; dy += 0.25)
      for (double vj : {0.0, 20.0, 35.0}) {
        const double f = potential_field(ego, car(100.0 + dx, 5.0 + dy, vj), p);
        CHECK((f >= -1.0 && f <= 0.0));
      }
  // A slower vehicle ahead repels from farther away than an equally fast one.
  CHECK(potential_field(ego, car(125.0, 5.0, 15.0), p) <
        potential_field(ego, car(125.0, 5.0, 30.0), p));
  // Monotone: closer is worse.
  CHECK(potential_field(ego, car(110.0, 5.0, 25.0), p) <
        potential_field(ego, car(120.0, 5.0, 25.0), p));
}

TEST_CASE("reward: each term by hand and equation 5", "[lanefree][reward]") {
  const MdpParams p{.collision_constant_d = 10.0,
                    .speed_epsilon_mps = 1.0,
                    .field_weight_alpha = 2.0,
                    .collision_weight_beta = 3.0,
                    .speed_weight_c = 4.0};
  CHECK(collision_term(false, 3, p) == 0.0);
  CHECK(collision_term(true, 4, p) == -2.5);
  CHECK(collision_term(true, 1, p) == -10.0);
  CHECK(collision_term(true, 0, p) == -10.0);  // n_s taken as >= 1
  CHECK(speed_term(30.0, 30.0, p) == 1.0);
  CHECK(speed_term(27.0, 30.0, p) == 0.25);
  CHECK(speed_term(33.0, 30.0, p) == 0.25);
  CHECK(combine_reward(-0.5, 0.0, 0.25, p).total == 2.0 * -0.5 + 4.0 * 0.25);
  CHECK(combine_reward(-0.5, -2.5, 0.25, p).total == 2.0 * -0.5 + 3.0 * -2.5);
}

TEST_CASE("reward: the domain's r_f and r on hand-made states", "[lanefree][reward]") {
  const MdpParams p{};
  const std::vector<Vehicle> others{car(110.0, 5.0, 25.0, 30.0, 1), car(130.0, 1.0, 25.0, 30.0, 2),
                                    car(90.0, 5.5, 35.0, 30.0, 3)};
  const Vehicle ego = car(100.0, 5.0, 28.0, 30.0, 0);
  LaneFreeDomain d(p);
  const NodeState root = d.reset(Scene{ego, others, Road{}});
  REQUIRE(root.outcome == Outcome::none);
  double expected = 0.0;
  for (const Vehicle& o : others) expected += potential_field(ego, o, p);
  CHECK(d.field_sum(root) == Approx(expected).epsilon(1e-12));
  const RewardTerms t = d.reward_terms(root);
  CHECK(t.collision == 0.0);
  CHECK(t.speed == 1.0 / 3.0);
  CHECK(t.total == Approx(expected + 1.0 / 3.0));

  // d_max prunes: with d_max = 15 only the vehicles 10 m away count.
  LaneFreeDomain near(MdpParams{.field_range_dmax_m = 15.0});
  const NodeState r2 = near.reset(Scene{ego, others, Road{}});
  CHECK(near.field_sum(r2) ==
        Approx(potential_field(ego, others[0], p) + potential_field(ego, others[2], p))
            .epsilon(1e-12));

  // A collision at depth n_s: r = alpha r_f + beta (-D / n_s), the speed term is dropped.
  NodeState hit = root;
  hit.px_m = 109.0;
  hit.outcome = Outcome::collision;
  hit.depth = 4;
  // At depth 4 (1 s) the neighbours moved by their speeds.
  Vehicle moved = d.ego_at(hit);
  double field4 = 0.0;
  for (std::size_t j = 0; j < d.observed_count(); ++j)
    field4 += potential_field(moved, d.predicted(j, 4), p);
  CHECK(d.reward(hit) == Approx(field4 - 10.0 / 4.0));
}

TEST_CASE("reward: vehicles behind count only with nudging", "[lanefree][reward][nudging]") {
  const Vehicle ego = car(100.0, 5.0, 28.0);
  const std::vector<Vehicle> behind{car(85.0, 5.0, 35.0, 35.0, 7)};
  LaneFreeDomain iso(MdpParams{.nudging = true});
  LaneFreeDomain front(MdpParams{.nudging = false});
  const NodeState a = iso.reset(Scene{ego, behind, Road{}});
  const NodeState b = front.reset(Scene{ego, behind, Road{}});
  CHECK(iso.field_sum(a) < 0.0);
  CHECK(front.field_sum(b) == 0.0);
  CHECK(iso.state_neighbour_count() == 1);
  CHECK(front.state_neighbour_count() == 0);
  CHECK(front.observed_count() == 1);  // still observed for the features
  // A vehicle ahead counts in both.
  const std::vector<Vehicle> ahead{car(115.0, 5.0, 20.0, 30.0, 8)};
  const NodeState c = iso.reset(Scene{ego, ahead, Road{}});
  const NodeState e = front.reset(Scene{ego, ahead, Road{}});
  CHECK(iso.field_sum(c) < 0.0);
  CHECK(front.field_sum(e) == iso.field_sum(c));
}
