#pragma once
/// @file detail/simd_gemm.hpp
/// Float products of the network on the AVX2 and AVX-512 paths of simd.hpp:
///   C = op(A) op(B) [+ bias, per row of C] [then max(0, .)]
/// with A (m x k), B (k x n) and C (m x n) column-major and op() the identity or the
/// transpose. The dense layer out = relu(W A + b) is one call, batch 1 (n = 1) a
/// matrix-vector product; training's W^T dZ and dZ A^T are the transposed forms.
///
/// Scheme (Goto / BLIS): for each block of NC columns and KC depth, the columns of op(B) are
/// packed into panels of NR (k-major), then for each MR rows of op(A) (packed into one MR x KC
/// panel that stays in L1, or read in place when at most 8 tiles use it) a register-blocked
/// kernel computes an MR x NR tile by KC rank-1 updates, going on from the partial sums of
/// earlier depth blocks; the bias and the ReLU are applied when the last block's tile is
/// stored. Row and column tails are handled in the kernels (masks, a kernel per column count),
/// so no work is padded but the row vectors. Products of one column (matvec(), skipping zero
/// inputs) and of a few columns (skinny(), taller tiles) have kernels of their own.
///
/// Row independence: every kernel computes an element of C as one chain of FMAs from zero over
/// the depth in increasing order, then adds the bias (a skipped zero input adds exactly
/// nothing). So a column of C is the same, bit for bit, whichever kernel computed it and
/// whatever the other columns of the product: a network's output for a state does not depend
/// on the batch it is evaluated in (tests/nn/test_simd.cpp), which batched searches rely on.
///
/// Training's Adam update on the same paths is detail/simd_adam.hpp.
///
/// The kernels are inline functions with GCC / Clang `target` attributes: they compile
/// without any -m flag and run only when simd::supported() says so. Every sum is taken in a
/// fixed order, so results are deterministic for a given path.

#include <lfmcts/nn/simd.hpp>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#if LFMCTS_NN_X86_KERNELS
#include <immintrin.h>
#define LFMCTS_NN_TARGET_AVX2 __attribute__((target("avx2,fma")))
#define LFMCTS_NN_TARGET_AVX512 __attribute__((target("avx512f,avx2,fma")))
#endif

namespace lfmcts::nn::detail {

using SimdIndex = std::ptrdiff_t;

/// A column-major operand with leading dimension `ld`; `transposed` means op(X) = X^T.
struct GemmOperand {
  const float* data = nullptr;
  SimdIndex ld = 0;
  bool transposed = false;
};

/// A 64-byte aligned float buffer that grows on request only (a std::vector, so that its
/// allocations are the ordinary operator new ones). Copies get a buffer of the same size (the
/// contents are scratch and are not copied).
class PackBuffer {
 public:
  PackBuffer() = default;
  PackBuffer(const PackBuffer& other) { reserve(other.size_); }
  PackBuffer& operator=(const PackBuffer& other) {
    if (this != &other) reserve(other.size_);
    return *this;
  }
  PackBuffer(PackBuffer&&) noexcept = default;
  PackBuffer& operator=(PackBuffer&&) noexcept = default;
  ~PackBuffer() = default;

  /// Makes room for `floats` values; allocates only when that is more than it holds.
  void reserve(std::size_t floats) {
    if (floats <= size_) return;
    storage_.assign(floats + 16, 0.0f);
    const auto address = reinterpret_cast<std::uintptr_t>(storage_.data());
    offset_ = ((64 - address % 64) % 64) / sizeof(float);
    size_ = floats;
  }
  float* data() noexcept { return size_ == 0 ? nullptr : storage_.data() + offset_; }
  std::size_t size() const noexcept { return size_; }

