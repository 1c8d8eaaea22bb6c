// Tests of nn/train.hpp: finite-difference gradients (double, every weight and bias, hard and
// soft targets, with dropout), learning a separable problem, determinism, config validation.
#include <lfmcts/nn/train.hpp>

#include <catch2/catch.hpp>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstdint>

using namespace lfmcts::nn;

namespace {

using MatrixD = Eigen::MatrixXd;
using LayerD = BasicDenseLayer<double>;

std::vector<LayerD> random_layers(const std::vector<Eigen::Index>& sizes, Rng& rng) {
  std::vector<LayerD> layers(sizes.size() - 1);
  for (std::size_t l = 0; l < layers.size(); ++l) {
    layers[l].weights.resize(sizes[l + 1], sizes[l]);
    for (Eigen::Index k = 0; k < layers[l].weights.size(); ++k)
      layers[l].weights.data()[k] = rng.uniform(-0.8, 0.8);
    layers[l].bias.resize(sizes[l + 1]);
    for (Eigen::Index k = 0; k < layers[l].bias.size(); ++k)
      layers[l].bias(k) = rng.uniform(-0.2, 0.2);
    layers[l].activation = l + 1 == layers.size() ? Activation::softmax : Activation::relu;
  }
  return layers;
}

// Central differences of the loss against the analytic gradient, for every parameter. The
// dropout mask is made identical in every evaluation by reseeding the engine.
void check_gradients(const MatrixD& targets, bool with_dropout) {
  Rng rng(2024);
  std::vector<LayerD> layers = random_layers({5, 7, 6, 4, 3}, rng);
  MatrixD x(5, 4);
  for (Eigen::Index k = 0; k < x.size(); ++k) x.data()[k] = rng.uniform(-1.5, 1.5);
  const std::vector<double> dropout =
      with_dropout ? std::vector<double>{0.3, 0.3, 0.0} : std::vector<double>{};
  BasicGradients<double> grads, scratch_grads;
  BackpropScratch<double> scratch;
  auto loss_of = [&](const std::vector<LayerD>& ls, BasicGradients<double>& g) {
    Rng mask_rng(99);
    return loss_and_gradients<double>(ls, x, targets, dropout, with_dropout ? &mask_rng : nullptr,
                                      g, scratch);
  };
  loss_of(layers, grads);
  const double h = 1e-6;
  std::size_t checked = 0;
  double worst = 0;
  for (std::size_t l = 0; l < layers.size(); ++l) {
    auto check_parameter = [&](double& parameter, double analytic) {
      const double saved = parameter;
      parameter = saved + h;
      const double up = loss_of(layers, scratch_grads);
      parameter = saved - h;
      const double down = loss_of(layers, scratch_grads);
      parameter = saved;
      const double numeric = (up - down) / (2 * h);
      // Doubles with h = 1e-6: truncation error ~h^2, rounding ~1e-16/h = 1e-10.
      const double error = std::abs(numeric - analytic) / std::max(1.0, std::abs(numeric));
      worst = std::max(worst, error);
      CHECK(error < 1e-7);
      ++checked;
    };
    for (Eigen::Index k = 0; k < layers[l].weights.size(); ++k)
      check_parameter(layers[l].weights.data()[k], grads.weights[l].data()[k]);
    for (Eigen::Index k = 0; k < layers[l].bias.size(); ++k)
      check_parameter(layers[l].bias.data()[k], grads.biases[l].data()[k]);
  }
  CHECK(checked == 5 * 7 + 7 + 7 * 6 + 6 + 6 * 4 + 4 + 4 * 3 + 3);
  INFO("worst relative error " << worst);
  SUCCEED();
}

// A separable problem: label = argmax of three fixed linear scores, keeping points with a margin.
Dataset separable_dataset(Eigen::Index n, std::uint64_t seed) {
  Rng rng(seed);
  Eigen::MatrixXf u(3, 6);
  u << 1, -1, 0.5, 0, 0, 0.3, -0.5, 1, 0, 1, -0.3, 0, 0, 0, -1, 0.5, 1, -0.2;
  Eigen::MatrixXf features(6, n);
  std::vector<int> labels;
  Eigen::Index j = 0;
  while (j < n) {
    Eigen::VectorXf f(6);
    for (int i = 0; i < 6; ++i) f(i) = static_cast<float>(rng.uniform(-2, 2));
    Eigen::VectorXf s = u * f;
    Eigen::Index best = 0;
    s.maxCoeff(&best);
    float second = -1e9f;
    for (int k = 0; k < 3; ++k)
      if (k != best) second = std::max(second, s(k));
    if (s(best) - second < 0.3f) continue;                               // margin
    features.col(j++) = f * 10.0f + Eigen::VectorXf::Constant(6, 5.0f);  // un-normalised
    labels.push_back(static_cast<int>(best));
  }
  return Dataset::from_labels(features, labels, 3);
}

double accuracy(const Mlp& net, const Dataset& data) {
  Workspace ws;
  const Eigen::MatrixXf p = net.forward(data.features, ws);
  std::size_t correct = 0;
  for (Eigen::Index j = 0; j < p.cols(); ++j) {
    Eigen::Index arg = 0;
    p.col(j).maxCoeff(&arg);
    correct += arg == data.actions[static_cast<std::size_t>(j)];
  }
  return double(correct) / double(p.cols());
}

TrainConfig small_config() {
  return TrainConfig{.hidden_sizes = {32, 16},
                     .dropout = {0.1, 0.0},
                     .epochs = 25,
                     .batch_size = 32,
                     .learning_rate = 3e-3,
                     .learning_rate_decay = 0.97,
                     .seed = 5};
}

}  // namespace

