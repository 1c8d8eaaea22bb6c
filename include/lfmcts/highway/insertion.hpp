#pragma once
/// @file insertion.hpp
/// Demand: when vehicles arrive at the entrance, and where across the road, and at what speed,
/// a new vehicle enters (demand.insertion).
///
/// A new vehicle (length l, width w) enters with its centre at x = 0. Vehicle j on the road is
/// one it would follow when their rectangles, widened by the lateral entry gap, overlap
/// laterally: |y - y_j| < (w + w_j)/2 + lateral_gap_m. The bumper gap to it is
/// g_j = x_j - (l + l_j)/2 (negative when the rectangles overlap longitudinally).
///
/// "safe" (the default): the newcomer at speed v may take y only when, for every vehicle j it
/// would follow there, g_j >= s(v, v_j), the secure gap
///
///   s(v, v_j) = max( g_min,  v tau + (v^2 - v_j^2) / (2 b),  T_ttc (v - v_j) ),
///   g_min = max(demand.longitudinal_gap_m, metrics.collision_gap_m),
///
/// with tau = demand.reaction_time_s (0.5 s by default), b = 5 m/s^2 (the MDP's hardest
/// braking, lanefree::longitudinal_accelerations_mps2[0]) and T_ttc = metrics.ttc_threshold_s.
/// The middle term is SUMO's secure gap (MSCFModel::getSecureGap: the follower reacts after
/// tau and then both brake at b, so the follower stops behind the leader's stopping point); the
/// first and last keep a newcomer from being a gap collision or a TTC event at birth under the
/// configured thresholds. s grows with v, so a position safe at v is safe at every lower speed.
/// Where no position is safe at the departure speed:
///   entry_speed "departure" (the default): the arrival waits (below);
///   entry_speed "highest_safe": it enters at the highest speed v <= departure_speed_mps at
///     which some position is safe, v_max,j = min(-b tau + sqrt((b tau)^2 + 2 b g_j + v_j^2),
///     v_j + g_j / T_ttc) for each blocking vehicle (nothing when g_j < g_min).
/// Across the safe positions, lateral_choice "uniform" (the default) draws y uniformly over
/// their set; "safest" keeps the part of it with the largest margin min_j (g_j - s(v, v_j)),
/// a part with no vehicle to follow first, and draws uniformly over that.
///
/// "gap" (the rule before the fair entrance): vehicle j blocks the newcomer when the two
/// rectangles, each grown by the entry safety gaps, overlap:
///   |x_j| < (l + l_j)/2 + longitudinal_gap_m  and  |y - y_j| < (w + w_j)/2 + lateral_gap_m,
/// whatever the speeds, and the newcomer enters at departure_speed_mps, uniformly over the free
/// set.
///
/// The free centre positions y are [w/2, W - w/2] minus the union of the blocked open
/// intervals. When that set is empty the arrival waits at the entrance (the insertion backlog)
/// and is retried at the next step, first come, first served.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "../core/random.hpp"
#include "../lanefree/actions.hpp"
#include "../lanefree/vehicle.hpp"

