#pragma once
/// @file mlp.hpp
/// Dense multilayer perceptron and its inference (paper appendix A, table 6: 62 -> 512 -> 256
/// -> 128 -> 15, ReLU hidden layers, softmax output).
///
/// Forward pass for a batch X (n_0 x B, one column per sample):
///   A_0 = (X - mean) .* scale                       (input normalisation, per feature)
///   A_l = relu(W_l A_{l-1} + b_l),  l = 1..L-1     (W_l is n_l x n_{l-1})
///   P   = softmax(W_L A_{L-1} + b_L)               (per column, max-subtracted)
///   V   = w_v A_{L-1} + b_v                         (optional value head, 1 x B, linear)
///
/// The value head (beyond the paper; AlphaZero's second output) reads the last hidden layer,
/// like the policy layer, and predicts the search's root value of the state.
///
/// Layout: every matrix is column-major, activations are (features x batch), so a sample is one
/// contiguous column and a caller's buffer of B samples, sample after sample, maps onto it
/// without a copy. The cost per sample is FLOPs = 2 * sum_l n_{l-1} n_l.
///
/// Thread safety: a BasicMlp is immutable once built; its const member functions may be called
/// from any number of threads at once. A BasicWorkspace is the mutable scratch memory of one
/// forward call: use one workspace per thread (never share one between concurrent calls).
///
/// Allocation: a workspace holds one buffer per layer, sized for the largest batch it has seen
/// (or reserved with reserve()). Once warm, forward() allocates nothing: the GEMMs write into
/// the buffers with noalias(), and batch 1 takes the matrix-vector path.
///
/// Instruction set: the float products run on the path simd::active() names (simd.hpp): the
/// AVX2 or AVX-512 kernels of detail/simd_gemm.hpp, chosen at run time, or Eigen ("generic").

#include <lfmcts/nn/detail/bf16_gemm.hpp>
#include <lfmcts/nn/detail/gemm.hpp>
#include <lfmcts/nn/detail/simd_gemm.hpp>
#include <lfmcts/nn/simd.hpp>

#include <Eigen/Core>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace lfmcts::nn {

/// Activation of a layer's output.
enum class Activation {
  relu,     ///< max(0, z), element-wise (hidden layers)
  softmax,  ///< exp(z_k - max z) / sum_j exp(z_j - max z), per column (output layer)
  linear    ///< z (the value head)
};

/// Name of an activation as written in model files ("relu", "softmax", "linear").
inline const char* to_string(Activation activation) noexcept {
  switch (activation) {
    case Activation::relu:
      return "relu";
    case Activation::softmax:
      return "softmax";
    default:
      return "linear";
  }
}

/// One dense layer: output = activation(weights * input + bias).
template <class Scalar>
struct BasicDenseLayer {
  using Matrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;

  Matrix weights;                            ///< out x in
  Vector bias;                               ///< out
  Activation activation = Activation::relu;  ///< applied after the affine map

  /// Number of inputs (columns of weights).
  Eigen::Index inputs() const noexcept { return weights.cols(); }
  /// Number of outputs (rows of weights).
  Eigen::Index outputs() const noexcept { return weights.rows(); }
};

/// The arithmetic of a float network's hidden layers (BasicMlp<float>::set_precision).
enum class Precision {
  float32,  ///< float weights and activations (the default)
  bf16      ///< the layers after the first in bfloat16 (AVX-512 BF16), float sums
};

/// The names of the precisions, for printing and for parsing (the highway configuration's
/// `planner.network_precision` reads this table).
inline constexpr std::pair<const char*, Precision> precision_names[] = {
    {"float32", Precision::float32}, {"bf16", Precision::bf16}};

/// Name of a precision: "float32" or "bf16" ("?" for a value outside the enum).
constexpr const char* to_string(Precision precision) noexcept {
  for (const auto& [name, p] : precision_names)
    if (p == precision) return name;
  return "?";
}

/// Whether this machine and build can run `precision` (float32 always; bf16 needs AVX-512 BF16).
inline bool precision_supported(Precision precision) noexcept {
  return precision == Precision::float32 || detail::bf16::supported();
}

template <class Scalar>
class BasicMlp;

