#pragma once
/// @file metrics.hpp
/// What the highway simulator measures, with exact definitions (docs/highway.md repeats them).
///
/// - collisions: pair events. A pair of vehicles whose rectangles overlap (strictly) after a step
///   and did not overlap after the previous step counts once; both vehicles go on; a pair that
///   separates and overlaps again counts again.
/// - boundary_events: a vehicle whose rectangle leaves [0, W] laterally after a step and was
///   inside after the previous one counts once (it is clamped back onto the road).
/// - mean_speed_mps: the mean of vx over vehicle-steps: every vehicle on the road at the start of
///   a step contributes its vx then.
/// - mean_delay_s: over vehicles that left the road, travel time minus travelled distance over
///   desired speed, (t_exit - t_entry) - (L - x_entry) / v_d; t_exit is interpolated within the
///   step in which the centre passes x = L.
/// - decision times: steady_clock around each planner call; p99 from a log histogram (bins 1%
///   wide, so p99 is exact to within 1%). When the vehicles plan in groups
///   (planner.vehicle_batch), a call decides many vehicles, so each decision gets the amortised
///   time instead: the step's planning wall time times the threads over the step's decisions
///   (amortised_decision_times).
/// - search trees (TreeMetrics): over the decisions that came with a search (not the NN-only
///   planner's), the tree's nodes (root included) and its deepest node's depth (root = 0) when
///   the decision was taken: their means over those decisions and the deepest over the run.
///
/// Surrogate safety measures (SafetyMetrics, config section "metrics"), on every measured state:
/// the state at t = 0 and the state after each step's motion, before vehicles exit (so a pair
/// that meets in a vehicle's exit step counts). Two vehicles i (ahead, x_i >= x_j) and j are in
/// lateral overlap when |y_i - y_j| < (w_i + w_j) / 2; their bumper gap is
/// g = (x_i - x_j) - (l_i + l_j) / 2 (negative when the rectangles overlap longitudinally).
/// - collision_pair_steps: strictly overlapping pairs summed over measured states (what
///   TrafficFluid's statistics output counts: one per pair per step).
/// - gap_collisions: onsets of pairs in lateral overlap with g < collision_gap_m (SUMO's minGap,
///   2.5 m, by default): the SUMO-style collision count; a strict overlap is one too.
/// - time to collision, for pairs in lateral overlap with g >= 0 and the follower closing
///   (v_j > v_i): TTC = g / (v_j - v_i). ttc_events: onsets of pairs with TTC < ttc_threshold_s
///   (1.5 s, the SSAM convention); min_ttc_s over the run; a vehicle's TTC in a state is its
///   smallest as a follower, and, with TTC* the threshold and T the time step (Minderhoud and
///   Bovy 2001), tet_s = sum over vehicles and states of T where TTC < TTC*, and
///   tit_s2 = the sum of (TTC* - TTC) * T there.
/// - gaps: every vehicle's gap to its nearest leader in lateral overlap within the view range
///   (planner.visibility_m), one sample per vehicle and measured state: min_gap_m, and the 1st
///   and 5th percentiles (a histogram of 1 cm bins, so exact to 1 cm).
/// - conflicts_at_birth: inserted vehicles whose state at insertion (x = 0, the entry speed,
///   before their first decision) already has g < collision_gap_m or TTC < ttc_threshold_s as a
///   follower of a vehicle on the road in lateral overlap; counted once per vehicle.
///
/// Zones (metrics.entrance_zone_m, 50 m by default): every measure is also split between the
/// entrance zone, x < entrance_zone_m (and [x_e, x_e + entrance_zone_m) behind each further
/// entrance at x_e), and the rest of the road. A pair event (collision, gap
/// collision, TTC event) and a pair step belong to the zone of the rear vehicle's centre in the
/// state where it is counted (for an event, the state in which it starts; on a tie in x, the
/// vehicle listed second); TET, TIT, the smallest TTC and the gap samples to the zone of the
/// follower's centre in each state. The zones add up to the totals (the smallest values: the
/// smaller of the two).
///
/// Entrances (a road with entrances[]): the same measures are also split by the entrance the
/// rear vehicle (for pair events and pair steps) or the follower (TET, TIT, the smallest TTC,
/// the gap samples) came in by, and by zone within each entrance (SafetyMetrics::by_entrance).
/// A pair thus counts for one entrance, the one of the vehicle behind, where EntranceMetrics'
/// involvement counts count it for both vehicles' entrances. Scripted and placed vehicles came
/// in by none, so what they count as the vehicle behind is in the totals only.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace lfmcts::highway {

