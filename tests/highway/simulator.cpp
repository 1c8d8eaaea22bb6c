#include <atomic>
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "helpers.hpp"

using namespace hwtest;

namespace {}  // namespace

TEST_CASE("simulator: constant-speed vehicles, metrics computed by hand", "[highway][metrics]") {
  // A: x 0 -> 500 at 25 m/s: on the road at t = 0 .. 19.75 (80 samples), exits at t = 20.
  // B: x 100 -> 500 at 32 m/s: 50 samples (t = 0 .. 12.25), exits at t = 12.5.
  hw::Simulator sim(scripted({{vehicle(1, 0.0, 2.0, 25.0, 25.0), constant},
                              {vehicle(2, 100.0, 6.0, 32.0, 25.0), constant}},
                             30.0),
                    {});
  sim.run();
  const hw::RunMetrics m = sim.metrics();
  CHECK(m.steps == 120);
  CHECK(m.simulated_time_s == 30.0);
  CHECK(m.vehicles_exited == 2);
  CHECK(m.vehicles_entered == 0);
  CHECK(m.scripted_vehicles == 2);
  CHECK(m.vehicles_on_road == 0);
  CHECK(m.vehicle_steps == 130);
  CHECK(m.mean_speed_mps() == Approx((80 * 25.0 + 50 * 32.0) / 130.0));
  // Delays: A 20 - 500/25 = 0; B 12.5 - 400/25 = -3.5 (faster than desired).
  CHECK(m.mean_delay_s() == Approx(-1.75));
  CHECK(m.decisions() == 0);
  CHECK(m.collisions == 0);
  const auto trips = sim.trips();
  REQUIRE(trips.size() == 2);
  for (const hw::Trip& t : trips) {
    REQUIRE(t.exited());
    if (t.id == 1) {
      CHECK(t.exit_time_s == Approx(20.0));
      CHECK(t.delay_s(500.0) == Approx(0.0).margin(1e-9));
      CHECK(t.mean_speed_mps() == Approx(25.0));
      CHECK(t.speed_samples == 80);
    } else {
      CHECK(t.exit_time_s == Approx(12.5));
      CHECK(t.delay_s(500.0) == Approx(-3.5));
      CHECK(t.mean_speed_mps() == Approx(32.0));
    }
  }
}

TEST_CASE("simulator: exit time is interpolated inside the step", "[highway][exit]") {
  // x 490 at 30 m/s: passes 500 after 1/3 s, in the step [0.25, 0.5).
  hw::Simulator sim(scripted({{vehicle(7, 490.0, 5.0, 30.0, 30.0), constant}}, 1.0), {});
  sim.step();
  CHECK(sim.agents().size() == 1);
  sim.step();
  CHECK(sim.agents().empty());
  CHECK(sim.metrics().vehicles_exited == 1);
  REQUIRE(sim.trips()[0].exited());
  CHECK(sim.trips()[0].exit_time_s == Approx(1.0 / 3.0));
  CHECK(sim.trips()[0].delay_s(500.0) == Approx(0.0).margin(1e-12));
}

TEST_CASE("simulator: a pair overlapping for 3 steps counts one collision",
          "[highway][collision]") {
  // b 5 m ahead, a 10 m/s faster, same lane: dx = 5 - 2.5k overlaps for k = 1, 2, 3 only.
  hw::Simulator sim(
      scripted({{vehicle(1, 100.0, 5.0, 35.0), constant}, {vehicle(2, 105.0, 5.0, 25.0), constant}},
               3.0),
      {});
  std::vector<std::uint64_t> counts;
  int overlapping_steps = 0;
  while (!sim.done()) {
    sim.step();
    counts.push_back(sim.metrics().collisions);
    if (sim.agents().size() == 2 &&
        lf::vehicles_overlap(sim.agents()[0].vehicle, sim.agents()[1].vehicle))
      ++overlapping_steps;
  }
  CHECK(overlapping_steps == 3);
  CHECK(counts.front() == 1);
  CHECK(counts.back() == 1);
  const auto trips = sim.trips();
  CHECK(trips[0].collisions == 1);
  CHECK(trips[1].collisions == 1);
}