 private:
  std::vector<float> storage_;
  std::size_t offset_ = 0;
  std::size_t size_ = 0;
};

/// Copies `count` (<= w) vectors into a k-major panel: dst[p * w + r] = src[r + p * ld] for
/// p < depth, zero for count <= r < w (the contiguous case of avx2::pack()).
inline void copy_panel(const float* src, SimdIndex ld, SimdIndex count, SimdIndex depth,
                       SimdIndex w, float* dst) {
  for (SimdIndex p = 0; p < depth; ++p) {
    const float* s = src + p * ld;
    float* d = dst + p * w;
    SimdIndex r = 0;
    for (; r < count; ++r) d[r] = s[r];
    for (; r < w; ++r) d[r] = 0.0f;
  }
}

#if LFMCTS_NN_X86_KERNELS

// ---------------------------------------------------------------------------------------------
// AVX-512: 32 x 12 tiles (24 accumulators), matrix-vector in blocks of 128 rows.
namespace avx512 {

inline constexpr SimdIndex mr = 32, nr = 12, kc = 256, nc = 384;

/// The first `rows` of 16 lanes (all for rows >= 16, none for rows <= 0).
LFMCTS_NN_TARGET_AVX512 inline __mmask16 lanes(SimdIndex rows) {
  if (rows >= 16) return static_cast<__mmask16>(0xFFFF);
  if (rows <= 0) return 0;
  return static_cast<__mmask16>((1u << rows) - 1u);
}

/// max(v, 0). (_mm512_max_ps would do, but GCC 12 reports -Wmaybe-uninitialized inside its
/// own avx512fintrin.h for it, the _mm512_undefined_ps idiom; the zero-masked form has none.)
LFMCTS_NN_TARGET_AVX512 inline __m512 max0(__m512 v) {
  return _mm512_maskz_max_ps(static_cast<__mmask16>(0xFFFF), v, _mm512_setzero_ps());
}

/// Stores a 32 x N tile's sums (c0: rows 0-15, c1: rows 16-31 of each column) into the first
/// `rows` rows of C (leading dimension ldc), + bias (none when null), then ReLU. The float
/// tile's and the bf16 tile's (bf16_gemm.hpp) store.
template <int N>
[[gnu::always_inline]] LFMCTS_NN_TARGET_AVX512 inline void store_tile(
    const __m512 (&c0)[N], const __m512 (&c1)[N], float* c, SimdIndex ldc, SimdIndex rows,
    const float* bias, bool relu) {
  const __mmask16 m0 = lanes(rows), m1 = lanes(rows - 16);
  const bool upper = rows > 16;
  const __m512 zero = _mm512_setzero_ps();
  const bool with_bias = bias != nullptr;
  const __m512 b0 = with_bias ? _mm512_maskz_loadu_ps(m0, bias) : zero;
  const __m512 b1 = with_bias && upper ? _mm512_maskz_loadu_ps(m1, bias + 16) : zero;
#pragma GCC unroll 16
  for (int j = 0; j < N; ++j) {
    float* cj = c + j * ldc;
    __m512 v0 = with_bias ? _mm512_add_ps(c0[j], b0) : c0[j];
    if (relu) v0 = max0(v0);
    _mm512_mask_storeu_ps(cj, m0, v0);
    if (upper) {
      __m512 v1 = with_bias ? _mm512_add_ps(c1[j], b1) : c1[j];
      if (relu) v1 = max0(v1);
      _mm512_mask_storeu_ps(cj + 16, m1, v1);
    }
  }
}

/// C tile (rows x N) = [C if accumulate, else 0] + sum_p a_p b_p^T, in one chain of FMAs per
/// element in depth order; then + bias (given on the last depth block only), then ReLU. The
/// sums are matvec()'s and skinny()'s, term for term: every kernel computes an element of C the
/// same way. a: mr floats per depth (step `astep`), b: nr floats per depth (first N used).
template <int N>
LFMCTS_NN_TARGET_AVX512 inline void tile(SimdIndex depth, const float* a, SimdIndex astep,
                                         const float* b, float* c, SimdIndex ldc, SimdIndex rows,
                                         const float* bias, bool accumulate, bool relu) {
  const __mmask16 m0 = lanes(rows), m1 = lanes(rows - 16);
  const bool upper = rows > 16;
  __m512 c0[N], c1[N];
#pragma GCC unroll 16
  for (int j = 0; j < N; ++j) {
    // An earlier depth block's sums go on in the same chain: each element of C is one sum in
    // depth order, whatever the blocking (so a column's result does not depend on the batch).
    c0[j] = accumulate ? _mm512_maskz_loadu_ps(m0, c + j * ldc) : _mm512_setzero_ps();
    c1[j] = accumulate && upper ? _mm512_maskz_loadu_ps(m1, c + j * ldc + 16) : _mm512_setzero_ps();
  }
  for (SimdIndex p = 0; p < depth; ++p) {
    __m512 a0 = _mm512_loadu_ps(a);
    __m512 a1 = _mm512_loadu_ps(a + 16);
    // Keeps a0 and a1 in registers: GCC otherwise folds the loads into each FMA, N loads of A
    // per depth instead of one (A read in place comes from L2: 30% slower at batch 15).
    __asm__("" : "+v"(a0), "+v"(a1));
#pragma GCC unroll 16
    for (int j = 0; j < N; ++j) {
      const __m512 bj = _mm512_set1_ps(b[j]);
      c0[j] = _mm512_fmadd_ps(a0, bj, c0[j]);
      c1[j] = _mm512_fmadd_ps(a1, bj, c1[j]);
    }
    a += astep;
    b += nr;
  }
  store_tile<N>(c0, c1, c, ldc, rows, bias, relu);
}

LFMCTS_NN_TARGET_AVX512 inline void kernel(SimdIndex cols, SimdIndex depth, const float* a,
                                           SimdIndex astep, const float* b, float* c, SimdIndex ldc,
                                           SimdIndex rows, const float* bias, bool accumulate,
                                           bool relu) {
#define LFMCTS_NN_TILE(n) \
  case n:                 \
    return tile<n>(depth, a, astep, b, c, ldc, rows, bias, accumulate, relu)
  switch (cols) {
    LFMCTS_NN_TILE(1);
    LFMCTS_NN_TILE(2);
    LFMCTS_NN_TILE(3);
    LFMCTS_NN_TILE(4);
    LFMCTS_NN_TILE(5);
    LFMCTS_NN_TILE(6);
    LFMCTS_NN_TILE(7);
    LFMCTS_NN_TILE(8);
    LFMCTS_NN_TILE(9);
    LFMCTS_NN_TILE(10);
    LFMCTS_NN_TILE(11);
    default:
      return tile<12>(depth, a, astep, b, c, ldc, rows, bias, accumulate, relu);
  }
#undef LFMCTS_NN_TILE
}

/// Depths of a matrix-vector product taken per pass over the nonzero inputs (a stack buffer).
inline constexpr SimdIndex matvec_chunk = 512;

/// Writes to idx the p in [p0, p1) (p1 - p0 <= matvec_chunk) with x[p] != 0 (NaN included), in
/// increasing order; returns their number. idx holds matvec_chunk + 16 values.
LFMCTS_NN_TARGET_AVX512 inline int nonzeros(const float* x, SimdIndex p0, SimdIndex p1,
                                            std::int32_t* idx) {
  int count = 0;
  SimdIndex p = p0;
  __m512i ids =
      _mm512_add_epi32(_mm512_set_epi32(15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1, 0),
                       _mm512_set1_epi32(static_cast<int>(p0)));
  for (; p + 16 <= p1; p += 16) {
    const __mmask16 nz =
        _mm512_cmp_ps_mask(_mm512_loadu_ps(x + p), _mm512_setzero_ps(), _CMP_NEQ_UQ);
    // Register compress then a plain store: the compress-to-memory form is slow on Zen 4.
    _mm512_storeu_si512(idx + count, _mm512_maskz_compress_epi32(nz, ids));
    count += __builtin_popcount(nz);
    ids = _mm512_add_epi32(ids, _mm512_set1_epi32(16));
  }
  for (; p < p1; ++p) {
    idx[count] = static_cast<std::int32_t>(p);
    count += x[p] != 0.0f ? 1 : 0;
  }
  return count;
}

/// y (rows, at most 16 V) = W x [+ bias], then ReLU; W column-major with leading dimension ldw.
/// Columns of W whose input is exactly zero are skipped (ReLU outputs are often zero): the
/// sum is the dense one unless W holds infinities or NaNs where x is zero.
template <int V>
LFMCTS_NN_TARGET_AVX512 inline void matvec_block(SimdIndex rows, SimdIndex depth, const float* w,
                                                 SimdIndex ldw, const float* x, float* y,
                                                 const float* bias, bool relu) {
  const __mmask16 tail = lanes(rows - 16 * (V - 1));
  __m512 acc[V];
#pragma GCC unroll 16
  for (int v = 0; v < V; ++v) acc[v] = _mm512_setzero_ps();
  alignas(64) std::int32_t idx[matvec_chunk + 16];
  for (SimdIndex p0 = 0; p0 < depth; p0 += matvec_chunk) {
    const int count = nonzeros(x, p0, std::min(depth, p0 + matvec_chunk), idx);
    for (int c = 0; c < count; ++c) {
      const SimdIndex p = idx[c];
      const __m512 xp = _mm512_set1_ps(x[p]);
      const float* col = w + p * ldw;
#pragma GCC unroll 16
      for (int v = 0; v + 1 < V; ++v)
        acc[v] = _mm512_fmadd_ps(_mm512_loadu_ps(col + 16 * v), xp, acc[v]);
      acc[V - 1] = _mm512_fmadd_ps(_mm512_maskz_loadu_ps(tail, col + 16 * (V - 1)), xp, acc[V - 1]);
    }
  }
#pragma GCC unroll 16
  for (int v = 0; v < V; ++v) {
    const __mmask16 m = v + 1 == V ? tail : static_cast<__mmask16>(0xFFFF);
    __m512 r = acc[v];
    if (bias != nullptr) r = _mm512_add_ps(r, _mm512_maskz_loadu_ps(m, bias + 16 * v));
    if (relu) r = max0(r);
    _mm512_mask_storeu_ps(y + 16 * v, m, r);
  }
}

LFMCTS_NN_TARGET_AVX512 inline void matvec(SimdIndex m, SimdIndex depth, const float* w,
                                           SimdIndex ldw, const float* x, float* y,
                                           const float* bias, bool relu) {
  constexpr SimdIndex block = 128;
  for (SimdIndex i = 0; i < m; i += block) {
    const SimdIndex rows = std::min(block, m - i);
    const float* bi = bias != nullptr ? bias + i : nullptr;
#define LFMCTS_NN_BLOCK(v)                                        \
  case v:                                                         \
    matvec_block<v>(rows, depth, w + i, ldw, x, y + i, bi, relu); \
    break
    switch ((rows + 15) / 16) {
      LFMCTS_NN_BLOCK(1);
      LFMCTS_NN_BLOCK(2);
      LFMCTS_NN_BLOCK(3);
      LFMCTS_NN_BLOCK(4);
      LFMCTS_NN_BLOCK(5);
      LFMCTS_NN_BLOCK(6);
      LFMCTS_NN_BLOCK(7);
      default:
        matvec_block<8>(rows, depth, w + i, ldw, x, y + i, bi, relu);
    }
#undef LFMCTS_NN_BLOCK
  }
}

/// sqrt(v), in the zero-masked form for the reason given at max0().
LFMCTS_NN_TARGET_AVX512 inline __m512 sqrt(__m512 v) {
  return _mm512_maskz_sqrt_ps(static_cast<__mmask16>(0xFFFF), v);
}

/// C (rows <= 16 V, N columns) = W B [+ bias], then ReLU, for few columns: V vectors of rows
/// per column, so that N <= 6 columns still keep 8 to 24 independent sums (the 32-row tile
/// would keep 2 N and wait on the FMA latency). W is read in place; element (p, j) of B is
/// b[p * bp + j * bj] (so N = 1 with a strided B is here, a contiguous one is matvec()).
template <int V, int N>
LFMCTS_NN_TARGET_AVX512 inline void skinny_block(SimdIndex rows, SimdIndex depth, const float* w,
                                                 SimdIndex ldw, const float* b, SimdIndex bp,
                                                 SimdIndex bj, float* c, SimdIndex ldc,
                                                 const float* bias, bool relu) {
  __mmask16 mask[V];
  __m512 acc[N][V];
#pragma GCC unroll 8
  for (int v = 0; v < V; ++v) {
    mask[v] = lanes(rows - 16 * v);
#pragma GCC unroll 8
    for (int j = 0; j < N; ++j) acc[j][v] = _mm512_setzero_ps();
  }
  for (SimdIndex p = 0; p < depth; ++p) {
    const float* col = w + p * ldw;
    __m512 wv[V];
#pragma GCC unroll 8
    for (int v = 0; v < V; ++v) wv[v] = _mm512_maskz_loadu_ps(mask[v], col + 16 * v);
#pragma GCC unroll 8
    for (int j = 0; j < N; ++j) {
      const __m512 bjp = _mm512_set1_ps(b[p * bp + j * bj]);
#pragma GCC unroll 8
      for (int v = 0; v < V; ++v) acc[j][v] = _mm512_fmadd_ps(wv[v], bjp, acc[j][v]);
    }
  }
#pragma GCC unroll 8
  for (int v = 0; v < V; ++v) {
    if (mask[v] == 0) break;
    const __m512 bv =
        bias != nullptr ? _mm512_maskz_loadu_ps(mask[v], bias + 16 * v) : _mm512_setzero_ps();
#pragma GCC unroll 8
    for (int j = 0; j < N; ++j) {
      __m512 r = _mm512_add_ps(acc[j][v], bv);
      if (relu) r = max0(r);
      _mm512_mask_storeu_ps(c + j * ldc + 16 * v, mask[v], r);
    }
  }
}

/// skinny_block() over all rows (n <= 6): 128-row blocks for 1 or 2 columns, 64 for 3 to 6.
LFMCTS_NN_TARGET_AVX512 inline void skinny(SimdIndex m, SimdIndex n, SimdIndex depth,
                                           const float* w, SimdIndex ldw, const float* b,
                                           SimdIndex bp, SimdIndex bj, float* c, SimdIndex ldc,
                                           const float* bias, bool relu) {
  const SimdIndex block = n <= 2 ? 128 : 64;
  for (SimdIndex i = 0; i < m; i += block) {
    const SimdIndex rows = std::min(block, m - i);
    const float* bi = bias != nullptr ? bias + i : nullptr;
    switch (n) {
      case 1:
        skinny_block<8, 1>(rows, depth, w + i, ldw, b, bp, bj, c + i, ldc, bi, relu);
        break;
      case 2:
        skinny_block<8, 2>(rows, depth, w + i, ldw, b, bp, bj, c + i, ldc, bi, relu);
        break;
      case 3:
        skinny_block<4, 3>(rows, depth, w + i, ldw, b, bp, bj, c + i, ldc, bi, relu);
        break;
      case 4:
        skinny_block<4, 4>(rows, depth, w + i, ldw, b, bp, bj, c + i, ldc, bi, relu);
        break;
      case 5:
        skinny_block<4, 5>(rows, depth, w + i, ldw, b, bp, bj, c + i, ldc, bi, relu);
        break;
      default:
        skinny_block<4, 6>(rows, depth, w + i, ldw, b, bp, bj, c + i, ldc, bi, relu);
    }
  }
}

struct Isa {
  static constexpr SimdIndex mr = avx512::mr, nr = avx512::nr, kc = avx512::kc, nc = avx512::nc;
  static void kernel(SimdIndex cols, SimdIndex depth, const float* a, SimdIndex astep,
                     const float* b, float* c, SimdIndex ldc, SimdIndex rows, const float* bias,
                     bool accumulate, bool relu) {
    avx512::kernel(cols, depth, a, astep, b, c, ldc, rows, bias, accumulate, relu);
  }
  static void matvec(SimdIndex m, SimdIndex depth, const float* w, SimdIndex ldw, const float* x,
                     float* y, const float* bias, bool relu) {
    avx512::matvec(m, depth, w, ldw, x, y, bias, relu);
  }
  static constexpr SimdIndex skinny_cols = 6;
  static void skinny(SimdIndex m, SimdIndex n, SimdIndex depth, const float* w, SimdIndex ldw,
                     const float* b, SimdIndex bp, SimdIndex bj, float* c, SimdIndex ldc,
                     const float* bias, bool relu) {
    avx512::skinny(m, n, depth, w, ldw, b, bp, bj, c, ldc, bias, relu);
  }
  static void pack(const float* src, SimdIndex ld, bool contiguous, SimdIndex count,
                   SimdIndex depth, SimdIndex w, float* dst);
};

}  // namespace avx512

// ---------------------------------------------------------------------------------------------
// AVX2 + FMA: 16 x 6 tiles (12 accumulators), matrix-vector in blocks of 64 rows.
namespace avx2 {

inline constexpr SimdIndex mr = 16, nr = 6, kc = 256, nc = 384;

/// The first `rows` of 8 lanes as a maskload / maskstore mask.
LFMCTS_NN_TARGET_AVX2 inline __m256i lanes(SimdIndex rows) {
  static constexpr std::int32_t table[16] = {-1, -1, -1, -1, -1, -1, -1, -1,
                                             0,  0,  0,  0,  0,  0,  0,  0};
  const SimdIndex r = std::clamp<SimdIndex>(rows, 0, 8);
  return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(table + 8 - r));
}

/// Loads the first `rows` (clamped to [0, 8]) of 8 floats, zero beyond.
LFMCTS_NN_TARGET_AVX2 inline __m256 load_rows(const float* p, SimdIndex rows) {
  return rows >= 8 ? _mm256_loadu_ps(p) : _mm256_maskload_ps(p, lanes(rows));
}

/// Stores the first `rows` (clamped to [0, 8]) of 8 floats.
LFMCTS_NN_TARGET_AVX2 inline void store_rows(float* p, SimdIndex rows, __m256 v) {
  if (rows >= 8) {
    _mm256_storeu_ps(p, v);
  } else {
    _mm256_maskstore_ps(p, lanes(rows), v);
  }
}

/// dst[p * w + i] = src[p + i * ld] for i, p < 8: an 8 x 8 transpose in registers.
LFMCTS_NN_TARGET_AVX2 inline void transpose8(const float* src, SimdIndex ld, float* dst,
                                             SimdIndex w) {
  const __m256 r0 = _mm256_loadu_ps(src), r1 = _mm256_loadu_ps(src + ld);
  const __m256 r2 = _mm256_loadu_ps(src + 2 * ld), r3 = _mm256_loadu_ps(src + 3 * ld);
  const __m256 r4 = _mm256_loadu_ps(src + 4 * ld), r5 = _mm256_loadu_ps(src + 5 * ld);
  const __m256 r6 = _mm256_loadu_ps(src + 6 * ld), r7 = _mm256_loadu_ps(src + 7 * ld);
  const __m256 t0 = _mm256_unpacklo_ps(r0, r1), t1 = _mm256_unpackhi_ps(r0, r1);
  const __m256 t2 = _mm256_unpacklo_ps(r2, r3), t3 = _mm256_unpackhi_ps(r2, r3);
  const __m256 t4 = _mm256_unpacklo_ps(r4, r5), t5 = _mm256_unpackhi_ps(r4, r5);
  const __m256 t6 = _mm256_unpacklo_ps(r6, r7), t7 = _mm256_unpackhi_ps(r6, r7);
  const __m256 u0 = _mm256_shuffle_ps(t0, t2, 0x44), u1 = _mm256_shuffle_ps(t0, t2, 0xEE);
  const __m256 u2 = _mm256_shuffle_ps(t1, t3, 0x44), u3 = _mm256_shuffle_ps(t1, t3, 0xEE);
  const __m256 u4 = _mm256_shuffle_ps(t4, t6, 0x44), u5 = _mm256_shuffle_ps(t4, t6, 0xEE);
  const __m256 u6 = _mm256_shuffle_ps(t5, t7, 0x44), u7 = _mm256_shuffle_ps(t5, t7, 0xEE);
  _mm256_storeu_ps(dst, _mm256_permute2f128_ps(u0, u4, 0x20));
  _mm256_storeu_ps(dst + w, _mm256_permute2f128_ps(u1, u5, 0x20));
  _mm256_storeu_ps(dst + 2 * w, _mm256_permute2f128_ps(u2, u6, 0x20));
  _mm256_storeu_ps(dst + 3 * w, _mm256_permute2f128_ps(u3, u7, 0x20));
  _mm256_storeu_ps(dst + 4 * w, _mm256_permute2f128_ps(u0, u4, 0x31));
  _mm256_storeu_ps(dst + 5 * w, _mm256_permute2f128_ps(u1, u5, 0x31));
  _mm256_storeu_ps(dst + 6 * w, _mm256_permute2f128_ps(u2, u6, 0x31));
  _mm256_storeu_ps(dst + 7 * w, _mm256_permute2f128_ps(u3, u7, 0x31));
}

/// dst[p * w + i] = src[p + i * ld] for i, p < 4.
LFMCTS_NN_TARGET_AVX2 inline void transpose4(const float* src, SimdIndex ld, float* dst,
                                             SimdIndex w) {
  const __m128 r0 = _mm_loadu_ps(src), r1 = _mm_loadu_ps(src + ld);
  const __m128 r2 = _mm_loadu_ps(src + 2 * ld), r3 = _mm_loadu_ps(src + 3 * ld);
  const __m128 t0 = _mm_unpacklo_ps(r0, r1), t1 = _mm_unpackhi_ps(r0, r1);
  const __m128 t2 = _mm_unpacklo_ps(r2, r3), t3 = _mm_unpackhi_ps(r2, r3);
  _mm_storeu_ps(dst, _mm_movelh_ps(t0, t2));
  _mm_storeu_ps(dst + w, _mm_movehl_ps(t2, t0));
  _mm_storeu_ps(dst + 2 * w, _mm_movelh_ps(t1, t3));
  _mm_storeu_ps(dst + 3 * w, _mm_movehl_ps(t3, t1));
}

/// Packs `count` (<= w) vectors of op(X) into a k-major panel: dst[p * w + r] = x_r[p] for
/// p < depth, zero for count <= r < w. `contiguous`: x_r[p] = src[r + p * ld] (a copy), else
/// x_r[p] = src[p + r * ld] (a transpose, in 8 x 8 and 4 x 4 register blocks). The AVX-512 path
/// uses it too.
LFMCTS_NN_TARGET_AVX2 inline void pack(const float* src, SimdIndex ld, bool contiguous,
                                       SimdIndex count, SimdIndex depth, SimdIndex w, float* dst) {
  if (contiguous) {
    copy_panel(src, ld, count, depth, w, dst);
    return;
  }
  // Padding first, in one contiguous pass over the panel; the values then overwrite it.
  if (count < w) std::fill(dst, dst + depth * w, 0.0f);
  const SimdIndex depth8 = depth - depth % 8, depth4 = depth - depth % 4;
  SimdIndex r = 0;
  for (; r + 8 <= count; r += 8) {
    for (SimdIndex p = 0; p < depth8; p += 8) transpose8(src + p + r * ld, ld, dst + p * w + r, w);
    for (SimdIndex p = depth8; p < depth; ++p)
      for (SimdIndex i = 0; i < 8; ++i) dst[p * w + r + i] = src[p + (r + i) * ld];
  }
  for (; r + 4 <= count; r += 4) {
    for (SimdIndex p = 0; p < depth4; p += 4) transpose4(src + p + r * ld, ld, dst + p * w + r, w);
    for (SimdIndex p = depth4; p < depth; ++p)
      for (SimdIndex i = 0; i < 4; ++i) dst[p * w + r + i] = src[p + (r + i) * ld];
  }
  // The last (up to 3) vectors depth by depth (writing them vector by vector stores every w
  // floats over the whole panel: that, for the padding too, was 7 us of a 55 us batch-15
  // forward pass).
  for (SimdIndex p = 0; r < count && p < depth; ++p)
    for (SimdIndex i = r; i < count; ++i) dst[p * w + i] = src[p + i * ld];
}

template <int N>
LFMCTS_NN_TARGET_AVX2 inline void tile(SimdIndex depth, const float* a, SimdIndex astep,
                                       const float* b, float* c, SimdIndex ldc, SimdIndex rows,
                                       const float* bias, bool accumulate, bool relu) {
  const bool upper = rows > 8;
  __m256 c0[N], c1[N];
#pragma GCC unroll 8
  for (int j = 0; j < N; ++j) {  // as in avx512::tile(): one chain per element across blocks
    c0[j] = accumulate ? load_rows(c + j * ldc, rows) : _mm256_setzero_ps();
    c1[j] = accumulate && upper ? load_rows(c + j * ldc + 8, rows - 8) : _mm256_setzero_ps();
  }
  for (SimdIndex p = 0; p < depth; ++p) {
    __m256 a0 = _mm256_loadu_ps(a);
    __m256 a1 = _mm256_loadu_ps(a + 8);
    __asm__("" : "+x"(a0), "+x"(a1));  // in registers, as in avx512::tile()
#pragma GCC unroll 8
    for (int j = 0; j < N; ++j) {
      const __m256 bj = _mm256_broadcast_ss(b + j);
      c0[j] = _mm256_fmadd_ps(a0, bj, c0[j]);
      c1[j] = _mm256_fmadd_ps(a1, bj, c1[j]);
    }
    a += astep;
    b += nr;
  }
  const __m256 zero = _mm256_setzero_ps();
  const bool with_bias = bias != nullptr;
  const __m256 b0 = with_bias ? load_rows(bias, rows) : zero;
  const __m256 b1 = with_bias && upper ? load_rows(bias + 8, rows - 8) : zero;
#pragma GCC unroll 8
  for (int j = 0; j < N; ++j) {
    float* cj = c + j * ldc;
    __m256 v0 = with_bias ? _mm256_add_ps(c0[j], b0) : c0[j];
    if (relu) v0 = _mm256_max_ps(v0, zero);
    store_rows(cj, rows, v0);
    if (upper) {
      __m256 v1 = with_bias ? _mm256_add_ps(c1[j], b1) : c1[j];
      if (relu) v1 = _mm256_max_ps(v1, zero);
      store_rows(cj + 8, rows - 8, v1);
    }
  }
}

LFMCTS_NN_TARGET_AVX2 inline void kernel(SimdIndex cols, SimdIndex depth, const float* a,
                                         SimdIndex astep, const float* b, float* c, SimdIndex ldc,
                                         SimdIndex rows, const float* bias, bool accumulate,
                                         bool relu) {
  switch (cols) {
    case 1:
      return tile<1>(depth, a, astep, b, c, ldc, rows, bias, accumulate, relu);
    case 2:
      return tile<2>(depth, a, astep, b, c, ldc, rows, bias, accumulate, relu);
    case 3:
      return tile<3>(depth, a, astep, b, c, ldc, rows, bias, accumulate, relu);
    case 4:
      return tile<4>(depth, a, astep, b, c, ldc, rows, bias, accumulate, relu);
    case 5:
      return tile<5>(depth, a, astep, b, c, ldc, rows, bias, accumulate, relu);
    default:
      return tile<6>(depth, a, astep, b, c, ldc, rows, bias, accumulate, relu);
  }
}

/// As avx512::matvec_block (zero inputs skipped), 8 lanes per vector.
template <int V>
LFMCTS_NN_TARGET_AVX2 inline void matvec_block(SimdIndex rows, SimdIndex depth, const float* w,
                                               SimdIndex ldw, const float* x, float* y,
                                               const float* bias, bool relu) {
  constexpr SimdIndex chunk = 512;
  const SimdIndex tail = rows - 8 * (V - 1);
  const __m256i tail_mask = lanes(tail);
  __m256 acc[V];
#pragma GCC unroll 8
  for (int v = 0; v < V; ++v) acc[v] = _mm256_setzero_ps();
  std::int32_t idx[chunk];
  for (SimdIndex p0 = 0; p0 < depth; p0 += chunk) {
    const SimdIndex p1 = std::min(depth, p0 + chunk);
    int count = 0;
    for (SimdIndex p = p0; p < p1; ++p) {
      idx[count] = static_cast<std::int32_t>(p);
      count += x[p] != 0.0f ? 1 : 0;
    }
    for (int c = 0; c < count; ++c) {
      const SimdIndex p = idx[c];
      const __m256 xp = _mm256_broadcast_ss(x + p);
      const float* col = w + p * ldw;
#pragma GCC unroll 8
      for (int v = 0; v + 1 < V; ++v)
        acc[v] = _mm256_fmadd_ps(_mm256_loadu_ps(col + 8 * v), xp, acc[v]);
      const __m256 last = tail >= 8 ? _mm256_loadu_ps(col + 8 * (V - 1))
                                    : _mm256_maskload_ps(col + 8 * (V - 1), tail_mask);
      acc[V - 1] = _mm256_fmadd_ps(last, xp, acc[V - 1]);
    }
  }
  const __m256 zero = _mm256_setzero_ps();
#pragma GCC unroll 8
  for (int v = 0; v < V; ++v) {
    const SimdIndex n = v + 1 == V ? tail : 8;
    __m256 r = acc[v];
    if (bias != nullptr) r = _mm256_add_ps(r, load_rows(bias + 8 * v, n));
    if (relu) r = _mm256_max_ps(r, zero);
    store_rows(y + 8 * v, n, r);
  }
}

LFMCTS_NN_TARGET_AVX2 inline void matvec(SimdIndex m, SimdIndex depth, const float* w,
                                         SimdIndex ldw, const float* x, float* y, const float* bias,
                                         bool relu) {
  constexpr SimdIndex block = 64;
  for (SimdIndex i = 0; i < m; i += block) {
    const SimdIndex rows = std::min(block, m - i);
    const float* bi = bias != nullptr ? bias + i : nullptr;
    switch ((rows + 7) / 8) {
      case 1:
        matvec_block<1>(rows, depth, w + i, ldw, x, y + i, bi, relu);
        break;
      case 2:
        matvec_block<2>(rows, depth, w + i, ldw, x, y + i, bi, relu);
        break;
      case 3:
        matvec_block<3>(rows, depth, w + i, ldw, x, y + i, bi, relu);
        break;
      case 4:
        matvec_block<4>(rows, depth, w + i, ldw, x, y + i, bi, relu);
        break;
      case 5:
        matvec_block<5>(rows, depth, w + i, ldw, x, y + i, bi, relu);
        break;
      case 6:
        matvec_block<6>(rows, depth, w + i, ldw, x, y + i, bi, relu);
        break;
      case 7:
        matvec_block<7>(rows, depth, w + i, ldw, x, y + i, bi, relu);
        break;
      default:
        matvec_block<8>(rows, depth, w + i, ldw, x, y + i, bi, relu);
    }
  }
}

/// As avx512::skinny_block(), 8 lanes per vector.
template <int V, int N>
LFMCTS_NN_TARGET_AVX2 inline void skinny_block(SimdIndex rows, SimdIndex depth, const float* w,
                                               SimdIndex ldw, const float* b, SimdIndex bp,
                                               SimdIndex bj, float* c, SimdIndex ldc,
                                               const float* bias, bool relu) {
  __m256 acc[N][V];
#pragma GCC unroll 8
  for (int v = 0; v < V; ++v)
#pragma GCC unroll 8
    for (int j = 0; j < N; ++j) acc[j][v] = _mm256_setzero_ps();
  const bool full = rows == 8 * V;
  for (SimdIndex p = 0; p < depth; ++p) {
    const float* col = w + p * ldw;
    __m256 wv[V];
    if (full) {
#pragma GCC unroll 8
      for (int v = 0; v < V; ++v) wv[v] = _mm256_loadu_ps(col + 8 * v);
    } else {
#pragma GCC unroll 8
      for (int v = 0; v < V; ++v) wv[v] = load_rows(col + 8 * v, rows - 8 * v);
    }
#pragma GCC unroll 8
    for (int j = 0; j < N; ++j) {
      const __m256 bjp = _mm256_broadcast_ss(b + p * bp + j * bj);
#pragma GCC unroll 8
      for (int v = 0; v < V; ++v) acc[j][v] = _mm256_fmadd_ps(wv[v], bjp, acc[j][v]);
    }
  }
  const __m256 zero = _mm256_setzero_ps();
#pragma GCC unroll 8
  for (int v = 0; v < V; ++v) {
    const SimdIndex left = rows - 8 * v;
    if (left <= 0) break;
    const __m256 bv = bias != nullptr ? load_rows(bias + 8 * v, left) : zero;
#pragma GCC unroll 8
    for (int j = 0; j < N; ++j) {
      __m256 r = _mm256_add_ps(acc[j][v], bv);
      if (relu) r = _mm256_max_ps(r, zero);
      store_rows(c + j * ldc + 8 * v, left, r);
    }
  }
}

/// skinny_block() over all rows (n <= 3): 32-row blocks for 1 or 2 columns, 24 for 3.
LFMCTS_NN_TARGET_AVX2 inline void skinny(SimdIndex m, SimdIndex n, SimdIndex depth, const float* w,
                                         SimdIndex ldw, const float* b, SimdIndex bp, SimdIndex bj,
                                         float* c, SimdIndex ldc, const float* bias, bool relu) {
  const SimdIndex block = n <= 2 ? 32 : 24;
  for (SimdIndex i = 0; i < m; i += block) {
    const SimdIndex rows = std::min(block, m - i);
    const float* bi = bias != nullptr ? bias + i : nullptr;
    if (n == 1) {
      skinny_block<4, 1>(rows, depth, w + i, ldw, b, bp, bj, c + i, ldc, bi, relu);
    } else if (n == 2) {
      skinny_block<4, 2>(rows, depth, w + i, ldw, b, bp, bj, c + i, ldc, bi, relu);
    } else {
      skinny_block<3, 3>(rows, depth, w + i, ldw, b, bp, bj, c + i, ldc, bi, relu);
    }
  }
}

struct Isa {
  static constexpr SimdIndex mr = avx2::mr, nr = avx2::nr, kc = avx2::kc, nc = avx2::nc;
  static void kernel(SimdIndex cols, SimdIndex depth, const float* a, SimdIndex astep,
                     const float* b, float* c, SimdIndex ldc, SimdIndex rows, const float* bias,
                     bool accumulate, bool relu) {
    avx2::kernel(cols, depth, a, astep, b, c, ldc, rows, bias, accumulate, relu);
  }
  static void matvec(SimdIndex m, SimdIndex depth, const float* w, SimdIndex ldw, const float* x,
                     float* y, const float* bias, bool relu) {
    avx2::matvec(m, depth, w, ldw, x, y, bias, relu);
  }
  static constexpr SimdIndex skinny_cols = 3;
  static void skinny(SimdIndex m, SimdIndex n, SimdIndex depth, const float* w, SimdIndex ldw,
                     const float* b, SimdIndex bp, SimdIndex bj, float* c, SimdIndex ldc,
                     const float* bias, bool relu) {
    avx2::skinny(m, n, depth, w, ldw, b, bp, bj, c, ldc, bias, relu);
  }
  static void pack(const float* src, SimdIndex ld, bool contiguous, SimdIndex count,
                   SimdIndex depth, SimdIndex w, float* dst) {
    avx2::pack(src, ld, contiguous, count, depth, w, dst);
  }
};

}  // namespace avx2

