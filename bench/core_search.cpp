// Core overhead: iterations per second of lfmcts::Search on toy domains whose step and
// evaluation cost next to nothing, for 30 to 1000 iterations per search. What remains is the
// cost of selection, expansion, backpropagation and the node pool, which tells the core's
// overhead apart from a domain's own cost.
//
// Run: build/release/bench/bench_core_search --benchmark_repetitions=5
//      --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <lfmcts/core/core.hpp>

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

}  // namespace

BENCHMARK(BM_CoreSearch<lfmcts::Uct>)->Arg(30)->Arg(100)->Arg(200)->Arg(500)->Arg(1000);
BENCHMARK(BM_CoreSearch<lfmcts::PuctVariant4>)->Arg(30)->Arg(100)->Arg(200)->Arg(500)->Arg(1000);

BENCHMARK_MAIN();
