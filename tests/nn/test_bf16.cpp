// Tests of the bf16 precision of the float network (BasicMlp::set_precision, detail/bf16_gemm.hpp):
// the rounding against hand values, the forward pass against a double reference that rounds
// the same values to bf16, a column's output the same bits in any batch, the value head, and
// the errors. On a machine without AVX-512 BF16 only the errors and the rounding are tested.
#include <lfmcts/nn/detail/bf16_gemm.hpp>
#include <lfmcts/nn/mlp.hpp>
#include <lfmcts/nn/train.hpp>

#include <catch2/catch.hpp>

#include "random_data.hpp"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

namespace nn = lfmcts::nn;
namespace bf = lfmcts::nn::detail::bf16;
using Catch::Contains;

namespace {

nn::Mlp random_network(const std::vector<Eigen::Index>& sizes, std::uint64_t seed,
                       bool value_head = false) {
  nn::Rng rng(seed);
  nn::Mlp net = nn::make_initialised_mlp(sizes, rng);
  std::vector<nn::Mlp::Layer> layers = net.layers();
  for (auto& layer : layers)
    for (Eigen::Index k = 0; k < layer.bias.size(); ++k)
      layer.bias(k) = static_cast<float>(rng.uniform(-0.1, 0.1));
  // A normalisation that is not the identity, as a trained model's.
  Eigen::VectorXf mean(sizes.front()), scale(sizes.front());
  for (Eigen::Index i = 0; i < mean.size(); ++i) {
    mean(i) = static_cast<float>(rng.uniform(-0.5, 0.5));
    scale(i) = static_cast<float>(rng.uniform(0.5, 2.0));
  }
  if (!value_head) return nn::Mlp(std::move(layers), mean, scale);
  nn::Mlp::Layer head;
  head.weights.resize(1, sizes[sizes.size() - 2]);
  for (Eigen::Index i = 0; i < head.weights.cols(); ++i)
    head.weights(0, i) = static_cast<float>(rng.uniform(-0.1, 0.1));
  head.bias = Eigen::VectorXf::Constant(1, 0.05f);
  head.activation = nn::Activation::linear;
  return nn::Mlp(std::move(layers), mean, scale, std::move(head));
}

using nn_test::random_inputs;

float bf(float f) {
  return bf::from_bf16(bf::to_bf16(f));
}

/// The bf16 forward pass of one column in double: the first layer in float's values, every later
/// layer on bf16-rounded weights and inputs, summed exactly enough (double), + bias, ReLU; the
/// softmax in double.
Eigen::VectorXd reference(const nn::Mlp& net, const Eigen::VectorXf& x) {
  Eigen::VectorXd a = ((x - net.input_mean()).cwiseProduct(net.input_scale())).cast<double>();
  const auto& layers = net.layers();
  for (std::size_t l = 0; l < layers.size(); ++l) {
    const auto& layer = layers[l];
    Eigen::VectorXd z(layer.outputs());
    for (Eigen::Index o = 0; o < layer.outputs(); ++o) {
      double sum = 0.0;
      for (Eigen::Index i = 0; i < layer.inputs(); ++i) {
        const double w = l == 0 ? layer.weights(o, i) : bf(layer.weights(o, i));
        const double in = l == 0 ? a(i) : bf(static_cast<float>(a(i)));
        sum += w * in;
      }
      z(o) = sum + layer.bias(o);
    }
    if (l + 1 < layers.size()) {
      a = z.cwiseMax(0.0);
    } else {
      const double max = z.maxCoeff();
      a = (z.array() - max).exp();
      a /= a.sum();
    }
  }
  return a;
}

}  // namespace

TEST_CASE("bf16: rounding to nearest even, by hand", "[nn][bf16]") {
  CHECK(bf::to_bf16(1.0f) == 0x3F80);
  CHECK(bf::to_bf16(-2.0f) == 0xC000);
  // 1 + 2^-8 is half way between 1 and 1 + 2^-7: to the even one, 1.
  CHECK(bf::to_bf16(1.00390625f) == 0x3F80);
  // 1 + 3 * 2^-8 is half way between 1 + 2^-7 (odd) and 1 + 2^-6: up to the even one.
  CHECK(bf::to_bf16(1.01171875f) == 0x3F82);
  CHECK(bf::to_bf16(1.0f + 0x1p-8f + 0x1p-20f) == 0x3F81);  // past half way: up
  CHECK(bf::from_bf16(0x3F81) == 1.0078125f);
  CHECK(std::isnan(bf::from_bf16(bf::to_bf16(std::numeric_limits<float>::quiet_NaN()))));
  CHECK(bf::from_bf16(bf::to_bf16(std::numeric_limits<float>::infinity())) ==
        std::numeric_limits<float>::infinity());
  CHECK(bf::pairs(7) == 4);
  CHECK(bf::packed_words(33, 7) == 2 * 4 * 32);  // two blocks of 32 rows, four pairs
}