TEST_CASE("train: analytic gradients match finite differences, hard labels", "[nn][train]") {
  MatrixD t = MatrixD::Zero(3, 4);
  t(0, 0) = t(2, 1) = t(1, 2) = t(2, 3) = 1;
  check_gradients(t, false);
  check_gradients(t, true);
}

TEST_CASE("train: analytic gradients match finite differences, soft targets", "[nn][train]") {
  MatrixD t(3, 4);
  t << 0.2, 0.5, 0.0, 1.0 / 3, 0.7, 0.25, 0.9, 1.0 / 3, 0.1, 0.25, 0.1, 1.0 / 3;
  check_gradients(t, false);
  check_gradients(t, true);
}

TEST_CASE("train: soft-target loss equals the cross-entropy computed by hand", "[nn][train]") {
  // One layer 1 -> 2 with zero weights and bias (a, b): P = softmax(a, b).
  std::vector<LayerD> layers(1);
  layers[0].weights = MatrixD::Zero(2, 1);
  layers[0].bias.resize(2);
  layers[0].bias << 0.3, -0.4;
  layers[0].activation = Activation::softmax;
  MatrixD x = MatrixD::Ones(1, 1), t(2, 1);
  t << 0.25, 0.75;
  BasicGradients<double> g;
  BackpropScratch<double> s;
  const double loss = loss_and_gradients<double>(layers, x, t, {}, nullptr, g, s);
  const double p0 = std::exp(0.3) / (std::exp(0.3) + std::exp(-0.4));
  CHECK(loss == Approx(-(0.25 * std::log(p0) + 0.75 * std::log(1 - p0))).epsilon(1e-12));
  CHECK(g.biases[0](0) == Approx(p0 - 0.25).epsilon(1e-12));
  CHECK(g.biases[0](1) == Approx(1 - p0 - 0.75).epsilon(1e-12));
}

TEST_CASE("train: learns a separable problem to >= 98% accuracy", "[nn][train]") {
  const Dataset data = separable_dataset(1500, 3);
  std::vector<EpochStats> seen;
  const TrainResult result =
      train(data, small_config(), [&](const EpochStats& s) { seen.push_back(s); });
  REQUIRE(seen.size() == 25);
  CHECK(result.history.size() == 25);
  CHECK(seen.front().epoch == 1);
  CHECK(seen.back().learning_rate == Approx(3e-3 * std::pow(0.97, 24)));
  CHECK(result.validation_indices.size() == 150);
  CHECK(result.train_indices.size() == 1350);
  CHECK(seen.back().validation_accuracy >= 0.98);
  CHECK(seen.back().train_loss < seen.front().train_loss);
  CHECK(accuracy(result.model, data) >= 0.98);
  // Normalisation was fitted: features were 10 f + 5 with f ~ U(-2, 2).
  CHECK(result.model.input_mean().mean() == Approx(5.0).margin(1.0));
  CHECK(result.model.input_scale().mean() == Approx(1.0 / (10 * 4 / std::sqrt(12.0))).epsilon(0.1));
}