TEST_CASE("simulator: a pair that separates and overlaps again counts again",
          "[highway][collision]") {
  // a oscillates laterally around y = 4 (amplitude ~0.5 m); b rides alongside at y = 5.9, so a
  // overlaps b near each top of its swing. Count onsets independently from the states.
  hw::SimulationConfig c = scripted(
      {{vehicle(1, 100.0, 4.0, 25.0), planner}, {vehicle(2, 100.0, 5.9, 25.0), constant}}, 12.0);
  c.vehicles[0].vehicle.vy_mps = 1.0;
  hw::Simulator sim(c, maker<LateralOscillator>(4.0));
  bool was = false;
  std::uint64_t onsets = 0;
  while (!sim.done()) {
    sim.step();
    const bool now = lf::vehicles_overlap(sim.agents()[0].vehicle, sim.agents()[1].vehicle);
    onsets += now && !was;
    was = now;
    REQUIRE(sim.metrics().collisions == onsets);
  }
  CHECK(onsets >= 2);
  CHECK(sim.metrics().decisions() == sim.metrics().steps);  // only a plans
}

TEST_CASE("simulator: leaving the road is a boundary event, the vehicle is clamped back",
          "[highway][boundary]") {
  // Drifts right at 1 m/s from y = 1.0: its edge passes y = 0 after 0.2 s.
  hw::SimulationConfig c = scripted({{vehicle(1, 100.0, 1.0, 25.0), constant}}, 2.0);
  c.vehicles[0].vehicle.vy_mps = -1.0;
  hw::Simulator sim(c, {});
  sim.run();
  CHECK(sim.metrics().boundary_events == 1);  // once: clamped with vy = 0, it stays on the edge
  CHECK(sim.agents()[0].vehicle.py_m == Approx(0.8));
  CHECK(sim.agents()[0].vehicle.vy_mps == 0.0);
  CHECK(sim.trips()[0].boundary_events == 1);
}

TEST_CASE("simulator: capacity exceeded during a run is a clear error (on_full = fail)",
          "[highway][ring]") {
  hw::SimulationConfig c;
  c.capacity = 5;
  c.duration_s = 60.0;
  c.demand.flow_veh_per_h = 12000.0;
  c.on_full = hw::FullRoadAction::fail;
  hw::Simulator sim(c, maker<KeepVelocity>());
  REQUIRE_THROWS_AS(sim.run(), hw::CapacityError);
  hw::Simulator again(c, maker<KeepVelocity>());
  REQUIRE_THROWS_WITH(again.run(), Catch::Contains("simulation.capacity = 5 exceeded"));
}

