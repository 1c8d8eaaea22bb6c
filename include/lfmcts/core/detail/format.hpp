#pragma once
/// @file detail/format.hpp
/// The one number formatter of messages and text outputs (configuration errors, SUMO files,
/// Fpu::to_string): num(v), ten significant digits ("%.10g"), so that 0.1 reads "0.1" and
/// 1e-12 "1e-12". Files that must round-trip exactly (CSV rows, models, datasets) use
/// std::to_chars instead.

#include <cstdio>
#include <string>

namespace lfmcts::detail {

inline std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

}  // namespace lfmcts::detail
