// Decision time of NN-MCTS (nudging state, PUCT variant 4, network prior) at 100 and 200
// iterations with each of the paper's three prior forms, next to MCTS (nudging) with the
// uniform prior in the same run. Scene: the ego at 27 m/s mid-road with 8 neighbours within
// +-45 m; rollout depth 6; one thread.
//
// The network is the shipped model (models/default.json) when it loads, else a randomly
// initialised network of the paper's shape (62 -> 512 -> 256 -> 128 -> 15): the cost of the
// forward passes is the same, and that is what is measured.
//
// `guided` measures the highway's configurations of the planners at 30, 100 and 200
// iterations: first-play urgency and leaf evaluation (rollout, network, mixed).
//
// `batched` measures the highway's nn-mcts (its defaults as resolve() sets them) deciding N
// vehicles together (AgentPlanner::decide_group: N searches interleaved, one forward pass per
// round for the expansions that wait), N = 1, 16, 64 and 150, at 30, 100 and 200 iterations;
// `us_per_decision` is the time of the group over N, the amortised cost of one decision. Next
// to it, `mcts-nudging` decides the same scenes one by one through the same interface.
//
// Run: build/release/bench/bench_nn_mcts_decision --benchmark_repetitions=5
//      --benchmark_report_aggregates_only=true
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ == 12
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"  // see bench/nn_inference.cpp
#endif
#include <benchmark/benchmark.h>

#include <filesystem>
#include <lfmcts/highway/config.hpp>
#include <lfmcts/highway/planners.hpp>
#include <lfmcts/lanefree/nn_prior.hpp>
#include <lfmcts/lanefree/planner.hpp>
#include <lfmcts/nn/model_io.hpp>
#include <lfmcts/nn/train.hpp>
#include <vector>

#include "bench_scenes.hpp"