/// Per-thread scratch memory of BasicMlp::forward(): one activation buffer and one set of GEMM
/// packing blocks per layer. Movable, not copyable.
template <class Scalar>
class BasicWorkspace {
 public:
  using Matrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;

  BasicWorkspace() = default;
  /// Workspace sized for `net` and batches of up to `max_batch` samples.
  BasicWorkspace(const BasicMlp<Scalar>& net, Eigen::Index max_batch) { reserve(net, max_batch); }

  /// Sizes the buffers for `net` and `max_batch` samples; allocates only when they grow.
  void reserve(const BasicMlp<Scalar>& net, Eigen::Index max_batch);

  /// Largest batch the buffers hold without reallocation.
  Eigen::Index capacity() const noexcept { return capacity_; }

 private:
  friend class BasicMlp<Scalar>;
  std::vector<Matrix> buffers_;                    // [0] normalised input, [l] output of layer l
  std::vector<detail::GemmBuffers<Scalar>> gemm_;  // [l] packing blocks of layer l's product
  Matrix values_;                                  // 1 x capacity: the value head's outputs
  Matrix column_, value_;    // the value head of a batch: one hidden column and its value
  detail::PackBuffer pack_;  // packing blocks of the SIMD paths (float)
  std::vector<std::uint32_t> bf16_panel_;  // a column panel of the bf16 products (bf16 nets)
  Eigen::Index capacity_ = 0;
  Eigen::Index last_batch_ = 0;  // batch of the last forward()
  bool values_valid_ = false;    // the last forward() computed the value head's outputs
};

/// A dense MLP: input normalisation, ReLU hidden layers, softmax output.
template <class Scalar>
class BasicMlp {
 public:
  using Matrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
  using Layer = BasicDenseLayer<Scalar>;
  using Workspace = BasicWorkspace<Scalar>;
  /// Read-only view of a (features x batch) block of workspace memory.
  using ConstMatrixMap = Eigen::Map<const Matrix>;

  BasicMlp() = default;

  /// Builds a network from its layers and input normalisation; throws std::invalid_argument
  /// when sizes do not chain or the activations are not relu..., softmax.
  BasicMlp(std::vector<Layer> layers, Vector input_mean, Vector input_scale)
      : layers_(std::move(layers)), mean_(std::move(input_mean)), scale_(std::move(input_scale)) {
    check();
  }

  /// The same with a value head: a 1 x n_{L-1} linear layer on the last hidden activations.
  BasicMlp(std::vector<Layer> layers, Vector input_mean, Vector input_scale, Layer value_head)
      : layers_(std::move(layers)),
        mean_(std::move(input_mean)),
        scale_(std::move(input_scale)),
        value_head_(std::move(value_head)),
        has_value_head_(true) {
    check();
  }

  /// Layer sizes n_0, n_1, ..., n_L (input size first, output size last).
  std::vector<Eigen::Index> layer_sizes() const {
    std::vector<Eigen::Index> sizes;
    if (layers_.empty()) return sizes;
    sizes.push_back(layers_.front().inputs());
    for (const auto& layer : layers_) sizes.push_back(layer.outputs());
    return sizes;
  }
  /// Number of input features n_0 (0 for an empty network).
  Eigen::Index input_size() const noexcept {
    return layers_.empty() ? 0 : layers_.front().inputs();
  }
  /// Number of outputs n_L (0 for an empty network).
  Eigen::Index output_size() const noexcept {
    return layers_.empty() ? 0 : layers_.back().outputs();
  }
  /// FLOPs of one sample's forward pass, 2 * sum_l n_{l-1} n_l (normalisation not counted).
  double flops_per_sample() const noexcept {
    double flops = 0;
    for (const auto& layer : layers_)
      flops += 2.0 * static_cast<double>(layer.inputs()) * static_cast<double>(layer.outputs());
    return flops;
  }
  /// True when the network has no layers (default constructed).
  bool empty() const noexcept { return layers_.empty(); }
  /// True when the network has a value head (model format version 2).
  bool has_value_head() const noexcept { return has_value_head_; }
  /// The value head (1 x n_{L-1}, linear); meaningful only when has_value_head().
  const Layer& value_head() const noexcept { return value_head_; }
  /// Mutable access to the value head, for training; callers keep its shape.
  Layer& mutable_value_head() noexcept { return value_head_; }

