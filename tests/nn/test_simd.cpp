// Tests of nn/simd.hpp and detail/simd_gemm.hpp: the path API and LFMCTS_NN_ISA, the kernels
// against a double reference (every shape class, transposes, bias, ReLU, no write outside C),
// and every path the machine supports against the generic one for the forward pass, training
// gradients, the Adam step and training reproducibility.
//
// Tolerances: kernels, |c - ref| <= 1e-5 * max(1, sum_p |a_ip b_pj|) (the float rounding bound
// of a k-term sum scaled to the magnitudes summed); forward probabilities (in [0, 1]),
// absolute 1e-5; gradients, |g - g_generic| <= 1e-5 * max(1, |g_generic|).
#include <lfmcts/nn/detail/simd_adam.hpp>
#include <lfmcts/nn/detail/simd_gemm.hpp>
#include <lfmcts/nn/mlp.hpp>
#include <lfmcts/nn/simd.hpp>
#include <lfmcts/nn/train.hpp>

#include <catch2/catch.hpp>

#include "random_data.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

namespace nn = lfmcts::nn;
using Catch::Contains;
using nn::simd::Path;

namespace {

/// Restores the active path when a test leaves.
struct RestorePath {
  Path saved = nn::simd::active();
  ~RestorePath() { nn::simd::set_path(saved); }
};

std::vector<Path> simd_paths() {
  std::vector<Path> paths = nn::simd::available();
  paths.erase(std::remove(paths.begin(), paths.end(), Path::generic), paths.end());
  return paths;
}

nn::Mlp random_network(const std::vector<Eigen::Index>& sizes, std::uint64_t seed) {
  nn::Rng rng(seed);
  nn::Mlp net = nn::make_initialised_mlp(sizes, rng);
  for (auto& layer : net.mutable_layers())
    for (Eigen::Index k = 0; k < layer.bias.size(); ++k)
      layer.bias(k) = static_cast<float>(rng.uniform(-0.1, 0.1));
  return net;
}

using nn_test::random_inputs;

}  // namespace

TEST_CASE("simd: the path names, the available paths and the default rule", "[nn][simd]") {
  for (Path p : {Path::generic, Path::avx2, Path::avx512})
    CHECK(nn::simd::parse_path(nn::simd::to_string(p)) == p);
  CHECK(!nn::simd::parse_path("sse2"));
  CHECK(!nn::simd::parse_path("AVX2"));
  const std::vector<Path> available = nn::simd::available();
  REQUIRE(!available.empty());
  CHECK(available.front() == Path::generic);
  CHECK(nn::simd::supported(Path::generic));
  for (Path p : {Path::generic, Path::avx2, Path::avx512})
    CHECK(nn::simd::supported(p) ==
          (std::find(available.begin(), available.end(), p) != available.end()));
  CHECK(available.back() == nn::simd::best());
  if (nn::simd::supported(Path::avx512)) CHECK(nn::simd::supported(Path::avx2));
#if !LFMCTS_NN_X86_KERNELS
  CHECK(available == std::vector<Path>{Path::generic});
#endif
  std::string names;
  for (Path p : available) names += std::string(" ") + nn::simd::to_string(p);
  INFO("this machine runs:" << names);
  SUCCEED();
}

TEST_CASE("simd: set_path() switches, and refuses unknown or unsupported paths", "[nn][simd]") {
  RestorePath restore;
  for (Path p : nn::simd::available()) {
    nn::simd::set_path(p);
    CHECK(nn::simd::active() == p);
    nn::simd::set_path(nn::simd::to_string(p));
    CHECK(nn::simd::active() == p);
  }
  nn::simd::set_path("auto");
  CHECK(nn::simd::active() == nn::simd::best());
  CHECK_THROWS_WITH(nn::simd::set_path("avx9000"),
                    Contains("\"avx9000\" is not a path") &&
                        Contains("allowed values are auto, generic, avx2, avx512"));
  int unsupported = 0;
  for (Path p : {Path::avx2, Path::avx512}) {
    if (nn::simd::supported(p)) continue;
    ++unsupported;
    CHECK_THROWS_WITH(nn::simd::set_path(p), Contains("not supported by this machine or build") &&
                                                 Contains("which runs: generic"));
    CHECK_THROWS_AS(nn::simd::set_path(nn::simd::to_string(p)), std::invalid_argument);
  }
  INFO(unsupported << " paths unsupported here (the generic-only build tests the rest)");
  CHECK(nn::simd::active() == nn::simd::best());  // a refused path changes nothing
}

