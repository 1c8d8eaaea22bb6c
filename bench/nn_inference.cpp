// Inference of the paper's network (62 -> 512 -> 256 -> 128 -> 15) at the batch sizes of the
// paper's table (1, 16, 241, 3616 = tree depth 1..4), single thread, plus a square float GEMM
// for the machine's achieved peak in the same run.
//   counters: items_per_second = samples/s; GFLOPS = 2 * sum(in*out) * samples / s / 1e9
// GCC 12 with -march=native on AVX-512 machines reports -Wmaybe-uninitialized inside its own
// avx512fintrin.h (the _mm512_undefined_* idiom) when Eigen's kernels inline here: a compiler
// false positive, silenced for this file only.
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ == 12
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <lfmcts/nn/mlp.hpp>
#include <lfmcts/nn/rng.hpp>
#include <lfmcts/nn/train.hpp>

#include <benchmark/benchmark.h>

#include <Eigen/Core>

namespace {

namespace nn = lfmcts::nn;

const nn::Mlp& paper_network() {
  static const nn::Mlp net = [] {
    nn::Rng rng(1);
    return nn::make_initialised_mlp({62, 512, 256, 128, 15}, rng);
  }();
  return net;
}

void BM_NnForward(benchmark::State& state) {
  const nn::Mlp& net = paper_network();
  const auto batch = static_cast<Eigen::Index>(state.range(0));
  nn::Rng rng(2);
  Eigen::MatrixXf x(62, batch);
  for (Eigen::Index k = 0; k < x.size(); ++k) x.data()[k] = static_cast<float>(rng.uniform(-1, 1));
  nn::Workspace workspace(net, batch);
  for (auto _ : state) {
    auto p = net.forward(x, workspace);
    benchmark::DoNotOptimize(p.data());
    benchmark::ClobberMemory();
  }
  const double samples = double(state.iterations()) * double(batch);
  state.SetItemsProcessed(static_cast<std::int64_t>(samples));
  state.counters["GFLOPS"] =
      benchmark::Counter(samples * net.flops_per_sample() / 1e9, benchmark::Counter::kIsRate);
  state.counters["batch"] = double(batch);
}
BENCHMARK(BM_NnForward)->Arg(1)->Arg(16)->Arg(241)->Arg(3616)->Unit(benchmark::kMicrosecond);

void BM_SquareGemm(benchmark::State& state) {
  const auto n = static_cast<Eigen::Index>(state.range(0));
  const Eigen::MatrixXf a = Eigen::MatrixXf::Random(n, n), b = Eigen::MatrixXf::Random(n, n);
  Eigen::MatrixXf c(n, n);
  for (auto _ : state) {
    c.noalias() = a * b;
    benchmark::DoNotOptimize(c.data());
    benchmark::ClobberMemory();
  }
  state.counters["GFLOPS"] =
      benchmark::Counter(double(state.iterations()) * 2.0 * double(n) * double(n) * double(n) / 1e9,
                         benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SquareGemm)->Arg(1024)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