  /// The name of what the inputs mean, as the model file says ("input_features", model format
  /// version 3); empty for a network that does not say (versions 1 and 2). The network does
  /// not read it: a domain does (the lane-free one: lanefree::feature_set_of).
  const std::string& input_features() const noexcept { return input_features_; }
  /// Names what the inputs mean (empty: unsaid).
  void set_input_features(std::string name) { input_features_ = std::move(name); }

  /// The layers, first to last.
  const std::vector<Layer>& layers() const noexcept { return layers_; }
  /// Per-feature input mean (x_norm = (x - mean) * scale).
  const Vector& input_mean() const noexcept { return mean_; }
  /// Per-feature input scale (x_norm = (x - mean) * scale).
  const Vector& input_scale() const noexcept { return scale_; }

  /// Forward pass of the columns of `inputs` (n_0 x B). Returns a view of the probabilities
  /// (n_L x B) in `workspace`, valid until its next use. No allocation when warm. Float
  /// networks run their products on simd::active() (which throws std::invalid_argument on a
  /// bad LFMCTS_NN_ISA); double ones on Eigen.
  ConstMatrixMap forward(const Eigen::Ref<const Matrix>& inputs, Workspace& workspace) const {
    return forward(inputs, workspace, true);
  }

  /// forward(), computing the value head's outputs only when `values` (and the network has
  /// one): predict() without a value buffer skips it. last_values() after a pass without
  /// values throws.
  ConstMatrixMap forward(const Eigen::Ref<const Matrix>& inputs, Workspace& workspace,
                         bool values) const {
    if (inputs.rows() != input_size())
      throw std::invalid_argument("BasicMlp::forward: inputs have " +
                                  std::to_string(inputs.rows()) + " rows, the network expects " +
                                  std::to_string(input_size()));
    const simd::Path path = std::is_same_v<Scalar, float> ? simd::active() : simd::Path::generic;
    const Eigen::Index batch = inputs.cols();
    workspace.reserve(*this, batch);
    if (path == simd::Path::generic && batch > 1) {
      // Eigen's matrix product sums in another order than its matrix-vector product, so on the
      // generic path each column runs alone, as a batch of 1 in column 0 of the buffers (the
      // last one, column 0 itself, last): a column's result does not depend on its batch.
      const std::size_t last = layers_.size();
      for (Eigen::Index j = batch - 1; j >= 0; --j) {
        forward_columns(inputs.col(j), workspace, path, values);
        if (j == 0) break;
        workspace.buffers_[last].col(j) = workspace.buffers_[last].col(0);
        if (has_value_head_ && values) workspace.values_(0, j) = workspace.values_(0, 0);
      }
    } else {
      forward_columns(inputs, workspace, path, values);
    }
    workspace.last_batch_ = batch;
    workspace.values_valid_ = values && has_value_head_;
    return ConstMatrixMap(workspace.buffers_[layers_.size()].data(), output_size(), batch);
  }

  /// The value head's outputs (1 x B) of the last forward() on `workspace`, valid until its
  /// next use; throws std::logic_error when the network has no value head.
  ConstMatrixMap last_values(const Workspace& workspace) const {
    if (!has_value_head_) throw std::logic_error("BasicMlp::last_values: no value head");
    if (!workspace.values_valid_)
      throw std::logic_error(
          "BasicMlp::last_values: the last forward pass on this workspace computed no values "
          "(predict() without a value buffer skips the value head)");
    return ConstMatrixMap(workspace.values_.data(), 1, workspace.last_batch_);
  }

  /// Forward pass over a caller buffer: `features` holds B = features.size() / n_0 samples,
  /// sample after sample (n_0 values each); the probabilities are written to `probabilities`
  /// (B * n_L values, sample after sample). Throws std::invalid_argument on size mismatch.
  /// The value head, if any, is not computed (use the overload with a value buffer).
  void predict(std::span<const Scalar> features, std::span<Scalar> probabilities,
               Workspace& workspace) const {
    predict_impl(features, probabilities, workspace, false);
  }