// The AVX-512 path packs with the AVX2 routine (AVX-512F implies AVX2).
inline void avx512::Isa::pack(const float* src, SimdIndex ld, bool contiguous, SimdIndex count,
                              SimdIndex depth, SimdIndex w, float* dst) {
  avx2::pack(src, ld, contiguous, count, depth, w, dst);
}

/// Floats of packing space one product with at most `max_cols` columns needs on path Isa.
template <class Isa>
constexpr std::size_t pack_floats_of(SimdIndex max_cols) {
  const SimdIndex cols = std::min(Isa::nc, std::max<SimdIndex>(max_cols, 1));
  const SimdIndex panels = (cols + Isa::nr - 1) / Isa::nr;
  return static_cast<std::size_t>(Isa::mr * Isa::kc + panels * Isa::nr * Isa::kc);
}

/// The blocked product on path Isa (see the file comment); `pack` holds
/// pack_floats_of<Isa>(n) floats.
template <class Isa>
void gemm_blocked(SimdIndex m, SimdIndex n, SimdIndex k, const GemmOperand& a, const GemmOperand& b,
                  float* c, SimdIndex ldc, const float* bias, bool relu, float* pack) {
  if (n == 1 && !a.transposed && !b.transposed) {
    Isa::matvec(m, k, a.data, a.ld, b.data, c, bias, relu);
    return;
  }
  if (n <= Isa::skinny_cols && !a.transposed) {
    Isa::skinny(m, n, k, a.data, a.ld, b.data, b.transposed ? b.ld : 1, b.transposed ? 1 : b.ld, c,
                ldc, bias, relu);
    return;
  }
  float* a_pack = pack;                      // Isa::mr x Isa::kc
  float* b_pack = pack + Isa::mr * Isa::kc;  // panels of Isa::nr x Isa::kc
  for (SimdIndex jc = 0; jc < n; jc += Isa::nc) {
    const SimdIndex ncols = std::min(Isa::nc, n - jc);
    // A read in place when at most 8 tiles use each of its panels: no packing pass (measured
    // on Zen 5 at batches 16 to 96: as fast as packed or faster, up to 30% at batch 16).
    const bool in_place = !a.transposed && ncols <= 8 * Isa::nr;
    for (SimdIndex pc = 0; pc < k; pc += Isa::kc) {
      const SimdIndex depth = std::min(Isa::kc, k - pc);
      for (SimdIndex jr = 0; jr < ncols; jr += Isa::nr) {
        const SimdIndex cols = std::min(Isa::nr, ncols - jr);
        const SimdIndex j = jc + jr;
        if (b.transposed) {
          Isa::pack(b.data + j + pc * b.ld, b.ld, true, cols, depth, Isa::nr, b_pack + jr * depth);
        } else {
          Isa::pack(b.data + pc + j * b.ld, b.ld, false, cols, depth, Isa::nr, b_pack + jr * depth);
        }
      }
      const bool accumulate = pc > 0;
      const bool last = pc + depth == k;
      for (SimdIndex ir = 0; ir < m; ir += Isa::mr) {
        const SimdIndex rows = std::min(Isa::mr, m - ir);
        const float* panel = a_pack;
        SimdIndex step = Isa::mr;
        if (in_place && rows == Isa::mr) {
          panel = a.data + ir + pc * a.ld;
          step = a.ld;
        } else if (a.transposed) {
          Isa::pack(a.data + pc + ir * a.ld, a.ld, false, rows, depth, Isa::mr, a_pack);
        } else {
          Isa::pack(a.data + ir + pc * a.ld, a.ld, true, rows, depth, Isa::mr, a_pack);
        }
        const float* bias_rows = bias != nullptr && last ? bias + ir : nullptr;
        for (SimdIndex jr = 0; jr < ncols; jr += Isa::nr) {
          const SimdIndex cols = std::min(Isa::nr, ncols - jr);
          Isa::kernel(cols, depth, panel, step, b_pack + jr * depth, c + ir + (jc + jr) * ldc, ldc,
                      rows, bias_rows, accumulate, relu && last);
        }
      }
    }
  }
}

