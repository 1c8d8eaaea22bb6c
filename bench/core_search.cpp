// Core overhead: iterations per second of lfmcts::Search on toy domains whose step and
// evaluation cost next to nothing, for 30 to 1000 iterations per search. What remains is the
// cost of selection, expansion, backpropagation and the node pool, which tells the core's
// overhead apart from a domain's own cost.
//
// BM_RootParallel: the same decision by lfmcts::RootParallelSearch on 1 and 2 threads (wall
// time, UseRealTime), for the speed-up of root parallelism; on Cheap15 and on Rollout15, whose
// leaves take a 200-step random rollout (a leaf cost closer to a real domain's).
// BM_RootParallelThreadsPerRun: the same trees on threads started and joined per decision, the
// baseline of the search's kept fork-join team (fork_join.hpp).
// BM_TreeParallel: the same with lfmcts::TreeParallelSearch (one tree, virtual loss). With one
// thread, BM_RootParallel is Search::run itself, the baseline of both speed-ups.
//
// Run: build/release/bench/bench_core_search --benchmark_repetitions=5
//      --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <lfmcts/core/core.hpp>
#include <lfmcts/core/root_parallel.hpp>
#include <lfmcts/core/tree_parallel.hpp>
#include <thread>
#include <vector>

namespace {

/// 15 actions (like the lane-free domain), a 16-byte state, a one-draw "rollout".
struct Cheap15 {
  struct State {
    double x = 0.0;
    std::uint32_t depth = 0;
  };
  static constexpr std::size_t action_count = 15;
  State step(const State& s, lfmcts::Action a) const {
    return {s.x + 0.1 * (static_cast<double>(a) - 7.0), s.depth + 1};
  }
  bool is_terminal(const State& s) const { return s.depth >= 20; }
  double evaluate(const State& s, lfmcts::DefaultRng& rng) const {
    return 1.0 / (1.0 + s.x * s.x) + 0.01 * lfmcts::uniform_real01(rng);
  }
};

/// Cheap15 with a 200-step random rollout from each leaf (about a microsecond, closer to the
/// leaf cost of a real domain).
struct Rollout15 : Cheap15 {
  double evaluate(const State& leaf, lfmcts::DefaultRng& rng) const {
    State s = leaf;
    for (int i = 0; i < 200; ++i)
      s = step(s, static_cast<lfmcts::Action>(lfmcts::uniform_index(rng, action_count)));
    return 1.0 / (1.0 + s.x * s.x);
  }
};

template <class Policy>
void BM_CoreSearch(benchmark::State& state) {
  const auto iterations = static_cast<std::uint64_t>(state.range(0));
  lfmcts::Search<Cheap15, Policy> search(lfmcts::SearchConfig{.iterations = iterations});
  lfmcts::DefaultRng rng(1);
  const Cheap15 domain;
  std::size_t nodes = 0;
  for (auto _ : state) {
    const auto& result = search.run(domain, {}, rng);
    nodes = result.nodes;
    benchmark::DoNotOptimize(result.action);
  }
  state.counters["iterations_per_s"] =
      benchmark::Counter(static_cast<double>(iterations) * static_cast<double>(state.iterations()),
                         benchmark::Counter::kIsRate);
  state.counters["nodes"] = static_cast<double>(nodes);
  state.counters["bytes_per_node"] =
      static_cast<double>(sizeof(Cheap15::State) + sizeof(lfmcts::NodeStats));
}

/// Arguments: threads, total iterations per decision.
template <class Domain>
void BM_RootParallel(benchmark::State& state) {
  const auto threads = static_cast<std::size_t>(state.range(0));
  const auto iterations = static_cast<std::uint64_t>(state.range(1));
  lfmcts::RootParallelSearch<Domain, lfmcts::Uct> search(
      lfmcts::SearchConfig{.iterations = iterations}, {.threads = threads});
  const Domain domain;
  std::uint64_t seed = 1;
  for (auto _ : state) {
    const auto& result = search.run(domain, {}, seed++);
    benchmark::DoNotOptimize(result.action);
  }
  state.counters["iterations_per_s"] =
      benchmark::Counter(static_cast<double>(iterations) * static_cast<double>(state.iterations()),
                         benchmark::Counter::kIsRate);
}

/// The baseline of BM_RootParallel's kept threads: the same trees, seeds and shares, on threads
/// started and joined for every decision (what RootParallelSearch did before it kept a
/// fork-join team), without the merge. Arguments: threads, total iterations per decision.
template <class Domain>
void BM_RootParallelThreadsPerRun(benchmark::State& state) {
  const auto threads = static_cast<std::size_t>(state.range(0));
  const auto iterations = static_cast<std::uint64_t>(state.range(1));
  std::vector<lfmcts::Search<Domain, lfmcts::Uct>> trees;
  for (std::size_t i = 0; i < threads; ++i)
    trees.emplace_back(
        lfmcts::SearchConfig{.iterations = lfmcts::root_parallel_share(iterations, threads, i)});
  const Domain domain;
  std::uint64_t seed = 1;
  for (auto _ : state) {
    auto work = [&](std::size_t i) {
      lfmcts::DefaultRng rng(lfmcts::root_parallel_seed(seed, i));
      benchmark::DoNotOptimize(trees[i].run(domain, {}, rng).action);
    };
    {
      std::vector<std::jthread> workers;
      for (std::size_t i = 1; i < threads; ++i) workers.emplace_back(work, i);
      work(0);
    }
    ++seed;
  }
  state.counters["iterations_per_s"] =
      benchmark::Counter(static_cast<double>(iterations) * static_cast<double>(state.iterations()),
                         benchmark::Counter::kIsRate);
}

/// Arguments: threads, total iterations per decision.
template <class Domain>
void BM_TreeParallel(benchmark::State& state) {
  const auto threads = static_cast<std::size_t>(state.range(0));
  const auto iterations = static_cast<std::uint64_t>(state.range(1));
  lfmcts::TreeParallelSearch<Domain, lfmcts::Uct> search(
      lfmcts::SearchConfig{.iterations = iterations}, {.threads = threads});
  const Domain domain;
  std::uint64_t seed = 1;
  for (auto _ : state) {
    const auto& result = search.run(domain, {}, seed++);
    benchmark::DoNotOptimize(result.action);
  }
  state.counters["iterations_per_s"] =
      benchmark::Counter(static_cast<double>(iterations) * static_cast<double>(state.iterations()),
                         benchmark::Counter::kIsRate);
}

}  // namespace