  /// predict() that also writes the value head's output of every sample to `values` (B
  /// values); std::invalid_argument without a value head or on a size mismatch.
  void predict(std::span<const Scalar> features, std::span<Scalar> probabilities,
               std::span<Scalar> values, Workspace& workspace) const {
    if (!has_value_head_)
      throw std::invalid_argument("BasicMlp::predict: the network has no value head");
    predict_impl(features, probabilities, workspace, true);
    const auto v = last_values(workspace);
    if (values.size() != static_cast<std::size_t>(v.cols()))
      throw std::invalid_argument("BasicMlp::predict: value buffer has " +
                                  std::to_string(values.size()) + " values, expected " +
                                  std::to_string(v.cols()));
    std::copy(v.data(), v.data() + v.size(), values.data());
  }

 private:
  void predict_impl(std::span<const Scalar> features, std::span<Scalar> probabilities,
                    Workspace& workspace, bool values) const {
    const auto n_in = static_cast<std::size_t>(input_size());
    const auto n_out = static_cast<std::size_t>(output_size());
    if (n_in == 0 || features.size() % n_in != 0)
      throw std::invalid_argument("BasicMlp::predict: " + std::to_string(features.size()) +
                                  " feature values is not a multiple of the input size " +
                                  std::to_string(n_in));
    const std::size_t batch = features.size() / n_in;
    if (probabilities.size() != batch * n_out)
      throw std::invalid_argument("BasicMlp::predict: probability buffer has " +
                                  std::to_string(probabilities.size()) + " values, expected " +
                                  std::to_string(batch * n_out) + " (" + std::to_string(batch) +
                                  " samples x " + std::to_string(n_out) + ")");
    const Eigen::Map<const Matrix> x(features.data(), input_size(),
                                     static_cast<Eigen::Index>(batch));
    const auto p = forward(x, workspace, values);
    std::copy(p.data(), p.data() + p.size(), probabilities.data());
  }

 public:
  /// Softmax of every column of `z`, in place: exp(z - max) / sum, so no overflow.
  /// A column of at most 64 values is computed in an aligned copy: Eigen's vectorised exp, max
  /// and sum then take the same packets whatever the column's address, so a column's result
  /// does not depend on its place in the batch (the same bits at batch 1 and in any batch).
  template <class Derived>
  static void softmax_columns(Eigen::MatrixBase<Derived>& z) {
    constexpr Eigen::Index small = 64;
    for (Eigen::Index j = 0; j < z.cols(); ++j) {
      auto column = z.col(j);
      if (column.size() <= small) {
        alignas(64) Scalar copy[small];
        Eigen::Map<Eigen::Matrix<Scalar, Eigen::Dynamic, 1>, Eigen::Aligned64> c(copy,
                                                                                 column.size());
        c = column;
        softmax(c);
        column = c;
      } else {
        softmax(column);
      }
    }
  }

  template <class Column>
  static void softmax(Column&& column) {
    const Scalar max = column.maxCoeff();
    column.array() = (column.array() - max).exp();
    column /= column.sum();
  }

  /// Mutable access to the layers, for training; callers keep the shapes unchanged. Drops the
  /// bf16 copy of the weights: precision() is float32 again (call set_precision() after the
  /// change).
  std::vector<Layer>& mutable_layers() noexcept {
    bf16_weights_.clear();
    return layers_;
  }

  /// The arithmetic of the hidden layers' products: float32 (the default), or bf16, where every
  /// layer after the first takes its weights and inputs in bfloat16 (8 bits of mantissa,
  /// rounded to nearest even) and sums in float on AVX-512 BF16 (detail/bf16_gemm.hpp). The
  /// first layer (the normalised features), the bias, the ReLU, the softmax and the value head
  /// stay float. A state's output is then the same bits in any batch, as with float32, but not
  /// the same bits as float32's. Float networks only. Throws std::invalid_argument for bf16 on
  /// a machine without AVX-512 BF16 (precision_supported()).
  void set_precision(Precision precision) {
    static_assert(std::is_same_v<Scalar, float>, "BasicMlp::set_precision: float networks only");
    if (precision == Precision::bf16 && !detail::bf16::supported())
      throw std::invalid_argument(
          "BasicMlp::set_precision: \"bf16\" needs AVX-512 BF16, which this machine or build "
          "does not have: allowed here is \"float32\"");
    bf16_weights_.clear();
    if (precision == Precision::bf16) {
      bf16_weights_.resize(layers_.size());
      for (std::size_t l = 1; l < layers_.size(); ++l) {
        const Layer& layer = layers_[l];
        bf16_weights_[l] = detail::bf16::pack_weights(layer.weights.data(), layer.weights.rows(),
                                                      layer.outputs(), layer.inputs());
      }
    }
  }
  /// The precision set_precision() set (float32 by default).
  Precision precision() const noexcept {
    return bf16_weights_.empty() ? Precision::float32 : Precision::bf16;
  }