TEST_CASE("simulator: a full road ends the run where the next vehicle was due (on_full = stop)",
          "[highway][ring]") {
  // 12000 veh/h at 25 m/s: none of the first vehicles reaches the end of the 500-m road (20 s)
  // before the sixth is due, so a road for 5 fills then.
  hw::SimulationConfig c;
  c.duration_s = 60.0;
  c.demand.flow_veh_per_h = 12000.0;
  REQUIRE(c.on_full == hw::FullRoadAction::stop);  // the default
  hw::SimulationConfig roomy = c;                  // the same run with room for everyone
  c.capacity = 5;
  hw::Simulator sim(c, maker<KeepVelocity>());
  sim.run();
  hw::Simulator all(roomy, maker<KeepVelocity>());
  all.run();
  const hw::RunMetrics m = sim.metrics();
  REQUIRE(sim.done());
  REQUIRE(sim.road_full());
  REQUIRE(all.trips().size() > 6);
  REQUIRE(all.trips()[4].entry_time_s < 20.0);
  // The road filled when the sixth vehicle of the roomy run entered, and the run ended with
  // that step: the first five trips are the roomy run's, the sixth waits at the entrance.
  CHECK(m.road_full_at_s == all.trips()[5].entry_time_s);
  CHECK(m.simulated_time_s == m.road_full_at_s + c.time_step_s);
  CHECK(m.steps == static_cast<std::uint64_t>(std::llround(m.simulated_time_s / c.time_step_s)));
  CHECK(m.steps < sim.total_steps());
  REQUIRE(sim.trips().size() == 5);
  for (std::size_t i = 0; i < 5; ++i) {
    CHECK(sim.trips()[i].entry_time_s == all.trips()[i].entry_time_s);
    CHECK(sim.trips()[i].id == all.trips()[i].id);
  }
  CHECK(m.vehicles_on_road == 5);
  CHECK(m.vehicles_entered == 5);
  CHECK(m.insertion_backlog >= 1);
  CHECK(m.vehicles_balance());
  // The roomy run never filled its road and ran every step.
  CHECK(std::isnan(all.metrics().road_full_at_s));
  CHECK_FALSE(all.road_full());
  CHECK(all.steps_done() == all.total_steps());
}

TEST_CASE("simulator: scenes hold the vehicles within the view range on both sides",
          "[highway][scene]") {
  struct Recorder final : hw::AgentPlanner {
    std::vector<std::uint32_t>* seen;
    explicit Recorder(std::vector<std::uint32_t>* s) : seen(s) {}
    hw::AgentDecision decide(const lf::Scene& scene, lfmcts::DefaultRng&) override {
      if (scene.ego.id == 3)
        for (const lf::Vehicle& v : scene.neighbours) seen->push_back(v.id);
      return {};
    }
  };
  std::vector<std::uint32_t> seen;
  hw::SimulationConfig c = scripted({{vehicle(1, 300.0, 2.0, 25.0), constant},
                                     {vehicle(2, 240.0, 2.0, 25.0), constant},
                                     {vehicle(3, 200.0, 2.0, 25.0), planner},
                                     {vehicle(4, 151.0, 2.0, 25.0), constant},
                                     {vehicle(5, 149.0, 5.0, 25.0), constant}},
                                    0.25);
  hw::Simulator sim(c, [&] { return std::make_unique<Recorder>(&seen); });
  sim.step();
  // view range 50 m (MdpParams default): 2 (40 m ahead) and 4 (49 m behind), not 1 nor 5.
  std::sort(seen.begin(), seen.end());
  CHECK(seen == std::vector<std::uint32_t>{2, 4});
}

TEST_CASE("simulator: same seed, same run on 1 and 3 threads", "[highway][determinism]") {
  auto run = [](std::size_t threads) {
    hw::SimulationConfig c;
    c.duration_s = 30.0;
    c.threads = threads;
    c.seed = 42;
    c.demand.flow_veh_per_h = 9400.0;
    hw::Simulator sim(c, maker<RandomAction>());
    std::vector<double> states;
    while (!sim.done()) {
      sim.step();
      for (std::size_t i = 0; i < sim.agents().size(); ++i) {
        const lf::Vehicle& v = sim.agents()[i].vehicle;
        states.insert(states.end(), {double(v.id), v.px_m, v.py_m, v.vx_mps, v.vy_mps});
      }
    }
    return std::pair{states, sim.metrics()};
  };
  const auto [s1, m1] = run(1);
  const auto [s3, m3] = run(3);
  CHECK(s1 == s3);
  CHECK(m1.collisions == m3.collisions);
  CHECK(m1.boundary_events == m3.boundary_events);
  CHECK(m1.vx_sum_mps == m3.vx_sum_mps);
  CHECK(m1.delay_sum_s == m3.delay_sum_s);
  CHECK(m1.vehicles_entered == m3.vehicles_entered);
  CHECK(m1.decisions() == m3.decisions());
  const auto [s1b, m1b] = run(1);  // and again: reproducible
  CHECK(s1 == s1b);
}