TEST_CASE("train: soft targets train too", "[nn][train]") {
  Dataset data = separable_dataset(600, 8);
  // Soft targets: 0.8 on the label, 0.1 elsewhere.
  data.visits.setConstant(0.1f);
  for (Eigen::Index j = 0; j < data.size(); ++j)
    data.visits(data.actions[std::size_t(j)], j) = 0.8f;
  TrainConfig config = small_config();
  config.targets = TargetKind::soft_targets;
  config.epochs = 40;
  const TrainResult result = train(data, config);
  CHECK(accuracy(result.model, data) >= 0.95);
  // The optimum of the soft loss is P = targets, so the confidence settles near 0.8.
  Workspace ws;
  const Eigen::MatrixXf p = result.model.forward(data.features, ws);
  CHECK(p.colwise().maxCoeff().mean() == Approx(0.8).margin(0.1));
}

TEST_CASE("train: the same seed gives bit-identical weights", "[nn][train]") {
  const Dataset data = separable_dataset(300, 4);
  TrainConfig config = small_config();
  config.epochs = 3;
  const TrainResult a = train(data, config);
  const TrainResult b = train(data, config);
  config.seed = 6;
  const TrainResult c = train(data, config);
  bool all_equal = true, any_differs = false;
  for (std::size_t l = 0; l < a.model.layers().size(); ++l) {
    const auto& wa = a.model.layers()[l].weights;
    const auto& wb = b.model.layers()[l].weights;
    const auto& wc = c.model.layers()[l].weights;
    for (Eigen::Index k = 0; k < wa.size(); ++k) {
      all_equal &=
          std::bit_cast<std::uint32_t>(wa.data()[k]) == std::bit_cast<std::uint32_t>(wb.data()[k]);
      any_differs |= wa.data()[k] != wc.data()[k];
    }
    for (Eigen::Index k = 0; k < a.model.layers()[l].bias.size(); ++k)
      all_equal &= std::bit_cast<std::uint32_t>(a.model.layers()[l].bias(k)) ==
                   std::bit_cast<std::uint32_t>(b.model.layers()[l].bias(k));
  }
  CHECK(all_equal);
  CHECK(any_differs);
  CHECK(a.validation_indices == b.validation_indices);
  CHECK(a.history.back().train_loss == b.history.back().train_loss);
}

TEST_CASE("train: a stop flag ends training after the current mini-batch", "[nn][train]") {
  const Dataset data = separable_dataset(300, 4);
  TrainConfig config = small_config();
  config.epochs = 6;
  const TrainResult plain = train(data, config);
  CHECK(plain.stopped_by == 0);

  // A flag that stays 0 changes nothing: same epochs, bit-identical weights.
  std::atomic<int> flag{0};
  config.stop_signal = &flag;
  const TrainResult unset = train(data, config);
  CHECK(unset.stopped_by == 0);
  REQUIRE(unset.history.size() == 6);
  CHECK(unset.history.back().train_loss == plain.history.back().train_loss);
  const auto& wa = plain.model.layers().front().weights;
  const auto& wb = unset.model.layers().front().weights;
  CHECK(std::equal(wa.data(), wa.data() + wa.size(), wb.data()));

  // Set after epoch 2's progress call: epoch 3 stops after its first batch, without stats.
  std::vector<int> seen;
  const TrainResult stopped = train(data, config, [&](const EpochStats& s) {
    seen.push_back(s.epoch);
    if (s.epoch == 2) flag.store(15);
  });
  CHECK(stopped.stopped_by == 15);
  CHECK(seen == std::vector<int>{1, 2});
  CHECK(stopped.history.size() == 2);
  CHECK(stopped.model.layers().size() == plain.model.layers().size());

  // Already set: one mini-batch, no completed epoch.
  const TrainResult at_once = train(data, config);
  CHECK(at_once.stopped_by == 15);
  CHECK(at_once.history.empty());
}

TEST_CASE("train: the engine's draws are fixed", "[nn][train]") {
  // Golden values: a change here changes every trained model.
  Rng rng(0);
  CHECK(rng() == 0x99ec5f36cb75f2b4ULL);
  CHECK(rng.index(10) < 10);
  std::uint64_t s = 0;
  CHECK(lfmcts::splitmix64(s) == 0xe220a8397b1dcdafULL);
}

