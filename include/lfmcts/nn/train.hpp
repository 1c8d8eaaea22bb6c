#pragma once
/// @file train.hpp
/// Native training of the MLP (paper appendix C, table 6): cross-entropy, Adam, mini-batches,
/// inverted dropout after hidden layers, exponential learning-rate decay, He initialisation.
///
/// Per mini-batch of B samples (columns), with A_0 the normalised inputs:
///   Z_l = W_l A_{l-1} + b_l;  A_l = relu(Z_l) .* M_l  (M_l = 0 w.p. p_l, else 1/(1-p_l))
///   P = softmax(Z_L);  loss = -(1/B) sum_j sum_k T_kj log P_kj
///   dZ_L = (P - T) / B;  dW_l = dZ_l A_{l-1}^T;  db_l = dZ_l 1;
///   dZ_{l-1} = (W_l^T dZ_l) .* M_{l-1} .* 1(Z_{l-1} > 0)
/// T is the root visit distribution (soft targets, the default) or the one-hot label (hard
/// targets, as in the paper). With a value head (data of format version 2), V = w_v A_{L-1} +
/// b_v is trained on the root value z with loss_v = c_v (1/B) sum_j (V_j - z_j)^2, added to the
/// cross-entropy: dV = 2 c_v (V - z) / B, dw_v = dV A_{L-1}^T, and w_v^T dV joins W_L^T dZ_L in
/// the gradient of A_{L-1}. Adam (Kingma and Ba 2015, algorithm 1), t counting batches from 1:
///   m = b1 m + (1-b1) g;  v = b2 v + (1-b2) g^2;  w -= lr_e (m/(1-b1^t)) / (sqrt(v/(1-b2^t)) +
///   eps)
/// Learning rate in epoch e (from 0): lr_e = learning_rate * learning_rate_decay^e.
/// He initialisation, uniform form: W_l ~ U(-sqrt(6/n_{l-1}), +sqrt(6/n_{l-1})), b_l = 0.
/// Input normalisation fitted on the training split: mean and population std per feature,
/// scale = 1/std (1 where std == 0).
///
/// Determinism: every random draw comes from nn::Rng with seeds derived from config.seed and
/// the products are single-threaded with a fixed summation order, so the same seed, data, build
/// and instruction-set path (simd.hpp: the float products run on simd::active()) give
/// bit-identical weights; different paths may differ in the last bits. Thread safety: train()
/// uses only its arguments; concurrent calls are independent.

#include <lfmcts/nn/dataset.hpp>
#include <lfmcts/nn/detail/simd_adam.hpp>
#include <lfmcts/nn/mlp.hpp>
#include <lfmcts/nn/rng.hpp>
#include <lfmcts/nn/simd.hpp>

#include <Eigen/Core>

#include <algorithm>
#include <atomic>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <numeric>
#include <optional>
#include <span>
#include <sstream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace lfmcts::nn {

/// What the cross-entropy is taken against.
enum class TargetKind {
  hard_labels,  ///< one-hot of the chosen action (the paper's choice)
  soft_targets  ///< the root visit distribution of the search (the default)
};

/// Training options; defaults are the paper's table 6 where it gives a value.
struct TrainConfig {
  std::vector<int> hidden_sizes{512, 256, 128};   ///< hidden layer widths n_1..n_{L-1}
  std::vector<double> dropout{0.3, 0.3, 0.0};     ///< dropout rate after each hidden layer
  int epochs = 50;                                ///< passes over the training split
  int batch_size = 64;                            ///< samples per Adam step
  double learning_rate = 1e-3;                    ///< lr_0
  double learning_rate_decay = 0.95;              ///< per-epoch factor: lr_e = lr_0 * decay^e
  double adam_beta1 = 0.9;                        ///< first-moment decay
  double adam_beta2 = 0.999;                      ///< second-moment decay
  double adam_epsilon = 1e-7;                     ///< added to sqrt(v_hat)
  double validation_split = 0.1;                  ///< fraction held out, chosen by the seed
  std::uint64_t seed = 1;                         ///< seeds split, init, shuffles and dropout
  TargetKind targets = TargetKind::soft_targets;  ///< loss targets
  bool value_head = true;     ///< add and train a value head when the data have root values
  double value_weight = 1.0;  ///< c_v, the value loss's weight against the cross-entropy
  /// Optional stop flag (e.g. set by a SIGINT handler), read after every mini-batch: when it
  /// holds a non-zero value, train() stops after that batch and returns early with
  /// TrainResult::stopped_by set to it. Null (the default): every epoch runs; not read, so it
  /// changes nothing else (same draws, same weights).
  const std::atomic<int>* stop_signal = nullptr;