namespace {
/// A 5 s MCTS run at 9400 veh/h on `threads` threads: every vehicle's x, y and action at every
/// step, and the decisions that went on from a kept tree.
std::pair<std::vector<double>, std::uint64_t> mcts_run(std::size_t threads,
                                                       lf::TreeReuse reuse = {}) {
  hw::HighwayConfig c;
  c.simulation.duration_s = 5.0;
  c.simulation.threads = threads;
  c.simulation.demand.flow_veh_per_h = 9400.0;
  c.planner.config.search.iterations = 30;
  c.planner.config.tree_reuse = reuse;
  hw::resolve(c, hw::planner_registry());
  hw::Simulator sim(c.simulation, hw::planner_maker(hw::planner_registry(), c.planner));
  std::vector<double> states;
  while (!sim.done()) {
    sim.step();
    for (std::size_t i = 0; i < sim.agents().size(); ++i) {
      const auto& a = sim.agents()[i];
      states.insert(states.end(), {a.vehicle.px_m, a.vehicle.py_m, double(a.action)});
    }
  }
  return {states, sim.metrics().reused_decisions};
}
}  // namespace

TEST_CASE("simulator: MCTS agents give the same run on 1 and 2 threads",
          "[highway][determinism][mcts]") {
  CHECK(mcts_run(1).first == mcts_run(2).first);
}

namespace {
/// Keeps per vehicle its id and its decision count; checks the slot it gets is the vehicle's.
class CountingMemory final : public hw::AgentPlanner {
 public:
  struct Memory final : hw::AgentMemory {
    explicit Memory(std::uint32_t vehicle) : id(vehicle) { ++live; }
    ~Memory() override { --live; }
    std::uint32_t id;
    std::uint64_t decisions = 0;
    static inline std::atomic<long> live{0};
  };
  static inline std::atomic<long> wrong_slot{0};
  hw::AgentDecision decide(const lf::Scene&, lfmcts::DefaultRng&) override {
    ++wrong_slot;  // never called: uses_memory() is true
    return {};
  }
  bool uses_memory() const noexcept override { return true; }
  hw::AgentDecision decide_with_memory(const lf::Scene& scene, lfmcts::DefaultRng&,
                                       std::unique_ptr<hw::AgentMemory>& memory) override {
    if (!memory) memory = std::make_unique<Memory>(scene.ego.id);
    auto& m = static_cast<Memory&>(*memory);
    if (m.id != scene.ego.id) ++wrong_slot;
    ++m.decisions;
    // Keep lane, hold speed: a vehicle's decisions are its steps on the road.
    return {0.0, 0.0, static_cast<std::int32_t>(lf::neutral_action), nullptr, m.decisions > 1};
  }
};
}  // namespace

TEST_CASE("simulator: a planner's per-vehicle memory follows its vehicle and leaves with it",
          "[highway][memory][pool]") {
  for (std::size_t threads : {1, 2}) {
    CAPTURE(threads);
    CountingMemory::wrong_slot = 0;
    {
      hw::SimulationConfig c;
      c.duration_s = 60.0;  // long enough for the first vehicles to cross the 500 m road
      c.threads = threads;
      c.demand.flow_veh_per_h = 5400.0;
      hw::Simulator sim(c, maker<CountingMemory>());
      while (!sim.done()) sim.step();
      const hw::RunMetrics m = sim.metrics();
      REQUIRE(m.vehicles_exited > 0);
      CHECK(CountingMemory::wrong_slot == 0);
      // One memory per vehicle on the road; those that left took theirs with them.
      CHECK(CountingMemory::Memory::live == static_cast<long>(m.vehicles_on_road));
      // Every decision but each vehicle's first found its memory.
      CHECK(m.reused_decisions == m.decisions() - (m.vehicles_exited + m.vehicles_on_road));
    }
    CHECK(CountingMemory::Memory::live == 0);
  }
}

