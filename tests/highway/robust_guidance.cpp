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
