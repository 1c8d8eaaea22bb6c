// Tests of lanefree/planner.hpp: the single-decision API and the behaviour it must show with
// the default parameters (fixed seeds; each requirement can fail).
#include <catch2/catch.hpp>
#include <cmath>
#include <lfmcts/lanefree/planner.hpp>
#include <vector>

using namespace lfmcts::lanefree;

namespace {
Vehicle car(double px, double py, double vx, double vd, std::uint32_t id) {
  return Vehicle{.px_m = px, .py_m = py, .vx_mps = vx, .desired_speed_mps = vd, .id = id};
}

/// Drives the ego for `decisions` steps among constant-velocity neighbours; returns the ego.
Vehicle drive(Planner& planner, Vehicle ego, std::vector<Vehicle> others, int decisions,
              std::uint64_t seed, std::vector<lfmcts::Action>* actions = nullptr) {
  const double step_s = planner.config().mdp.time_step_s;
  for (int k = 0; k < decisions; ++k) {
    lfmcts::DefaultRng rng(lfmcts::derive_seed(seed, k));
    const Decision d = planner.decide(Scene{ego, others, Road{}}, rng);
    if (actions) actions->push_back(d.action);
    advance(ego, d.ax_mps2, d.ay_mps2, step_s);
    for (Vehicle& o : others) advance(o, 0.0, 0.0, step_s);
  }
  return ego;
}
}  // namespace

TEST_CASE("planner: a decision reports its action and statistics", "[lanefree][planner]") {
  Planner planner(PlannerConfig{.search = {.iterations = 300}});
  const std::vector<Vehicle> others{car(130.0, 5.0, 20.0, 20.0, 1)};
  lfmcts::DefaultRng rng(1);
  const Decision d = planner.decide(Scene{car(100.0, 5.0, 25.0, 30.0, 0), others, Road{}}, rng);
  REQUIRE(d.action < action_count);
  CHECK(d.ax_mps2 == acceleration(d.action).ax_mps2);
  CHECK(d.ay_mps2 == acceleration(d.action).ay_mps2);
  CHECK(d.iterations == 300);
  REQUIRE(d.search != nullptr);
  CHECK(d.search->action == d.action);
  CHECK(d.search->children.size() == 15);
  CHECK(d.visits == d.search->children[d.action].visits);
  CHECK(d.nodes >= 16);
  CHECK(d.max_depth >= 1);
  // Same seed, same decision, also with a reused planner.
  lfmcts::DefaultRng again(1);
  const Decision e = planner.decide(Scene{car(100.0, 5.0, 25.0, 30.0, 0), others, Road{}}, again);
  CHECK(e.action == d.action);
  CHECK(e.q == d.q);
  CHECK(e.nodes == d.nodes);
}

TEST_CASE("planner: PUCT variant 4 with a prior provider", "[lanefree][planner]") {
  Planner planner(
      PlannerConfig{.search = {.iterations = 400}, .policy = PolicyKind::puct_variant_4});
  const std::vector<Vehicle> none;
  const Scene scene{car(100.0, 5.1, 25.0, 30.0, 0), none, Road{}};
  lfmcts::DefaultRng rng(3);
  CHECK(planner.decide(scene, rng).action < action_count);
  // A prior that puts all mass on keep/straight and is seen at every expansion.
  std::uint64_t calls = 0;
  lfmcts::CallablePrior prior([&](const NodeState&, std::span<float> out) {
    ++calls;
    for (float& p : out) p = 0.0f;
    out[neutral_action] = 1.0f;
  });
  const Decision d = planner.decide(scene, rng, prior);
  CHECK(calls == prior.calls());
  CHECK(calls >= 1);
  CHECK(d.search->children[neutral_action].prior == 1.0f);
}