TEST_CASE("simulator: MCTS with tree reuse gives the same run on 1 and 2 threads",
          "[highway][determinism][mcts][reuse]") {
  // Tolerances wide enough that most decisions reuse (any neighbour acceleration passes).
  const lf::TreeReuse reuse{
      .enabled = true, .position_tolerance_m = 2.0, .speed_tolerance_mps = 3.0};
  const auto [s1, reused1] = mcts_run(1, reuse);
  const auto [s2, reused2] = mcts_run(2, reuse);
  CHECK(s1 == s2);
  CHECK(reused1 == reused2);
  CHECK(reused1 > 0);
  CHECK(s1 != mcts_run(1).first);  // reuse changes the run
}

TEST_CASE("metrics: latency histogram mean and p99", "[highway][metrics]") {
  hw::LatencyHistogram h;
  CHECK(h.quantile_us(0.99) == 0.0);
  for (int i = 1; i <= 1000; ++i) h.add(static_cast<double>(i));
  CHECK(h.count() == 1000);
  CHECK(h.mean_us() == Approx(500.5));
  CHECK(h.quantile_us(0.99) == Approx(990.0).epsilon(0.011));
  CHECK(h.quantile_us(0.5) == Approx(500.0).epsilon(0.011));
  hw::LatencyHistogram g;
  g.add(1e7);
  h.merge(g);
  CHECK(h.count() == 1001);
  CHECK(h.quantile_us(1.0) == Approx(1e7).epsilon(0.011));
}

namespace {
/// Keeps lane and speed, and reports a made-up search for vehicles of even id: a tree of
/// 1 + id % 4 nodes whose deepest node is at depth id % 4. Counts what it reported.
class FakeSearch final : public hw::AgentPlanner {
 public:
  static inline std::atomic<std::uint64_t> searched{0}, nodes{0}, depth{0}, max_depth{0};
  hw::AgentDecision decide(const lf::Scene& scene, lfmcts::DefaultRng&) override {
    hw::AgentDecision d{0.0, 0.0, static_cast<std::int32_t>(lf::neutral_action), nullptr, false};
    if (scene.ego.id % 2 == 0) {
      result_.nodes = 1 + scene.ego.id % 4;
      result_.max_depth = scene.ego.id % 4;
      ++searched;
      nodes += result_.nodes;
      depth += result_.max_depth;
      std::uint64_t m = max_depth.load();
      while (result_.max_depth > m && !max_depth.compare_exchange_weak(m, result_.max_depth)) {
      }
      d.search = &result_;
    }
    return d;
  }

 private:
  lfmcts::SearchResult result_;
};
}  // namespace

TEST_CASE("simulator: tree sizes are summed over the decisions that searched, on any threads",
          "[highway][metrics][trees]") {
  std::vector<std::uint64_t> first;  // the totals on one thread
  for (std::size_t threads : {1, 2}) {
    CAPTURE(threads);
    FakeSearch::searched = FakeSearch::nodes = FakeSearch::depth = FakeSearch::max_depth = 0;
    hw::SimulationConfig c;
    c.duration_s = 10.0;
    c.threads = threads;
    c.demand.flow_veh_per_h = 5400.0;
    hw::Simulator sim(c, maker<FakeSearch>());
    while (!sim.done()) sim.step();
    const hw::TreeMetrics t = sim.metrics().trees;
    REQUIRE(FakeSearch::searched > 0);
    CHECK(FakeSearch::searched < sim.metrics().decisions());  // odd ids did not search
    CHECK(t.decisions == FakeSearch::searched);
    CHECK(t.nodes_sum == FakeSearch::nodes);
    CHECK(t.depth_sum == FakeSearch::depth);
    CHECK(t.max_depth == FakeSearch::max_depth);
    CHECK(t.max_depth == 2);  // even ids: id % 4 is 0 or 2
    CHECK(t.mean_nodes() == Approx(static_cast<double>(FakeSearch::nodes) /
                                   static_cast<double>(FakeSearch::searched)));
    CHECK(t.mean_max_depth() == Approx(t.mean_nodes() - 1.0));
    const std::vector<std::uint64_t> totals{t.decisions, t.nodes_sum, t.depth_sum, t.max_depth};
    if (threads == 1) first = totals;
    CHECK(totals == first);
  }
}