/// Histogram of durations in microseconds with logarithmic bins 1% wide from 0.01 us to ~1e5 s,
/// for percentiles without storing every sample. Fixed size, no allocation.
class LatencyHistogram {
 public:
  static constexpr double min_us = 0.01;
  static constexpr double growth = 1.01;
  static constexpr std::size_t bin_count = 3000;

  void add(double us) noexcept {
    ++count_;
    sum_us_ += us;
    bins_[bin_of(us)] += 1;
  }

  void merge(const LatencyHistogram& other) noexcept {
    count_ += other.count_;
    sum_us_ += other.sum_us_;
    for (std::size_t b = 0; b < bin_count; ++b) bins_[b] += other.bins_[b];
  }

  [[nodiscard]] std::uint64_t count() const noexcept { return count_; }
  [[nodiscard]] double mean_us() const noexcept {
    return count_ == 0 ? 0.0 : sum_us_ / static_cast<double>(count_);
  }

  /// The q-quantile (q in (0, 1]) as the upper edge of the bin that holds it; 0 when empty.
  [[nodiscard]] double quantile_us(double q) const noexcept {
    if (count_ == 0) return 0.0;
    const auto rank = static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(count_)));
    std::uint64_t seen = 0;
    for (std::size_t b = 0; b < bin_count; ++b) {
      seen += bins_[b];
      if (seen >= rank && seen > 0) return upper_edge(b);
    }
    return upper_edge(bin_count - 1);
  }

 private:
  static std::size_t bin_of(double us) noexcept {
    if (!(us > min_us)) return 0;
    const double b = std::ceil(std::log(us / min_us) / std::log(growth));
    return b >= static_cast<double>(bin_count - 1) ? bin_count - 1 : static_cast<std::size_t>(b);
  }
  static double upper_edge(std::size_t b) noexcept {
    return min_us * std::pow(growth, static_cast<double>(b));
  }

  std::array<std::uint64_t, bin_count> bins_{};
  std::uint64_t count_ = 0;
  double sum_us_ = 0.0;
};

/// Fixed-width histogram of gaps in metres, 1 cm bins from -10 m to 100 m (values outside go to
/// the end bins), for percentiles without storing samples. Fixed size, no allocation.
class GapHistogram {
 public:
  static constexpr double min_m = -10.0;
  static constexpr double bin_m = 0.01;
  static constexpr std::size_t bin_count = 11000;

  void add(double gap_m) noexcept {
    ++count_;
    const double b = std::floor((gap_m - min_m) / bin_m);
    const std::size_t i = !(b > 0.0)                                ? 0
                          : b >= static_cast<double>(bin_count - 1) ? bin_count - 1
                                                                    : static_cast<std::size_t>(b);
    bins_[i] += 1;
  }
  void merge(const GapHistogram& other) noexcept {
    count_ += other.count_;
    for (std::size_t b = 0; b < bin_count; ++b) bins_[b] += other.bins_[b];
  }
  [[nodiscard]] std::uint64_t count() const noexcept { return count_; }
  /// The q-quantile (q in (0, 1]) as the centre of the bin that holds it; NaN when empty.
  [[nodiscard]] double quantile_m(double q) const noexcept {
    if (count_ == 0) return std::numeric_limits<double>::quiet_NaN();
    const auto rank = std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::ceil(q * count_)));
    std::uint64_t seen = 0;
    for (std::size_t b = 0; b < bin_count; ++b) {
      seen += bins_[b];
      if (seen >= rank) return min_m + (static_cast<double>(b) + 0.5) * bin_m;
    }
    return min_m + (static_cast<double>(bin_count) - 0.5) * bin_m;
  }

 private:
  std::array<std::uint64_t, bin_count> bins_{};
  std::uint64_t count_ = 0;
};

/// Sizes of the search trees behind a run's decisions (definitions in the file comment).
struct TreeMetrics {
  std::uint64_t decisions = 0;  ///< decisions that came with a search
  std::uint64_t nodes_sum = 0;  ///< sum over them of the tree's node count, root included
  std::uint64_t depth_sum = 0;  ///< sum over them of the tree's deepest node's depth
  std::uint64_t max_depth = 0;  ///< deepest node of any of them (root = 0)

