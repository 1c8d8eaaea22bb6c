// Tests of nn/mlp.hpp: hand-computed inference, batched vs single, the caller-buffer API, the
// internal GEMM against Eigen's product, and no allocation per forward call once warm.
#include <lfmcts/nn/mlp.hpp>
#include <lfmcts/nn/rng.hpp>
#include <lfmcts/nn/simd.hpp>

#include <catch2/catch.hpp>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <vector>

using namespace lfmcts::nn;

namespace {

Eigen::VectorXf vec2(float a, float b) {
  Eigen::VectorXf v(2);
  v << a, b;
  return v;
}

// The hand network: 2 -> 2 (relu) -> 2 (softmax), mean (1, 0), scale (2, 1).
Mlp hand_network() {
  std::vector<Mlp::Layer> layers(2);
  layers[0].weights.resize(2, 2);
  layers[0].weights << 1.0f, -1.0f, 0.5f, 2.0f;
  layers[0].bias = vec2(0.0f, -1.0f);
  layers[0].activation = Activation::relu;
  layers[1].weights.resize(2, 2);
  layers[1].weights << 1.0f, 0.0f, -1.0f, 1.0f;
  layers[1].bias = vec2(0.5f, 0.0f);
  layers[1].activation = Activation::softmax;
  return Mlp(std::move(layers), vec2(1.0f, 0.0f), vec2(2.0f, 1.0f));
}

Mlp random_network(const std::vector<Eigen::Index>& sizes, std::uint64_t seed) {
  Rng rng(seed);
  std::vector<Mlp::Layer> layers(sizes.size() - 1);
  for (std::size_t l = 0; l < layers.size(); ++l) {
    layers[l].weights.resize(sizes[l + 1], sizes[l]);
    for (Eigen::Index k = 0; k < layers[l].weights.size(); ++k)
      layers[l].weights.data()[k] = static_cast<float>(rng.uniform(-0.3, 0.3));
    layers[l].bias.resize(sizes[l + 1]);
    for (Eigen::Index k = 0; k < layers[l].bias.size(); ++k)
      layers[l].bias(k) = static_cast<float>(rng.uniform(-0.1, 0.1));
    layers[l].activation = l + 1 == layers.size() ? Activation::softmax : Activation::relu;
  }
  Eigen::VectorXf mean(sizes[0]), scale(sizes[0]);
  for (Eigen::Index i = 0; i < sizes[0]; ++i) {
    mean(i) = static_cast<float>(rng.uniform(-1, 1));
    scale(i) = static_cast<float>(rng.uniform(0.5, 2));
  }
  return Mlp(std::move(layers), mean, scale);
}

Eigen::MatrixXf random_inputs(Eigen::Index rows, Eigen::Index cols, std::uint64_t seed) {
  Rng rng(seed);
  Eigen::MatrixXf x(rows, cols);
  for (Eigen::Index k = 0; k < x.size(); ++k) x.data()[k] = static_cast<float>(rng.uniform(-2, 2));
  return x;
}

// Reference forward pass with plain Eigen expressions, in double.
Eigen::MatrixXd reference_forward(const Mlp& net, const Eigen::MatrixXf& x) {
  Eigen::MatrixXd a =
      ((x.cast<double>().colwise() - net.input_mean().cast<double>()).array().colwise() *
       net.input_scale().cast<double>().array())
          .matrix();
  for (const auto& layer : net.layers()) {
    Eigen::MatrixXd z = (layer.weights.cast<double>() * a).colwise() + layer.bias.cast<double>();
    if (layer.activation == Activation::relu) {
      a = z.cwiseMax(0.0);
    } else {
      for (Eigen::Index j = 0; j < z.cols(); ++j) {
        z.col(j).array() = (z.col(j).array() - z.col(j).maxCoeff()).exp();
        z.col(j) /= z.col(j).sum();
      }
      a = z;
    }
  }
  return a;
}

}  // namespace

TEST_CASE("mlp: a hand-computed 2-2-2 network", "[nn][mlp]") {
  const Mlp net = hand_network();
  Eigen::MatrixXf x(2, 2);
  x << 1.5f, 0.0f, 1.0f, -1.0f;  // columns (1.5, 1) and (0, -1)
  // Sample 0: x_norm = (1, 1), z1 = (0, 1.5), h = (0, 1.5), z2 = (0.5, 1.5).
  // Sample 1: x_norm = (-2, -1), z1 = (-1, -4), h = (0, 0), z2 = (0.5, 0).
  const double p00 = 1.0 / (1.0 + std::exp(1.0));
  const double p01 = 1.0 / (1.0 + std::exp(-0.5));
  Workspace ws;
  const auto p = net.forward(x, ws);
  REQUIRE(p.rows() == 2);
  REQUIRE(p.cols() == 2);
  CHECK(p(0, 0) == Approx(p00).epsilon(1e-6));
  CHECK(p(1, 0) == Approx(1.0 - p00).epsilon(1e-6));
  CHECK(p(0, 1) == Approx(p01).epsilon(1e-6));
  CHECK(p(1, 1) == Approx(1.0 - p01).epsilon(1e-6));
  CHECK(net.layer_sizes() == std::vector<Eigen::Index>{2, 2, 2});
  CHECK(net.flops_per_sample() == 16.0);

  // Single-sample path gives the same numbers.
  const Eigen::MatrixXf one = x.col(1);
  const auto q = net.forward(one, ws);
  CHECK(q(0, 0) == Approx(p01).epsilon(1e-6));
}