TEST_CASE("bf16: names, and the error where the machine has no AVX-512 BF16", "[nn][bf16]") {
  CHECK(std::string(nn::to_string(nn::Precision::float32)) == "float32");
  CHECK(std::string(nn::to_string(nn::Precision::bf16)) == "bf16");
  CHECK(std::string(nn::to_string(static_cast<nn::Precision>(7))) == "?");
  CHECK(nn::precision_supported(nn::Precision::float32));
  nn::Mlp net = random_network({6, 8, 3}, 1);
  CHECK(net.precision() == nn::Precision::float32);
  if (nn::precision_supported(nn::Precision::bf16)) {
    net.set_precision(nn::Precision::bf16);
    CHECK(net.precision() == nn::Precision::bf16);
    (void)net.mutable_layers();  // training changes the weights: back to float32
    CHECK(net.precision() == nn::Precision::float32);
  } else {
    CHECK_THROWS_WITH(net.set_precision(nn::Precision::bf16),
                      Contains("AVX-512 BF16") && Contains("float32"));
  }
}

TEST_CASE("bf16: the forward pass matches a double reference on bf16-rounded values",
          "[nn][bf16]") {
  if (!nn::precision_supported(nn::Precision::bf16)) {
    WARN("this machine has no AVX-512 BF16: the bf16 kernels are not tested");
    return;
  }
  // Odd depths, rows that are not a multiple of 32, and the paper's shape.
  for (const std::vector<Eigen::Index>& sizes :
       {std::vector<Eigen::Index>{7, 37, 19, 5}, std::vector<Eigen::Index>{62, 512, 256, 128, 15},
        std::vector<Eigen::Index>{3, 33, 1, 2}}) {
    nn::Mlp net = random_network(sizes, 7 + sizes.size());
    net.set_precision(nn::Precision::bf16);
    const Eigen::MatrixXf x = random_inputs(sizes.front(), 29, 3);
    nn::Workspace ws;
    const Eigen::MatrixXf p = net.forward(x, ws);
    for (Eigen::Index j = 0; j < x.cols(); ++j) {
      const Eigen::VectorXd ref = reference(net, x.col(j));
      for (Eigen::Index o = 0; o < ref.size(); ++o) {
        CAPTURE(sizes.size(), j, o);
        // Float sums of at most 512 exact products: relative error about 512 * 2^-24.
        CHECK(std::abs(p(o, j) - ref(o)) <= 1e-4);
      }
    }
  }
}

TEST_CASE("bf16: a column's output is the same bits in any batch", "[nn][bf16]") {
  if (!nn::precision_supported(nn::Precision::bf16)) {
    WARN("this machine has no AVX-512 BF16: the bf16 kernels are not tested");
    return;
  }
  nn::Mlp net = random_network({62, 512, 256, 128, 15}, 11, true);
  net.set_precision(nn::Precision::bf16);
  const Eigen::MatrixXf x = random_inputs(62, 64, 5);
  nn::Workspace alone, batched;
  std::vector<float> p1(15), v1(1);
  for (const Eigen::Index batch : {Eigen::Index{1}, Eigen::Index{13}, Eigen::Index{64}}) {
    const Eigen::MatrixXf p = net.forward(x.leftCols(batch), batched);
    const Eigen::MatrixXf v = net.last_values(batched);
    for (Eigen::Index j = 0; j < batch; ++j) {
      const Eigen::VectorXf column = x.col(j);
      net.predict(std::span<const float>(column.data(), 62), p1, v1, alone);
      CAPTURE(batch, j);
      CHECK(std::memcmp(p1.data(), p.col(j).data(), 15 * sizeof(float)) == 0);
      CHECK(std::memcmp(v1.data(), &v(0, j), sizeof(float)) == 0);
    }
  }
  // And near the float network's: bf16 keeps 8 bits of every hidden weight and input.
  nn::Mlp exact = random_network({62, 512, 256, 128, 15}, 11, true);
  nn::Workspace ws;
  const Eigen::MatrixXf pe = exact.forward(x, ws);
  const Eigen::MatrixXf pb = net.forward(x, batched);
  CHECK((pe - pb).cwiseAbs().maxCoeff() < 0.05);
  CHECK((pe - pb).cwiseAbs().maxCoeff() > 0.0);  // it is not the float pass
  // A workspace that served the float network of the same shape serves the bf16 one as well
  // (a float network's workspace has no bf16 panel until a bf16 network asks for it): the same
  // bits as the bf16 network's own workspace.
  const Eigen::MatrixXf pw = net.forward(x, ws);
  CHECK(std::memcmp(pw.data(), pb.data(), static_cast<std::size_t>(pb.size()) * sizeof(float)) ==
        0);
}