  /// One decision's tree: `nodes` nodes, the deepest at depth `depth`.
  void add(std::uint64_t nodes, std::uint64_t depth) noexcept {
    ++decisions;
    nodes_sum += nodes;
    depth_sum += depth;
    max_depth = std::max(max_depth, depth);
  }
  void merge(const TreeMetrics& o) noexcept {
    decisions += o.decisions;
    nodes_sum += o.nodes_sum;
    depth_sum += o.depth_sum;
    max_depth = std::max(max_depth, o.max_depth);
  }
  /// Mean node count per searched decision; NaN when no decision searched.
  [[nodiscard]] double mean_nodes() const noexcept {
    return decisions == 0 ? std::numeric_limits<double>::quiet_NaN()
                          : static_cast<double>(nodes_sum) / static_cast<double>(decisions);
  }
  /// Mean depth of the deepest node per searched decision; NaN when no decision searched.
  [[nodiscard]] double mean_max_depth() const noexcept {
    return decisions == 0 ? std::numeric_limits<double>::quiet_NaN()
                          : static_cast<double>(depth_sum) / static_cast<double>(decisions);
  }
};

/// The safety measures of one zone of the road (entrance or the rest; file comment).
struct ZoneSafety {
  std::uint64_t collisions = 0;  ///< overlap onsets whose rear vehicle is in the zone
  std::uint64_t collision_pair_steps = 0;
  std::uint64_t gap_collisions = 0;
  std::uint64_t ttc_events = 0;
  double min_ttc_s = std::numeric_limits<double>::infinity();  ///< inf: no closing pair
  double tet_s = 0.0;
  double tit_s2 = 0.0;
  double min_gap_m = std::numeric_limits<double>::infinity();  ///< inf: no leader ever
  GapHistogram gaps{};
};

/// The two zones of the safety split: the first metrics.entrance_zone_m metres, and the rest.
enum class Zone : std::uint8_t { entrance = 0, road = 1 };
inline constexpr std::size_t zone_count = 2;
inline constexpr const char* zone_names[zone_count] = {"entrance", "road"};

/// The safety measures of one entrance's vehicles (as the rear vehicle or follower), over the
/// whole road and by zone (file comment, "Entrances").
struct EntranceSafety {
  ZoneSafety all{};
  std::array<ZoneSafety, zone_count> zones{};
};

/// The surrogate safety measures of a run (definitions in the file comment).
struct SafetyMetrics {
  bool measured = true;  ///< false with metrics.safety off: only the pair steps are counted
  std::uint64_t collision_pair_steps = 0;
  std::uint64_t gap_collisions = 0;
  std::uint64_t ttc_events = 0;
  double min_ttc_s = std::numeric_limits<double>::infinity();  ///< inf: no closing pair
  double tet_s = 0.0;                                          ///< time exposed time-to-collision
  double tit_s2 = 0.0;  ///< time integrated time-to-collision
  double min_gap_m = std::numeric_limits<double>::infinity();  ///< inf: no leader ever
  GapHistogram gaps{};                                         ///< nearest-leader gaps
  /// Inserted vehicles that broke the gap or TTC threshold against a vehicle on the road in
  /// the state they were inserted into, before their first decision.
  std::uint64_t conflicts_at_birth = 0;
  double entrance_zone_m = 50.0;  ///< the zone split's boundary (metrics.entrance_zone_m)
  /// Every measure above (collisions included) split by zone, indexed by Zone.
  std::array<ZoneSafety, zone_count> zones{};
  /// With entrances[]: every measure split by entrance (the main one first) and zone; empty on
  /// a road with only the main entrance (nothing to split).
  std::vector<EntranceSafety> by_entrance{};
};

/// What the simulator does with two vehicles whose rectangles overlap.
enum class CollisionAction : std::uint8_t {
  continue_driving,  ///< both go on (the paper's setting; the pair counts once per onset)
  remove,            ///< both leave the road at once and are counted as removed
};

/// What the simulator does when a vehicle is due to enter and the road already holds
/// simulation.capacity vehicles (a jam that does not clear: the queue grows without bound).
enum class FullRoadAction : std::uint8_t {
  stop,  ///< the run ends after that step, complete, with road_full_at_s set
  fail,  ///< CapacityError: the run fails and writes no summary
};

