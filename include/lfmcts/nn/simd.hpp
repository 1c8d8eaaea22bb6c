#pragma once
/// @file simd.hpp
/// Runtime choice of the instruction set that runs the float network's products (forward pass
/// and training), so that a program built with the compiler's default flags (x86-64: SSE2)
/// still runs the network at the machine's vector speed. The library forces no architecture
/// flag on its users: the AVX2 and AVX-512 kernels are ordinary inline functions carrying GCC /
/// Clang `target` attributes, and only the one chosen at run time is executed.
///
/// Paths:
///   generic  Eigen's products, vectorised for whatever the translation unit is compiled with
///            (SSE2 by default on x86-64, AVX-512 under -march=native on such a machine).
///   avx2     8-wide kernels (AVX2 + FMA), x86-64 only.
///   avx512   16-wide kernels (AVX-512F, with AVX2 + FMA), x86-64 only.
///
/// Rule: the first use picks the widest path the CPU (and its operating system) supports, as
/// __builtin_cpu_supports reports it, unless the environment variable LFMCTS_NN_ISA names one
/// (generic, avx2, avx512, or auto for the default rule). The variable is read once, at the
/// first use; set_path() overrides it at any time. An unknown name, or a path this machine
/// cannot run, throws std::invalid_argument naming the allowed values.
///
/// Which computations dispatch: the products of BasicMlp<float>::forward (and so predict) and
/// of loss_and_gradients<float> (and so train). Double networks always take the generic path.
///
/// Reproducibility: every path is deterministic, so the same path, seed and data give
/// bit-identical results. Different paths sum in different orders and may differ in the last
/// bits (tests/nn/test_simd.cpp bounds the difference).
///
/// Thread safety: all functions may be called concurrently. A forward or training call reads
/// the path once when it starts; set_path() while calls run affects only later calls.

#include <atomic>
#include <cstdlib>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

/// The x86 kernels exist with GCC or Clang on x86-64 (define LFMCTS_NN_NO_DISPATCH to build
/// the generic path only).
#if (defined(__x86_64__) || defined(_M_X64)) && (defined(__GNUC__) || defined(__clang__)) && \
    !defined(LFMCTS_NN_NO_DISPATCH)
#define LFMCTS_NN_X86_KERNELS 1
#else
#define LFMCTS_NN_X86_KERNELS 0
#endif

namespace lfmcts::nn::simd {

/// An instruction-set path of the float products.
enum class Path {
  generic,  ///< Eigen, as compiled
  avx2,     ///< AVX2 + FMA kernels
  avx512    ///< AVX-512F kernels
};

/// Name of a path: "generic", "avx2" or "avx512".
inline const char* to_string(Path path) noexcept {
  switch (path) {
    case Path::avx2:
      return "avx2";
    case Path::avx512:
      return "avx512";
    case Path::generic:
      break;
  }
  return "generic";
}

/// The path of a name ("generic", "avx2", "avx512"); nullopt for anything else.
inline std::optional<Path> parse_path(std::string_view name) noexcept {
  for (Path p : {Path::generic, Path::avx2, Path::avx512})
    if (name == to_string(p)) return p;
  return std::nullopt;
}

/// True when this machine and build can run `path` (generic always).
inline bool supported(Path path) noexcept {
#if LFMCTS_NN_X86_KERNELS
  static const bool avx2 = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  }();
  static const bool avx512 = [] {
    __builtin_cpu_init();
    return avx2 && __builtin_cpu_supports("avx512f");
  }();
  switch (path) {
    case Path::avx2:
      return avx2;
    case Path::avx512:
      return avx512;
    case Path::generic:
      break;
  }
  return true;
#else
  return path == Path::generic;
#endif
}

/// The paths this machine supports, narrowest first (generic is always first).
inline std::vector<Path> available() {
  std::vector<Path> paths;
  for (Path p : {Path::generic, Path::avx2, Path::avx512})
    if (supported(p)) paths.push_back(p);
  return paths;
}

/// The widest supported path: what the first use picks without LFMCTS_NN_ISA.
inline Path best() noexcept {
  return supported(Path::avx512) ? Path::avx512
         : supported(Path::avx2) ? Path::avx2
                                 : Path::generic;
}

namespace detail {

inline std::string list_available() {
  std::string list;
  for (Path p : available()) list += std::string(list.empty() ? "" : ", ") + to_string(p);
  return list;
}

/// The path of a name given by a user (`what` says where it came from), checked against the
/// machine; throws std::invalid_argument with the allowed values.
inline Path checked_path(std::string_view name, const std::string& what) {
  if (name == "auto") return best();
  const auto path = parse_path(name);
  if (!path)
    throw std::invalid_argument(what + " \"" + std::string(name) +
                                "\" is not a path: allowed values are auto, generic, avx2, avx512");
  if (!supported(*path))
    throw std::invalid_argument(
        what + " \"" + std::string(name) +
        "\" is not supported by this machine or build, which runs: " + list_available());
  return *path;
}

/// -1 until the first use, then the index of the active path.
inline std::atomic<int>& active_slot() noexcept {
  static std::atomic<int> slot{-1};
  return slot;
}

}  // namespace detail

/// Makes `path` the active one. Throws std::invalid_argument when the machine does not
/// support it (the message lists the paths it does).
inline void set_path(Path path) {
  if (!supported(path))
    throw std::invalid_argument(
        std::string("lfmcts::nn::simd::set_path: \"") + to_string(path) +
        "\" is not supported by this machine or build, which runs: " + detail::list_available());
  detail::active_slot().store(static_cast<int>(path), std::memory_order_relaxed);
}

/// set_path() by name: "auto", "generic", "avx2" or "avx512"; throws std::invalid_argument on
/// any other name or an unsupported path.
inline void set_path(std::string_view name) {
  detail::active_slot().store(
      static_cast<int>(detail::checked_path(name, "lfmcts::nn::simd::set_path:")),
      std::memory_order_relaxed);
}

/// The active path. The first call reads LFMCTS_NN_ISA (unset or empty: best()) unless
/// set_path() came first; a bad value throws std::invalid_argument, at every call until
/// set_path() is called.
inline Path active() {
  auto& slot = detail::active_slot();
  const int current = slot.load(std::memory_order_relaxed);
  if (current >= 0) return static_cast<Path>(current);
  const char* env = std::getenv("LFMCTS_NN_ISA");
  const Path chosen = env == nullptr || *env == '\0'
                          ? best()
                          : detail::checked_path(env, "environment variable LFMCTS_NN_ISA =");
  int expected = -1;
  slot.compare_exchange_strong(expected, static_cast<int>(chosen), std::memory_order_relaxed);
  return static_cast<Path>(slot.load(std::memory_order_relaxed));
}

}  // namespace lfmcts::nn::simd