  /// Throws std::invalid_argument naming the first bad field, its value and the allowed range.
  void validate() const {
    auto bad = [](const std::string& field, const std::string& value, const std::string& range) {
      throw std::invalid_argument("TrainConfig." + field + " = " + value + ": must be " + range);
    };
    auto str = [](double x) {
      std::ostringstream s;
      s << x;
      return s.str();
    };
    if (hidden_sizes.empty()) bad("hidden_sizes", "[]", "a non-empty list of widths");
    for (std::size_t i = 0; i < hidden_sizes.size(); ++i)
      if (hidden_sizes[i] < 1 || hidden_sizes[i] > (1 << 20))
        bad("hidden_sizes[" + std::to_string(i) + "]", std::to_string(hidden_sizes[i]),
            "in [1, 1048576]");
    if (dropout.size() != hidden_sizes.size())
      bad("dropout", "a list of " + std::to_string(dropout.size()) + " rates",
          "one rate per hidden layer (" + std::to_string(hidden_sizes.size()) + ")");
    for (std::size_t i = 0; i < dropout.size(); ++i)
      if (!(dropout[i] >= 0.0 && dropout[i] < 1.0))
        bad("dropout[" + std::to_string(i) + "]", str(dropout[i]), "in [0, 1)");
    if (epochs < 1 || epochs > 1000000) bad("epochs", std::to_string(epochs), "in [1, 1000000]");
    if (batch_size < 1 || batch_size > 1000000)
      bad("batch_size", std::to_string(batch_size), "in [1, 1000000]");
    if (!(learning_rate > 0.0 && learning_rate <= 10.0))
      bad("learning_rate", str(learning_rate), "in (0, 10]");
    if (!(learning_rate_decay > 0.0 && learning_rate_decay <= 1.0))
      bad("learning_rate_decay", str(learning_rate_decay), "in (0, 1]");
    if (!(adam_beta1 >= 0.0 && adam_beta1 < 1.0)) bad("adam_beta1", str(adam_beta1), "in [0, 1)");
    if (!(adam_beta2 >= 0.0 && adam_beta2 < 1.0)) bad("adam_beta2", str(adam_beta2), "in [0, 1)");
    if (!(adam_epsilon > 0.0 && adam_epsilon <= 1.0))
      bad("adam_epsilon", str(adam_epsilon), "in (0, 1]");
    if (!(validation_split >= 0.0 && validation_split < 1.0))
      bad("validation_split", str(validation_split), "in [0, 1)");
    if (!(value_weight >= 0.0 && value_weight <= 1e6))
      bad("value_weight", str(value_weight), "in [0, 1e6]");
  }
};

/// Metrics of one epoch. Training loss and accuracy are averaged over the epoch's batches as
/// trained (with dropout); validation ones are computed after the epoch without dropout
/// (NaN without a validation split). Accuracy compares the argmax with the chosen action.
struct EpochStats {
  int epoch = 0;                   ///< 1-based
  double learning_rate = 0;        ///< lr_e used in this epoch
  double train_loss = 0;           ///< mean cross-entropy, nats
  double train_accuracy = 0;       ///< fraction in [0, 1]
  double validation_loss = 0;      ///< mean cross-entropy against the targets, nats
  double validation_accuracy = 0;  ///< fraction in [0, 1]
  /// Mean KL(visits || P) of the validation split, nats: the distance to the visit
  /// distribution, whatever the targets.
  double validation_kl = 0;
  double train_value_mse = 0;       ///< mean (V - z)^2 over the epoch (NaN without value head)
  double validation_value_mse = 0;  ///< mean (V - z)^2 on the validation split (NaN idem)
  double seconds = 0;               ///< wall-clock time of the epoch, s
};

/// Called after every epoch.
using ProgressCallback = std::function<void(const EpochStats&)>;

/// The trained network, its history and the split used.
struct TrainResult {
  Mlp model;                                     ///< weights after the last epoch (or batch)
  std::vector<EpochStats> history;               ///< one entry per completed epoch
  std::vector<Eigen::Index> train_indices;       ///< dataset columns trained on
  std::vector<Eigen::Index> validation_indices;  ///< dataset columns held out
  /// The value of TrainConfig::stop_signal that stopped training early, 0 if every epoch ran.
  /// When non-zero, `history` holds the epochs completed before the stop and `model` the
  /// weights after the last mini-batch trained (partway through an epoch): not a finished
  /// model.
  int stopped_by = 0;
};