TEST_CASE("train: config validation names the field, value and range", "[nn][train]") {
  using Catch::Contains;
  CHECK_NOTHROW(TrainConfig{}.validate());
  CHECK_THROWS_WITH(TrainConfig{.epochs = 0}.validate(),
                    Contains("TrainConfig.epochs = 0: must be in [1, 1000000]"));
  CHECK_THROWS_WITH(TrainConfig{.batch_size = -3}.validate(), Contains("batch_size = -3"));
  CHECK_THROWS_WITH(TrainConfig{.learning_rate = 0}.validate(),
                    Contains("learning_rate = 0: must be in (0, 10]"));
  CHECK_THROWS_WITH(TrainConfig{.learning_rate_decay = 1.5}.validate(),
                    Contains("learning_rate_decay = 1.5"));
  CHECK_THROWS_WITH(TrainConfig{.validation_split = 1}.validate(),
                    Contains("validation_split = 1: must be in [0, 1)"));
  CHECK_THROWS_WITH((TrainConfig{.dropout = {0.3, 1.0, 0}}.validate()),
                    Contains("dropout[1] = 1: must be in [0, 1)"));
  CHECK_THROWS_WITH((TrainConfig{.dropout = {0.3}}.validate()),
                    Contains("one rate per hidden layer"));
  CHECK_THROWS_WITH(TrainConfig{.adam_beta2 = 1}.validate(), Contains("adam_beta2 = 1"));
  CHECK_THROWS_AS(train(Dataset{}, TrainConfig{.epochs = 0}), std::invalid_argument);
}

TEST_CASE("train: value-head gradients match finite differences", "[nn][train]") {
  for (const bool with_dropout : {false, true}) {
    Rng rng(77);
    std::vector<LayerD> layers = random_layers({5, 7, 6, 4, 3}, rng);
    LayerD head;
    head.weights.resize(1, 4);
    for (Eigen::Index k = 0; k < 4; ++k) head.weights(0, k) = rng.uniform(-0.8, 0.8);
    head.bias = Eigen::VectorXd::Constant(1, 0.1);
    head.activation = Activation::linear;
    MatrixD x(5, 4);
    for (Eigen::Index k = 0; k < x.size(); ++k) x.data()[k] = rng.uniform(-1.5, 1.5);
    MatrixD t(3, 4);
    t << 0.2, 0.5, 0.0, 1.0 / 3, 0.7, 0.25, 0.9, 1.0 / 3, 0.1, 0.25, 0.1, 1.0 / 3;
    Eigen::Matrix<double, 1, Eigen::Dynamic> z(4);
    z << -2.0, 0.5, 1.0, -11.0;
    const std::vector<double> dropout =
        with_dropout ? std::vector<double>{0.3, 0.3, 0.0} : std::vector<double>{};
    BasicGradients<double> grads, other;
    BackpropScratch<double> scratch;
    auto loss_of = [&](BasicGradients<double>& g) {
      Rng mask_rng(99);
      return loss_and_gradients<double>(layers, x, t, dropout, with_dropout ? &mask_rng : nullptr,
                                        g, scratch, ValueTerm<double>{&head, &z, 0.7});
    };
    loss_of(grads);
    // The value part of the loss is c_v (1/B) sum (V - z)^2, computed here by hand.
    CHECK(scratch.value_loss ==
          Approx(0.7 * (scratch.values - z).squaredNorm() / 4).epsilon(1e-12));
    const double h = 1e-6;
    std::size_t checked = 0;
    auto check_parameter = [&](double& parameter, double analytic) {
      const double saved = parameter;
      parameter = saved + h;
      const double up = loss_of(other);
      parameter = saved - h;
      const double down = loss_of(other);
      parameter = saved;
      const double numeric = (up - down) / (2 * h);
      CHECK(std::abs(numeric - analytic) / std::max(1.0, std::abs(numeric)) < 1e-7);
      ++checked;
    };
    for (std::size_t l = 0; l < layers.size(); ++l) {
      for (Eigen::Index k = 0; k < layers[l].weights.size(); ++k)
        check_parameter(layers[l].weights.data()[k], grads.weights[l].data()[k]);
      for (Eigen::Index k = 0; k < layers[l].bias.size(); ++k)
        check_parameter(layers[l].bias.data()[k], grads.biases[l].data()[k]);
    }
    for (Eigen::Index k = 0; k < 4; ++k)
      check_parameter(head.weights.data()[k], grads.value_weights.data()[k]);
    check_parameter(head.bias(0), grads.value_bias(0));
    CHECK(checked == 5 * 7 + 7 + 7 * 6 + 6 + 6 * 4 + 4 + 4 * 3 + 3 + 4 + 1);
  }
}