TEST_CASE("simd: LFMCTS_NN_ISA is read at the first use and checked", "[nn][simd]") {
  RestorePath restore;
  const char* old = std::getenv("LFMCTS_NN_ISA");
  const std::string saved = old != nullptr ? old : "";
  auto first_use_with = [](const char* value) {
    ::setenv("LFMCTS_NN_ISA", value, 1);
    nn::simd::detail::active_slot().store(-1);  // as before the first use
    return nn::simd::active();
  };
  CHECK(first_use_with("") == nn::simd::best());
  CHECK(first_use_with("auto") == nn::simd::best());
  CHECK(first_use_with("generic") == Path::generic);
  CHECK(nn::simd::active() == Path::generic);  // read once: kept
  ::setenv("LFMCTS_NN_ISA", "avx2", 1);
  CHECK(nn::simd::active() == Path::generic);
  for (Path p : nn::simd::available()) CHECK(first_use_with(nn::simd::to_string(p)) == p);
  CHECK_THROWS_WITH(first_use_with("fast"),
                    Contains("LFMCTS_NN_ISA") && Contains("\"fast\" is not a path") &&
                        Contains("allowed values are auto, generic, avx2, avx512"));
  CHECK_THROWS_AS(nn::simd::active(), std::invalid_argument);  // until it is fixed or set
  const nn::Mlp net = random_network({3, 4, 2}, 1);
  nn::Workspace ws;
  CHECK_THROWS_AS(net.forward(Eigen::MatrixXf::Zero(3, 1), ws), std::invalid_argument);
  for (Path p : {Path::avx2, Path::avx512})
    if (!nn::simd::supported(p))
      CHECK_THROWS_WITH(first_use_with(nn::simd::to_string(p)),
                        Contains("not supported by this machine"));
  if (old != nullptr) {
    ::setenv("LFMCTS_NN_ISA", saved.c_str(), 1);
  } else {
    ::unsetenv("LFMCTS_NN_ISA");
  }
  nn::simd::set_path(restore.saved);
}