namespace detail {

/// The names the configuration file uses for the enumerators, in the order the messages list
/// them. One table per enum serves the reader, the writer and validate()'s messages alike.
inline constexpr std::pair<const char*, CollisionAction> collision_action_names[] = {
    {"continue", CollisionAction::continue_driving}, {"remove", CollisionAction::remove}};
inline constexpr std::pair<const char*, FullRoadAction> full_road_action_names[] = {
    {"stop", FullRoadAction::stop}, {"fail", FullRoadAction::fail}};

/// The name `names` gives `value`, or nullptr when it lists no such enumerator.
template <class Enum, std::size_t N>
constexpr const char* find_name(Enum value, const std::pair<const char*, Enum> (&names)[N]) {
  for (const auto& entry : names)
    if (entry.second == value) return entry.first;
  return nullptr;
}

/// True when `value` is one of the enumerators `names` lists.
template <class Enum, std::size_t N>
constexpr bool enum_named(Enum value, const std::pair<const char*, Enum> (&names)[N]) {
  return find_name(value, names) != nullptr;
}

/// The name `names` gives `value`, or "?" for a value no entry lists (a number cast to the
/// enum), which the configuration reader then rejects.
template <class Enum, std::size_t N>
constexpr const char* enum_name(Enum value, const std::pair<const char*, Enum> (&names)[N]) {
  const char* name = find_name(value, names);
  return name != nullptr ? name : "?";
}

/// The names of `names`, quoted and joined by ", ", with `last` before the final one:
/// `last` = " or " gives "a", "b" or "c"; `last` = ", " gives "a", "b", "c".
template <class Enum, std::size_t N>
std::string quoted_names(const std::pair<const char*, Enum> (&names)[N], const char* last) {
  std::string out;
  for (std::size_t i = 0; i < N; ++i) {
    if (i > 0) out += i + 1 == N ? last : ", ";
    out += '"';
    out += names[i].first;
    out += '"';
  }
  return out;
}

/// The names of `names`, quoted, as validate()'s messages list them: "a" or "b";
/// "a", "b" or "c".
template <class Enum, std::size_t N>
std::string quoted_names_or(const std::pair<const char*, Enum> (&names)[N]) {
  return quoted_names(names, " or ");
}

}  // namespace detail

/// How a vehicle is driven.
enum class Controller : std::uint8_t {
  planner,   ///< plans every step with the run's planner
  constant,  ///< keeps its initial velocity (scripted scenarios)
  scripted,  ///< follows its profile of speeds (ScriptedVehicle::schedule)
};

namespace detail {
/// The configuration's names of the controllers (reader, writer, trips.csv and messages).
inline constexpr std::pair<const char*, Controller> controller_names[] = {
    {"planner", Controller::planner},
    {"constant", Controller::constant},
    {"scripted", Controller::scripted}};
}  // namespace detail

/// Whether a vehicle from an entrance with a merge_by_m merged (Trip::merge).
enum class MergeState : std::uint8_t {
  none,        ///< not from such an entrance
  pending,     ///< not yet decided (still before merge_by_m and not wholly on the road there)
  merged,      ///< wholly within the road's cross-section at merge_by_m, front not past it
  not_merged,  ///< its front passed merge_by_m first
};

/// One vehicle's trip: from its entry (insertion, or t = 0 for a scripted vehicle) to its exit.
struct Trip {
  std::uint32_t id = 0;
  Controller controller = Controller::planner;
  double entry_time_s = 0.0;
  double entry_x_m = 0.0;
  double entry_speed_mps = 0.0;  ///< vx at entry (below the departure speed: a slowed entry)
  double desired_speed_mps = 0.0;
  double exit_time_s = std::numeric_limits<double>::quiet_NaN();  ///< NaN while on the road
  double vx_sum_mps = 0.0;          ///< sum of vx over the steps sampled
  std::uint64_t speed_samples = 0;  ///< steps sampled
  std::uint32_t collisions = 0;     ///< collision events this vehicle took part in
  std::uint32_t boundary_events = 0;
  std::uint32_t gap_collisions = 0;  ///< gap-collision onsets this vehicle took part in
  std::uint32_t ttc_events = 0;      ///< TTC-event onsets this vehicle took part in
  double min_ttc_s = std::numeric_limits<double>::infinity();  ///< as a follower
  double min_gap_m =
      std::numeric_limits<double>::infinity();  ///< to any vehicle in lateral overlap
  double removed_time_s = std::numeric_limits<double>::quiet_NaN();  ///< set when removed
  /// Set when a scripted vehicle left at its schedule's leave time (not an exit at x = L).
  double left_time_s = std::numeric_limits<double>::quiet_NaN();
  std::uint32_t entrance_collisions = 0;      ///< of collisions: in the entrance zone
  std::uint32_t entrance_gap_collisions = 0;  ///< of gap_collisions: in the entrance zone
  std::uint32_t entrance_ttc_events = 0;      ///< of ttc_events: in the entrance zone
  bool conflict_at_birth = false;             ///< see SafetyMetrics::conflicts_at_birth
  /// The entrance it came in by (index into RunMetrics::entrances; 0 the main one), -1 for a
  /// scripted or placed vehicle.
  std::int32_t entrance = -1;
  /// Of a vehicle from an entrance that must merge (merge_by_m): whether it did.
  MergeState merge = MergeState::none;

