// Robust guidance (issue 30): the default nn-mcts must be able to overrule a confident prior that
// leads into a collision. A scene built so that the prior's favourite collides, and the shipped
// model on a stopped car, each against the earlier default (relative first-play urgency without
// floor or widening), which follows the prior.
#include <catch2/catch.hpp>
#include <string>
#include <vector>

#include "helpers.hpp"

using namespace hwtest;

namespace {

/// A prior provider that puts `mass` on one action and spreads the rest evenly.
struct Favourite {
  lfmcts::Action action;
  float mass;
  template <class D>
  void begin(const D&, const typename D::State&) noexcept {}
  template <class State>
  void priors(const lfmcts::ExpansionRequest<State>&, std::span<float> out) const noexcept {
    const float rest = (1.0f - mass) / static_cast<float>(out.size() - 1);
    for (std::size_t a = 0; a < out.size(); ++a) out[a] = a == action ? mass : rest;
  }
};

constexpr lfmcts::Action accelerate_hard = lf::action_index(4, 1);  // {+5, 0}
constexpr lfmcts::Action brake_hard = lf::action_index(0, 1);       // {-5, 0}

/// Under the MDP's own model (the neighbours at constant velocity), does `a` followed by hard
/// braking for 3 s end in a collision or a road exit?
bool unsafe(const lf::LaneFreeDomain& domain, const lf::NodeState& root, lfmcts::Action a) {
  lf::NodeState s = domain.step(root, a);
  for (int k = 0; k < 12 && !domain.is_terminal(s); ++k) s = domain.step(s, brake_hard);
  return domain.is_terminal(s);
}

/// The ego at 25 m/s, 15 m (bumper to bumper) behind a car at 15 m/s in the same place across
/// the road: accelerating hard closes the gap in under 1.2 s, braking hard keeps it above 5 m.
lf::Scene closing_scene() {
  const lf::Vehicle ego{
      .px_m = 100.0, .py_m = 5.1, .vx_mps = 25.0, .desired_speed_mps = 30.0, .id = 0};
  static const std::vector<lf::Vehicle> slow{
      {.px_m = 118.5, .py_m = 5.1, .vx_mps = 15.0, .desired_speed_mps = 15.0, .id = 1}};
  return lf::Scene{ego, slow, lf::Road{}};
}

/// How many of 20 seeds choose an unsafe action, with the planner configuration of `config`.
int unsafe_choices(const std::string& config, std::uint32_t iterations) {
  hw::HighwayConfig c = resolved(config);
  c.planner.config.search.iterations = iterations;
  lf::Planner planner(c.planner.config);
  lf::LaneFreeDomain probe(c.planner.config.mdp);
  const lf::Scene scene = closing_scene();
  const lf::NodeState root = probe.reset(scene);
  int bad = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    lfmcts::DefaultRng rng(seed);
    const lf::Decision d = planner.decide(scene, rng, Favourite{accelerate_hard, 0.99f});
    bad += unsafe(probe, root, d.action);
  }
  return bad;
}

}  // namespace

TEST_CASE("robust guidance: the scene makes the prior's favourite collide and leaves a way out",
          "[highway][robust]") {
  const hw::HighwayConfig c = resolved(R"({"planner": {"kind": "nn-mcts"}})");
  lf::LaneFreeDomain probe(c.planner.config.mdp);
  const lf::NodeState root = probe.reset(closing_scene());
  REQUIRE(root.outcome == lf::Outcome::none);
  CHECK(unsafe(probe, root, accelerate_hard));
  CHECK_FALSE(unsafe(probe, root, brake_hard));
}

TEST_CASE("robust guidance: default nn-mcts overrules a prior of 0.99 on a colliding action",
          "[highway][robust]") {
  const std::string nn_mcts = R"({"planner": {"kind": "nn-mcts"}})";
  for (const std::uint32_t n : {30u, 100u, 1000u}) {
    INFO(n << " iterations");
    CHECK(unsafe_choices(nn_mcts, n) == 0);
  }
  // The earlier default follows the prior into the collision: the scene needs the mechanism.
  const std::string before =
      R"({"planner": {"kind": "nn-mcts", "fpu_floor": null, "full_widening_visits": 0}})";
  CHECK(unsafe_choices(before, 100) >= 15);
}