namespace lfmcts::highway {

/// How arrival times are spaced.
enum class ArrivalProcess : std::uint8_t {
  equally_spaced,  ///< one arrival every 3600 / flow seconds, the first at t = 0
  poisson,         ///< exponential inter-arrival times with mean 3600 / flow seconds
};

/// Where a new vehicle may enter (file comment).
enum class InsertionRule : std::uint8_t {
  safe,  ///< only where the secure gap to every vehicle it would follow is kept (default)
  gap,   ///< wherever the rectangles grown by the entry gaps are free (the earlier rule)
};

/// The speed of a new vehicle under the "safe" rule when no position is safe at the departure
/// speed.
enum class EntrySpeed : std::uint8_t {
  departure,     ///< always the departure speed: the arrival waits (default)
  highest_safe,  ///< the highest safe speed not above the departure speed
};

/// Which safe lateral position a new vehicle takes under the "safe" rule.
enum class LateralChoice : std::uint8_t {
  uniform,  ///< uniformly over the safe set (default)
  safest,   ///< uniformly over the part of it with the largest secure-gap margin
};

namespace detail {
/// The configuration's names of the insertion enums (reader, writer and messages).
inline constexpr std::pair<const char*, InsertionRule> insertion_rule_names[] = {
    {"safe", InsertionRule::safe}, {"gap", InsertionRule::gap}};
inline constexpr std::pair<const char*, EntrySpeed> entry_speed_names[] = {
    {"departure", EntrySpeed::departure}, {"highest_safe", EntrySpeed::highest_safe}};
inline constexpr std::pair<const char*, LateralChoice> lateral_choice_names[] = {
    {"uniform", LateralChoice::uniform}, {"safest", LateralChoice::safest}};
}  // namespace detail

/// The MDP's hardest braking (m/s^2, positive): the b of the secure gap.
inline constexpr double entry_braking_mps2 = -lanefree::longitudinal_accelerations_mps2[0];

/// The demand at the entrance (paper table "Simulation Parameters").
struct DemandConfig {
  double flow_veh_per_h = 9400.0;  ///< 0: nothing is inserted
  ArrivalProcess arrival = ArrivalProcess::equally_spaced;
  double departure_speed_mps = 25.0;
  double desired_speed_min_mps = 25.0;  ///< desired speed ~ uniform [min, max)
  double desired_speed_max_mps = 35.0;
  double longitudinal_gap_m = 2.5;  ///< entry safety gap, bumper to bumper
  double lateral_gap_m = 0.4;       ///< entry safety gap, side to side
  InsertionRule insertion = InsertionRule::safe;
  double reaction_time_s = 0.5;  ///< tau of the secure gap ("safe" only)
  EntrySpeed entry_speed = EntrySpeed::departure;
  LateralChoice lateral_choice = LateralChoice::uniform;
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

/// The constants of the secure gap s(v, v_j) (file comment).
struct SecureGapParams {
  double reaction_time_s = 0.5;              ///< tau
  double braking_mps2 = entry_braking_mps2;  ///< b > 0
  double min_gap_m = 2.5;                    ///< g_min
  double ttc_threshold_s = 1.5;              ///< T_ttc > 0
};

/// s(v, v_j): the smallest bumper gap at which a vehicle at `follower_mps` may enter behind one
/// at `leader_mps` (file comment).
[[nodiscard]] inline double secure_gap_m(double follower_mps, double leader_mps,
                                         const SecureGapParams& p) noexcept {
  const double v = follower_mps, u = leader_mps;
  const double braking = v * p.reaction_time_s + (v * v - u * u) / (2.0 * p.braking_mps2);
  return std::max({p.min_gap_m, braking, p.ttc_threshold_s * (v - u)});
}

/// The highest speed v >= 0 with s(v, leader_mps) <= gap_m; negative when there is none
/// (gap_m < g_min). The exact root: callers keep a margin below it (see place_safe).
[[nodiscard]] inline double highest_safe_speed_mps(double gap_m, double leader_mps,
                                                   const SecureGapParams& p) noexcept {
  if (!(gap_m >= p.min_gap_m)) return -1.0;
  const double bt = p.braking_mps2 * p.reaction_time_s;
  const double by_braking =
      -bt + std::sqrt(bt * bt + 2.0 * p.braking_mps2 * gap_m + leader_mps * leader_mps);
  const double by_ttc = leader_mps + gap_m / p.ttc_threshold_s;
  return std::max(0.0, std::min(by_braking, by_ttc));
}

/// A vehicle that a newcomer at the entrance would follow somewhere across the road: the open
/// interval of centre positions y where it would (widened by the lateral gap), its bumper gap
/// and its speed.
struct EntryLeader {
  double lo_m = 0.0;
  double hi_m = 0.0;
  double gap_m = 0.0;
  double vx_mps = 0.0;
};

/// Where and how fast a new vehicle enters.
struct Placement {
  double y_m = 0.0;
  double vx_mps = 0.0;
};

/// Scratch space of place_safe, kept by the caller so that a warm simulator does not allocate.
struct PlacementScratch {
  std::vector<Interval> blocked;
  std::vector<Interval> free;
  std::vector<double> speeds;
  std::vector<double> cuts;
  std::vector<Interval> best;