BENCHMARK(BM_CoreSearch<lfmcts::Uct>)->Arg(30)->Arg(100)->Arg(200)->Arg(500)->Arg(1000);
BENCHMARK(BM_CoreSearch<lfmcts::PuctVariant4>)->Arg(30)->Arg(100)->Arg(200)->Arg(500)->Arg(1000);
BENCHMARK(BM_RootParallel<Cheap15>)
    ->ArgNames({"threads", "iterations"})
    ->ArgsProduct({{1, 2}, {100, 1000, 10000}})
    ->UseRealTime()
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_RootParallel<Rollout15>)
    ->ArgNames({"threads", "iterations"})
    ->ArgsProduct({{1, 2}, {1000, 10000}})
    ->UseRealTime()
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_RootParallelThreadsPerRun<Cheap15>)
    ->ArgNames({"threads", "iterations"})
    ->ArgsProduct({{2}, {100, 1000, 10000}})
    ->UseRealTime()
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_TreeParallel<Cheap15>)
    ->ArgNames({"threads", "iterations"})
    ->ArgsProduct({{1, 2}, {1000, 10000}})
    ->UseRealTime()
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_TreeParallel<Rollout15>)
    ->ArgNames({"threads", "iterations"})
    ->ArgsProduct({{1, 2}, {1000, 10000}})
    ->UseRealTime()
    ->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
