#pragma once
/// @file safety.hpp
/// The safety monitor: the one place where a pair of vehicles is judged (metrics.hpp defines
/// every measure). The simulator (simulator.hpp), the SUMO bridge (sumo/bridge.hpp) and the
/// replay (replay.hpp) all count with it, so a threshold or a rule changed here changes all
/// three.
///
/// - The pair rule (namespace safety): lateral overlap, bumper gap, time to collision, and
///   whether a pair is a gap collision or a TTC event under MetricsConfig's thresholds.
/// - OnsetTracker: the onsets of a pair relation from one measured state to the next (a pair
///   counts when it holds now and did not in the previous measured state).
/// - SafetyMonitor: every measure of a measured state (overlaps, gap collisions, TTC events,
///   TET and TIT, the nearest-leader gaps, the zones), written into a RunMetrics-style
///   SafetyMetrics and the vehicles' Trip records.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <limits>
#include <span>
#include <utility>
#include <vector>

#include "../lanefree/vehicle.hpp"
#include "metrics.hpp"

namespace lfmcts::highway {

/// The surrogate safety measures (JSON section "metrics"; definitions in metrics.hpp).
struct MetricsConfig {
  /// Compute the safety measures (off: collisions only, as before they existed).
  bool safety = true;
  /// A pair in lateral overlap with a bumper gap below this is a gap collision (SUMO's minGap).
  double collision_gap_m = 2.5;
  /// A time to collision below this is a TTC event, and TET / TIT integrate below it (SSAM).
  double ttc_threshold_s = 1.5;
  /// The safety measures are split between the entrance zone, x < this (and as far behind each
  /// further entrance), and the rest of the road (m).
  double entrance_zone_m = 50.0;
};

namespace safety {

/// Whether two vehicles whose centres are `dy` apart laterally overlap: |dy| < (w_a + w_b) / 2.
[[nodiscard]] inline bool lateral_overlap(double dy, double width_a, double width_b) noexcept {
  return std::abs(dy) < 0.5 * (width_a + width_b);
}

/// The bumper-to-bumper gap of two vehicles whose centres are `dx` >= 0 apart longitudinally:
/// dx - (l_a + l_b) / 2, negative when the rectangles overlap longitudinally.
[[nodiscard]] inline double bumper_gap(double dx, double length_a, double length_b) noexcept {
  return dx - 0.5 * (length_a + length_b);
}

/// The time to collision of a follower at `v_follower` behind a leader at `v_leader` with a
/// bumper gap `gap_m`: gap / (v_follower - v_leader) when gap >= 0 and the follower closes in;
/// infinity otherwise.
[[nodiscard]] inline double time_to_collision(double gap_m, double v_leader,
                                              double v_follower) noexcept {
  if (gap_m >= 0.0 && v_follower > v_leader) return gap_m / (v_follower - v_leader);
  return std::numeric_limits<double>::infinity();
}

/// Whether a pair in lateral overlap with bumper gap `gap_m` is a gap collision (an overlap,
/// gap < 0, is one too).
[[nodiscard]] inline bool gap_collision(double gap_m, const MetricsConfig& m) noexcept {
  return gap_m < m.collision_gap_m;
}

/// Whether a time to collision is a TTC event.
[[nodiscard]] inline bool ttc_event(double ttc_s, const MetricsConfig& m) noexcept {
  return ttc_s < m.ttc_threshold_s;
}

/// Whether `follower`, behind `leader` (leader.px_m >= follower.px_m), breaks the gap or the TTC
/// threshold: lateral overlap and a gap collision or a TTC event (conflicts_at_birth).
[[nodiscard]] inline bool conflict(const lanefree::Vehicle& leader,
                                   const lanefree::Vehicle& follower,
                                   const MetricsConfig& m) noexcept {
  if (!lateral_overlap(leader.py_m - follower.py_m, leader.width_m, follower.width_m)) return false;
  const double gap = bumper_gap(leader.px_m - follower.px_m, leader.length_m, follower.length_m);
  return gap_collision(gap, m) ||
         ttc_event(time_to_collision(gap, leader.vx_mps, follower.vx_mps), m);
}

/// Whether x is in an entrance zone: x < zone_m behind the main entrance (x = 0), or
/// [x_e, x_e + zone_m) behind one of the further entrances at x_e. The one rule of the safety
/// monitor's split and of the replay's event zones.
[[nodiscard]] inline bool in_entrance_zone(double x_m, double zone_m,
                                           std::span<const double> further_x_m) noexcept {
  if (x_m < zone_m) return true;
  for (const double x : further_x_m)
    if (x_m >= x && x_m < x + zone_m) return true;
  return false;
}

/// The key of an unordered pair of vehicle ids: (smaller << 32) | larger.
[[nodiscard]] constexpr std::uint64_t pair_key(std::uint32_t a, std::uint32_t b) noexcept {
  return (std::uint64_t{a < b ? a : b} << 32) | (a < b ? b : a);
}

}  // namespace safety

/// The onsets of a pair relation over measured states. Add the pairs that hold in a state
/// (each once), then end the state: a pair counts as an onset when it did not hold in the
/// previous state. `Pair` needs a `std::uint64_t key` (safety::pair_key).
template <class Pair>
class OnsetTracker {
 public:
  void reserve(std::size_t n) {
    now_.reserve(n);
    before_.reserve(n);
  }
  void add(const Pair& p) { now_.push_back(p); }
  /// Whether the pair `key` held in the previous state (before end_state()).
  [[nodiscard]] bool held_before(std::uint64_t key) const noexcept {
    return std::binary_search(before_.begin(), before_.end(), key);
  }
  /// The pairs added in this state, in the order they were added.
  [[nodiscard]] std::span<const Pair> now() const noexcept { return now_; }
  /// Ends the state: calls on_onset(pair) for every pair added that did not hold before, in
  /// the order of their keys, and returns their number. No allocation once warm.
  template <class OnOnset>
  std::size_t end_state(OnOnset&& on_onset) {
    std::sort(now_.begin(), now_.end(), [](const Pair& p, const Pair& q) { return p.key < q.key; });
    std::size_t k = 0, onsets = 0;
    for (const Pair& p : now_) {
      while (k < before_.size() && before_[k] < p.key) ++k;
      if (k < before_.size() && before_[k] == p.key) continue;
      on_onset(p);
      ++onsets;
    }
    before_.clear();
    for (const Pair& p : now_) before_.push_back(p.key);
    now_.clear();
    return onsets;
  }
  /// Ends the state without visiting the onsets; returns their number.
  std::size_t end_state() {
    return end_state([](const Pair&) {});
  }