/// Gradients of the loss with respect to every layer's weights and bias (and the value
/// head's, when there is one).
template <class Scalar>
struct BasicGradients {
  std::vector<Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>> weights;  ///< dL/dW_l
  std::vector<Eigen::Matrix<Scalar, Eigen::Dynamic, 1>> biases;                ///< dL/db_l
  Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> value_weights;         ///< dL/dw_v
  Eigen::Matrix<Scalar, Eigen::Dynamic, 1> value_bias;                         ///< dL/db_v
};

/// Scratch buffers of one forward/backward pass (reused between batches).
template <class Scalar>
struct BackpropScratch {
  using Matrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  std::vector<Matrix> activations;  ///< [0] input, [l] A_l after dropout; [L] P
  std::vector<Matrix> masks;        ///< dropout factor per hidden layer (empty when p = 0)
  Matrix logits;                    ///< Z_L
  Matrix delta, delta_prev;         ///< dL/dZ of the current and previous layer
  Matrix values;                    ///< V (1 x B) with a value head
  Matrix value_delta;               ///< dL/dV
  Scalar value_loss = 0;            ///< c_v (1/B) sum (V - z)^2, the value part of the loss
  detail::PackBuffer pack;          ///< packing blocks of the SIMD products (float)
};

/// The value head and its targets for loss_and_gradients (all null: no value head).
template <class Scalar>
struct ValueTerm {
  const BasicDenseLayer<Scalar>* head = nullptr;                      ///< 1 x n_{L-1}, linear
  const Eigen::Matrix<Scalar, 1, Eigen::Dynamic>* targets = nullptr;  ///< z, 1 x B
  Scalar weight = Scalar(1);                                          ///< c_v
};

namespace detail {

/// d[k] = a[k] > 0 ? g[k] * m[k] : 0 (m null: g[k]), for a >= 0 as ReLU outputs are. The test
/// is on the bits (a positive, non-zero float has a positive signed integer image), and the
/// choice a bit mask, so that compilers vectorise the loop: GCC 12 keeps a branch for any
/// floating-point form of it (Eigen 3.4's select included).
template <class Scalar>
void relu_backward(Eigen::Index size, const Scalar* a, const Scalar* g, const Scalar* m,
                   Scalar* d) {
  using Bits = std::conditional_t<sizeof(Scalar) == 4, std::int32_t, std::int64_t>;
  static_assert(sizeof(Bits) == sizeof(Scalar));
  auto pick = [](Scalar a_k, Scalar v) {
    const Bits on = -static_cast<Bits>(std::bit_cast<Bits>(a_k) > 0);
    return std::bit_cast<Scalar>(static_cast<Bits>(std::bit_cast<Bits>(v) & on));
  };
  if (m != nullptr) {
    for (Eigen::Index k = 0; k < size; ++k) d[k] = pick(a[k], g[k] * m[k]);
  } else {
    for (Eigen::Index k = 0; k < size; ++k) d[k] = pick(a[k], g[k]);
  }
}

/// c = op(a) op(b) [+ bias per row] [then ReLU], with c resized to rows x cols: the SIMD path
/// for float when `path` has kernels, else Eigen (identical up to rounding).
template <class Scalar, class A, class B>
void train_product(simd::Path path, const A& a, bool a_transposed, const B& b, bool b_transposed,
                   Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& c,
                   const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>* bias, bool relu,
                   PackBuffer& pack) {
  const Eigen::Index rows = a_transposed ? a.cols() : a.rows();
  const Eigen::Index depth = a_transposed ? a.rows() : a.cols();
  const Eigen::Index cols = b_transposed ? b.rows() : b.cols();
  c.resize(rows, cols);
  if constexpr (std::is_same_v<Scalar, float>) {
    if (path != simd::Path::generic) {
      pack.reserve(simd_pack_floats(cols));
      if (simd_gemm(path, rows, cols, depth, {a.data(), a.outerStride(), a_transposed},
                    {b.data(), b.outerStride(), b_transposed}, c.data(), c.outerStride(),
                    bias != nullptr ? bias->data() : nullptr, relu, pack.data()))
        return;
    }
  }
  if (bias != nullptr) {
    c.colwise() = *bias;
  } else {
    c.setZero();
  }
  if (a_transposed && b_transposed) {
    c.noalias() += a.transpose() * b.transpose();
  } else if (a_transposed) {
    c.noalias() += a.transpose() * b;
  } else if (b_transposed) {
    c.noalias() += a * b.transpose();
  } else {
    c.noalias() += a * b;
  }
  if (relu) c = c.cwiseMax(Scalar(0));
}

}  // namespace detail