TEST_CASE("behaviour: on a free road below its desired speed the ego accelerates",
          "[lanefree][behaviour]") {
  const std::vector<Vehicle> none;
  for (bool nudging : {true, false}) {
    Planner planner(PlannerConfig{.mdp = {.nudging = nudging}});
    for (std::uint64_t seed = 1; seed <= 10; ++seed) {
      lfmcts::DefaultRng rng(seed);
      const Decision d = planner.decide(Scene{car(100.0, 5.1, 25.0, 30.0, 0), none, Road{}}, rng);
      INFO("seed " << seed << " nudging " << nudging << " action " << action_name(d.action));
      CHECK(d.ax_mps2 > 0.0);
    }
  }
}

TEST_CASE("behaviour: above its desired speed the ego slows down", "[lanefree][behaviour]") {
  const std::vector<Vehicle> none;
  Planner planner;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    lfmcts::DefaultRng rng(seed);
    const Decision d = planner.decide(Scene{car(100.0, 5.1, 34.0, 28.0, 0), none, Road{}}, rng);
    INFO("seed " << seed << " action " << action_name(d.action));
    CHECK(d.ax_mps2 < 0.0);
  }
}

TEST_CASE("behaviour: a much slower vehicle ahead makes the ego brake or move aside",
          "[lanefree][behaviour]") {
  // 30 m ahead at 15 m/s, ego at 25 m/s: 7.5 m/s closing... at 10 m/s closing the gap of
  // 26.5 m is gone in 2.65 s unless the ego reacts.
  const std::vector<Vehicle> slow{car(130.0, 5.1, 15.0, 15.0, 1)};
  for (bool nudging : {true, false}) {
    Planner planner(PlannerConfig{.mdp = {.nudging = nudging}});
    int collisions = 0;
    for (std::uint64_t seed = 1; seed <= 10; ++seed) {
      lfmcts::DefaultRng rng(seed);
      const Vehicle ego = car(100.0, 5.1, 25.0, 30.0, 0);
      const Decision d = planner.decide(Scene{ego, slow, Road{}}, rng);
      INFO("seed " << seed << " nudging " << nudging << " action " << action_name(d.action));
      CHECK((d.ax_mps2 < 0.0 || d.ay_mps2 != 0.0));
      // And over 4 s of driving it never runs into it.
      Vehicle e = ego;
      std::vector<Vehicle> o = slow;
      for (int k = 0; k < 16; ++k) {
        lfmcts::DefaultRng r(lfmcts::derive_seed(seed, k));
        const Decision dk = planner.decide(Scene{e, o, Road{}}, r);
        advance(e, dk.ax_mps2, dk.ay_mps2, 0.25);
        advance(o[0], 0.0, 0.0, 0.25);
        collisions += vehicles_overlap(e, o[0]) ? 1 : 0;
        CHECK_FALSE(leaves_road(e, Road{}));
      }
    }
    CHECK(collisions == 0);
  }
}

TEST_CASE("behaviour: never an action that collides in one step when a safe one exists",
          "[lanefree][behaviour]") {
  // Random close encounters; only scenes where some but not all one-step successors collide.
  lfmcts::DefaultRng scenes(2024);
  Planner planner;
  LaneFreeDomain probe;
  int tested = 0;
  for (int i = 0; i < 20000 && tested < 40; ++i) {
    const Vehicle ego = car(100.0, lfmcts::uniform_real(scenes, 2.0, 8.2),
                            lfmcts::uniform_real(scenes, 15.0, 30.0), 30.0, 0);
    std::vector<Vehicle> others;
    const int n = 1 + static_cast<int>(lfmcts::uniform_index(scenes, 3));
    for (int j = 0; j < n; ++j)
      others.push_back(car(100.0 + lfmcts::uniform_real(scenes, -12.0, 12.0),
                           ego.py_m + lfmcts::uniform_real(scenes, -3.0, 3.0),
                           lfmcts::uniform_real(scenes, 10.0, 30.0), 30.0, j + 1u));
    const Scene scene{ego, others, Road{}};
    const NodeState root = probe.reset(scene);
    if (root.outcome != Outcome::none) continue;
    int unsafe = 0;
    for (lfmcts::Action a = 0; a < action_count; ++a)
      unsafe += probe.is_terminal(probe.step(root, a));
    if (unsafe == 0 || unsafe == static_cast<int>(action_count)) continue;
    ++tested;
    lfmcts::DefaultRng rng(static_cast<std::uint64_t>(i));
    const Decision d = planner.decide(scene, rng);
    INFO("scene " << i << " action " << action_name(d.action) << " unsafe " << unsafe);
    CHECK_FALSE(probe.is_terminal(probe.step(root, d.action)));
  }
  CHECK(tested == 40);
}