namespace {

using namespace lfmcts::lanefree;

const lfmcts::nn::Mlp& network() {
  static const lfmcts::nn::Mlp net = [] {
    const std::filesystem::path shipped = std::filesystem::path(LFMCTS_MODEL_DIR) / "default.json";
    if (std::filesystem::exists(shipped))
      return lfmcts::nn::load(shipped, {.input_size = 62, .output_size = 15});
    lfmcts::nn::Rng rng(1);
    return lfmcts::nn::make_initialised_mlp({62, 512, 256, 128, 15}, rng);
  }();
  return net;
}

/// form: 0 = uniform prior with UCT (MCTS (nudging)), 1 memoized, 2 batched, 3 precomputed.
void decision(benchmark::State& state) {
  const auto iterations = static_cast<std::uint64_t>(state.range(0));
  const int form = static_cast<int>(state.range(1));
  const std::vector<Vehicle> others = bench::neighbours(8);
  const Scene scene{bench::ego(), others, Road{}};
  Planner planner(
      PlannerConfig{.mdp = {.nudging = true},
                    .search = {.iterations = iterations},
                    .policy = form == 0 ? PolicyKind::uct : PolicyKind::puct_variant_4});
  lfmcts::DefaultRng rng(1);
  std::uint64_t decisions = 0;
  if (form == 0) {
    planner.decide(scene, rng);
    for (auto _ : state) {
      benchmark::DoNotOptimize(planner.decide(scene, rng).action);
      ++decisions;
    }
    state.SetLabel("mcts-nudging (uniform prior)");
  } else {
    const PriorForm prior_form = form == 1   ? PriorForm::memoized
                                 : form == 2 ? PriorForm::batched
                                             : PriorForm::precomputed;
    NetworkPrior prior(network(), planner.domain(), prior_form);
    planner.decide(scene, rng, prior);
    for (auto _ : state) {
      benchmark::DoNotOptimize(planner.decide(scene, rng, prior).action);
      ++decisions;
    }
    state.SetLabel(std::string("nn-mcts, ") + to_string(prior_form) + " prior");
  }
  state.counters["decisions_per_s"] =
      benchmark::Counter(static_cast<double>(decisions), benchmark::Counter::kIsRate);
}

/// The highway's planners as it configures them (memoized prior): variant 0 = MCTS (nudging),
/// 1 = NN-MCTS with unvisited children first (the paper's), 2 = NN-MCTS with relative
/// first-play urgency 0.1 (the highway's nn-mcts default), 3 = 2 with the value head as leaf
/// evaluator (leaf_evaluation network), 4 = 2 with mixed leaf evaluation (value_mix 0.5),
/// 5 = 2 with a floor of 0 under the first-play urgency and full widening at 20 visits (the
/// highway's nn-mcts default since issue 30; 2 is the default before it).
/// Variants 3 and 4 need a model with a value head (the shipped one has it).
void guided(benchmark::State& state) {
  const auto iterations = static_cast<std::uint64_t>(state.range(0));
  const int variant = static_cast<int>(state.range(1));
  const std::vector<Vehicle> others = bench::neighbours(8);
  const Scene scene{bench::ego(), others, Road{}};
  PlannerConfig config{.mdp = {.nudging = true},
                       .search = {.iterations = iterations},
                       .policy = variant == 0 ? PolicyKind::uct : PolicyKind::puct_variant_4};
  if (variant >= 2) config.search.fpu = lfmcts::Fpu::relative(0.1);
  if (variant == 5) {
    config.search.fpu = lfmcts::Fpu::relative(0.1, 0.0);
    config.search.full_widening_visits = 20;
  }
  Planner planner(config);
  lfmcts::DefaultRng rng(1);
  std::uint64_t decisions = 0;
  if (variant == 0) {
    planner.decide(scene, rng);
    for (auto _ : state) {
      benchmark::DoNotOptimize(planner.decide(scene, rng).action);
      ++decisions;
    }
    state.SetLabel("mcts-nudging");
  } else if (variant <= 2 || variant == 5) {
    NetworkPrior prior(network(), planner.domain(), PriorForm::memoized);
    planner.decide(scene, rng, prior);
    for (auto _ : state) {
      benchmark::DoNotOptimize(planner.decide(scene, rng, prior).action);
      ++decisions;
    }
    state.SetLabel(variant == 1   ? "nn-mcts, unvisited first, rollout"
                   : variant == 2 ? "nn-mcts, relative fpu 0.1, rollout"
                                  : "nn-mcts, relative fpu 0.1, floor 0, widening 20, rollout");
  } else {
    if (!network().has_value_head()) {
      state.SkipWithError("the model has no value head");
      return;
    }
    const LeafEvaluation evaluation =
        variant == 3 ? LeafEvaluation::network : LeafEvaluation::mixed;
    NetworkGuide guide(network(), planner.domain(), evaluation, 0.5);
    planner.decide(scene, rng, guide, guide);
    for (auto _ : state) {
      benchmark::DoNotOptimize(planner.decide(scene, rng, guide, guide).action);
      ++decisions;
    }
    state.SetLabel(variant == 3 ? "nn-mcts, relative fpu 0.1, network leaves"
                                : "nn-mcts, relative fpu 0.1, mixed leaves 0.5");
  }
  state.counters["decisions_per_s"] =
      benchmark::Counter(static_cast<double>(decisions), benchmark::Counter::kIsRate);
}

/// `n` scenes: the shared neighbours with the ego at other lateral positions and speeds, so
/// that the searches differ.
std::vector<Scene> scenes_of(std::size_t n, const std::vector<Vehicle>& others) {
  static std::vector<Vehicle> egos;
  egos.clear();
  for (std::size_t i = 0; i < n; ++i) {
    Vehicle e = bench::ego();
    e.py_m = 2.0 + 0.7 * static_cast<double>(i % 10);
    e.vx_mps = 24.0 + 0.5 * static_cast<double>(i % 13);
    egos.push_back(e);
  }
  std::vector<Scene> scenes;
  for (std::size_t i = 0; i < n; ++i) scenes.push_back(Scene{egos[i], others, Road{}});
  return scenes;
}

/// kind 0 = mcts-nudging, 1 = nn-mcts (the highway's defaults), N scenes per group.
void batched(benchmark::State& state) {
  namespace hw = lfmcts::highway;
  const auto iterations = static_cast<std::uint64_t>(state.range(0));
  const auto n = static_cast<std::size_t>(state.range(1));
  const bool nn = state.range(2) == 1;
  hw::HighwayConfig c;
  c.planner.kind = nn ? "nn-mcts" : "mcts-nudging";
  c.planner.config.search.iterations = iterations;
  hw::resolve(c, hw::planner_registry());
  const std::unique_ptr<hw::AgentPlanner> planner =
      hw::planner_maker(hw::planner_registry(), c.planner)();
  const std::vector<Vehicle> others = bench::neighbours(8);
  const std::vector<Scene> scenes = scenes_of(n, others);
  std::vector<lfmcts::DefaultRng> rngs(n, lfmcts::DefaultRng(1));
  std::vector<hw::AgentDecision> out(n);
  planner->decide_group(scenes, rngs, out);  // warm
  for (auto _ : state) {
    for (std::size_t i = 0; i < n; ++i) rngs[i] = lfmcts::DefaultRng(i + 1);
    planner->decide_group(scenes, rngs, out);
    benchmark::DoNotOptimize(out.data());
  }
  const double decisions = static_cast<double>(state.iterations()) * static_cast<double>(n);
  state.counters["us_per_decision"] = benchmark::Counter(
      decisions / 1e6, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.SetLabel(nn ? (planner->plans_in_groups() ? "nn-mcts, group" : "nn-mcts, one by one")
                    : "mcts-nudging, one by one");
}

}  // namespace

BENCHMARK(batched)
    ->ArgNames({"iterations", "vehicles", "nn"})
    ->ArgsProduct({{30, 100, 200}, {1, 16, 64, 150}, {0, 1}})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(decision)
    ->ArgNames({"iterations", "form"})
    ->ArgsProduct({{100, 200}, {0, 1, 2, 3}})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(guided)
    ->ArgNames({"iterations", "variant"})
    ->ArgsProduct({{30, 100, 200}, {0, 1, 2, 3, 4, 5}})
    ->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
