#pragma once
/// @file detail/simd_adam.hpp
/// The Adam update of training (train.hpp) on the AVX2 and AVX-512 paths of simd.hpp, with the
/// load and store helpers and target attributes of detail/simd_gemm.hpp: adam_step().

#include <lfmcts/nn/detail/simd_gemm.hpp>

namespace lfmcts::nn::detail {

#if LFMCTS_NN_X86_KERNELS
namespace avx512 {

/// One Adam step over n parameters (see adam_step()), 16 at a time.
LFMCTS_NN_TARGET_AVX512 inline void adam(SimdIndex n, float* w, float* m, float* v, const float* g,
                                         float b1, float b2, float c1, float c2, float lr,
                                         float eps) {
  const __m512 vb1 = _mm512_set1_ps(b1), vb1c = _mm512_set1_ps(1.0f - b1);
  const __m512 vb2 = _mm512_set1_ps(b2), vb2c = _mm512_set1_ps(1.0f - b2);
  const __m512 vc1 = _mm512_set1_ps(c1), vc2 = _mm512_set1_ps(c2);
  const __m512 vlr = _mm512_set1_ps(lr), veps = _mm512_set1_ps(eps);
  for (SimdIndex k = 0; k < n; k += 16) {
    const __mmask16 mask = lanes(n - k);
    const __m512 gk = _mm512_maskz_loadu_ps(mask, g + k);
    const __m512 mk = _mm512_add_ps(_mm512_mul_ps(vb1, _mm512_maskz_loadu_ps(mask, m + k)),
                                    _mm512_mul_ps(vb1c, gk));
    const __m512 vk = _mm512_add_ps(_mm512_mul_ps(vb2, _mm512_maskz_loadu_ps(mask, v + k)),
                                    _mm512_mul_ps(vb2c, _mm512_mul_ps(gk, gk)));
    const __m512 step = _mm512_div_ps(_mm512_mul_ps(vlr, _mm512_mul_ps(mk, vc1)),
                                      _mm512_add_ps(sqrt(_mm512_mul_ps(vk, vc2)), veps));
    _mm512_mask_storeu_ps(m + k, mask, mk);
    _mm512_mask_storeu_ps(v + k, mask, vk);
    _mm512_mask_storeu_ps(w + k, mask, _mm512_sub_ps(_mm512_maskz_loadu_ps(mask, w + k), step));
  }
}

}  // namespace avx512

namespace avx2 {

/// One Adam step over n parameters (see adam_step()), 8 at a time.
LFMCTS_NN_TARGET_AVX2 inline void adam(SimdIndex n, float* w, float* m, float* v, const float* g,
                                       float b1, float b2, float c1, float c2, float lr,
                                       float eps) {
  const __m256 vb1 = _mm256_set1_ps(b1), vb1c = _mm256_set1_ps(1.0f - b1);
  const __m256 vb2 = _mm256_set1_ps(b2), vb2c = _mm256_set1_ps(1.0f - b2);
  const __m256 vc1 = _mm256_set1_ps(c1), vc2 = _mm256_set1_ps(c2);
  const __m256 vlr = _mm256_set1_ps(lr), veps = _mm256_set1_ps(eps);
  for (SimdIndex k = 0; k < n; k += 8) {
    const SimdIndex rows = n - k;
    const __m256 gk = load_rows(g + k, rows);
    const __m256 mk =
        _mm256_add_ps(_mm256_mul_ps(vb1, load_rows(m + k, rows)), _mm256_mul_ps(vb1c, gk));
    const __m256 vk = _mm256_add_ps(_mm256_mul_ps(vb2, load_rows(v + k, rows)),
                                    _mm256_mul_ps(vb2c, _mm256_mul_ps(gk, gk)));
    const __m256 step = _mm256_div_ps(_mm256_mul_ps(vlr, _mm256_mul_ps(mk, vc1)),
                                      _mm256_add_ps(_mm256_sqrt_ps(_mm256_mul_ps(vk, vc2)), veps));
    store_rows(m + k, rows, mk);
    store_rows(v + k, rows, vk);
    store_rows(w + k, rows, _mm256_sub_ps(load_rows(w + k, rows), step));
  }
}

}  // namespace avx2
#endif

/// One Adam step on a SIMD path (not generic), element by element:
///   m = b1 m + (1 - b1) g;  v = b2 v + (1 - b2) g^2;  w -= lr (m c1) / (sqrt(v c2) + eps)
/// with the operations of train()'s Eigen form, in the same order, in one pass. Returns false,
/// doing nothing, when `path` has no kernels in this build.
inline bool adam_step(simd::Path path, SimdIndex n, float* w, float* m, float* v, const float* g,
                      float b1, float b2, float c1, float c2, float lr, float eps) {
#if LFMCTS_NN_X86_KERNELS
  switch (path) {
    case simd::Path::avx512:
      avx512::adam(n, w, m, v, g, b1, b2, c1, c2, lr, eps);
      return true;
    case simd::Path::avx2:
      avx2::adam(n, w, m, v, g, b1, b2, c1, c2, lr, eps);
      return true;
    case simd::Path::generic:
      break;
  }
#else
  (void)path, (void)n, (void)w, (void)m, (void)v, (void)g, (void)b1, (void)b2, (void)c1, (void)c2,
      (void)lr, (void)eps;
#endif
  return false;
}

}  // namespace lfmcts::nn::detail
