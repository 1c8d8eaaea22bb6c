#pragma once
/// @file detail/lanes.hpp
/// Two doubles in one SSE2 register, with the arithmetic a selection policy's formula uses:
/// a formula written over a number type (policy.hpp, `visited_score`) evaluates two children at
/// once with it, with the same IEEE operations in the same order as over double, so the scores
/// are the scalar ones bit for bit (division and square root are exact in either form, and
/// nothing is fused). LaneScored<P> says whether a policy's formula can be so evaluated.

#if defined(__SSE2__)
#include <emmintrin.h>

#include <concepts>

namespace lfmcts::detail {

struct Lanes2 {
  __m128d v;

  static Lanes2 load(const double* p) noexcept { return {_mm_loadu_pd(p)}; }
  /// Two floats, widened (exactly) to doubles.
  static Lanes2 load_floats(const float* p) noexcept {
    return {_mm_cvtps_pd(_mm_castsi128_ps(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(p))))};
  }
  static Lanes2 broadcast(double x) noexcept { return {_mm_set1_pd(x)}; }

  friend Lanes2 operator+(Lanes2 a, Lanes2 b) noexcept { return {_mm_add_pd(a.v, b.v)}; }
  friend Lanes2 operator-(Lanes2 a, Lanes2 b) noexcept { return {_mm_sub_pd(a.v, b.v)}; }
  friend Lanes2 operator*(Lanes2 a, Lanes2 b) noexcept { return {_mm_mul_pd(a.v, b.v)}; }
  friend Lanes2 operator/(Lanes2 a, Lanes2 b) noexcept { return {_mm_div_pd(a.v, b.v)}; }
  friend Lanes2 operator+(Lanes2 a, double b) noexcept { return a + broadcast(b); }
  friend Lanes2 operator+(double a, Lanes2 b) noexcept { return broadcast(a) + b; }
  friend Lanes2 operator-(Lanes2 a, double b) noexcept { return a - broadcast(b); }
  friend Lanes2 operator-(double a, Lanes2 b) noexcept { return broadcast(a) - b; }
  friend Lanes2 operator*(Lanes2 a, double b) noexcept { return a * broadcast(b); }
  friend Lanes2 operator*(double a, Lanes2 b) noexcept { return broadcast(a) * b; }
  friend Lanes2 operator/(Lanes2 a, double b) noexcept { return a / broadcast(b); }
  friend Lanes2 operator/(double a, Lanes2 b) noexcept { return broadcast(a) / b; }
  friend Lanes2 sqrt(Lanes2 a) noexcept { return {_mm_sqrt_pd(a.v)}; }
};

/// A policy whose visited score is a formula over a number type (policy.hpp): the search's
/// selection then scores two children at a time with it.
template <class P>
concept LaneScored = requires(const P& p, Lanes2 x) {
  { p.visited_score(x, x, x, x) } -> std::same_as<Lanes2>;
};

}  // namespace lfmcts::detail
#endif
