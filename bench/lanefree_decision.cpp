// Decision time of the lane-free planner: iterations x neighbours x nudging, single thread.
//
// Counters: iterations/s (search iterations per second of decision time), nodes per decision
// and bytes per tree node (Search::bytes_per_node: the state, NodeStats and the selection's
// caches). The target is a 1000-iteration decision with 8 neighbours and rollout depth
// 6 under 1 ms on one core. Run: bench_lanefree_decision [--benchmark_filter=...]
#include <benchmark/benchmark.h>

#include <cstdint>
#include <lfmcts/lanefree/lanefree.hpp>
#include <limits>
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

/// Tree reuse on a drive of `steps` decisions among 8 constant-velocity neighbours, the case in
/// which the tree's prediction holds exactly (until a neighbour leaves the view): the ego takes
/// each decision's action, and with reuse its tree goes on to the next step. Timed: the drive's
/// decisions. Counters, from 5 drives run before the timing (seeds 1 .. 5): "reused", the share
/// of decisions that went on from a kept tree, and "agreement", the share of decisions that
/// take the action of a 50000-iteration search of the same scene, and "regret", the mean of that
/// search's largest Q (over its visited root children) minus its Q of the action taken (the
/// decision quality at equal iterations per step; 0 is the reference's own choice).
constexpr int drive_steps = 40;

template <class OnDecision>
void drive(Planner& planner, std::uint64_t seed, OnDecision&& on_decision) {
  Vehicle ego = bench::ego();
  std::vector<Vehicle> others = bench::neighbours(8);
  const double step_s = planner.config().mdp.time_step_s;
  planner.forget();
  for (int k = 0; k < drive_steps; ++k) {
    lfmcts::DefaultRng rng(lfmcts::derive_seed(seed, static_cast<std::uint64_t>(k)));
    const Scene scene{ego, others, Road{}};
    const Decision d = planner.decide(scene, rng);
    on_decision(scene, d);
    advance(ego, d.ax_mps2, d.ay_mps2, step_s);
    for (Vehicle& o : others) advance(o, 0.0, 0.0, step_s);
  }
}

void reuse_drive(benchmark::State& state) {
  const auto iterations = static_cast<std::uint64_t>(state.range(0));
  const bool reuse = state.range(1) != 0;
  const PlannerConfig config{.mdp = {.nudging = true},
                             .search = {.iterations = iterations},
                             .tree_reuse = {.enabled = reuse}};
  Planner planner(config);
  PlannerConfig reference_config = config;
  reference_config.search.iterations = 50000;
  reference_config.tree_reuse.enabled = false;
  Planner reference(reference_config);
  std::uint64_t decisions = 0, reused = 0, agreed = 0;
  double regret = 0.0;
  for (std::uint64_t seed = 1; seed <= 5; ++seed)
    drive(planner, seed, [&](const Scene& scene, const Decision& d) {
      lfmcts::DefaultRng rng(lfmcts::derive_seed(seed, 999));
      const Decision best = reference.decide(scene, rng);
      agreed += best.action == d.action ? 1 : 0;
      double best_q = -std::numeric_limits<double>::infinity();
      for (const auto& c : best.search->children)
        if (c.visits > 0 && c.q > best_q) best_q = c.q;
      regret += best_q - best.search->children[d.action].q;
      reused += d.reused ? 1 : 0;
      ++decisions;
    });
  std::uint64_t timed = 0;
  for (auto _ : state)
    drive(planner, 1, [&](const Scene&, const Decision& d) {
      benchmark::DoNotOptimize(d.action);
      ++timed;
    });
  state.SetItemsProcessed(static_cast<std::int64_t>(timed));
  state.counters["reused"] = static_cast<double>(reused) / static_cast<double>(decisions);
  state.counters["agreement"] = static_cast<double>(agreed) / static_cast<double>(decisions);
  state.counters["regret"] = regret / static_cast<double>(decisions);
  state.SetLabel(reuse ? "tree reuse" : "fresh trees");
}
BENCHMARK(reuse_drive)
    ->ArgsProduct({{100, 1000}, {0, 1}})
    ->ArgNames({"iterations", "reuse"})
    ->Unit(benchmark::kMillisecond);

/// The root state of bench::neighbours(n) around an ego mid-road (nudging or front-only).
NodeState bench_root(LaneFreeDomain& domain, const std::vector<Vehicle>& others) {
  return domain.reset(
      Scene{Vehicle{.px_m = 200.0, .py_m = 5.1, .vx_mps = 27.0, .desired_speed_mps = 30.0, .id = 0},
            others, Road{}});
}

/// The rollout alone (evaluate of a root child), 8 or 32 neighbours: the hot path. 32 is a
/// jammed road's view (a queue within 50 m on either side).
void rollout(benchmark::State& state) {
  const std::vector<Vehicle> others = bench::neighbours(static_cast<int>(state.range(1)));
  LaneFreeDomain domain(MdpParams{.nudging = state.range(0) != 0});
  const NodeState child = domain.step(bench_root(domain, others), neutral_action);
  lfmcts::DefaultRng rng(3);
  for (auto _ : state) benchmark::DoNotOptimize(domain.evaluate(child, rng));
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}
BENCHMARK(rollout)->ArgsProduct({{0, 1}, {8, 32}})->ArgNames({"nudging", "neighbours"});

/// The potential field's sum r_f at a root child (every rollout's final reward takes one).
void field(benchmark::State& state) {
  const std::vector<Vehicle> others = bench::neighbours(static_cast<int>(state.range(1)));
  LaneFreeDomain domain(MdpParams{.nudging = state.range(0) != 0});
  const NodeState child = domain.step(bench_root(domain, others), neutral_action);
  for (auto _ : state) {
    benchmark::DoNotOptimize(child);
    benchmark::DoNotOptimize(domain.field_sum(child));
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}
BENCHMARK(field)->ArgsProduct({{0, 1}, {8, 32, 64}})->ArgNames({"nudging", "neighbours"});

/// The 62 features of one state, 8 neighbours.
void features(benchmark::State& state) {
  const std::vector<Vehicle> others = bench::neighbours(8);
  LaneFreeDomain domain;
  const NodeState root = bench_root(domain, others);
  std::vector<float> out(feature_count);
  for (auto _ : state) {
    encode_features(domain, root, out);
    benchmark::DoNotOptimize(out.data());
  }
}
BENCHMARK(features);

}  // namespace

BENCHMARK_MAIN();