namespace {

// Labels drawn from known distributions: q(x) = softmax(U x); each record's "visits" are the
// frequencies of 8 draws from q(x) (a small search's visit counts), the label their mode.
struct DrawnData {
  Dataset data;
  Eigen::MatrixXf truth;  // q(x) per record
};

DrawnData drawn_dataset(Eigen::Index n, std::uint64_t seed) {
  Rng rng(seed);
  Eigen::MatrixXf u(3, 4);
  u << 1.2, -0.8, 0.3, 0, -0.5, 1, 0, 0.6, 0, -0.4, -1, 0.5;
  DrawnData d;
  d.data.features.resize(4, n);
  d.data.visits = Eigen::MatrixXf::Zero(3, n);
  d.truth.resize(3, n);
  for (Eigen::Index j = 0; j < n; ++j) {
    Eigen::VectorXf f(4);
    for (int i = 0; i < 4; ++i) f(i) = static_cast<float>(rng.uniform(-1.5, 1.5));
    Eigen::VectorXf s = u * f;
    s = (s.array() - s.maxCoeff()).exp();
    s /= s.sum();
    d.truth.col(j) = s;
    for (int draw = 0; draw < 8; ++draw) {
      const double r = rng.uniform();
      int k = 0;
      for (double acc = s(0); k < 2 && r >= acc; acc += s(++k)) {
      }
      d.data.visits(k, j) += 1.0f / 8;
    }
    Eigen::Index mode = 0;
    d.data.visits.col(j).maxCoeff(&mode);
    d.data.features.col(j) = f;
    d.data.actions.push_back(static_cast<int>(mode));
  }
  return d;
}

double mean_kl(const Mlp& net, const Eigen::MatrixXf& features, const Eigen::MatrixXf& truth) {
  Workspace ws;
  const Eigen::MatrixXf p = net.forward(features, ws);
  double kl = 0;
  for (Eigen::Index j = 0; j < p.cols(); ++j) kl += detail::kl_divergence(truth.col(j), p.col(j));
  return kl / double(p.cols());
}

}  // namespace

TEST_CASE(
    "train: soft targets reach a lower KL than hard labels on labels drawn from known "
    "distributions",
    "[nn][train]") {
  const DrawnData train_set = drawn_dataset(3000, 21), test_set = drawn_dataset(1000, 22);
  TrainConfig config = small_config();
  config.epochs = 20;
  config.targets = TargetKind::hard_labels;
  const TrainResult hard = train(train_set.data, config);
  config.targets = TargetKind::soft_targets;
  const TrainResult soft = train(train_set.data, config);
  const double kl_hard = mean_kl(hard.model, test_set.data.features, test_set.truth);
  const double kl_soft = mean_kl(soft.model, test_set.data.features, test_set.truth);
  INFO("KL(q || P) on fresh data: hard " << kl_hard << ", soft " << kl_soft);
  CHECK(kl_soft < 0.5 * kl_hard);
  // The reported validation KL (to the visit frequencies) orders them the same way.
  CHECK(soft.history.back().validation_kl < hard.history.back().validation_kl);
  CHECK(std::isnan(soft.history.back().validation_value_mse));  // no values: no value head
  CHECK_FALSE(soft.model.has_value_head());
}

TEST_CASE("train: the value head learns the root values - without values nothing changes",
          "[nn][train]") {
  DrawnData d = drawn_dataset(2000, 31);
  // Root value z = a known function of the features.
  d.data.q = Eigen::MatrixXf::Zero(3, d.data.size());
  d.data.values.resize(d.data.size());
  for (Eigen::Index j = 0; j < d.data.size(); ++j)
    d.data.values(j) = 0.8f * d.data.features(0, j) - std::abs(d.data.features(1, j)) - 1.0f;
  const double variance = (d.data.values.array() - d.data.values.mean()).square().mean();
  TrainConfig config = small_config();
  config.epochs = 30;
  const TrainResult with_value = train(d.data, config);
  REQUIRE(with_value.model.has_value_head());
  const EpochStats& last = with_value.history.back();
  INFO("value MSE " << last.validation_value_mse << " against variance " << variance);
  CHECK(last.validation_value_mse < 0.05 * variance);
  CHECK(last.train_value_mse < with_value.history.front().train_value_mse);
  Workspace ws;
  const Eigen::MatrixXf x = d.data.features.leftCols(50);
  with_value.model.forward(x, ws);
  const Eigen::MatrixXf v = with_value.model.last_values(ws);
  CHECK((v.transpose() - d.data.values.head(50)).array().abs().mean() < 0.3);

  // value_head = false trains the policy exactly as on data without values: same draws.
  config.value_head = false;
  const TrainResult off = train(d.data, config);
  Dataset plain = d.data;
  plain.q.resize(0, 0);
  plain.values.resize(0);
  const TrainResult none = train(plain, config);
  CHECK_FALSE(off.model.has_value_head());
  for (std::size_t l = 0; l < off.model.layers().size(); ++l)
    CHECK(off.model.layers()[l].weights == none.model.layers()[l].weights);
}