TEST_CASE("simd: the kernels match a double reference and write only C", "[nn][simd]") {
  using nn::detail::SimdIndex;
  nn::Rng rng(17);
  for (Path path : simd_paths()) {
    double worst = 0;
    for (SimdIndex m : {1, 5, 15, 16, 17, 33, 64, 130})
      for (SimdIndex n : {1, 2, 3, 4, 6, 7, 12, 13, 25, 100, 400})
        for (SimdIndex k : {1, 7, 62, 257, 600})
          for (int variant = 0; variant < 16; ++variant) {
            const bool ta = variant & 1, tb = variant & 2, relu = variant & 4,
                       with_bias = variant & 8;
            const SimdIndex lda = (ta ? k : m) + 3, ldb = (tb ? n : k) + 1, ldc = m + 2;
            std::vector<float> a(static_cast<std::size_t>(lda * (ta ? m : k)));
            std::vector<float> b(static_cast<std::size_t>(ldb * (tb ? k : n)));
            std::vector<float> bias(static_cast<std::size_t>(m));
            for (auto* v : {&a, &b, &bias})
              for (float& x : *v) x = static_cast<float>(rng.uniform(-1, 1));
            for (std::size_t q = 0; q < a.size(); q += 3) a[q] = 0.0f;  // zeros as after ReLU
            for (std::size_t q = 0; q < b.size(); q += 4) b[q] = 0.0f;
            constexpr std::size_t guard = 64;
            std::vector<float> c(static_cast<std::size_t>(ldc * n) + guard, 7.0f);
            std::vector<float> pack(nn::detail::simd_pack_floats(n) + guard, -3.0f);
            REQUIRE(nn::detail::simd_gemm(path, m, n, k, {a.data(), lda, ta}, {b.data(), ldb, tb},
                                          c.data(), ldc, with_bias ? bias.data() : nullptr, relu,
                                          pack.data()));
            bool bad_guard = false;
            for (std::size_t q = c.size() - guard; q < c.size(); ++q) bad_guard |= c[q] != 7.0f;
            for (std::size_t q = pack.size() - guard; q < pack.size(); ++q)
              bad_guard |= pack[q] != -3.0f;
            bool bad_value = false;
            for (SimdIndex j = 0; j < n; ++j)
              for (SimdIndex i = 0; i < ldc; ++i) {
                const float got = c[static_cast<std::size_t>(i + j * ldc)];
                if (i >= m) {
                  bad_guard |= got != 7.0f;
                  continue;
                }
                double sum = with_bias ? bias[static_cast<std::size_t>(i)] : 0.0, scale = 1.0;
                for (SimdIndex p = 0; p < k; ++p) {
                  const double x = a[static_cast<std::size_t>(ta ? p + i * lda : i + p * lda)];
                  const double y = b[static_cast<std::size_t>(tb ? j + p * ldb : p + j * ldb)];
                  sum += x * y;
                  scale += std::abs(x * y);
                }
                if (relu) sum = std::max(sum, 0.0);
                const double error = std::abs(sum - got) / scale;
                worst = std::max(worst, error);
                bad_value |= !(error <= 1e-5);
              }
            if (bad_guard || bad_value) {
              INFO(nn::simd::to_string(path) << " m " << m << " n " << n << " k " << k << " ta "
                                             << ta << " tb " << tb << " relu " << relu);
              CHECK(!bad_guard);
              CHECK(!bad_value);
            }
          }
    INFO(nn::simd::to_string(path) << ": worst scaled error " << worst);
    CHECK(worst < 1e-6);
  }
}

TEST_CASE("simd: every path gives the generic forward pass within 1e-5", "[nn][simd]") {
  RestorePath restore;
  const std::vector<std::vector<Eigen::Index>> shapes{
      {62, 512, 256, 128, 15}, {7, 13, 5}, {62, 128, 64, 15}, {33, 17, 65, 3}, {1, 1, 2}};
  for (const auto& shape : shapes) {
    const nn::Mlp net = random_network(shape, 3 + shape.size());
    for (Eigen::Index batch : {1, 2, 3, 5, 15, 16, 241}) {
      const Eigen::MatrixXf x = random_inputs(shape.front(), batch, 40 + batch);
      nn::simd::set_path(Path::generic);
      nn::Workspace ws;
      const Eigen::MatrixXf expected = net.forward(x, ws);
      for (Path path : simd_paths()) {
        nn::simd::set_path(path);
        nn::Workspace ws_path;
        const Eigen::MatrixXf got = net.forward(x, ws_path);
        INFO(nn::simd::to_string(path) << ", network of " << shape.size() << " sizes from "
                                       << shape.front() << ", batch " << batch);
        REQUIRE(got.rows() == expected.rows());
        REQUIRE(got.cols() == batch);
        CHECK((got - expected).cwiseAbs().maxCoeff() <= 1e-5f);
        // Same path, same numbers: a second call and a reused workspace.
        const Eigen::MatrixXf again = net.forward(x, ws_path);
        CHECK(again == got);
      }
    }
  }
}