 private:
  std::vector<Pair> now_;
  std::vector<std::uint64_t> before_;
};

/// A pair found in a measured state: vehicles at indices index_a (ahead) and index_b (behind,
/// the rear vehicle, listed second) of the state's front-first order.
struct SafetyPair {
  std::uint64_t key;  ///< safety::pair_key of the ids
  std::uint32_t trip_a;
  std::uint32_t trip_b;
  std::uint32_t index_a;
  std::uint32_t index_b;
};

/// Every pair measure of a run (definitions in metrics.hpp), one measured state at a time.
class SafetyMonitor {
 public:
  /// `view_range_m`: how far ahead the nearest-leader gap is sampled (planner.visibility_m);
  /// `time_step_s`: the time one measured state stands for (TET, TIT).
  SafetyMonitor(const MetricsConfig& config, double view_range_m, double time_step_s)
      : config_(config), view_range_m_(view_range_m), time_step_s_(time_step_s) {}

  /// Room for `capacity` vehicles on the road: no allocation in measure() up to it.
  void reserve(std::size_t capacity) {
    overlaps_.reserve(4 * capacity);
    gaps_.reserve(4 * capacity);
    ttcs_.reserve(4 * capacity);
    follower_ttc_.reserve(capacity);
    leader_gap_.reserve(capacity);
    nearest_gap_.reserve(capacity);
  }

  [[nodiscard]] const MetricsConfig& config() const noexcept { return config_; }