  void reserve(std::size_t n) {
    blocked.reserve(n);
    free.reserve(n + 1);
    speeds.reserve(n + 1);
    cuts.reserve(2 * n + 2 * (n + 1));
    best.reserve(2 * n + 2 * (n + 1));
  }
};

namespace detail {
/// The part of `free` with the largest margin min_j (g_j - s(v, v_j)) over the leaders whose
/// interval covers it (+inf where none does), into `out` (a union of segments, or of points
/// when `free` has no segment of positive length).
inline void safest_part(std::span<const Interval> free, std::span<const EntryLeader> leaders,
                        double v, const SecureGapParams& p, PlacementScratch& s) {
  s.best.clear();
  double best_margin = -std::numeric_limits<double>::infinity();
  bool best_is_segment = false;
  auto margin_at = [&](double y) {
    double m = std::numeric_limits<double>::infinity();
    for (const EntryLeader& l : leaders)
      if (l.lo_m < y && y < l.hi_m) m = std::min(m, l.gap_m - secure_gap_m(v, l.vx_mps, p));
    return m;
  };
  auto consider = [&](Interval piece, double m, bool segment) {
    // Segments win over points: a point is only chosen when no segment is free.
    if (segment != best_is_segment) {
      if (!segment) return;
      s.best.clear();
      best_is_segment = true;
      best_margin = m;
    } else if (m < best_margin) {
      return;
    } else if (m > best_margin) {
      s.best.clear();
      best_margin = m;
    }
    s.best.push_back(piece);
  };
  for (const Interval& f : free) {
    if (!(f.hi > f.lo)) {
      consider(f, margin_at(f.lo), false);
      continue;
    }
    s.cuts.clear();
    s.cuts.push_back(f.lo);
    for (const EntryLeader& l : leaders) {
      if (l.lo_m > f.lo && l.lo_m < f.hi) s.cuts.push_back(l.lo_m);
      if (l.hi_m > f.lo && l.hi_m < f.hi) s.cuts.push_back(l.hi_m);
    }
    s.cuts.push_back(f.hi);
    std::sort(s.cuts.begin(), s.cuts.end());
    for (std::size_t k = 0; k + 1 < s.cuts.size(); ++k) {
      const double a = s.cuts[k], b = s.cuts[k + 1];
      if (!(b > a)) continue;
      consider({a, b}, margin_at(0.5 * (a + b)), true);
    }
  }
}
}  // namespace detail

/// The "safe" rule (file comment): a position in [lo_m, hi_m] and a speed for a newcomer whose
/// departure speed is `departure_mps`, given every vehicle it could follow and every vehicle
/// that could follow it (`followers`: an entrance inside the road, such as an on-ramp, has
/// traffic behind it; y is blocked at speed v where a follower's gap g_f < s(v_f, v)); nullopt
/// when it must wait. Deterministic for the same generator state; draws one number when it
/// places. The safest part weighs the leaders only.
template <class Rng>
std::optional<Placement> place_safe(double lo_m, double hi_m, std::span<const EntryLeader> leaders,
                                    std::span<const EntryLeader> followers, double departure_mps,
                                    EntrySpeed entry_speed, LateralChoice lateral,
                                    const SecureGapParams& p, PlacementScratch& s, Rng& rng) {
  // Candidate speeds, highest first: the departure speed, then (highest_safe) each leader's
  // highest safe speed below it, less 1e-9 m/s so that rounding in the root cannot make the
  // secure-gap test below fail at the very speed it was solved for.
  s.speeds.clear();
  s.speeds.push_back(departure_mps);
  if (entry_speed == EntrySpeed::highest_safe) {
    for (const EntryLeader& l : leaders) {
      const double v = highest_safe_speed_mps(l.gap_m, l.vx_mps, p);
      if (v >= 0.0 && v < departure_mps) s.speeds.push_back(std::max(0.0, v - 1e-9));
    }
    std::sort(s.speeds.begin() + 1, s.speeds.end(), std::greater<>());
  }
  for (const double v : s.speeds) {
    s.blocked.clear();
    for (const EntryLeader& l : leaders)
      if (l.gap_m < secure_gap_m(v, l.vx_mps, p)) s.blocked.push_back({l.lo_m, l.hi_m});
    for (const EntryLeader& f : followers)
      if (f.gap_m < secure_gap_m(f.vx_mps, v, p)) s.blocked.push_back({f.lo_m, f.hi_m});
    free_intervals(lo_m, hi_m, s.blocked, s.free);
    if (s.free.empty()) continue;
    std::optional<double> y;
    if (lateral == LateralChoice::uniform) {
      y = pick_position(std::span<const Interval>(s.free), rng);
    } else {
      detail::safest_part(s.free, leaders, v, p, s);
      y = pick_position(std::span<const Interval>(s.best), rng);
    }
    if (y) return Placement{*y, v};
  }
  return std::nullopt;
}

/// place_safe for an entrance with no traffic behind it (at the start of the road).
template <class Rng>
std::optional<Placement> place_safe(double lo_m, double hi_m, std::span<const EntryLeader> leaders,
                                    double departure_mps, EntrySpeed entry_speed,
                                    LateralChoice lateral, const SecureGapParams& p,
                                    PlacementScratch& s, Rng& rng) {
  return place_safe(lo_m, hi_m, leaders, std::span<const EntryLeader>(), departure_mps, entry_speed,
                    lateral, p, s, rng);
}

}  // namespace lfmcts::highway
