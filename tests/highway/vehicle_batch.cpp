// Planning in groups (planner.vehicle_batch, AgentPlanner::plans_in_groups): nn-mcts and nn
// decide a step's vehicles together, their network calls batched, and the run is the one they
// give vehicle by vehicle, on any number of threads.
#include <catch2/catch.hpp>
#include <string>
#include <vector>

#include "helpers.hpp"

using namespace hwtest;

namespace {

/// Every vehicle's state and action after every step, and the run's decision count.
struct Run {
  std::vector<double> states;
  std::uint64_t decisions = 0;
  std::uint64_t tree_nodes = 0;
  bool grouped = false;  // the run planned in groups (its decision times are amortised)
};

Run run(const std::string& kind, std::size_t vehicle_batch, std::size_t threads,
        const std::string& extra = "") {
  hw::HighwayConfig c = resolved(R"({"demand": {"flow_veh_per_h": 9400},
      "simulation": {"duration_s": 6, "seed": 3, "threads": )" +
                                 std::to_string(threads) + R"(},
      "vehicles": [{"id": 1, "x_m": 60, "y_m": 5.1, "vx_mps": 0, "controller": "constant"}],
      "planner": {"kind": ")" + kind +
                                 R"(", "iterations": 40, "vehicle_batch": )" +
                                 std::to_string(vehicle_batch) + extra + "}}");
  hw::Simulator sim(c.simulation, hw::planner_maker(hw::planner_registry(), c.planner));
  Run r;
  while (!sim.done()) {
    sim.step();
    for (std::size_t i = 0; i < sim.agents().size(); ++i) {
      const auto& a = sim.agents()[i];
      r.states.insert(r.states.end(), {a.vehicle.px_m, a.vehicle.py_m, a.vehicle.vx_mps,
                                       a.vehicle.vy_mps, double(a.action)});
    }
  }
  r.decisions = sim.metrics().decisions();
  r.tree_nodes = sim.metrics().trees.nodes_sum;
  r.grouped = sim.metrics().amortised_decision_times;
  return r;
}

}  // namespace

TEST_CASE("vehicle batch: nn-mcts in groups gives the run it gives vehicle by vehicle",
          "[highway][batch]") {
  const Run alone = run("nn-mcts", 1, 1);
  REQUIRE(alone.decisions > 100);  // the scene has vehicles to plan
  CHECK_FALSE(alone.grouped);
  for (const auto& [batch, threads] :
       std::vector<std::pair<std::size_t, std::size_t>>{{64, 1}, {7, 1}, {64, 2}, {3, 2}}) {
    INFO("vehicle_batch " << batch << ", threads " << threads);
    const Run grouped = run("nn-mcts", batch, threads);
    CHECK(grouped.grouped);
    CHECK(grouped.decisions == alone.decisions);
    CHECK(grouped.tree_nodes == alone.tree_nodes);  // the same trees, node for node in size
    CHECK(grouped.states == alone.states);
  }
}

TEST_CASE("vehicle batch: the network alone in groups gives the same run", "[highway][batch]") {
  const Run alone = run("nn", 1, 1);
  CHECK(run("nn", 64, 1).grouped);
  CHECK(run("nn", 64, 1).states == alone.states);
  CHECK(run("nn", 5, 2).states == alone.states);
}

TEST_CASE("vehicle batch: forms that plan vehicle by vehicle ignore it, with the same run",
          "[highway][batch]") {
  // The batched prior form and tree-reusing MCTS do not plan in groups; the key changes
  // nothing for them.
  const std::string batched_form = R"(, "prior_form": "batched")";
  CHECK_FALSE(run("nn-mcts", 64, 1, batched_form).grouped);
  CHECK(run("nn-mcts", 64, 1, batched_form).states == run("nn-mcts", 1, 1, batched_form).states);
  const std::string reuse = R"(, "tree_reuse": true)";
  CHECK(run("mcts-nudging", 64, 2, reuse).states == run("mcts-nudging", 1, 1, reuse).states);
}

TEST_CASE("vehicle batch: a bad value is refused, naming the key", "[highway][batch][config]") {
  CHECK_THROWS_WITH(resolved(R"({"planner": {"vehicle_batch": 0}})"),
                    Catch::Contains("planner.vehicle_batch") && Catch::Contains("1 .. 4096"));
  CHECK_THROWS_WITH(resolved(R"({"planner": {"vehicle_batch": 5000}})"),
                    Catch::Contains("planner.vehicle_batch"));
}