/// Forward and backward pass of a batch. `inputs` (n_0 x B) are already normalised, `targets`
/// (n_L x B) columns sum to 1. With `rng` non-null, dropout rates `dropout[l]` apply after
/// hidden layer l; with it null there is no dropout. With `value.head` set, the value head's
/// loss is added and its gradients go to grads.value_*. Returns the mean loss (nats, plus the
/// value part, which is also left in scratch.value_loss). The probabilities are left in
/// scratch.activations.back() and the values in scratch.values.
/// The float products run on `simd_path` (simd::active() when not given); a path the machine
/// does not support throws std::invalid_argument.
template <class Scalar>
Scalar loss_and_gradients(
    const std::vector<BasicDenseLayer<Scalar>>& layers,
    const Eigen::Ref<const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>>& inputs,
    const Eigen::Ref<const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>>& targets,
    std::span<const double> dropout, Rng* rng, BasicGradients<Scalar>& grads,
    BackpropScratch<Scalar>& s, const ValueTerm<Scalar>& value = {},
    std::optional<simd::Path> simd_path = std::nullopt) {
  const std::size_t n_layers = layers.size();
  const Eigen::Index batch = inputs.cols();
  if (simd_path && !simd::supported(*simd_path))
    throw std::invalid_argument(std::string("loss_and_gradients: instruction-set path \"") +
                                simd::to_string(*simd_path) + "\" is not supported here");
  const simd::Path path = !std::is_same_v<Scalar, float> ? simd::Path::generic
                          : simd_path                    ? *simd_path
                                                         : simd::active();
  s.activations.resize(n_layers + 1);
  s.masks.resize(n_layers);
  s.activations[0] = inputs;
  for (std::size_t l = 0; l < n_layers; ++l) {
    const auto& layer = layers[l];
    auto& out = s.activations[l + 1];
    const bool hidden = l + 1 < n_layers;
    detail::train_product(path, layer.weights, false, s.activations[l], false, out, &layer.bias,
                          hidden, s.pack);
    if (!hidden) {
      s.logits = out;
      BasicMlp<Scalar>::softmax_columns(out);
      break;
    }
    const double p = (rng && l < dropout.size()) ? dropout[l] : 0.0;
    if (p > 0.0) {
      auto& mask = s.masks[l];
      mask.resize(out.rows(), batch);
      const Scalar keep = Scalar(1.0 / (1.0 - p));
      // Drop when uniform() < p. uniform() is (r >> 11) * 2^-53 and p * 2^53 is exact, so the
      // integer test (r >> 11) < ceil(p * 2^53) is the same comparison, without the conversion;
      // the choice is a bit mask rather than a branch, which would mispredict at rate ~p.
      // Column by column, then row (storage order): the draw order is part of the
      // reproducibility contract.
      using Bits = std::conditional_t<sizeof(Scalar) == 4, std::uint32_t, std::uint64_t>;
      const auto threshold = static_cast<std::uint64_t>(std::ceil(p * 0x1.0p53));
      const Bits keep_bits = std::bit_cast<Bits>(keep);
      Scalar* m = mask.data();
      const Eigen::Index size = mask.size();
      for (Eigen::Index k = 0; k < size; ++k) {
        const Bits kept = static_cast<Bits>(0) - static_cast<Bits>(((*rng)() >> 11) >= threshold);
        m[k] = std::bit_cast<Scalar>(static_cast<Bits>(keep_bits & kept));
      }
      out.array() *= mask.array();
    } else {
      s.masks[l].resize(0, 0);
    }
  }

  // Cross-entropy from the logits, log P = z - max - log(sum exp(z - max)), so no log(0).
  Scalar loss = 0;
  for (Eigen::Index j = 0; j < batch; ++j) {
    const auto z = s.logits.col(j);
    const Scalar max = z.maxCoeff();
    const Scalar log_sum = std::log((z.array() - max).exp().sum());
    loss -= (targets.col(j).array() * (z.array() - max - log_sum)).sum();
  }
  loss /= Scalar(batch);

  // The value head reads A_{L-1} (after dropout), as the policy layer does.
  s.value_loss = 0;
  if (value.head) {
    const auto& hidden = s.activations[n_layers - 1];
    s.values.resize(1, batch);
    s.values.colwise() = value.head->bias;
    s.values.noalias() += value.head->weights * hidden;
    const auto diff = (s.values - *value.targets).eval();
    s.value_loss = value.weight * diff.squaredNorm() / Scalar(batch);
    s.value_delta = (Scalar(2) * value.weight / Scalar(batch)) * diff;
    grads.value_weights.noalias() = s.value_delta * hidden.transpose();
    grads.value_bias = s.value_delta.rowwise().sum();
  }

  grads.weights.resize(n_layers);
  grads.biases.resize(n_layers);
  s.delta = (s.activations[n_layers] - targets) / Scalar(batch);
  for (std::size_t l = n_layers; l-- > 0;) {
    detail::train_product<Scalar>(path, s.delta, false, s.activations[l], true, grads.weights[l],
                                  nullptr, false, s.pack);
    grads.biases[l] = s.delta.rowwise().sum();
    if (l == 0) break;
    detail::train_product<Scalar>(path, layers[l].weights, true, s.delta, false, s.delta_prev,
                                  nullptr, false, s.pack);
    if (value.head && l + 1 == n_layers)
      s.delta_prev.noalias() += value.head->weights.transpose() * s.value_delta;
    // A_{l} > 0 exactly where the unit was kept and its ReLU active; the mask factor then
    // scales the gradient as it scaled the activation.
    const auto& a = s.activations[l];
    s.delta.resize(a.rows(), a.cols());
    detail::relu_backward(a.size(), a.data(), s.delta_prev.data(),
                          s.masks[l - 1].size() > 0 ? s.masks[l - 1].data() : nullptr,
                          s.delta.data());
  }
  return loss + s.value_loss;
}

