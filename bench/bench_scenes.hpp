#pragma once
// Scenes shared by the decision benchmarks.
#include <cstdint>
#include <lfmcts/core/random.hpp>
#include <lfmcts/lanefree/vehicle.hpp>
#include <vector>

namespace bench {

/// `n` neighbours spread over +-45 m around an ego at x = 200 m, at several lateral positions
/// and speeds (deterministic, none overlapping the ego).
inline std::vector<lfmcts::lanefree::Vehicle> neighbours(int n) {
  std::vector<lfmcts::lanefree::Vehicle> v;
  lfmcts::DefaultRng rng(12345);
  for (int i = 0; i < n; ++i) {
    const double side = (i % 2 == 0) ? 1.0 : -1.0;
    const double dx = side * (6.0 + 39.0 * lfmcts::uniform_real01(rng));
    const double py = 0.9 + 8.4 * lfmcts::uniform_real01(rng);
    v.push_back(
        lfmcts::lanefree::Vehicle{.px_m = 200.0 + dx,
                                  .py_m = py,
                                  .vx_mps = lfmcts::uniform_real(rng, 22.0, 32.0),
                                  .desired_speed_mps = lfmcts::uniform_real(rng, 25.0, 35.0),
                                  .id = static_cast<std::uint32_t>(i + 1)});
  }
  return v;
}

/// The ego of those scenes: 27 m/s mid-road, desired 30 m/s.
inline lfmcts::lanefree::Vehicle ego() {
  return {.px_m = 200.0, .py_m = 5.1, .vx_mps = 27.0, .desired_speed_mps = 30.0, .id = 0};
}

}  // namespace bench
