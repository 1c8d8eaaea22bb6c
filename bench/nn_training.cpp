// Training speed of the paper's network (62 -> 512 -> 256 -> 128 -> 15, dropout 0.3, Adam,
// batch 64): time of one epoch over 6400 synthetic records (100 batches of 64), so time per
// 1000 batches = 10 x the reported time.
//   counters: items_per_second = training samples/s
// GCC 12 with -march=native on AVX-512 machines reports -Wmaybe-uninitialized inside its own
// avx512fintrin.h (the _mm512_undefined_* idiom) when Eigen's kernels inline here: a compiler
// false positive, silenced for this file only.
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ == 12
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <lfmcts/nn/train.hpp>

#include <benchmark/benchmark.h>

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

void BM_NnTrainEpoch(benchmark::State& state) {
  const nn::Dataset data = synthetic(6400);
  const nn::TrainConfig config{.epochs = 1, .validation_split = 0.0};
  for (auto _ : state) {
    auto result = nn::train(data, config);
    benchmark::DoNotOptimize(result.model.layers().data());
  }
  state.SetItemsProcessed(state.iterations() * data.size());
  state.counters["batches"] = 100;
}
BENCHMARK(BM_NnTrainEpoch)->Unit(benchmark::kMillisecond)->MinTime(2.0);

}  // namespace

BENCHMARK_MAIN();
