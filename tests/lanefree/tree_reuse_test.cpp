// Tree reuse in lanefree::Planner (PlannerConfig::tree_reuse): a planner that decides for one
// vehicle goes on from the chosen child's subtree when the new scene is the predicted one,
// within the tolerances, and searches a new tree otherwise.
#include <catch2/catch.hpp>
#include <lfmcts/lanefree/planner.hpp>
#include <stdexcept>
#include <vector>

using namespace lfmcts::lanefree;

namespace {

Vehicle car(double px, double py, double vx, std::uint32_t id) {
  return Vehicle{.px_m = px, .py_m = py, .vx_mps = vx, .desired_speed_mps = 30.0, .id = id};
}

PlannerConfig reusing(double position_m = 0.05, double speed_mps = 0.05) {
  return PlannerConfig{
      .mdp = {.nudging = true},
      .search = {.iterations = 300},
      .tree_reuse = {
          .enabled = true, .position_tolerance_m = position_m, .speed_tolerance_mps = speed_mps}};
}

/// One step later: the ego moved by the decision, each neighbour with acceleration `ax_mps2`.
struct NextScene {
  Vehicle ego;
  std::vector<Vehicle> others;
};
NextScene step_scene(const Vehicle& ego, const std::vector<Vehicle>& others, const Decision& d,
                     double ax_mps2, double step_s) {
  NextScene n{advanced(ego, d.ax_mps2, d.ay_mps2, step_s), others};
  for (Vehicle& o : n.others) advance(o, ax_mps2, 0.0, step_s);
  return n;
}

}  // namespace

TEST_CASE("tree reuse: the predicted scene goes on from the kept subtree",
          "[lanefree][planner][reuse]") {
  Planner planner(reusing());
  const double step_s = planner.config().mdp.time_step_s;
  const Vehicle ego = car(100.0, 5.0, 25.0, 0);
  const std::vector<Vehicle> others{car(125.0, 5.5, 22.0, 1), car(80.0, 3.0, 27.0, 2)};
  lfmcts::DefaultRng rng(1);
  const Decision first = planner.decide(Scene{ego, others, Road{}}, rng);
  CHECK_FALSE(first.reused);
  const std::uint32_t kept_visits = first.visits;
  REQUIRE(kept_visits > 0);

  // Constant velocity, as the tree predicted: the next decision starts from the kept child.
  const NextScene next = step_scene(ego, others, first, 0.0, step_s);
  const Decision second = planner.decide(Scene{next.ego, next.others, Road{}}, rng);
  CHECK(second.reused);
  CHECK(second.iterations == 300);
  CHECK(planner.nodes()[0].visits == kept_visits + 300);
  CHECK(planner.reuse_counts().reused == 1);
  CHECK(planner.reuse_counts().fresh == 1);
  // The kept root holds the observed ego.
  CHECK(planner.states()[0].px_m == next.ego.px_m);
  CHECK(planner.states()[0].vx_mps == next.ego.vx_mps);
  CHECK(planner.states()[0].depth == 0);
}

TEST_CASE("tree reuse: a scene off the prediction searches a new tree, as without reuse",
          "[lanefree][planner][reuse]") {
  const Vehicle ego = car(100.0, 5.0, 25.0, 0);
  const std::vector<Vehicle> others{car(125.0, 5.5, 22.0, 1), car(80.0, 3.0, 27.0, 2)};
  const double step_s = PlannerConfig{}.mdp.time_step_s;

  // A new scene in which each neighbour accelerated by `ax` during the step, and the decision
  // for it of a reusing planner that saw the first scene.
  auto second_decision = [&](Planner& planner, double ax, std::vector<Vehicle>* extra = nullptr) {
    lfmcts::DefaultRng rng(7);
    const Decision first = planner.decide(Scene{ego, others, Road{}}, rng);
    NextScene next = step_scene(ego, others, first, ax, step_s);
    if (extra) next.others.insert(next.others.end(), extra->begin(), extra->end());
    lfmcts::DefaultRng second_rng(8);
    return std::pair{planner.decide(Scene{next.ego, next.others, Road{}}, second_rng), next};
  };

  SECTION("neighbours that braked at 1 m/s^2: 0.25 m/s off, beyond 0.05 m/s") {
    Planner planner(reusing());
    const auto [d, next] = second_decision(planner, -1.0);
    CHECK_FALSE(d.reused);
    // The same decision as a planner without reuse that sees only the second scene.
    PlannerConfig plain_config = reusing();
    plain_config.tree_reuse.enabled = false;
    Planner plain(plain_config);
    lfmcts::DefaultRng rng(8);
    const Decision e = plain.decide(Scene{next.ego, next.others, Road{}}, rng);
    CHECK(e.action == d.action);
    CHECK(e.q == d.q);
    CHECK(e.nodes == d.nodes);
    CHECK(plain.nodes()[0].visits == planner.nodes()[0].visits);
  }
  SECTION("the same braking within a 0.3 m/s and 0.05 m tolerance is reused") {
    // 1 m/s^2 over 0.25 s: 0.25 m/s and 0.03125 m off.
    Planner planner(reusing(0.05, 0.3));
    CHECK(second_decision(planner, -1.0).first.reused);
  }
  SECTION("a position tolerance below the 0.03125 m miss is not") {
    Planner planner(reusing(0.03, 0.3));
    CHECK_FALSE(second_decision(planner, -1.0).first.reused);
  }
  SECTION("a neighbour that came into view") {
    Planner planner(reusing());
    std::vector<Vehicle> newcomer{car(140.0, 8.0, 20.0, 9)};
    CHECK_FALSE(second_decision(planner, 0.0, &newcomer).first.reused);
  }
  SECTION("another ego") {
    Planner planner(reusing());
    lfmcts::DefaultRng rng(7);
    const Decision first = planner.decide(Scene{ego, others, Road{}}, rng);
    NextScene next = step_scene(ego, others, first, 0.0, step_s);
    next.ego.id = 5;
    CHECK_FALSE(planner.decide(Scene{next.ego, next.others, Road{}}, rng).reused);
  }
  SECTION("forget() drops the prediction") {
    Planner planner(reusing());
    lfmcts::DefaultRng rng(7);
    const Decision first = planner.decide(Scene{ego, others, Road{}}, rng);
    const NextScene next = step_scene(ego, others, first, 0.0, step_s);
    planner.forget();
    CHECK_FALSE(planner.decide(Scene{next.ego, next.others, Road{}}, rng).reused);
  }
}

TEST_CASE("tree reuse: off by default", "[lanefree][planner][reuse]") {
  Planner planner(PlannerConfig{.search = {.iterations = 100}});
  const Vehicle ego = car(100.0, 5.0, 25.0, 0);
  const std::vector<Vehicle> none;
  lfmcts::DefaultRng rng(1);
  const Decision first = planner.decide(Scene{ego, none, Road{}}, rng);
  const Vehicle next = advanced(ego, first.ax_mps2, first.ay_mps2, 0.25);
  CHECK_FALSE(planner.decide(Scene{next, none, Road{}}, rng).reused);
  CHECK(planner.nodes()[0].visits == 100);
  CHECK(planner.reuse_counts().reused == 0);
}

TEST_CASE("tree reuse: bad tolerances are refused, naming the field",
          "[lanefree][planner][reuse]") {
  using Catch::Matchers::Contains;
  CHECK_THROWS_WITH(Planner(reusing(-0.1, 0.05)), Contains("tree_reuse.position_tolerance_m"));
  CHECK_THROWS_WITH(Planner(reusing(0.05, std::nan(""))),
                    Contains("tree_reuse.speed_tolerance_mps"));
}