TEST_CASE("robust guidance: the shipped model with default nn-mcts passes a stopped car",
          "[highway][robust]") {
  // The first 60 s of examples/scenarios/incident_stopped_car.json (5400 veh/h, a car stopped
  // in mid-road at x = 250 m), 100 iterations, seed 1. Overlaps: pairs of rectangles that
  // touch. Issue 30's target: no more than MCTS (nudging) at the same budget.
  auto overlaps = [](const std::string& planner) {
    hw::HighwayConfig c = resolved(R"({"demand": {"flow_veh_per_h": 5400},
      "simulation": {"duration_s": 60, "seed": 1},
      "vehicles": [{"id": 1, "x_m": 250, "y_m": 5.1, "vx_mps": 0, "controller": "constant"}],
      "planner": )" + planner + "}");
    c.planner.config.search.iterations = 100;
    hw::Simulator sim(c.simulation, hw::planner_maker(hw::planner_registry(), c.planner));
    sim.run();
    return sim.metrics().collisions;
  };
  const auto now = overlaps(R"({"kind": "nn-mcts"})");
  const auto search = overlaps(R"({"kind": "mcts-nudging"})");
  const auto before =
      overlaps(R"({"kind": "nn-mcts", "fpu_floor": null, "full_widening_visits": 0})");
  INFO("overlaps: default " << now << ", MCTS (nudging) " << search << ", earlier default "
                            << before);
  CHECK(now <= search);
  CHECK(before >= 10);
}

namespace {

/// The ego at 25 m/s right behind a car at 25 m/s in the same place across the road, `gap_m`
/// bumper to bumper (the vehicles are 3.5 m long). Owns the neighbour that the Scene refers to.
struct Tailgating {
  explicit Tailgating(double gap_m)
      : lead{{.px_m = 100.0 + 3.5 + gap_m,
              .py_m = 5.1,
              .vx_mps = 25.0,
              .desired_speed_mps = 25.0,
              .id = 1}} {}
  lf::Scene scene() const {
    const lf::Vehicle ego{
        .px_m = 100.0, .py_m = 5.1, .vx_mps = 25.0, .desired_speed_mps = 30.0, .id = 0};
    return lf::Scene{ego, lead, lf::Road{}};
  }
  std::vector<lf::Vehicle> lead;
};

/// The earlier default (relative first-play urgency 0.1 without floor or widening), which
/// follows a prior into a collision, with or without the dead-end check.
lf::PlannerConfig earlier_default(bool avoid_dead_ends) {
  hw::HighwayConfig c = resolved(
      std::string(R"({"planner": {"kind": "nn-mcts", "fpu_floor": null, "full_widening_visits": 0,
      "avoid_dead_ends": )") +
      (avoid_dead_ends ? "true" : "false") + "}}");
  c.planner.config.search.iterations = 100;
  return c.planner.config;
}

}  // namespace

TEST_CASE("avoid_dead_ends: a choice that collides at once is overruled", "[highway][robust]") {
  // 0.1 m behind: accelerating hard (+5 m/s^2 for T = 0.25 s) closes 5 * 0.25^2 / 2 = 0.156 m
  // and collides in the first step; keeping the speed or braking does not.
  const Tailgating tailgating(0.1);
  const lf::Scene scene = tailgating.scene();
  lf::LaneFreeDomain probe(earlier_default(false).mdp);
  const lf::NodeState root = probe.reset(scene);
  REQUIRE(root.outcome == lf::Outcome::none);
  REQUIRE(probe.step(root, accelerate_hard).outcome == lf::Outcome::collision);
  REQUIRE(probe.step(root, brake_hard).outcome == lf::Outcome::none);
  lf::Planner follows(earlier_default(false));
  lf::Planner checked(earlier_default(true));
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    INFO("seed " << seed);
    lfmcts::DefaultRng a(seed), b(seed);
    // Without the check the search follows the prior into the collision ...
    const lf::Decision d = follows.decide(scene, a, Favourite{accelerate_hard, 0.99f});
    CHECK(d.action == accelerate_hard);
    CHECK_FALSE(d.overruled);
    // ... with it, the same search's choice is replaced by an action that does not collide.
    const lf::Decision e = checked.decide(scene, b, Favourite{accelerate_hard, 0.99f});
    REQUIRE(e.search != nullptr);
    CHECK(e.search->action == accelerate_hard);
    CHECK(e.overruled);
    CHECK(probe.step(root, e.action).outcome == lf::Outcome::none);
    CHECK(e.visits == e.search->children[e.action].visits);
  }
}

