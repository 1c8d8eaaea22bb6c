#pragma once
/// @file detail/gemm.hpp
/// C += A * B for column-major float/double blocks, with Eigen's GEMM kernel and packing
/// buffers that are allocated once and reused.
///
/// Why: Eigen's `c.noalias() = a * b` packs its operands into scratch blocks that it puts on the
/// stack up to EIGEN_STACK_ALLOCATION_LIMIT (128 KiB) and otherwise mallocs and frees on every
/// product. For the 512 x 256 layer that is a malloc per call. Here the blocking object (which
/// owns the packing blocks) lives in the inference workspace instead. This uses Eigen's
/// internal GEMM entry point, whose signature is that of Eigen 3.4; on any other version the
/// code falls back to the public product (correct, but it may allocate per call).

#include <Eigen/Core>

#include <memory>

#if EIGEN_VERSION_AT_LEAST(3, 4, 0) && !EIGEN_VERSION_AT_LEAST(3, 4, 90)
#define LFMCTS_NN_EIGEN_INTERNAL_GEMM 1
#else
#define LFMCTS_NN_EIGEN_INTERNAL_GEMM 0
#endif

namespace lfmcts::nn::detail {

/// Packing buffers of one GEMM shape (rows x depth times depth x columns, columns at most the
/// capacity it was made for).
template <class Scalar>
class GemmBuffers {
 public:
  GemmBuffers() = default;
  GemmBuffers(Eigen::Index rows, Eigen::Index max_cols, Eigen::Index depth) {
    reset(rows, max_cols, depth);
  }

  /// (Re)allocates the packing blocks for this shape.
  void reset(Eigen::Index rows, Eigen::Index max_cols, Eigen::Index depth) {
#if LFMCTS_NN_EIGEN_INTERNAL_GEMM
    blocking_ = std::make_unique<Blocking>(rows, max_cols, depth, 1, true);
    blocking_->allocateAll();
#else
    (void)rows, (void)max_cols, (void)depth;
#endif
  }

  /// c += a * b; all three column-major with unit inner stride, c not aliasing a or b.
  template <class A, class B, class C>
  void multiply_add(const A& a, const B& b, C& c) {
    eigen_assert(a.rows() == c.rows() && b.cols() == c.cols() && a.cols() == b.rows());
#if LFMCTS_NN_EIGEN_INTERNAL_GEMM
    if (c.cols() > 1 && c.rows() > 1 && a.cols() > 0 && blocking_) {
      using Product =
          Eigen::internal::general_matrix_matrix_product<Eigen::Index, Scalar, Eigen::ColMajor,
                                                         false, Scalar, Eigen::ColMajor, false,
                                                         Eigen::ColMajor, 1>;
      Product::run(c.rows(), c.cols(), a.cols(), a.data(), a.outerStride(), b.data(),
                   b.outerStride(), c.data(), 1, c.outerStride(), Scalar(1), *blocking_, nullptr);
      return;
    }
#endif
    c.noalias() += a * b;
  }

 private:
#if LFMCTS_NN_EIGEN_INTERNAL_GEMM
  using Blocking =
      Eigen::internal::gemm_blocking_space<Eigen::ColMajor, Scalar, Scalar, Eigen::Dynamic,
                                           Eigen::Dynamic, Eigen::Dynamic>;
  std::unique_ptr<Blocking> blocking_;  // not copyable: it owns raw packing blocks
#endif
};

}  // namespace lfmcts::nn::detail
