#pragma once
/// @file insertion.hpp
/// Demand: when vehicles arrive at the entrance, and where across the road a new vehicle fits.
///
/// A new vehicle (length l, width w) enters with its centre at x = 0. Vehicle j blocks it when
/// the two rectangles, each grown by the entry safety gaps, would overlap:
///   |x_j| < (l + l_j)/2 + longitudinal_gap_m  and  |y - y_j| < (w + w_j)/2 + lateral_gap_m.
/// The free centre positions y are [w/2, W - w/2] minus the union of the blocked open
/// intervals; the new vehicle takes a position uniformly distributed over that free set. When
/// the set is empty the arrival waits at the entrance (the insertion backlog) and is retried at
/// the next step, first come, first served.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "../core/random.hpp"
#include "../lanefree/vehicle.hpp"

namespace lfmcts::highway {

/// How arrival times are spaced.
enum class ArrivalProcess : std::uint8_t {
  equally_spaced,  ///< one arrival every 3600 / flow seconds, the first at t = 0
  poisson,         ///< exponential inter-arrival times with mean 3600 / flow seconds
};

/// The demand at the entrance (paper table "Simulation Parameters").
struct DemandConfig {
  double flow_veh_per_h = 9400.0;  ///< 0: nothing is inserted
  ArrivalProcess arrival = ArrivalProcess::equally_spaced;
  double departure_speed_mps = 25.0;
  double desired_speed_min_mps = 25.0;  ///< desired speed ~ uniform [min, max)
  double desired_speed_max_mps = 35.0;
  double longitudinal_gap_m = 2.5;  ///< entry safety gap, bumper to bumper
  double lateral_gap_m = 0.4;       ///< entry safety gap, side to side
  double vehicle_length_m = lanefree::Vehicle{}.length_m;
  double vehicle_width_m = lanefree::Vehicle{}.width_m;
};

/// A closed interval [lo, hi] of lateral positions (m).
struct Interval {
  double lo = 0.0;
  double hi = 0.0;
};

/// Cumulative arrivals of a demand; query times must not decrease.
class ArrivalSchedule {
 public:
  ArrivalSchedule(const DemandConfig& demand, std::uint64_t seed)
      : process_(demand.arrival), rate_per_s_(demand.flow_veh_per_h / 3600.0), rng_(seed) {
    if (process_ == ArrivalProcess::poisson && rate_per_s_ > 0.0) next_s_ = exponential();
  }

  /// Number of arrivals with arrival time <= t_s.
  [[nodiscard]] std::uint64_t arrivals_until(double t_s) noexcept {
    if (!(rate_per_s_ > 0.0) || t_s < 0.0) return 0;
    if (process_ == ArrivalProcess::equally_spaced)
      // The small epsilon keeps t = k * headway exactly on an arrival despite rounding.
      return static_cast<std::uint64_t>(std::floor(t_s * rate_per_s_ + 1e-9)) + 1;
    while (next_s_ <= t_s) {
      ++count_;
      next_s_ += exponential();
    }
    return count_;
  }

 private:
  double exponential() noexcept { return -std::log1p(-uniform_real01(rng_)) / rate_per_s_; }

  ArrivalProcess process_;
  double rate_per_s_;
  DefaultRng rng_;
  double next_s_ = 0.0;
  std::uint64_t count_ = 0;
};

/// Free centre positions in [lo, hi] once the open intervals `blocked` are removed, written to
/// `out` in increasing order (blocked is sorted in place; no allocation beyond out's capacity).
inline void free_intervals(double lo, double hi, std::span<Interval> blocked,
                           std::vector<Interval>& out) {
  out.clear();
  if (hi < lo) return;
  std::sort(blocked.begin(), blocked.end(),
            [](const Interval& a, const Interval& b) { return a.lo < b.lo; });
  double cursor = lo;  // the lowest position not yet decided; it is free unless covered later
  for (const Interval& b : blocked) {
    if (cursor > hi) return;
    if (b.hi <= cursor) continue;  // open interval ending at or below cursor: cursor stays free
    if (b.lo >= cursor) out.push_back({cursor, std::min(b.lo, hi)});  // b.lo itself is free
    cursor = b.hi;
  }
  if (cursor <= hi) out.push_back({cursor, hi});
}

/// A position drawn uniformly over the free set (by length; among the points when every free
/// interval is a single point); nullopt when there is none.
template <class Rng>
std::optional<double> pick_position(std::span<const Interval> free, Rng& rng) {
  if (free.empty()) return std::nullopt;
  double total_m = 0.0;
  for (const Interval& f : free) total_m += f.hi - f.lo;
  if (total_m <= 0.0) return free[uniform_index(rng, free.size())].lo;
  double u = uniform_real01(rng) * total_m;
  for (const Interval& f : free) {
    const double len = f.hi - f.lo;
    if (u < len) return f.lo + u;
    u -= len;
  }
  return free.back().hi;
}

}  // namespace lfmcts::highway
