// Inference of the paper's network (62 -> 512 -> 256 -> 128 -> 15) at the batch sizes of the
// paper's table (1, 16, 241, 3616 = tree depth 1..4), single thread, on every instruction-set
// path this machine supports (nn/simd.hpp), so that the paths compare in one process; plus a
// smaller network (62 -> 128 -> 64 -> 15) and a square float GEMM for the achieved peak.
//   names: BM_NnForward/<path>/<batch>, BM_NnForwardSmall/<path>/<batch>,
//          BM_SquareGemm/<path>/1024 (generic = Eigen's product); and where the machine has
//          AVX-512 BF16, BM_NnForward/avx512-bf16/<batch> and BM_NnForwardSmall/avx512-bf16/...:
//          the same networks with Precision::bf16 (the first layer on avx512, the others in
//          bf16; nn/mlp.hpp set_precision)
//   counters: items_per_second = samples/s; GFLOPS = 2 * sum(in*out) * samples / s / 1e9;
//             us_per_row = the time of one sample (row) of the batch, in us
//   batches of the paper's network: 1 to 241 as a batched search's rounds have them, and 3616
// The path the program uses without being told (the widest, or LFMCTS_NN_ISA) is labelled
// "default".
// GCC 12 with -march=native on AVX-512 machines reports -Wmaybe-uninitialized inside its own
// avx512fintrin.h (the _mm512_undefined_* idiom) when Eigen's kernels inline here: a compiler
// false positive, silenced for this file only.
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ == 12
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <lfmcts/nn/detail/simd_gemm.hpp>
#include <lfmcts/nn/mlp.hpp>
#include <lfmcts/nn/rng.hpp>
#include <lfmcts/nn/simd.hpp>
#include <lfmcts/nn/train.hpp>

#include <benchmark/benchmark.h>

#include <Eigen/Core>

#include <string>
#include <vector>

namespace {

namespace nn = lfmcts::nn;

const nn::Mlp& paper_network() {
  static const nn::Mlp net = [] {
    nn::Rng rng(1);
    return nn::make_initialised_mlp({62, 512, 256, 128, 15}, rng);
  }();
  return net;
}

/// `net` with Precision::bf16.
nn::Mlp bf16_copy(const nn::Mlp& net) {
  nn::Mlp copy = net;
  copy.set_precision(nn::Precision::bf16);
  return copy;
}

const nn::Mlp& small_network() {
  static const nn::Mlp net = [] {
    nn::Rng rng(1);
    return nn::make_initialised_mlp({62, 128, 64, 15}, rng);
  }();
  return net;
}

void forward(benchmark::State& state, const nn::Mlp& net, nn::simd::Path path) {
  nn::simd::set_path(path);
  if (net.precision() != nn::Precision::float32) state.SetLabel("bf16");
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
  // The cost of one row (state) of the batch, in microseconds: what a batched search pays per
  // evaluation.
  state.counters["us_per_row"] =
      benchmark::Counter(samples / 1e6, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void square_gemm(benchmark::State& state, nn::simd::Path path) {
  const auto n = static_cast<Eigen::Index>(state.range(0));
  const Eigen::MatrixXf a = Eigen::MatrixXf::Random(n, n), b = Eigen::MatrixXf::Random(n, n);
  Eigen::MatrixXf c(n, n);
  nn::detail::PackBuffer pack;
  pack.reserve(nn::detail::simd_pack_floats(n));
  for (auto _ : state) {
    if (!nn::detail::simd_gemm(path, n, n, n, {a.data(), n, false}, {b.data(), n, false}, c.data(),
                               n, nullptr, false, pack.data()))
      c.noalias() = a * b;
    benchmark::DoNotOptimize(c.data());
    benchmark::ClobberMemory();
  }
  state.counters["GFLOPS"] =
      benchmark::Counter(double(state.iterations()) * 2.0 * double(n) * double(n) * double(n) / 1e9,
                         benchmark::Counter::kIsRate);
}

/// The batches of the paper's network: 1 to 241 as a batched search's rounds have them, and 3616.
void paper_batches(benchmark::internal::Benchmark* b) {
  for (const int batch : {1, 2, 4, 8, 16, 32, 64, 150, 241, 3616}) b->Arg(batch);
  b->Unit(benchmark::kMicrosecond);
}

}  // namespace

int main(int argc, char** argv) {
  const nn::simd::Path chosen = nn::simd::active();  // before any set_path: the default rule
  for (const nn::simd::Path path : nn::simd::available()) {
    const std::string name = nn::simd::to_string(path);
    const std::string label = path == chosen ? "default" : "";
    benchmark::RegisterBenchmark(("BM_NnForward/" + name).c_str(), [path, label](
                                                                       benchmark::State& state) {
      forward(state, paper_network(), path);
      state.SetLabel(label);
    })->Apply(paper_batches);
    benchmark::RegisterBenchmark(("BM_NnForwardSmall/" + name).c_str(),
                                 [path, label](benchmark::State& state) {
                                   forward(state, small_network(), path);
                                   state.SetLabel(label);
                                 })
        ->Arg(1)
        ->Arg(16)
        ->Arg(241)
        ->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark(("BM_SquareGemm/" + name).c_str(),
                                 [path, label](benchmark::State& state) {
                                   square_gemm(state, path);
                                   state.SetLabel(label);
                                 })
        ->Arg(1024)
        ->Unit(benchmark::kMillisecond);
  }
  if (nn::precision_supported(nn::Precision::bf16) && nn::simd::supported(nn::simd::Path::avx512)) {
    static const nn::Mlp paper_bf16 = bf16_copy(paper_network());
    static const nn::Mlp small_bf16 = bf16_copy(small_network());
    benchmark::RegisterBenchmark("BM_NnForward/avx512-bf16", [](benchmark::State& state) {
      forward(state, paper_bf16, nn::simd::Path::avx512);
    })->Apply(paper_batches);
    benchmark::RegisterBenchmark(
        "BM_NnForwardSmall/avx512-bf16",
        [](benchmark::State& state) { forward(state, small_bf16, nn::simd::Path::avx512); })
        ->Arg(1)
        ->Arg(16)
        ->Arg(241)
        ->Unit(benchmark::kMicrosecond);
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