TEST_CASE("simd: a column's output is the same bits in any batch, on every path", "[nn][simd]") {
  // Row independence (detail/simd_gemm.hpp): batched searches must build the trees of
  // unbatched ones, so a state's probabilities and value may not depend on its batch. Each
  // column of a batch is compared bit for bit with the same column alone, at batch sizes that
  // take every kernel (matvec, the few-column tiles, the in-place and the packed GEMM, more
  // than one depth block) and at columns whose addresses have every alignment.
  RestorePath restore;
  const std::vector<std::vector<Eigen::Index>> shapes{
      {62, 512, 256, 128, 15}, {7, 13, 5}, {33, 300, 17, 65, 3}, {1, 1, 2}};
  for (const auto& shape : shapes) {
    const nn::Mlp plain = random_network(shape, 11 + shape.size());
    // The same layers with a value head (model format version 2).
    nn::Rng rng(5);
    nn::Mlp::Layer head;
    head.weights = Eigen::MatrixXf(1, shape[shape.size() - 2]);
    for (Eigen::Index k = 0; k < head.weights.size(); ++k)
      head.weights.data()[k] = static_cast<float>(rng.uniform(-0.5, 0.5));
    head.bias = Eigen::VectorXf::Constant(1, 0.25f);
    head.activation = nn::Activation::linear;
    const nn::Mlp valued(plain.layers(), plain.input_mean(), plain.input_scale(), head);
    for (const nn::Mlp* net : {&plain, &valued}) {
      const Eigen::MatrixXf x = random_inputs(shape.front(), 300, 77);
      for (Path path : nn::simd::available()) {
        nn::simd::set_path(path);
        nn::Workspace single;
        Eigen::MatrixXf alone(net->output_size(), x.cols());
        Eigen::VectorXf alone_values(x.cols());
        for (Eigen::Index j = 0; j < x.cols(); ++j) {
          alone.col(j) = net->forward(x.col(j), single);
          if (net->has_value_head()) alone_values(j) = net->last_values(single)(0, 0);
        }
        for (Eigen::Index batch : {2, 3, 6, 7, 12, 13, 16, 97, 150, 241, 300}) {
          INFO(nn::simd::to_string(path)
               << ", network of " << shape.size() << " sizes from " << shape.front()
               << (net->has_value_head() ? ", value head" : "") << ", batch " << batch);
          nn::Workspace ws;
          const Eigen::MatrixXf got = net->forward(x.leftCols(batch), ws);
          std::size_t differing = 0;
          for (Eigen::Index k = 0; k < got.size(); ++k)
            differing += std::bit_cast<std::uint32_t>(got.data()[k]) ==
                                 std::bit_cast<std::uint32_t>(alone.data()[k])
                             ? 0
                             : 1;
          CHECK(differing == 0);
          if (net->has_value_head()) {
            const auto v = net->last_values(ws);
            for (Eigen::Index j = 0; j < batch; ++j)
              CHECK(std::bit_cast<std::uint32_t>(v(0, j)) ==
                    std::bit_cast<std::uint32_t>(alone_values(j)));
          }
        }
      }
    }
  }
}

TEST_CASE("simd: every path gives the generic training gradients within 1e-5", "[nn][simd]") {
  const std::vector<std::vector<Eigen::Index>> shapes{{62, 512, 256, 128, 15}, {7, 13, 5}};
  for (const auto& shape : shapes) {
    const nn::Mlp net = random_network(shape, 9);
    for (Eigen::Index batch : {1, 3, 64, 241}) {
      const Eigen::MatrixXf x = random_inputs(shape.front(), batch, 7);
      Eigen::MatrixXf t = Eigen::MatrixXf::Zero(shape.back(), batch);
      for (Eigen::Index j = 0; j < batch; ++j) t(j % shape.back(), j) = 1.0f;
      const std::vector<double> dropout(shape.size() - 2, 0.3);
      auto run = [&](Path path, nn::BasicGradients<float>& grads) {
        nn::BackpropScratch<float> scratch;
        nn::Rng rng(5);
        return nn::loss_and_gradients<float>(net.layers(), x, t, dropout, &rng, grads, scratch, {},
                                             path);
      };
      nn::BasicGradients<float> expected;
      const float loss = run(Path::generic, expected);
      for (Path p : {Path::avx2, Path::avx512})
        if (!nn::simd::supported(p)) CHECK_THROWS_AS(run(p, expected), std::invalid_argument);
      for (Path path : simd_paths()) {
        nn::BasicGradients<float> got;
        const float path_loss = run(path, got);
        INFO(nn::simd::to_string(path) << ", " << shape.size() << " sizes, batch " << batch);
        CHECK(std::abs(path_loss - loss) <= 1e-5f * std::max(1.0f, std::abs(loss)));
        for (std::size_t l = 0; l < expected.weights.size(); ++l) {
          INFO("layer " << l);
          REQUIRE(got.weights[l].rows() == expected.weights[l].rows());
          REQUIRE(got.weights[l].cols() == expected.weights[l].cols());
          const Eigen::ArrayXXf scale = expected.weights[l].array().abs().max(1.0f);
          CHECK(((got.weights[l] - expected.weights[l]).array().abs() / scale).maxCoeff() <= 1e-5f);
          CHECK((got.biases[l] - expected.biases[l]).cwiseAbs().maxCoeff() <= 1e-5f);
        }
      }
    }
  }
}