TEST_CASE("avoid_dead_ends: a node whose every child collides is a dead end too",
          "[highway][robust]") {
  // 0.25 m behind: accelerating hard leaves 0.25 - 0.156 = 0.094 m after one step, at 26.25
  // m/s; from there even braking hard closes 1.25 * 0.25 - 5 * 0.25^2 / 2 = 0.156 m in the next
  // step, so every one of the 15 actions collides. Accelerating is a dead end one level down.
  const Tailgating tailgating(0.25);
  const lf::Scene scene = tailgating.scene();
  lf::LaneFreeDomain probe(earlier_default(false).mdp);
  const lf::NodeState root = probe.reset(scene);
  const lf::NodeState after = probe.step(root, accelerate_hard);
  REQUIRE(after.outcome == lf::Outcome::none);
  for (lfmcts::Action a = 0; a < lf::action_count; ++a) {
    INFO("action " << a);
    REQUIRE(probe.step(after, a).outcome == lf::Outcome::collision);
  }
  REQUIRE(probe.step(root, brake_hard).outcome == lf::Outcome::none);
  lf::Planner follows(earlier_default(false));
  lf::Planner checked(earlier_default(true));
  int followed = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    INFO("seed " << seed);
    lfmcts::DefaultRng a(seed), b(seed);
    followed +=
        follows.decide(scene, a, Favourite{accelerate_hard, 0.99f}).action == accelerate_hard;
    const lf::Decision e = checked.decide(scene, b, Favourite{accelerate_hard, 0.99f});
    CHECK(e.action != accelerate_hard);
    CHECK(e.overruled == (e.search->action == accelerate_hard));
    CHECK(probe.step(root, e.action).outcome == lf::Outcome::none);
  }
  CHECK(followed >= 15);  // the scene needs the check: the search alone follows the prior
}

TEST_CASE("avoid_dead_ends: off by default, read from the configuration", "[highway][config]") {
  CHECK_FALSE(resolved("{}").planner.config.avoid_dead_ends);
  CHECK_FALSE(resolved(R"({"planner": {"kind": "nn-mcts"}})").planner.config.avoid_dead_ends);
  CHECK(resolved(R"({"planner": {"avoid_dead_ends": true}})").planner.config.avoid_dead_ends);
  CHECK(hw::to_json(resolved(
            R"({"planner": {"avoid_dead_ends": true}})"))["planner"]["avoid_dead_ends"] == true);
  CHECK_THAT(error_of(R"({"planner": {"avoid_dead_ends": "yes"}})"),
             Catch::Contains("planner.avoid_dead_ends"));
}

TEST_CASE("avoid_dead_ends: overruled decisions reach the run's metrics and summary",
          "[highway][robust]") {
  // A planner whose every decision says it was overruled, and one from the registry's
  // conversion (to_agent_decision, which every searching kind uses).
  struct Overruled final : hw::AgentPlanner {
    hw::AgentDecision decide(const lf::Scene&, lfmcts::DefaultRng&) override {
      lf::Decision d;
      d.overruled = true;
      return hw::to_agent_decision(d);
    }
  };
  hw::HighwayConfig c = resolved(R"({"simulation": {"duration_s": 20, "seed": 1}})");
  hw::Simulator sim(c.simulation, maker<Overruled>());
  sim.run();
  const hw::RunMetrics m = sim.metrics();
  REQUIRE(m.decisions() > 0);
  CHECK(m.overruled_decisions == m.decisions());
  CHECK(hw::metrics_json(m)["overruled_decisions"] == m.decisions());
  // And a planner that never overrules counts none.
  hw::Simulator plain(c.simulation, maker<KeepVelocity>());
  plain.run();
  CHECK(plain.metrics().overruled_decisions == 0);
}
