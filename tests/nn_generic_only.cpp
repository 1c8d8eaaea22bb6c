// The network module built without the x86 kernels (LFMCTS_NN_NO_DISPATCH, which is also what a
// non-x86 or non-GCC/Clang build gets): generic is the only path, the others are refused with
// the allowed values named (bf16 precision too), and inference and training work. A program of its
// own, since the macro changes inline functions (mixing it with the other tests would break the
// ODR).
#define LFMCTS_NN_NO_DISPATCH 1
#include <lfmcts/nn/nn.hpp>

#include <catch2/catch.hpp>

#include <cstdlib>

namespace nn = lfmcts::nn;
using Catch::Contains;

TEST_CASE("nn generic only: one path, the others refused", "[nn][simd]") {
  static_assert(LFMCTS_NN_X86_KERNELS == 0);
  CHECK(nn::simd::available() == std::vector<nn::simd::Path>{nn::simd::Path::generic});
  CHECK(nn::simd::best() == nn::simd::Path::generic);
  CHECK(nn::simd::active() == nn::simd::Path::generic);
  CHECK_THROWS_WITH(nn::simd::set_path(nn::simd::Path::avx2),
                    Contains("\"avx2\" is not supported by this machine or build, which runs: "
                             "generic"));
  CHECK_THROWS_WITH(nn::simd::set_path("avx512"), Contains("which runs: generic"));
  CHECK_THROWS_WITH(nn::simd::set_path("neon"), Contains("allowed values are"));
  ::setenv("LFMCTS_NN_ISA", "avx512", 1);
  nn::simd::detail::active_slot().store(-1);
  CHECK_THROWS_WITH(nn::simd::active(), Contains("LFMCTS_NN_ISA") &&
                                            Contains("not supported by this machine or build"));
  ::unsetenv("LFMCTS_NN_ISA");
  CHECK(nn::simd::active() == nn::simd::Path::generic);
  float pack = 0;
  CHECK(!nn::detail::simd_gemm(nn::simd::Path::avx2, 1, 1, 1, {&pack, 1, false}, {&pack, 1, false},
                               &pack, 1, nullptr, false, &pack));
}

TEST_CASE("nn generic only: inference and training run", "[nn][simd]") {
  nn::Rng rng(1);
  Eigen::MatrixXf features(4, 64);
  std::vector<int> labels;
  for (Eigen::Index j = 0; j < features.cols(); ++j) {
    for (Eigen::Index i = 0; i < 4; ++i) features(i, j) = static_cast<float>(rng.uniform(-1, 1));
    labels.push_back(features(0, j) > 0 ? 1 : 0);
  }
  const auto data = nn::Dataset::from_labels(features, labels, 2);
  const auto result =
      nn::train(data, {.hidden_sizes = {8}, .dropout = {0.1}, .epochs = 2, .batch_size = 16});
  nn::Workspace ws;
  const Eigen::MatrixXf p = result.model.forward(features, ws);
  CHECK(p.cols() == 64);
  CHECK(p.colwise().sum().isOnes(1e-5f));
  // bf16 needs the x86 kernels too: refused, naming what is allowed.
  CHECK_FALSE(nn::precision_supported(nn::Precision::bf16));
  nn::Mlp copy = result.model;
  CHECK_THROWS_WITH(copy.set_precision(nn::Precision::bf16),
                    Contains("needs AVX-512 BF16") && Contains("allowed here is \"float32\""));
  CHECK(copy.precision() == nn::Precision::float32);
  nn::BasicGradients<float> grads;
  nn::BackpropScratch<float> scratch;
  const Eigen::MatrixXf targets = Eigen::MatrixXf::Constant(2, 64, 0.5f);
  CHECK_THROWS_WITH(
      nn::loss_and_gradients<float>(result.model.layers(), features, targets, {}, nullptr, grads,
                                    scratch, {}, nn::simd::Path::avx2),
      Contains("\"avx2\" is not supported"));
  CHECK_NOTHROW(nn::loss_and_gradients<float>(result.model.layers(), features, targets, {}, nullptr,
                                              grads, scratch, {}, nn::simd::Path::generic));
}
