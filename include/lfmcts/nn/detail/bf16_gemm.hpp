#pragma once
/// @file detail/bf16_gemm.hpp
/// bfloat16 products of the network's hidden layers (BasicMlp<float> under Precision::bf16,
/// mlp.hpp) on AVX-512 BF16:
///   C = [relu](W B + bias)
/// with W (m x k) packed once into bf16 pairs, B (k x n) float activations, column-major,
/// converted to bf16 as they are packed, and C float. Each product of two bf16 values is exact
/// in float; VDPBF16PS adds two of them to a float accumulator per lane, so a layer costs half
/// the instructions of the float kernels' FMAs.
///
/// Scheme: W is packed at set_precision() into blocks of 32 output rows, pair-major (for pair p,
/// the 32 rows' (w[o][2p], w[o][2p+1]) as 32 bit words, zero past the last row or input). For
/// each 12 columns of B a panel of their pairs is packed (pair-major, 12 words a pair), then a
/// register-blocked kernel computes each 32 x N tile (N <= 12, 24 accumulators) over all pairs
/// and stores it with the bias and the ReLU.
///
/// Row independence: an element of C is one chain of VDPBF16PS from zero over the pairs in
/// increasing order, then + bias, whatever N and whatever the other columns; a column's
/// conversion to bf16 does not depend on the others. So a state's output is the same bits in
/// any batch, batch 1 included (which runs the same kernel, N = 1, without skipping zeros).
///
/// The kernels carry GCC / Clang `target` attributes like simd_gemm.hpp's: they compile without
/// any -m flag and run only when supported() says so.

#include <lfmcts/nn/detail/simd_gemm.hpp>
#include <lfmcts/nn/simd.hpp>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

#if LFMCTS_NN_X86_KERNELS
#include <immintrin.h>
#define LFMCTS_NN_TARGET_BF16 __attribute__((target("avx512f,avx512bw,avx512bf16,avx2,fma")))
#endif

namespace lfmcts::nn::detail::bf16 {

using Index = std::ptrdiff_t;

/// Output rows of a tile and of a packed weight block; columns of a panel.
inline constexpr Index mr = 32, nr = 12;

/// Whether this machine and build run the bf16 kernels (AVX-512F, AVX-512BW and AVX-512 BF16).
inline bool supported() noexcept {
#if LFMCTS_NN_X86_KERNELS
  static const bool ok = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
           __builtin_cpu_supports("avx512bf16");
  }();
  return ok;
#else
  return false;
#endif
}

/// A float as bfloat16, rounded to nearest even (a NaN stays a quiet NaN).
inline std::uint16_t to_bf16(float f) noexcept {
  std::uint32_t u = 0;
  std::memcpy(&u, &f, sizeof u);
  if ((u & 0x7FFFFFFFu) > 0x7F800000u) return static_cast<std::uint16_t>((u >> 16) | 0x40u);
  u += 0x7FFFu + ((u >> 16) & 1u);
  return static_cast<std::uint16_t>(u >> 16);
}

/// A bfloat16 as the float it stands for.
inline float from_bf16(std::uint16_t h) noexcept {
  const std::uint32_t u = std::uint32_t{h} << 16;
  float f = 0.0f;
  std::memcpy(&f, &u, sizeof f);
  return f;
}

/// Pairs of a depth k.
constexpr Index pairs(Index k) noexcept {
  return (k + 1) / 2;
}

/// Words of the packed weights of an m x k matrix.
constexpr std::size_t packed_words(Index m, Index k) noexcept {
  return static_cast<std::size_t>((m + mr - 1) / mr * pairs(k) * mr);
}

/// Words of the column panel a product of depth at most k needs (plus a vector of slack).
constexpr std::size_t panel_words(Index k) noexcept {
  return static_cast<std::size_t>(pairs(k) * nr + 16);
}

/// Packs W (m x k, column-major, leading dimension ldw) into the layout of the header comment.
inline std::vector<std::uint32_t> pack_weights(const float* w, Index ldw, Index m, Index k) {
  const Index np = pairs(k);
  std::vector<std::uint32_t> packed(packed_words(m, k), 0u);
  for (Index ib = 0; ib * mr < m; ++ib)
    for (Index p = 0; p < np; ++p)
      for (Index r = 0; r < mr; ++r) {
        const Index o = ib * mr + r;
        if (o >= m) continue;
        const std::uint32_t lo = to_bf16(w[o + 2 * p * ldw]);
        const std::uint32_t hi = 2 * p + 1 < k ? to_bf16(w[o + (2 * p + 1) * ldw]) : 0u;
        packed[static_cast<std::size_t>((ib * np + p) * mr + r)] = lo | (hi << 16);
      }
  return packed;
}

#if LFMCTS_NN_X86_KERNELS

using avx512::lanes;