  [[nodiscard]] bool removed() const noexcept { return !std::isnan(removed_time_s); }

  [[nodiscard]] bool exited() const noexcept { return !std::isnan(exit_time_s); }
  /// Mean of vx over the trip's sampled steps (0 when none).
  [[nodiscard]] double mean_speed_mps() const noexcept {
    return speed_samples == 0 ? 0.0 : vx_sum_mps / static_cast<double>(speed_samples);
  }
  /// (t_exit - t_entry) - (road_length - x_entry) / v_d; NaN while on the road.
  [[nodiscard]] double delay_s(double road_length_m) const noexcept {
    return (exit_time_s - entry_time_s) - (road_length_m - entry_x_m) / desired_speed_mps;
  }
};

/// One entrance's figures (summary.json's entrances.<name>): its vehicles, from the arrivals
/// to the merge and the exit, and the safety events they took part in.
struct EntranceMetrics {
  std::string name;
  double x_m = 0.0;
  bool merges = false;  ///< it has a merge_by_m: merged and not_merged count
  double merge_by_m = std::numeric_limits<double>::quiet_NaN();
  std::uint64_t arrivals = 0;
  std::uint64_t insertion_backlog = 0;  ///< arrivals waiting there now
  std::uint64_t max_insertion_backlog = 0;
  std::uint64_t vehicles_entered = 0;
  std::uint64_t slowed_entries = 0;
  std::uint64_t vehicles_exited = 0;
  std::uint64_t vehicles_removed = 0;
  std::uint64_t merged = 0;      ///< wholly on the road's cross-section at merge_by_m in time
  std::uint64_t not_merged = 0;  ///< front past merge_by_m before that
  std::uint64_t conflicts_at_birth = 0;
  // Involvements (a pair event counts once for each of its two vehicles that came in here);
  // summed from the trips by Simulator::metrics().
  std::uint64_t collisions = 0;
  std::uint64_t gap_collisions = 0;
  std::uint64_t ttc_events = 0;
  std::uint64_t entrance_zone_collisions = 0;  ///< of collisions: in an entrance zone
  std::uint64_t entrance_zone_gap_collisions = 0;
  std::uint64_t entrance_zone_ttc_events = 0;
  std::uint64_t boundary_events = 0;
  double vx_sum_mps = 0.0;  ///< over its vehicles' sampled steps
  std::uint64_t speed_samples = 0;
  double delay_sum_s = 0.0;  ///< over its exited vehicles
};

/// Adds each trip's events and speeds to the figures of the entrance it came in by (scripted
/// and placed vehicles, entrance -1, to none): the involvement counts of EntranceMetrics.
inline void add_trip_sums(std::vector<EntranceMetrics>& entrances, std::span<const Trip> trips) {
  for (const Trip& t : trips) {
    if (t.entrance < 0 || static_cast<std::size_t>(t.entrance) >= entrances.size()) continue;
    EntranceMetrics& e = entrances[static_cast<std::size_t>(t.entrance)];
    e.collisions += t.collisions;
    e.gap_collisions += t.gap_collisions;
    e.ttc_events += t.ttc_events;
    e.entrance_zone_collisions += t.entrance_collisions;
    e.entrance_zone_gap_collisions += t.entrance_gap_collisions;
    e.entrance_zone_ttc_events += t.entrance_ttc_events;
    e.boundary_events += t.boundary_events;
    e.vx_sum_mps += t.vx_sum_mps;
    e.speed_samples += t.speed_samples;
  }
}