namespace detail {

/// Independent stream `stream` of the training seed.
inline Rng training_stream(std::uint64_t seed, std::uint64_t stream) {
  std::uint64_t state = seed ^ (0xd1b54a32d192ed03ULL * (stream + 1));
  return Rng(splitmix64(state));
}

inline void fisher_yates(std::vector<Eigen::Index>& v, Rng& rng) {
  for (std::size_t i = v.size(); i > 1; --i) {
    const auto j = static_cast<std::size_t>(rng.index(i));
    std::swap(v[i - 1], v[j]);
  }
}

/// KL(v || p) of two distributions, nats (terms with v = 0 contribute 0; p floored at 1e-30).
template <class A, class B>
double kl_divergence(const A& v, const B& p) {
  double kl = 0;
  for (Eigen::Index k = 0; k < v.size(); ++k)
    if (v(k) > 0)
      kl += double(v(k)) * (std::log(double(v(k))) - std::log(std::max(double(p(k)), 1e-30)));
  return kl;
}

/// What evaluate() measures on a split.
struct SplitMetrics {
  double loss = 0, accuracy = 0, kl = 0, value_mse = 0;
};

/// Mean loss (cross-entropy), accuracy, KL to the visits and value MSE (NaN without a value
/// head) of the network on the given columns, no dropout, in chunks.
inline SplitMetrics evaluate(const std::vector<Mlp::Layer>& layers, const Mlp::Layer* value_head,
                             const Eigen::MatrixXf& inputs, const Eigen::MatrixXf& targets,
                             const Eigen::MatrixXf& visits, const Eigen::RowVectorXf& values,
                             const std::vector<int>& labels,
                             const std::vector<Eigen::Index>& columns, simd::Path path) {
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  if (columns.empty()) return {nan, nan, nan, nan};
  constexpr std::size_t chunk = 1024;
  BasicGradients<float> grads;
  BackpropScratch<float> scratch;
  Eigen::MatrixXf x, t;
  Eigen::RowVectorXf z;
  double loss_sum = 0, kl_sum = 0, mse_sum = 0;
  std::size_t correct = 0;
  for (std::size_t begin = 0; begin < columns.size(); begin += chunk) {
    const std::size_t end = std::min(columns.size(), begin + chunk);
    const auto b = static_cast<Eigen::Index>(end - begin);
    x.resize(inputs.rows(), b);
    t.resize(targets.rows(), b);
    if (value_head) z.resize(b);
    for (Eigen::Index j = 0; j < b; ++j) {
      const Eigen::Index col = columns[begin + static_cast<std::size_t>(j)];
      x.col(j) = inputs.col(col);
      t.col(j) = targets.col(col);
      if (value_head) z(j) = values(col);
    }
    // The backward pass is wasted work here, but evaluation is a small share of an epoch.
    const ValueTerm<float> term{value_head, value_head ? &z : nullptr, 1.0f};
    const double total =
        double(loss_and_gradients<float>(layers, x, t, {}, nullptr, grads, scratch, term, path));
    loss_sum += (total - double(scratch.value_loss)) * double(b);
    mse_sum += double(scratch.value_loss) * double(b);
    const auto& p = scratch.activations.back();
    for (Eigen::Index j = 0; j < b; ++j) {
      const Eigen::Index col = columns[begin + static_cast<std::size_t>(j)];
      Eigen::Index arg = 0;
      p.col(j).maxCoeff(&arg);
      correct += arg == labels[static_cast<std::size_t>(col)];
      kl_sum += kl_divergence(visits.col(col), p.col(j));
    }
  }
  const auto n = double(columns.size());
  return {loss_sum / n, double(correct) / n, kl_sum / n, value_head ? mse_sum / n : nan};
}

}  // namespace detail

