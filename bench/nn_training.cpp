// Training speed of the paper's network (62 -> 512 -> 256 -> 128 -> 15, dropout 0.3, Adam,
// batch 64): time of one epoch over 6400 synthetic records (100 batches of 64), so time per
// 1000 batches = 10 x the reported time, on every instruction-set path this machine supports
// (nn/simd.hpp): BM_NnTrainEpoch/<path>, the one used without being told labelled "default".
//   counters: items_per_second = training samples/s
// GCC 12 with -march=native on AVX-512 machines reports -Wmaybe-uninitialized inside its own
// avx512fintrin.h (the _mm512_undefined_* idiom) when Eigen's kernels inline here: a compiler
// false positive, silenced for this file only.
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ == 12
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <lfmcts/nn/simd.hpp>
#include <lfmcts/nn/train.hpp>

#include <benchmark/benchmark.h>

#include <string>

namespace {

namespace nn = lfmcts::nn;

nn::Dataset synthetic(Eigen::Index n) {
  nn::Rng rng(3);
  Eigen::MatrixXf features(62, n);
  std::vector<int> labels(static_cast<std::size_t>(n));
  for (Eigen::Index j = 0; j < n; ++j) {
    for (Eigen::Index i = 0; i < 62; ++i) features(i, j) = static_cast<float>(rng.uniform(-1, 1));
    labels[static_cast<std::size_t>(j)] = features(0, j) > 0 ? 3 : 11;
  }
  return nn::Dataset::from_labels(features, labels, 15);
}

void train_epoch(benchmark::State& state, nn::simd::Path path) {
  nn::simd::set_path(path);
  const nn::Dataset data = synthetic(6400);
  const nn::TrainConfig config{.epochs = 1, .validation_split = 0.0};
  for (auto _ : state) {
    auto result = nn::train(data, config);
    benchmark::DoNotOptimize(result.model.layers().data());
  }
  state.SetItemsProcessed(state.iterations() * data.size());
  state.counters["batches"] = 100;
}
}  // namespace

int main(int argc, char** argv) {
  const nn::simd::Path chosen = nn::simd::active();  // before any set_path: the default rule
  for (const nn::simd::Path path : nn::simd::available()) {
    const std::string label = path == chosen ? "default" : "";
    benchmark::RegisterBenchmark(
        (std::string("BM_NnTrainEpoch/") + nn::simd::to_string(path)).c_str(),
        [path, label](benchmark::State& state) {
          train_epoch(state, path);
          state.SetLabel(label);
        })
        ->Unit(benchmark::kMillisecond)
        ->MinTime(2.0);
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