TEST_CASE("simd: the Adam step of every path matches the generic formula", "[nn][simd]") {
  nn::Rng rng(23);
  const float b1 = 0.9f, b2 = 0.999f, c1 = 1.7f, c2 = 3.1f, lr = 1e-3f, eps = 1e-7f;
  for (Path path : simd_paths()) {
    for (Eigen::Index n : {1, 7, 8, 15, 16, 17, 100, 1000}) {
      Eigen::VectorXf w(n), m(n), v(n), g(n);
      for (Eigen::Index k = 0; k < n; ++k) {
        w(k) = static_cast<float>(rng.uniform(-1, 1));
        m(k) = static_cast<float>(rng.uniform(-0.1, 0.1));
        v(k) = static_cast<float>(rng.uniform(0, 0.01));
        g(k) = static_cast<float>(rng.uniform(-1, 1));
      }
      Eigen::VectorXf we = w, me = m, ve = v;
      me = b1 * me + (1.0f - b1) * g;
      ve = b2 * ve + (1.0f - b2) * g.cwiseProduct(g);
      we.array() -= lr * (me.array() * c1) / ((ve.array() * c2).sqrt() + eps);
      REQUIRE(nn::detail::adam_step(path, n, w.data(), m.data(), v.data(), g.data(), b1, b2, c1, c2,
                                    lr, eps));
      INFO(nn::simd::to_string(path) << ", n " << n);
      CHECK((m - me).cwiseAbs().maxCoeff() <= 1e-6f);
      CHECK((v - ve).cwiseAbs().maxCoeff() <= 1e-6f);
      CHECK((w - we).cwiseAbs().maxCoeff() <= 1e-6f);
    }
  }
}

TEST_CASE("simd: training on each path is bit-reproducible and close to generic", "[nn][simd]") {
  RestorePath restore;
  nn::Rng rng(31);
  Eigen::MatrixXf features(9, 300);
  std::vector<int> labels;
  for (Eigen::Index j = 0; j < features.cols(); ++j) {
    for (Eigen::Index i = 0; i < features.rows(); ++i)
      features(i, j) = static_cast<float>(rng.uniform(-1, 1));
    labels.push_back(features(0, j) > 0 ? 1 : (features(1, j) > 0 ? 2 : 0));
  }
  const nn::Dataset data = nn::Dataset::from_labels(features, labels, 3);
  const nn::TrainConfig config{
      .hidden_sizes = {40, 19}, .dropout = {0.2, 0.0}, .epochs = 3, .batch_size = 32, .seed = 8};
  auto weights_of = [](const nn::Mlp& net) {
    std::vector<std::uint32_t> bits;
    for (const auto& layer : net.layers()) {
      for (Eigen::Index k = 0; k < layer.weights.size(); ++k)
        bits.push_back(std::bit_cast<std::uint32_t>(layer.weights.data()[k]));
      for (Eigen::Index k = 0; k < layer.bias.size(); ++k)
        bits.push_back(std::bit_cast<std::uint32_t>(layer.bias(k)));
    }
    return bits;
  };
  nn::simd::set_path(Path::generic);
  const nn::TrainResult generic = nn::train(data, config);
  for (Path path : nn::simd::available()) {
    nn::simd::set_path(path);
    const nn::TrainResult a = nn::train(data, config);
    const nn::TrainResult b = nn::train(data, config);
    INFO(nn::simd::to_string(path));
    CHECK(weights_of(a.model) == weights_of(b.model));
    // A few epochs amplify rounding differences little: the losses agree closely.
    CHECK(std::abs(a.history.back().train_loss - generic.history.back().train_loss) < 1e-4);
  }
}