TEST_CASE("behaviour: a faster vehicle close behind: nudging gives way, front-only does not react",
          "[lanefree][behaviour][nudging]") {
  // The ego drives at its desired speed 25 m/s; a vehicle 30 m behind at 35 m/s would reach it
  // (touch its rear) in 2.65 s. Within 10 decisions (2.5 s) the nudging ego must move out of its
  // way laterally by at least 1.6 m, a full vehicle width, in every seed. The front-only ego must
  // drive exactly as on an empty road as long as the follower is behind it (until it comes
  // alongside, after 11 steps): it does not see it.
  const Vehicle ego = car(100.0, 5.1, 25.0, 25.0, 0);
  const std::vector<Vehicle> fast{car(70.0, 5.1, 35.0, 35.0, 1)};
  const std::vector<Vehicle> none;
  Planner nudging(PlannerConfig{.mdp = {.nudging = true}});
  Planner front_only(PlannerConfig{.mdp = {.nudging = false}});
  int gave_way = 0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    std::vector<lfmcts::Action> trace;
    const Vehicle a = drive(nudging, ego, fast, 10, seed, &trace);
    INFO("seed " << seed << " nudging ego dy = " << a.py_m - ego.py_m);
    for (lfmcts::Action x : trace) UNSCOPED_INFO(action_name(x));
    gave_way += std::abs(a.py_m - ego.py_m) >= 1.6 ? 1 : 0;
    std::vector<lfmcts::Action> with_follower, alone;
    const Vehicle b = drive(front_only, ego, fast, 10, seed, &with_follower);
    const Vehicle c = drive(front_only, ego, none, 10, seed, &alone);
    CHECK(with_follower == alone);
    CHECK(b.py_m == c.py_m);
    CHECK(std::abs(a.py_m - ego.py_m) >= 1.6);
  }
  CHECK(gave_way == 10);
}

TEST_CASE("planner: AlphaZero PUCT with relative first-play urgency", "[lanefree][planner]") {
  const PlannerConfig config{.search = {.iterations = 300, .fpu = lfmcts::Fpu::relative(0.2)},
                             .policy = PolicyKind::puct_alphazero,
                             .alphazero_c = 2.0};
  Planner planner(config);
  const std::vector<Vehicle> none;
  const Scene scene{car(100.0, 5.1, 25.0, 30.0, 0), none, Road{}};
  // A prior with all its mass on one action: AlphaZero's exploration term then only ever favours
  // that action, and with relative FPU the others are not tried just for being unvisited.
  lfmcts::CallablePrior prior([](const NodeState&, std::span<float> out) {
    for (float& p : out) p = 0.0f;
    out[neutral_action] = 1.0f;
  });
  lfmcts::DefaultRng rng(5);
  const Decision d = planner.decide(scene, rng, prior);
  REQUIRE(d.search != nullptr);
  CHECK(d.iterations == 300);
  CHECK(d.search->children[neutral_action].visits > 150);
  CHECK_THROWS_WITH(PlannerConfig{.alphazero_c = -1.0}.validate(),
                    Catch::Matchers::Contains("alphazero_c"));
}
