// Decision time of the lane-free planner: iterations x neighbours x nudging, single thread.
//
// Counters: iterations/s (search iterations per second of decision time), nodes per decision
// and bytes per tree node (Search::bytes_per_node: the state, NodeStats, the cached mean and
// the unvisited count). The target is a 1000-iteration decision with 8 neighbours and rollout depth
// 6 under 1 ms on one core. Run: bench_lanefree_decision [--benchmark_filter=...]
#include <benchmark/benchmark.h>

#include <cstdint>
#include <lfmcts/lanefree/lanefree.hpp>
#include <vector>

#include "bench_scenes.hpp"

namespace {

using namespace lfmcts::lanefree;

void decision(benchmark::State& state) {
  const auto iterations = static_cast<std::uint64_t>(state.range(0));
  const int n = static_cast<int>(state.range(1));
  const bool nudging = state.range(2) != 0;
  const std::vector<Vehicle> others = bench::neighbours(n);
  const Scene scene{bench::ego(), others, Road{}};
  Planner planner(PlannerConfig{.mdp = {.nudging = nudging}, .search = {.iterations = iterations}});
  lfmcts::DefaultRng rng(1);
  planner.decide(scene, rng);  // warm: the tree pool reaches its size
  std::uint64_t done = 0, nodes = 0, decisions = 0;
  for (auto _ : state) {
    const Decision d = planner.decide(scene, rng);
    benchmark::DoNotOptimize(d.action);
    done += d.iterations;
    nodes += d.nodes;
    ++decisions;
  }
  state.counters["iterations/s"] =
      benchmark::Counter(static_cast<double>(done), benchmark::Counter::kIsRate);
  state.counters["nodes"] = static_cast<double>(nodes) / static_cast<double>(decisions);
  state.counters["bytes/node"] = static_cast<double>(Planner::UctSearch::bytes_per_node);
  state.SetLabel(nudging ? "nudging" : "front-only");
}

void arguments(benchmark::internal::Benchmark* b) {
  for (int nudging : {0, 1})
    for (int n : {0, 4, 8, 16})
      for (int it : {30, 100, 200, 500, 1000}) b->Args({it, n, nudging});
  b->ArgNames({"iterations", "neighbours", "nudging"});
  b->Unit(benchmark::kMicrosecond);
}

BENCHMARK(decision)->Apply(arguments);

/// The rollout alone (evaluate of a root child), 8 neighbours: the hot path.
void rollout(benchmark::State& state) {
  const std::vector<Vehicle> others = bench::neighbours(8);
  LaneFreeDomain domain(MdpParams{.nudging = state.range(0) != 0});
  const NodeState root = domain.reset(
      Scene{Vehicle{.px_m = 200.0, .py_m = 5.1, .vx_mps = 27.0, .desired_speed_mps = 30.0, .id = 0},
            others, Road{}});
  const NodeState child = domain.step(root, neutral_action);
  lfmcts::DefaultRng rng(3);
  for (auto _ : state) benchmark::DoNotOptimize(domain.evaluate(child, rng));
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}
BENCHMARK(rollout)->Arg(0)->Arg(1)->ArgName("nudging");

/// The 62 features of one state, 8 neighbours.
void features(benchmark::State& state) {
  const std::vector<Vehicle> others = bench::neighbours(8);
  LaneFreeDomain domain;
  const NodeState root = domain.reset(
      Scene{Vehicle{.px_m = 200.0, .py_m = 5.1, .vx_mps = 27.0, .desired_speed_mps = 30.0, .id = 0},
            others, Road{}});
  std::vector<float> out(feature_count);
  for (auto _ : state) {
    encode_features(domain, root, out);
    benchmark::DoNotOptimize(out.data());
  }
}
BENCHMARK(features);

}  // namespace

BENCHMARK_MAIN();