/// Packs `cols` (<= nr) columns of B (depth k, leading dimension ldb) into a panel: word
/// p * nr + j holds column j's (b[2p], b[2p+1]) in bf16 (VCVTNE2PS2BF16: round to nearest
/// even), zero past the depth.
LFMCTS_NN_TARGET_BF16 inline void pack_panel(const float* b, Index ldb, Index cols, Index k,
                                             std::uint32_t* panel) {
  const __m512i stride =
      _mm512_mullo_epi32(_mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15),
                         _mm512_set1_epi32(static_cast<int>(nr)));
  for (Index j = 0; j < cols; ++j) {
    const float* col = b + j * ldb;
    for (Index q = 0; q < k; q += 32) {
      const __m512 lo = _mm512_maskz_loadu_ps(lanes(k - q), col + q);
      const __m512 hi = _mm512_maskz_loadu_ps(lanes(k - q - 16), col + q + 16);
      const __m512i words = reinterpret_cast<__m512i>(_mm512_cvtne2ps_pbh(hi, lo));
      const Index n_pairs = std::min<Index>(16, pairs(k) - q / 2);
      _mm512_mask_i32scatter_epi32(panel + (q / 2) * nr + j, lanes(n_pairs), stride, words, 4);
    }
  }
}

/// C tile (rows x N, rows <= 32) = sum over the pairs of a_p b_p^T, one chain of VDPBF16PS per
/// element in pair order from zero; then + bias, then ReLU (avx512::store_tile()).
template <int N>
LFMCTS_NN_TARGET_BF16 inline void tile(Index n_pairs, const std::uint32_t* a,
                                       const std::uint32_t* b, float* c, Index ldc, Index rows,
                                       const float* bias, bool relu) {
  __m512 c0[N], c1[N];
#pragma GCC unroll 16
  for (int j = 0; j < N; ++j) {
    c0[j] = _mm512_setzero_ps();
    c1[j] = _mm512_setzero_ps();
  }
  for (Index p = 0; p < n_pairs; ++p) {
    __m512i a0 = _mm512_loadu_si512(a);
    __m512i a1 = _mm512_loadu_si512(a + 16);
    __asm__("" : "+v"(a0), "+v"(a1));  // one load of A per pair (see simd_gemm.hpp's tile)
#pragma GCC unroll 16
    for (int j = 0; j < N; ++j) {
      const __m512i bj = _mm512_set1_epi32(static_cast<int>(b[j]));
      c0[j] =
          _mm512_dpbf16_ps(c0[j], reinterpret_cast<__m512bh>(a0), reinterpret_cast<__m512bh>(bj));
      c1[j] =
          _mm512_dpbf16_ps(c1[j], reinterpret_cast<__m512bh>(a1), reinterpret_cast<__m512bh>(bj));
    }
    a += mr;
    b += nr;
  }
  avx512::store_tile<N>(c0, c1, c, ldc, rows, bias, relu);  // the float tile's store
}

LFMCTS_NN_TARGET_BF16 inline void kernel(Index cols, Index n_pairs, const std::uint32_t* a,
                                         const std::uint32_t* b, float* c, Index ldc, Index rows,
                                         const float* bias, bool relu) {
#define LFMCTS_NN_BF16_TILE(n) \
  case n:                      \
    return tile<n>(n_pairs, a, b, c, ldc, rows, bias, relu)
  switch (cols) {
    LFMCTS_NN_BF16_TILE(1);
    LFMCTS_NN_BF16_TILE(2);
    LFMCTS_NN_BF16_TILE(3);
    LFMCTS_NN_BF16_TILE(4);
    LFMCTS_NN_BF16_TILE(5);
    LFMCTS_NN_BF16_TILE(6);
    LFMCTS_NN_BF16_TILE(7);
    LFMCTS_NN_BF16_TILE(8);
    LFMCTS_NN_BF16_TILE(9);
    LFMCTS_NN_BF16_TILE(10);
    LFMCTS_NN_BF16_TILE(11);
    default:
      return tile<12>(n_pairs, a, b, c, ldc, rows, bias, relu);
  }
#undef LFMCTS_NN_BF16_TILE
}

/// C (m x n, leading dimension ldc) = [relu](W B + bias) with W packed by pack_weights(m, k)
/// and B (k x n, leading dimension ldb); `panel` holds panel_words(k) words. Call only when
/// supported().
LFMCTS_NN_TARGET_BF16 inline void gemm(Index m, Index n, Index k, const std::uint32_t* w,
                                       const float* b, Index ldb, float* c, Index ldc,
                                       const float* bias, bool relu, std::uint32_t* panel) {
  const Index n_pairs = pairs(k);
  for (Index j0 = 0; j0 < n; j0 += nr) {
    const Index cols = std::min(nr, n - j0);
    pack_panel(b + j0 * ldb, ldb, cols, k, panel);
    for (Index ib = 0; ib * mr < m; ++ib)
      kernel(cols, n_pairs, w + ib * n_pairs * mr, panel, c + j0 * ldc + ib * mr, ldc,
             std::min(mr, m - ib * mr), bias + ib * mr, relu);
  }
}

#else

inline void gemm(Index, Index, Index, const std::uint32_t*, const float*, Index, float*, Index,
                 const float*, bool, std::uint32_t*) {}

#endif

}  // namespace lfmcts::nn::detail::bf16