#endif  // LFMCTS_NN_X86_KERNELS

/// Packing floats a product of at most `max_cols` columns needs on any SIMD path (0 without
/// the x86 kernels).
inline std::size_t simd_pack_floats(SimdIndex max_cols) {
#if LFMCTS_NN_X86_KERNELS
  return std::max(pack_floats_of<avx512::Isa>(max_cols), pack_floats_of<avx2::Isa>(max_cols));
#else
  (void)max_cols;
  return 0;
#endif
}

/// C (m x n, leading dimension ldc) = op(A) op(B) [+ bias per row] [then ReLU] on a SIMD path
/// (not generic: the callers run Eigen for that). Returns false, doing nothing, when `path`
/// has no kernels in this build. `pack` holds simd_pack_floats(n) floats. k = 0 gives the bias.
inline bool simd_gemm(simd::Path path, SimdIndex m, SimdIndex n, SimdIndex k, const GemmOperand& a,
                      const GemmOperand& b, float* c, SimdIndex ldc, const float* bias, bool relu,
                      float* pack) {
#if LFMCTS_NN_X86_KERNELS
  if (m <= 0 || n <= 0) return path != simd::Path::generic;
  if (k <= 0 && path != simd::Path::generic) {
    for (SimdIndex j = 0; j < n; ++j)
      for (SimdIndex i = 0; i < m; ++i) {
        const float v = bias != nullptr ? bias[i] : 0.0f;
        c[i + j * ldc] = relu ? std::max(v, 0.0f) : v;
      }
    return true;
  }
  switch (path) {
    case simd::Path::avx512:
      gemm_blocked<avx512::Isa>(m, n, k, a, b, c, ldc, bias, relu, pack);
      return true;
    case simd::Path::avx2:
      gemm_blocked<avx2::Isa>(m, n, k, a, b, c, ldc, bias, relu, pack);
      return true;
    case simd::Path::generic:
      break;
  }
#else
  (void)path, (void)m, (void)n, (void)k, (void)a, (void)b, (void)c, (void)ldc, (void)bias,
      (void)relu, (void)pack;
#endif
  return false;
}

}  // namespace lfmcts::nn::detail