TEST_CASE("mlp: batched and single forward agree with a double reference", "[nn][mlp]") {
  const Mlp net = random_network({62, 96, 64, 32, 15}, 7);
  Workspace ws;
  for (Eigen::Index batch : {1, 2, 5, 16, 241}) {
    const Eigen::MatrixXf x = random_inputs(62, batch, 100 + static_cast<std::uint64_t>(batch));
    const Eigen::MatrixXf p = net.forward(x, ws);
    const Eigen::MatrixXd ref = reference_forward(net, x);
    INFO("batch " << batch);
    CHECK((p.cast<double>() - ref).cwiseAbs().maxCoeff() < 1e-5);
    for (Eigen::Index j = 0; j < batch; ++j) {
      CHECK(p.col(j).sum() == Approx(1.0f).epsilon(1e-5));
      const Eigen::MatrixXf single = x.col(j);
      const Eigen::MatrixXf ps = net.forward(single, ws);
      CHECK((ps.col(0) - p.col(j)).cwiseAbs().maxCoeff() < 1e-6f);
    }
  }
}

TEST_CASE("mlp: predict() into a caller buffer", "[nn][mlp]") {
  const Mlp net = random_network({6, 8, 4}, 3);
  const Eigen::MatrixXf x = random_inputs(6, 3, 4);
  std::vector<float> features(x.data(), x.data() + x.size());
  std::vector<float> probabilities(3 * 4);
  Workspace ws(net, 3);
  net.predict(features, probabilities, ws);
  const Eigen::MatrixXd ref = reference_forward(net, x);
  for (int j = 0; j < 3; ++j)
    for (int k = 0; k < 4; ++k) CHECK(probabilities[j * 4 + k] == Approx(ref(k, j)).epsilon(1e-5));

  std::vector<float> wrong(5);
  CHECK_THROWS_WITH(net.predict(features, wrong, ws), Catch::Contains("expected 12"));
  std::vector<float> ragged(7);
  CHECK_THROWS_WITH(net.predict(ragged, probabilities, ws), Catch::Contains("multiple"));
  const Eigen::MatrixXf bad = Eigen::MatrixXf::Zero(5, 1);
  CHECK_THROWS_WITH(net.forward(bad, ws), Catch::Contains("expects 6"));
}

TEST_CASE("mlp: softmax does not overflow on large logits", "[nn][mlp]") {
  Eigen::MatrixXf z(3, 1);
  z << 1000.0f, 999.0f, -1000.0f;
  Mlp::softmax_columns(z);
  CHECK(z.allFinite());
  CHECK(z(0, 0) == Approx(1.0 / (1.0 + std::exp(-1.0))).epsilon(1e-6));
}

TEST_CASE("mlp: constructor rejects inconsistent layers", "[nn][mlp]") {
  std::vector<Mlp::Layer> layers(2);
  layers[0].weights = Eigen::MatrixXf::Zero(3, 2);
  layers[0].bias = Eigen::VectorXf::Zero(3);
  layers[1].weights = Eigen::MatrixXf::Zero(2, 4);
  layers[1].bias = Eigen::VectorXf::Zero(2);
  layers[1].activation = Activation::softmax;
  CHECK_THROWS_WITH(Mlp(layers, Eigen::VectorXf::Zero(2), Eigen::VectorXf::Ones(2)),
                    Catch::Contains("layer 1 takes 4 inputs but layer 0 gives 3"));
}

// Counting every heap allocation (operator new and Eigen's aligned_malloc both end in malloc):
// the executable's malloc interposes glibc's. Sanitizer builds have their own allocator, so
// the check runs only without AddressSanitizer.
#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__)
#define LFMCTS_NN_COUNT_MALLOC 1
namespace {
std::atomic<long> g_malloc_calls{0};
}
extern "C" void* __libc_malloc(std::size_t size);
extern "C" void* malloc(std::size_t size) noexcept {
  g_malloc_calls.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(size);
}
#endif

// Registered only where allocations can be counted; a sanitizer build registers a skipped
// ctest test in its place (tests/CMakeLists.txt), so the check never passes unchecked.
#ifdef LFMCTS_NN_COUNT_MALLOC
TEST_CASE("mlp: no heap allocation per forward call once warm", "[nn][mlp]") {
  const Mlp net = random_network({62, 512, 256, 128, 15}, 11);
  const simd::Path saved = simd::active();
  for (const simd::Path path : simd::available()) {  // every instruction-set path
    simd::set_path(path);
    INFO("path " << simd::to_string(path));
    Workspace ws;
    for (Eigen::Index batch : {1, 2, 5, 16, 241, 3616}) {
      const Eigen::MatrixXf x = random_inputs(62, batch, 5);
      net.forward(x, ws);  // warm up: sizes the workspace
      const long before = g_malloc_calls.load();
      for (int r = 0; r < 3; ++r) net.forward(x, ws);
      const long after = g_malloc_calls.load();
      INFO("batch " << batch);
      CHECK(after - before == 0);
    }
    // A smaller batch after a larger one reuses the buffers too.
    const Eigen::MatrixXf x = random_inputs(62, 15, 6);
    const long before = g_malloc_calls.load();
    net.forward(x, ws);
    CHECK(g_malloc_calls.load() - before == 0);
    CHECK(ws.capacity() == 3616);
  }
  // A workspace warmed on one path stays allocation-free on the others.
  Workspace ws;
  const Eigen::MatrixXf x = random_inputs(62, 241, 7);
  net.forward(x, ws);
  const std::vector<simd::Path> paths = simd::available();  // allocates: before counting
  const long before = g_malloc_calls.load();
  for (const simd::Path path : paths) {
    simd::set_path(path);
    net.forward(x, ws);
  }
  CHECK(g_malloc_calls.load() - before == 0);
  simd::set_path(saved);
}
#endif