  /// Measures one state of `n` vehicles. `at(i)` gives the i-th (an object with a
  /// lanefree::Vehicle `vehicle` and a `trip` index into `trips`), front first (x not
  /// increasing); `max_length_m` bounds every vehicle's length. Adds to `sm` and to the trips'
  /// counts (collisions among them), calls on_collision(pair) for each new overlap in key
  /// order, and returns the number of new overlaps (the run's collisions).
  template <class At, class OnCollision>
  std::size_t measure(std::size_t n, At&& at, double max_length_m, SafetyMetrics& sm,
                      std::span<Trip> trips, OnCollision&& on_collision) {
    const bool safety = config_.safety;
    const double gap_limit = config_.collision_gap_m;
    const double ttc_limit = config_.ttc_threshold_s;
    // How far behind a vehicle a pair can matter: overlap only, or the safety measures (gap
    // samples reach the view range; gap collisions and TTC events need a much shorter gap).
    double v_min = std::numeric_limits<double>::infinity(), v_max = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      v_min = std::min(v_min, at(i).vehicle.vx_mps);
      v_max = std::max(v_max, at(i).vehicle.vx_mps);
    }
    const double safety_gap_m =
        std::max({view_range_m_, gap_limit, ttc_limit * std::max(0.0, v_max - v_min)});
    constexpr double inf = std::numeric_limits<double>::infinity();
    if (safety) {
      follower_ttc_.assign(n, inf);
      leader_gap_.assign(n, inf);
      nearest_gap_.assign(n, inf);
    }
    for (std::size_t i = 0; i < n; ++i) {
      const auto& ai = at(i);
      const lanefree::Vehicle& a = ai.vehicle;
      const double reach_m = 0.5 * (a.length_m + max_length_m) + (safety ? safety_gap_m : 0.0);
      for (std::size_t j = i + 1; j < n; ++j) {
        const auto& aj = at(j);
        const lanefree::Vehicle& b = aj.vehicle;
        const double dx = a.px_m - b.px_m;  // >= 0: a is ahead
        if (dx >= reach_m) break;
        if (!safety::lateral_overlap(a.py_m - b.py_m, a.width_m, b.width_m)) continue;
        const double gap = safety::bumper_gap(dx, a.length_m, b.length_m);
        const SafetyPair pair{safety::pair_key(a.id, b.id), ai.trip, aj.trip,
                              static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j)};
        if (gap < 0.0) overlaps_.add(pair);
        if (!safety) continue;
        if (safety::gap_collision(gap, config_)) gaps_.add(pair);
        nearest_gap_[i] = std::min(nearest_gap_[i], gap);
        nearest_gap_[j] = std::min(nearest_gap_[j], gap);
        // i runs front to back, so the last leader written for j is its nearest one ahead.
        if (dx <= view_range_m_) leader_gap_[j] = gap;
        const double ttc = safety::time_to_collision(gap, a.vx_mps, b.vx_mps);
        if (ttc < inf) {
          follower_ttc_[j] = std::min(follower_ttc_[j], ttc);
          if (safety::ttc_event(ttc, config_)) ttcs_.add(pair);
        }
      }
    }
    auto zone_index = [&](std::size_t index) -> std::size_t {
      return in_entrance_zone(at(index).vehicle.px_m) ? 0 : 1;
    };
    // The split by entrance (SafetyMetrics::by_entrance): the vehicle's entrance, or null.
    auto entrance_of = [&](std::size_t index) -> EntranceSafety* {
      if (sm.by_entrance.empty()) return nullptr;
      const std::int32_t e = trips[at(index).trip].entrance;
      if (e < 0 || static_cast<std::size_t>(e) >= sm.by_entrance.size()) return nullptr;
      return &sm.by_entrance[static_cast<std::size_t>(e)];
    };
    // fn on every split a vehicle's measure goes to besides the totals: its zone, and its
    // entrance's whole and zone.
    auto for_splits_in = [&](std::size_t index, std::size_t z, auto&& fn) {
      fn(sm.zones[z]);
      if (EntranceSafety* es = entrance_of(index)) {
        fn(es->all);
        fn(es->zones[z]);
      }
    };
    auto for_splits = [&](std::size_t index, auto&& fn) {
      for_splits_in(index, zone_index(index), fn);
    };
    // A pair belongs to its rear vehicle (index_b, the one listed second): its centre's zone and
    // its entrance. An onset: those splits and both trips count it (and their entrance part,
    // in the entrance zone).
    auto count = [&](const SafetyPair& p, std::uint64_t ZoneSafety::*in_zone,
                     std::uint32_t Trip::*in_trip, std::uint32_t Trip::*in_trip_entrance) {
      const std::size_t z = zone_index(p.index_b);
      for_splits_in(p.index_b, z, [&](ZoneSafety& zs) { ++(zs.*in_zone); });
      const bool entrance_zone = z == 0;
      for (const std::uint32_t t : {p.trip_a, p.trip_b}) {
        ++(trips[t].*in_trip);
        if (entrance_zone) ++(trips[t].*in_trip_entrance);
      }
    };
    sm.collision_pair_steps += overlaps_.now().size();
    for (const SafetyPair& p : overlaps_.now())
      for_splits(p.index_b, [](ZoneSafety& zs) { ++zs.collision_pair_steps; });
    if (safety) {
      const double dt = time_step_s_;
      for (std::size_t j = 0; j < n; ++j) {
        const double ttc = follower_ttc_[j];
        const double gap = leader_gap_[j];
        // The follower's TET, TIT, smallest TTC and gap sample: the totals (SafetyMetrics) and
        // each split (ZoneSafety) have the same fields.
        auto add_follower = [&](auto& s) {
          if (ttc < ttc_limit) {
            s.tet_s += dt;
            s.tit_s2 += (ttc_limit - ttc) * dt;
          }
          if (ttc < s.min_ttc_s) s.min_ttc_s = ttc;
          if (gap < inf) {
            s.gaps.add(gap);
            s.min_gap_m = std::min(s.min_gap_m, gap);
          }
        };
        add_follower(sm);
        for_splits(j, add_follower);
        if (ttc < inf || nearest_gap_[j] < inf) {
          Trip& tj = trips[at(j).trip];
          tj.min_ttc_s = std::min(tj.min_ttc_s, ttc);
          tj.min_gap_m = std::min(tj.min_gap_m, nearest_gap_[j]);
        }
      }
      gaps_.end_state([&](const SafetyPair& p) {
        ++sm.gap_collisions;
        count(p, &ZoneSafety::gap_collisions, &Trip::gap_collisions,
              &Trip::entrance_gap_collisions);
      });
      ttcs_.end_state([&](const SafetyPair& p) {
        ++sm.ttc_events;
        count(p, &ZoneSafety::ttc_events, &Trip::ttc_events, &Trip::entrance_ttc_events);
      });
    }
    return overlaps_.end_state([&](const SafetyPair& p) {
      count(p, &ZoneSafety::collisions, &Trip::collisions, &Trip::entrance_collisions);
      on_collision(p);
    });
  }

  /// measure() without a collision callback.
  template <class At>
  std::size_t measure(std::size_t n, At&& at, double max_length_m, SafetyMetrics& sm,
                      std::span<Trip> trips) {
    return measure(n, at, max_length_m, sm, trips, [](const SafetyPair&) {});
  }

  /// The x of each entrance (the main one, 0, first): the entrance zone is x < entrance_zone_m
  /// behind the main one, and [x_e, x_e + entrance_zone_m) behind each other.
  void set_entrance_zones(std::vector<double> starts) { zone_starts_ = std::move(starts); }

  /// Whether x is in an entrance zone.
  [[nodiscard]] bool in_entrance_zone(double x_m) const noexcept {
    const std::span<const double> further = zone_starts_.empty()
                                                ? std::span<const double>{}
                                                : std::span<const double>(zone_starts_).subspan(1);
    return safety::in_entrance_zone(x_m, config_.entrance_zone_m, further);
  }

 private:
  MetricsConfig config_;
  std::vector<double> zone_starts_;  // entrances' x, the main one first
  double view_range_m_;
  double time_step_s_;
  OnsetTracker<SafetyPair> overlaps_;  // strict overlaps (collisions)
  OnsetTracker<SafetyPair> gaps_;      // lateral overlap with gap < collision_gap_m
  OnsetTracker<SafetyPair> ttcs_;      // closing with TTC < ttc_threshold_s
  // Per index of the measured state (contiguous, so the sweep touches no trip):
  std::vector<double> follower_ttc_;  // smallest TTC as a follower
  std::vector<double> leader_gap_;    // gap to the nearest leader in lateral overlap
  std::vector<double> nearest_gap_;   // smallest gap to any vehicle in lateral overlap
};

}  // namespace lfmcts::highway