/// He-uniform initialised network of the given sizes, identity normalisation; the draws go row
/// by row through W_1, then W_2, ... from `rng`.
inline Mlp make_initialised_mlp(const std::vector<Eigen::Index>& sizes, Rng& rng) {
  if (sizes.size() < 2) throw std::invalid_argument("make_initialised_mlp: need >= 2 sizes");
  std::vector<Mlp::Layer> layers(sizes.size() - 1);
  for (std::size_t l = 0; l + 1 < sizes.size(); ++l) {
    auto& layer = layers[l];
    layer.weights.resize(sizes[l + 1], sizes[l]);
    const double limit = std::sqrt(6.0 / double(sizes[l]));
    for (Eigen::Index o = 0; o < layer.weights.rows(); ++o)
      for (Eigen::Index i = 0; i < layer.weights.cols(); ++i)
        layer.weights(o, i) = static_cast<float>(rng.uniform(-limit, limit));
    layer.bias = Eigen::VectorXf::Zero(sizes[l + 1]);
    layer.activation = l + 2 == sizes.size() ? Activation::softmax : Activation::relu;
  }
  return Mlp(std::move(layers), Eigen::VectorXf::Zero(sizes.front()),
             Eigen::VectorXf::Ones(sizes.front()));
}

/// Trains a network of sizes F -> hidden_sizes -> A on `data`; throws std::invalid_argument on
/// a bad config or dataset. `progress`, if set, is called after every completed epoch.
/// With config.stop_signal set, a non-zero value stops training after the current mini-batch
/// (TrainResult::stopped_by); the epoch it interrupts gets no stats and no progress call.
inline TrainResult train(const Dataset& data, const TrainConfig& config,
                         const ProgressCallback& progress = {}) {
  config.validate();
  const Eigen::Index n = data.size();
  const Eigen::Index n_features = data.feature_count();
  const Eigen::Index n_actions = data.action_count();
  if (n_features < 1 || n_actions < 2)
    throw std::invalid_argument("train: dataset needs >= 1 feature and >= 2 actions, has " +
                                std::to_string(n_features) + " and " + std::to_string(n_actions));
  if (static_cast<Eigen::Index>(data.actions.size()) != n || data.visits.cols() != n)
    throw std::invalid_argument("train: dataset columns disagree (features, actions, visits)");
  if (!data.features.allFinite())
    throw std::invalid_argument("train: dataset has non-finite features");

  // One path for the whole run (a set_path() from another thread does not switch it midway).
  const simd::Path path = simd::active();
  TrainResult result;
  // Split: one shuffle of all indices; the first n_val go to validation.
  std::vector<Eigen::Index> order(static_cast<std::size_t>(n));
  std::iota(order.begin(), order.end(), Eigen::Index{0});
  Rng split_rng = detail::training_stream(config.seed, 0);
  detail::fisher_yates(order, split_rng);
  auto n_val = static_cast<std::size_t>(std::floor(config.validation_split * double(n)));
  if (config.validation_split > 0 && n_val == 0 && n >= 2) n_val = 1;
  if (static_cast<Eigen::Index>(n_val) >= n)
    throw std::invalid_argument("train: " + std::to_string(n) +
                                " records leave no training data after the validation split");
  result.validation_indices.assign(order.begin(),
                                   order.begin() + static_cast<std::ptrdiff_t>(n_val));
  result.train_indices.assign(order.begin() + static_cast<std::ptrdiff_t>(n_val), order.end());

  // Normalisation on the training split, in double.
  Eigen::VectorXd mean = Eigen::VectorXd::Zero(n_features), sq = Eigen::VectorXd::Zero(n_features);
  for (auto j : result.train_indices) mean += data.features.col(j).cast<double>();
  mean /= double(result.train_indices.size());
  for (auto j : result.train_indices)
    sq += (data.features.col(j).cast<double>() - mean).array().square().matrix();
  const Eigen::VectorXd stddev = (sq / double(result.train_indices.size())).cwiseSqrt();
  Eigen::VectorXf mean_f = mean.cast<float>(), scale_f(n_features);
  for (Eigen::Index i = 0; i < n_features; ++i)
    scale_f(i) = stddev(i) > 0 ? static_cast<float>(1.0 / stddev(i)) : 1.0f;
  const Eigen::MatrixXf inputs =
      ((data.features.array().colwise() - mean_f.array()).colwise() * scale_f.array()).matrix();

  // Targets: one-hot labels, or visit distributions renormalised to sum exactly to 1.
  Eigen::MatrixXf targets = Eigen::MatrixXf::Zero(n_actions, n);
  for (Eigen::Index j = 0; j < n; ++j) {
    const int a = data.actions[static_cast<std::size_t>(j)];
    if (a < 0 || a >= n_actions)
      throw std::invalid_argument("train: action " + std::to_string(a) + " of record " +
                                  std::to_string(j) + " is not in [0, " +
                                  std::to_string(n_actions) + ")");
    if (config.targets == TargetKind::hard_labels) {
      targets(a, j) = 1.0f;
    } else {
      const float sum = data.visits.col(j).sum();
      if (!(sum > 0.0f) || !data.visits.col(j).allFinite() || data.visits.col(j).minCoeff() < 0)
        throw std::invalid_argument("train: visit distribution of record " + std::to_string(j) +
                                    " is not a distribution (soft targets)");
      targets.col(j) = data.visits.col(j) / sum;
    }
  }

  std::vector<Eigen::Index> sizes{n_features};
  for (int h : config.hidden_sizes) sizes.push_back(h);
  sizes.push_back(n_actions);
  Rng init_rng = detail::training_stream(config.seed, 1);
  Rng train_rng = detail::training_stream(config.seed, 2);
  Mlp net = make_initialised_mlp(sizes, init_rng);
  auto& layers = net.mutable_layers();

  // The value head, when the data have root values: drawn after the layers, so a run without
  // one draws exactly what it drew before value heads existed.
  const bool with_value = config.value_head && data.has_values();
  Mlp::Layer value_head;
  Eigen::RowVectorXf values;
  if (with_value) {
    if (!data.values.allFinite())
      throw std::invalid_argument("train: dataset has non-finite root values");
    const Eigen::Index hidden = sizes[sizes.size() - 2];
    value_head.weights.resize(1, hidden);
    const double limit = std::sqrt(6.0 / double(hidden));
    for (Eigen::Index i = 0; i < hidden; ++i)
      value_head.weights(0, i) = static_cast<float>(init_rng.uniform(-limit, limit));
    value_head.bias = Eigen::VectorXf::Zero(1);
    value_head.activation = Activation::linear;
    values = data.values.transpose();
  }

  // Adam moments.
  BasicGradients<float> m, v, grads;
  for (const auto& layer : layers) {
    m.weights.push_back(Eigen::MatrixXf::Zero(layer.outputs(), layer.inputs()));
    m.biases.push_back(Eigen::VectorXf::Zero(layer.outputs()));
  }
  if (with_value) {
    m.value_weights = Eigen::MatrixXf::Zero(1, value_head.inputs());
    m.value_bias = Eigen::VectorXf::Zero(1);
  }
  v = m;
  Eigen::RowVectorXf z;
  const auto value_weight = static_cast<float>(config.value_weight);
  BackpropScratch<float> scratch;
  Eigen::MatrixXf x, t;
  const auto b1 = static_cast<float>(config.adam_beta1), b2 = static_cast<float>(config.adam_beta2);
  const auto eps = static_cast<float>(config.adam_epsilon);
  std::int64_t step = 0;
  std::vector<Eigen::Index> shuffled = result.train_indices;
  const auto batch_size = static_cast<std::size_t>(config.batch_size);

  for (int epoch = 0; epoch < config.epochs; ++epoch) {
    const auto start = std::chrono::steady_clock::now();
    const double lr = config.learning_rate * std::pow(config.learning_rate_decay, double(epoch));
    detail::fisher_yates(shuffled, train_rng);
    double loss_sum = 0, value_sum = 0;
    std::size_t correct = 0;
    for (std::size_t begin = 0; begin < shuffled.size(); begin += batch_size) {
      const std::size_t end = std::min(shuffled.size(), begin + batch_size);
      const auto b = static_cast<Eigen::Index>(end - begin);
      x.resize(n_features, b);
      t.resize(n_actions, b);
      if (with_value) z.resize(b);
      for (Eigen::Index j = 0; j < b; ++j) {
        const Eigen::Index col = shuffled[begin + static_cast<std::size_t>(j)];
        x.col(j) = inputs.col(col);
        t.col(j) = targets.col(col);
        if (with_value) z(j) = values(col);
      }
      const ValueTerm<float> term{with_value ? &value_head : nullptr, with_value ? &z : nullptr,
                                  value_weight};
      const float loss = loss_and_gradients<float>(layers, x, t, config.dropout, &train_rng, grads,
                                                   scratch, term, path);
      loss_sum += double(loss - scratch.value_loss) * double(b);
      if (with_value && value_weight > 0)
        value_sum += double(scratch.value_loss) / double(value_weight) * double(b);
      const auto& p = scratch.activations.back();
      for (Eigen::Index j = 0; j < b; ++j) {
        Eigen::Index arg = 0;
        p.col(j).maxCoeff(&arg);
        correct +=
            arg ==
            data.actions[static_cast<std::size_t>(shuffled[begin + static_cast<std::size_t>(j)])];
      }

      ++step;
      const float c1 = 1.0f / (1.0f - std::pow(b1, float(step)));
      const float c2 = 1.0f / (1.0f - std::pow(b2, float(step)));
      const auto lr_f = static_cast<float>(lr);
      auto adam = [&](auto& w, auto& mw, auto& vw, const auto& g) {
        if (detail::adam_step(path, w.size(), w.data(), mw.data(), vw.data(), g.data(), b1, b2, c1,
                              c2, lr_f, eps))
          return;
        mw = b1 * mw + (1.0f - b1) * g;
        vw = b2 * vw + (1.0f - b2) * g.cwiseProduct(g);
        w.array() -= lr_f * (mw.array() * c1) / ((vw.array() * c2).sqrt() + eps);
      };
      for (std::size_t l = 0; l < layers.size(); ++l) {
        adam(layers[l].weights, m.weights[l], v.weights[l], grads.weights[l]);
        adam(layers[l].bias, m.biases[l], v.biases[l], grads.biases[l]);
      }
      if (with_value) {
        adam(value_head.weights, m.value_weights, v.value_weights, grads.value_weights);
        adam(value_head.bias, m.value_bias, v.value_bias, grads.value_bias);
      }
      if (config.stop_signal && (result.stopped_by = config.stop_signal->load()) != 0) break;
    }
    if (result.stopped_by != 0) break;
    EpochStats stats;
    stats.epoch = epoch + 1;
    stats.learning_rate = lr;
    stats.train_loss = loss_sum / double(shuffled.size());
    stats.train_accuracy = double(correct) / double(shuffled.size());
    constexpr double nan = std::numeric_limits<double>::quiet_NaN();
    stats.train_value_mse =
        with_value && value_weight > 0 ? value_sum / double(shuffled.size()) : nan;
    const detail::SplitMetrics val =
        detail::evaluate(layers, with_value ? &value_head : nullptr, inputs, targets, data.visits,
                         values, data.actions, result.validation_indices, path);
    stats.validation_loss = val.loss;
    stats.validation_accuracy = val.accuracy;
    stats.validation_kl = val.kl;
    stats.validation_value_mse = val.value_mse;
    stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    result.history.push_back(stats);
    if (progress) progress(stats);
  }
  if (with_value)
    result.model =
        Mlp(std::move(layers), std::move(mean_f), std::move(scale_f), std::move(value_head));
  else
    result.model = Mlp(std::move(layers), std::move(mean_f), std::move(scale_f));
  return result;
}

}  // namespace lfmcts::nn