TEST_CASE("TreeMetrics: merging two workers' totals adds the sums and keeps the deeper tree",
          "[highway][metrics][trees]") {
  hw::TreeMetrics a, b;
  a.add(16, 1);
  a.add(31, 2);
  b.add(46, 5);
  a.merge(b);
  CHECK(a.decisions == 3);
  CHECK(a.nodes_sum == 93);
  CHECK(a.depth_sum == 8);
  CHECK(a.max_depth == 5);
  CHECK(a.mean_nodes() == Approx(31.0));
  CHECK(a.mean_max_depth() == Approx(8.0 / 3.0));
  b.merge(hw::TreeMetrics{});  // an idle worker changes nothing
  CHECK(b.decisions == 1);
  CHECK(b.max_depth == 5);
}

TEST_CASE("simulator: no search, no tree sizes", "[highway][metrics][trees]") {
  hw::SimulationConfig c;
  c.duration_s = 5.0;
  c.demand.flow_veh_per_h = 5400.0;
  hw::Simulator sim(c, maker<KeepVelocity>());
  while (!sim.done()) sim.step();
  const hw::RunMetrics m = sim.metrics();
  REQUIRE(m.decisions() > 0);
  CHECK(m.trees.decisions == 0);
  CHECK(std::isnan(m.trees.mean_nodes()));
  CHECK(std::isnan(m.trees.mean_max_depth()));
  CHECK(m.trees.max_depth == 0);
}

TEST_CASE("simulator: a one-iteration MCTS tree is the root and its 15 children",
          "[highway][metrics][trees][mcts]") {
  // The root is expanded before the first iteration, all 15 actions at once (the lane-free
  // domain rules none out); later expansions add 15 nodes each, one level deeper at most.
  for (std::uint64_t iterations : {1, 200}) {
    CAPTURE(iterations);
    hw::HighwayConfig c;
    c.simulation.duration_s = 3.0;
    c.simulation.demand.flow_veh_per_h = 9400.0;
    c.planner.config.search.iterations = iterations;
    hw::resolve(c, hw::planner_registry());
    hw::Simulator sim(c.simulation, hw::planner_maker(hw::planner_registry(), c.planner));
    while (!sim.done()) sim.step();
    const hw::RunMetrics m = sim.metrics();
    REQUIRE(m.decisions() > 0);
    CHECK(m.trees.decisions == m.decisions());
    CHECK((m.trees.nodes_sum - m.trees.decisions) % lf::action_count == 0);
    if (iterations == 1) {  // the one iteration visits a child and cannot expand it
      CHECK(m.trees.nodes_sum == (1 + lf::action_count) * m.decisions());
      CHECK(m.trees.depth_sum == m.decisions());
      CHECK(m.trees.max_depth == 1);
    } else {  // a leaf is expanded on its 5th visit (Min Visits): the search went deeper
      CHECK(m.trees.mean_nodes() > 1.0 + lf::action_count);
      CHECK(m.trees.mean_max_depth() > 1.0);
      // The root's children exist before the first iteration; a node at depth k - 1 made at
      // iteration t can be expanded at t + 5 at the earliest, so depth k needs 5 (k - 1) + 1.
      CHECK(m.trees.max_depth <= 1 + (iterations - 1) / 5);
    }
  }
}