 private:
  /// forward() of the columns of `inputs` together, into the first columns of the buffers
  /// (reserved). Each column's result is the same whatever the other columns (on a SIMD path;
  /// forward() runs the generic one column at a time).
  void forward_columns(const Eigen::Ref<const Matrix>& inputs, Workspace& workspace,
                       simd::Path path, bool values) const {
    const Eigen::Index batch = inputs.cols();
    auto& buffers = workspace.buffers_;

    // Normalisation writes straight into the first buffer: no copy of the caller's data.
    auto a0 = buffers[0].leftCols(batch);
    a0.array() = (inputs.array().colwise() - mean_.array()).colwise() * scale_.array();

    for (std::size_t l = 0; l < layers_.size(); ++l) {
      const Layer& layer = layers_[l];
      auto in = buffers[l].leftCols(batch);
      auto out = buffers[l + 1].leftCols(batch);
      if constexpr (std::is_same_v<Scalar, float>) {
        // One pass: bias, product and ReLU in the kernel's store.
        const bool relu = layer.activation == Activation::relu;
        if (l > 0 && !bf16_weights_.empty()) {
          detail::bf16::gemm(layer.outputs(), batch, layer.inputs(), bf16_weights_[l].data(),
                             in.data(), in.outerStride(), out.data(), out.outerStride(),
                             layer.bias.data(), relu, workspace.bf16_panel_.data());
          if (!relu) softmax_columns(out);
          continue;
        }
        if (detail::simd_gemm(path, layer.outputs(), batch, layer.inputs(),
                              {layer.weights.data(), layer.weights.rows(), false},
                              {in.data(), in.outerStride(), false}, out.data(), out.outerStride(),
                              layer.bias.data(), relu, workspace.pack_.data())) {
          if (!relu) softmax_columns(out);
          continue;
        }
      }
      // The bias is written first and the product accumulated onto it, so the bias add costs
      // no extra pass; ReLU is then one pass over the output.
      out.colwise() = layer.bias;
      if (batch == 1) {
        out.col(0).noalias() += layer.weights * in.col(0);  // matrix-vector for a single sample
      } else {
        workspace.gemm_[l].multiply_add(layer.weights, in, out);
      }
      if (layer.activation == Activation::relu) {
        out = out.cwiseMax(Scalar(0));
      } else {
        softmax_columns(out);
      }
    }
    if (!has_value_head_ || !values) return;
    const auto hidden = buffers[layers_.size() - 1].leftCols(batch);
    auto v = workspace.values_.leftCols(batch);
    if (batch == 1) {
      v.colwise() = value_head_.bias;
      v.noalias() += value_head_.weights * hidden;
      return;
    }
    // Batch 1's inner product, column by column on an aligned copy (Eigen's product of a row
    // by a matrix would sum in another order): the values do not depend on the batch either.
    auto& column = workspace.column_;
    auto& value = workspace.value_;
    for (Eigen::Index j = 0; j < batch; ++j) {
      column = hidden.col(j);
      value.colwise() = value_head_.bias;
      value.noalias() += value_head_.weights * column;
      v(0, j) = value(0, 0);
    }
  }