/// Totals of one run (or of the run so far).
struct RunMetrics {
  std::uint64_t steps = 0;
  double simulated_time_s = 0.0;
  /// When a vehicle could not enter because the road was full (on_full = stop), which ended
  /// the run; NaN if it never was.
  double road_full_at_s = std::numeric_limits<double>::quiet_NaN();
  std::uint64_t collisions = 0;
  std::uint64_t boundary_events = 0;
  std::uint64_t vehicles_entered = 0;  ///< inserted at x = 0 (scripted vehicles not included)
  std::uint64_t scripted_vehicles = 0;
  std::uint64_t vehicles_exited = 0;  ///< all vehicles, scripted or inserted, that left the road
  std::uint64_t vehicles_on_road = 0;
  std::uint64_t vehicles_removed = 0;  ///< taken off after a collision (on_collision = remove)
  /// Scripted vehicles taken off at their leave time, and vehicles cleared off the road for one
  /// that Simulator::place() put there.
  std::uint64_t vehicles_left = 0;
  std::uint64_t vehicles_placed = 0;    ///< put on the road between steps (Simulator::place)
  std::uint64_t vehicles_pending = 0;   ///< scripted vehicles whose appear time is still to come
  std::uint64_t arrivals = 0;           ///< demand arrivals so far
  std::uint64_t insertion_backlog = 0;  ///< arrivals waiting at the entrance now
  std::uint64_t max_insertion_backlog = 0;  ///< its maximum over the run
  double vx_sum_mps = 0.0;                  ///< over vehicle-steps
  std::uint64_t vehicle_steps = 0;
  double delay_sum_s = 0.0;      ///< over exited trips
  LatencyHistogram decision_us;  ///< one sample per decision
  /// The samples are amortised (planning in groups: the step's planning wall time times the
  /// threads over its decisions), not the time of each planner call.
  bool amortised_decision_times = false;
  std::uint64_t reused_decisions = 0;  ///< decisions that went on from a kept tree (tree reuse)
  /// Decisions whose search chose a dead end, overruled (planner.avoid_dead_ends).
  std::uint64_t overruled_decisions = 0;
  TreeMetrics trees{};  ///< the search trees behind the decisions
  double wall_time_s = 0.0;
  SafetyMetrics safety{};

  std::uint64_t slowed_entries = 0;  ///< inserted below the departure speed (highest_safe)
  /// Per entrance, the main one (x = 0, `demand`) first, then entrances[] in order.
  std::vector<EntranceMetrics> entrances{};

  /// Vehicles inserted per hour of simulated time (veh/h); NaN before any time passed.
  [[nodiscard]] double inflow_veh_per_h() const noexcept {
    return simulated_time_s > 0.0
               ? static_cast<double>(vehicles_entered) * 3600.0 / simulated_time_s
               : std::numeric_limits<double>::quiet_NaN();
  }
  /// The share of the demand's arrivals that entered; NaN when none arrived.
  [[nodiscard]] double served_share() const noexcept {
    return arrivals == 0 ? std::numeric_limits<double>::quiet_NaN()
                         : static_cast<double>(vehicles_entered) / static_cast<double>(arrivals);
  }

  /// entered + scripted + placed = exited + on the road + removed + left + pending: every
  /// vehicle is accounted for.
  [[nodiscard]] bool vehicles_balance() const noexcept {
    return vehicles_entered + scripted_vehicles + vehicles_placed ==
           vehicles_exited + vehicles_on_road + vehicles_removed + vehicles_left + vehicles_pending;
  }

  [[nodiscard]] std::uint64_t decisions() const noexcept { return decision_us.count(); }
  /// Mean vx over vehicle-steps; NaN when no vehicle was ever on the road.
  [[nodiscard]] double mean_speed_mps() const noexcept {
    return vehicle_steps == 0 ? std::numeric_limits<double>::quiet_NaN()
                              : vx_sum_mps / static_cast<double>(vehicle_steps);
  }
  /// Mean delay over exited vehicles; NaN when none exited.
  [[nodiscard]] double mean_delay_s() const noexcept {
    return vehicles_exited == 0 ? std::numeric_limits<double>::quiet_NaN()
                                : delay_sum_s / static_cast<double>(vehicles_exited);
  }
  /// Simulated seconds per wall-clock second (0 before any wall time was measured).
  [[nodiscard]] double realtime_factor() const noexcept {
    return wall_time_s > 0.0 ? simulated_time_s / wall_time_s : 0.0;
  }
};

}  // namespace lfmcts::highway
