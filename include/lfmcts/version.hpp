#pragma once
/// @file version.hpp
/// The library version. CMake reads the three numbers below; keep their form.

#define LFMCTS_VERSION_MAJOR 0
#define LFMCTS_VERSION_MINOR 1
#define LFMCTS_VERSION_PATCH 0

namespace lfmcts {
/// Version string, "major.minor.patch".
inline constexpr const char* version_string = "0.1.0";
}  // namespace lfmcts