  void check() const {
    auto fail = [](const std::string& what) { throw std::invalid_argument("BasicMlp: " + what); };
    if (layers_.empty()) fail("a network needs at least one layer");
    for (std::size_t l = 0; l < layers_.size(); ++l) {
      const Layer& layer = layers_[l];
      const std::string name = "layer " + std::to_string(l);
      if (layer.weights.rows() == 0 || layer.weights.cols() == 0)
        fail(name + " has an empty weight matrix");
      if (layer.bias.size() != layer.outputs())
        fail(name + " bias has " + std::to_string(layer.bias.size()) + " entries, expected " +
             std::to_string(layer.outputs()));
      if (l > 0 && layer.inputs() != layers_[l - 1].outputs())
        fail(name + " takes " + std::to_string(layer.inputs()) + " inputs but layer " +
             std::to_string(l - 1) + " gives " + std::to_string(layers_[l - 1].outputs()));
      const Activation expected = l + 1 == layers_.size() ? Activation::softmax : Activation::relu;
      if (layer.activation != expected)
        fail(name + " activation is " + to_string(layer.activation) + ", expected " +
             to_string(expected));
    }
    if (mean_.size() != input_size() || scale_.size() != input_size())
      fail("input normalisation has " + std::to_string(mean_.size()) + " means and " +
           std::to_string(scale_.size()) + " scales, expected " + std::to_string(input_size()));
    if (has_value_head_) {
      const Eigen::Index hidden = layers_.back().inputs();
      if (value_head_.weights.rows() != 1 || value_head_.weights.cols() != hidden ||
          value_head_.bias.size() != 1)
        fail("value head is " + std::to_string(value_head_.weights.rows()) + " x " +
             std::to_string(value_head_.weights.cols()) + " with " +
             std::to_string(value_head_.bias.size()) + " biases, expected 1 x " +
             std::to_string(hidden) + " with 1");
      if (value_head_.activation != Activation::linear)
        fail(std::string("value head activation is ") + to_string(value_head_.activation) +
             ", expected linear");
    }
  }

  std::vector<Layer> layers_;
  Vector mean_;
  Vector scale_;
  Layer value_head_;
  bool has_value_head_ = false;
  std::string input_features_;
  // [l] layer l's weights packed in bf16 (l >= 1); empty for a float32 network, so that its
  // emptiness is the precision.
  std::vector<std::vector<std::uint32_t>> bf16_weights_;
};

template <class Scalar>
void BasicWorkspace<Scalar>::reserve(const BasicMlp<Scalar>& net, Eigen::Index max_batch) {
  // Compares shapes without building a vector of sizes: this runs on every forward call and
  // must not allocate once warm.
  const auto& layers = net.layers();
  auto rows_of = [&](std::size_t l) { return l == 0 ? net.input_size() : layers[l - 1].outputs(); };
  if constexpr (std::is_same_v<Scalar, float>) {
    // The bf16 products' column panel: for a bf16 network only (a float32 one needs none).
    if (net.precision() == Precision::bf16) {
      Eigen::Index depth = 0;
      for (const auto& layer : layers) depth = std::max(depth, layer.inputs());
      const std::size_t words = detail::bf16::panel_words(depth);
      if (bf16_panel_.size() < words) bf16_panel_.assign(words, 0u);
    }
  }
  bool same_shape = buffers_.size() == layers.size() + 1 &&
                    (!net.has_value_head() || values_.cols() == capacity_);
  for (std::size_t l = 0; same_shape && l < buffers_.size(); ++l)
    same_shape = buffers_[l].rows() == rows_of(l);
  if (same_shape && max_batch <= capacity_) return;
  // Exactly the requested batch (no geometric growth): callers repeat the same few sizes.
  const Eigen::Index columns = std::max(max_batch, same_shape ? capacity_ : Eigen::Index{0});
  buffers_.resize(layers.size() + 1);
  for (std::size_t l = 0; l < buffers_.size(); ++l) buffers_[l].resize(rows_of(l), columns);
  gemm_.resize(layers.size());
  for (std::size_t l = 0; l < layers.size(); ++l)
    gemm_[l].reset(layers[l].outputs(), columns, layers[l].inputs());
  values_.resize(1, net.has_value_head() ? columns : 0);
  // The per-column value head's scratch, for batches only (batch 1 uses values_ directly).
  const bool batch_values = net.has_value_head() && columns > 1;
  column_.resize(batch_values ? layers.back().inputs() : 0, batch_values ? 1 : 0);
  value_.resize(batch_values ? 1 : 0, batch_values ? 1 : 0);
  if constexpr (std::is_same_v<Scalar, float>) {
    pack_.reserve(detail::simd_pack_floats(columns));
  }
  capacity_ = columns;
}

/// The float32 network used for inference.
using Mlp = BasicMlp<float>;
/// Workspace of the float32 network.
using Workspace = BasicWorkspace<float>;

}  // namespace lfmcts::nn
