#pragma once
/// @file replay.hpp
/// Replays of highway runs: one self-contained HTML file (data and viewer code inline, no
/// network) that shows the road from above, every vehicle as its rectangle, and the collision
/// and gap-collision events found from the positions. Made during a run (ReplayRecorder, the
/// highway binary's --replay) or afterwards from a run's trajectories.csv and summary.json
/// (read_replay_run, the replay binary). docs/highway.md, section Replay, describes the view.
/// The page itself is viewer.hpp, generated from assets/replay/. The types stay in namespace
/// lfmcts::highway, as when this header was lfmcts/highway/replay.hpp (which still includes it).
///
/// Events, from the positions at every step (not only the kept ones), for each pair, as the
/// simulator counts them (metrics.hpp) but on the states at the step times:
///   collision      onset of strict rectangle overlap (lanefree::rectangles_overlap);
///   gap collision  onset of lateral overlap (|dy| < (w_a + w_b)/2) with a bumper-to-bumper gap
///                  |dx| - (l_a + l_b)/2 below the threshold (summary.json's
///                  config.metrics.collision_gap_m, 2.5 m when absent); an overlap is one too.
/// "Onset": the pair is in that state at this step and was not at the previous step. Each
/// event has the zone of its rear vehicle's centre (entrance when x < the summary's
/// config.metrics.entrance_zone_m, 50 m when absent, or within that distance behind one of
/// config.entrances[]; road otherwise), as metrics.hpp splits the simulator's counts. A
/// vehicle's flags say whether it overlaps another (red), or else is in a gap collision (orange).
///
/// Encoding: every kept step is a frame; per vehicle and frame, x, y, vx, vy, ax and ay are
/// quantised to 16 bits over the run's range of each (error at most half a step, the step is
/// in the file), the action an int8, the event flags a byte; per vehicle, id, desired speed,
/// length, width and controller once. Typed arrays, little-endian, in base64.

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <unordered_map>
#include <utility>
#include <vector>

#include "../highway/config.hpp"
#include "../highway/metrics.hpp"
#include "../highway/safety.hpp"
#include "../highway/simulator.hpp"
#include "../highway/writers.hpp"
#include "../lanefree/actions.hpp"
#include "../lanefree/geometry.hpp"
#include "../version.hpp"
#include "viewer.hpp"

namespace lfmcts::highway {

/// Bad input to a replay (a file that is missing, malformed or of another run): the message
/// names the file, and the line or key, and what is allowed.
class ReplayInputError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// One vehicle at one step, as a replay records it.
struct ReplayVehicle {
  std::uint32_t id = 0;
  double x_m = 0.0;
  double y_m = 0.0;
  double vx_mps = 0.0;
  double vy_mps = 0.0;
  double ax_mps2 = 0.0;
  double ay_mps2 = 0.0;
  std::int32_t action = -1;
  double desired_speed_mps = 0.0;
  double length_m = 3.5;
  double width_m = 1.6;
  Controller controller = Controller::planner;
};

/// A collision or gap-collision onset (see the file comment).
struct ReplayEvent {
  enum class Kind : std::uint8_t { collision, gap };
  Kind kind = Kind::collision;
  std::uint64_t step = 0;
  double time_s = 0.0;
  std::uint32_t rear_id = 0;   ///< the vehicle with the smaller x (the lower id on a tie)
  std::uint32_t front_id = 0;  ///< the other one
  double x_m = 0.0;            ///< midpoint of the two centres
  double y_m = 0.0;
  double gap_m = 0.0;  ///< bumper-to-bumper gap |dx| - (l_a + l_b)/2 (negative when overlapping)
  Zone zone = Zone::road;  ///< of the rear vehicle's centre (see the file comment)
};

/// What to keep and how events are found.
struct ReplayOptions {
  std::size_t every = 1;          ///< keep every K-th step as a frame (plus every event step)
  double gap_threshold_m = 2.5;   ///< gap collision below this bumper-to-bumper gap
  double entrance_zone_m = 50.0;  ///< events whose rear vehicle is at x below this: entrance
  /// The x of the entrances besides the main one (config.entrances[].x_m): [x, x +
  /// entrance_zone_m) behind each is an entrance zone too, as the safety monitor splits.
  std::vector<double> entrance_x_m{};

  /// The zone of a rear vehicle at x.
  [[nodiscard]] Zone zone_at(double x_m) const noexcept {
    return safety::in_entrance_zone(x_m, entrance_zone_m, entrance_x_m) ? Zone::entrance
                                                                        : Zone::road;
  }
};

/// Per-vehicle event flags of a frame.
inline constexpr std::uint8_t replay_flag_gap = 1;      ///< in a gap collision, no overlap
inline constexpr std::uint8_t replay_flag_overlap = 2;  ///< overlapping another vehicle

namespace detail {

/// Standard base64 (RFC 4648, with padding).
inline std::string base64(std::span<const std::uint8_t> bytes) {
  static constexpr char table[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 3 <= bytes.size(); i += 3) {
    const std::uint32_t v = (std::uint32_t{bytes[i]} << 16) | (std::uint32_t{bytes[i + 1]} << 8) |
                            std::uint32_t{bytes[i + 2]};
    out += table[v >> 18];
    out += table[(v >> 12) & 63];
    out += table[(v >> 6) & 63];
    out += table[v & 63];
  }
  if (const std::size_t rest = bytes.size() - i; rest > 0) {
    std::uint32_t v = std::uint32_t{bytes[i]} << 16;
    if (rest == 2) v |= std::uint32_t{bytes[i + 1]} << 8;
    out += table[v >> 18];
    out += table[(v >> 12) & 63];
    out += rest == 2 ? table[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

/// Little-endian bytes of unsigned integers of `Bytes` bytes each, as base64.
template <std::size_t Bytes, class T>
std::string base64_le(std::span<const T> values) {
  std::vector<std::uint8_t> bytes;
  bytes.reserve(values.size() * Bytes);
  for (const T v : values) {
    std::uint64_t u;
    if constexpr (std::is_same_v<T, double>) {
      static_assert(Bytes == 8);
      std::memcpy(&u, &v, 8);
    } else {
      u = static_cast<std::uint64_t>(v);  // two's complement for negative int8 values
    }
    for (std::size_t b = 0; b < Bytes; ++b)
      bytes.push_back(static_cast<std::uint8_t>(u >> (8 * b)));
  }
  return base64(bytes);
}

/// A channel quantised to 16 bits: value = min + q * scale, scale the smallest power of two
/// that spans the range in 65535 steps and min a multiple of it, so that round values (0, 25,
/// 2.5, ...) stay exact and every other value is within scale / 2.
inline nlohmann::ordered_json quantised_channel(std::span<const double> values) {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -lo;
  for (const double v : values) {
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  if (values.empty()) lo = hi = 0.0;
  double scale = std::ldexp(1.0, -30);
  while ((hi - std::floor(lo / scale) * scale) / scale > 65535.0) scale *= 2.0;
  lo = std::floor(lo / scale) * scale;
  std::vector<std::uint16_t> q(values.size());
  for (std::size_t i = 0; i < values.size(); ++i)
    q[i] =
        static_cast<std::uint16_t>(std::clamp(std::lround((values[i] - lo) / scale), 0L, 65535L));
  return {{"min", lo}, {"scale", scale}, {"u16", base64_le<2>(std::span<const std::uint16_t>(q))}};
}

}  // namespace detail

/// One run's replay, built step by step: finds the events at every step, keeps the frames.
class ReplayBuilder {
 public:
  explicit ReplayBuilder(ReplayOptions options = {}) : options_(options) {
    if (options_.every == 0) options_.every = 1;
  }

  /// The vehicles on the road at `step` (time `time_s`); steps come in increasing order.
  void add_step(std::uint64_t step, double time_s, std::span<const ReplayVehicle> vehicles) {
    if (have_step_ && step <= last_step_)
      throw std::logic_error("ReplayBuilder::add_step: steps must increase");
    have_step_ = true;
    last_step_ = step;
    flags_.assign(vehicles.size(), 0);
    const std::size_t events_before = events_.size();
    detect(step, time_s, vehicles);
    const bool onset = events_.size() != events_before;
    if (step % options_.every != 0 && !onset) return;
    frame_steps_.push_back(step);
    frame_times_.push_back(time_s);
    frame_starts_.push_back(static_cast<std::uint32_t>(row_vehicle_.size()));
    for (std::size_t i = 0; i < vehicles.size(); ++i) {
      const ReplayVehicle& v = vehicles[i];
      row_vehicle_.push_back(vehicle_index(v));
      x_.push_back(v.x_m);
      y_.push_back(v.y_m);
      vx_.push_back(v.vx_mps);
      vy_.push_back(v.vy_mps);
      ax_.push_back(v.ax_mps2);
      ay_.push_back(v.ay_mps2);
      action_.push_back(static_cast<std::int8_t>(std::clamp(v.action, -128, 127)));
      row_flags_.push_back(flags_[i]);
    }
  }

  const std::vector<ReplayEvent>& events() const noexcept { return events_; }
  std::size_t frames() const noexcept { return frame_steps_.size(); }
  std::size_t rows() const noexcept { return row_vehicle_.size(); }
  std::size_t vehicles() const noexcept { return ids_.size(); }
  const ReplayOptions& options() const noexcept { return options_; }

  /// The run as the viewer reads it; `summary` is the run's summary.json (header, metrics).
  nlohmann::ordered_json to_json(const nlohmann::ordered_json& summary) const {
    using detail::base64_le;
    using json = nlohmann::ordered_json;
    std::uint64_t collisions = 0, gaps = 0, entrance_collisions = 0, entrance_gaps = 0;
    json events = json::array();
    for (const ReplayEvent& e : events_) {
      (e.kind == ReplayEvent::Kind::collision ? collisions : gaps) += 1;
      if (e.zone == Zone::entrance)
        (e.kind == ReplayEvent::Kind::collision ? entrance_collisions : entrance_gaps) += 1;
      events.push_back({{"kind", e.kind == ReplayEvent::Kind::collision ? "collision" : "gap"},
                        {"step", e.step},
                        {"time_s", e.time_s},
                        {"rear_id", e.rear_id},
                        {"front_id", e.front_id},
                        {"x_m", e.x_m},
                        {"y_m", e.y_m},
                        {"gap_m", e.gap_m},
                        {"zone", zone_names[static_cast<std::size_t>(e.zone)]}});
    }
    std::vector<std::uint8_t> constant(controllers_.size());
    for (std::size_t i = 0; i < controllers_.size(); ++i)
      constant[i] = controllers_[i] != Controller::planner ? 1 : 0;  // constant or scripted
    return {{"summary", summary},
            {"every", options_.every},
            {"gap_threshold_m", options_.gap_threshold_m},
            {"entrance_zone_m", options_.entrance_zone_m},
            {"entrance_x_m", options_.entrance_x_m},
            {"counts",
             {{"frames", frames()},
              {"rows", rows()},
              {"vehicles", vehicles()},
              {"collisions", collisions},
              {"gap_collisions", gaps},
              {"entrance_collisions", entrance_collisions},
              {"entrance_gap_collisions", entrance_gaps}}},
            {"events", events},
            {"frames",
             {{"step_u32", base64_le<4>(std::span<const std::uint64_t>(frame_steps_))},
              {"time_f64", base64_le<8>(std::span<const double>(frame_times_))},
              {"start_u32", base64_le<4>(std::span<const std::uint32_t>(frame_starts_))}}},
            {"vehicles",
             {{"id_u32", base64_le<4>(std::span<const std::uint32_t>(ids_))},
              {"desired_f64", base64_le<8>(std::span<const double>(desired_))},
              {"length_f64", base64_le<8>(std::span<const double>(lengths_))},
              {"width_f64", base64_le<8>(std::span<const double>(widths_))},
              {"constant_u8", base64_le<1>(std::span<const std::uint8_t>(constant))}}},
            {"rows",
             {{"vehicle_u32", base64_le<4>(std::span<const std::uint32_t>(row_vehicle_))},
              {"x", detail::quantised_channel(x_)},
              {"y", detail::quantised_channel(y_)},
              {"vx", detail::quantised_channel(vx_)},
              {"vy", detail::quantised_channel(vy_)},
              {"ax", detail::quantised_channel(ax_)},
              {"ay", detail::quantised_channel(ay_)},
              {"action_i8", base64_le<1>(std::span<const std::int8_t>(action_))},
              {"flags_u8", base64_le<1>(std::span<const std::uint8_t>(row_flags_))}}}};
  }

 private:
  std::uint32_t vehicle_index(const ReplayVehicle& v) {
    const auto [it, inserted] = index_.try_emplace(v.id, static_cast<std::uint32_t>(ids_.size()));
    if (inserted) {
      ids_.push_back(v.id);
      desired_.push_back(v.desired_speed_mps);
      lengths_.push_back(v.length_m);
      widths_.push_back(v.width_m);
      controllers_.push_back(v.controller);
    }
    return it->second;
  }

  // Pairs closer than the longest vehicle plus the gap threshold, by a sweep over x, judged by
  // the safety monitor's pair rule (safety.hpp).
  void detect(std::uint64_t step, double time_s, std::span<const ReplayVehicle> vs) {
    order_.resize(vs.size());
    double longest = 0.0;
    for (std::size_t i = 0; i < vs.size(); ++i) {
      order_[i] = static_cast<std::uint32_t>(i);
      longest = std::max(longest, vs[i].length_m);
    }
    std::sort(order_.begin(), order_.end(), [&](std::uint32_t a, std::uint32_t b) {
      return vs[a].x_m < vs[b].x_m || (vs[a].x_m == vs[b].x_m && vs[a].id < vs[b].id);
    });
    const MetricsConfig rule{.collision_gap_m = options_.gap_threshold_m};
    const double reach = longest + options_.gap_threshold_m;
    for (std::size_t oi = 0; oi < order_.size(); ++oi) {
      const ReplayVehicle& a = vs[order_[oi]];
      for (std::size_t oj = oi + 1; oj < order_.size(); ++oj) {
        const ReplayVehicle& b = vs[order_[oj]];
        const double dx = b.x_m - a.x_m;
        if (!(dx < reach)) break;
        if (!safety::lateral_overlap(b.y_m - a.y_m, a.width_m, b.width_m)) continue;
        const double gap = safety::bumper_gap(dx, a.length_m, b.length_m);
        const bool overlap = gap < 0.0;
        const bool gap_collision = safety::gap_collision(gap, rule);
        if (!gap_collision) continue;  // an overlap is a gap collision too
        const PairKey key{safety::pair_key(a.id, b.id)};
        const std::uint8_t flag = overlap ? replay_flag_overlap : replay_flag_gap;
        flags_[order_[oi]] |= flag;
        flags_[order_[oj]] |= flag;
        const ReplayEvent event{.kind = ReplayEvent::Kind::gap,
                                .step = step,
                                .time_s = time_s,
                                .rear_id = a.id,
                                .front_id = b.id,
                                .x_m = 0.5 * (a.x_m + b.x_m),
                                .y_m = 0.5 * (a.y_m + b.y_m),
                                .gap_m = gap,
                                .zone = options_.zone_at(a.x_m)};
        gaps_.add(key);
        if (!gaps_.held_before(key.key)) events_.push_back(event);
        if (overlap) {
          overlaps_.add(key);
          if (!overlaps_.held_before(key.key)) {
            events_.push_back(event);
            events_.back().kind = ReplayEvent::Kind::collision;
          }
        }
      }
    }
    overlaps_.end_state();
    gaps_.end_state();
  }

  struct PairKey {
    std::uint64_t key;
  };

  ReplayOptions options_;
  bool have_step_ = false;
  std::uint64_t last_step_ = 0;
  std::vector<ReplayEvent> events_;
  // Scratch of one step.
  std::vector<std::uint32_t> order_;
  std::vector<std::uint8_t> flags_;
  OnsetTracker<PairKey> overlaps_, gaps_;
  // Frames.
  std::vector<std::uint64_t> frame_steps_;
  std::vector<double> frame_times_;
  std::vector<std::uint32_t> frame_starts_;
  // Vehicles.
  std::unordered_map<std::uint32_t, std::uint32_t> index_;
  std::vector<std::uint32_t> ids_;
  std::vector<double> desired_, lengths_, widths_;
  std::vector<Controller> controllers_;
  // Rows (one per vehicle and frame).
  std::vector<std::uint32_t> row_vehicle_;
  std::vector<double> x_, y_, vx_, vy_, ax_, ay_;
  std::vector<std::int8_t> action_;
  std::vector<std::uint8_t> row_flags_;
};

namespace detail {
/// summary.json's (or {"config": ...}'s) config.metrics.<key> when present, `fallback`
/// otherwise; a value that is not a finite number >= 0 is a ReplayInputError naming `source`.
inline double replay_metrics_key(const nlohmann::ordered_json& summary, const char* key,
                                 double fallback, const std::string& source) {
  const auto config = summary.find("config");
  if (config == summary.end() || !config->is_object()) return fallback;
  const auto metrics = config->find("metrics");
  if (metrics == config->end() || !metrics->is_object()) return fallback;
  const auto value = metrics->find(key);
  if (value == metrics->end()) return fallback;
  if (!value->is_number() || !std::isfinite(value->get<double>()) || value->get<double>() < 0.0)
    throw ReplayInputError(source + ": config.metrics." + key + " = " + value->dump() +
                           ": allowed a finite number >= 0 (m)");
  return value->get<double>();
}
}  // namespace detail

/// The gap threshold of a run: summary.json's (or {"config": ...}'s) config.metrics.
/// collision_gap_m when present, 2.5 m otherwise. `source` names the file in errors.
inline double replay_gap_threshold_m(const nlohmann::ordered_json& summary,
                                     const std::string& source) {
  return detail::replay_metrics_key(summary, "collision_gap_m", 2.5, source);
}

/// The entrance zone of a run: config.metrics.entrance_zone_m when present, 50 m otherwise
/// (runs made before the zone split had none: their events are split at 50 m too).
inline double replay_entrance_zone_m(const nlohmann::ordered_json& summary,
                                     const std::string& source) {
  return detail::replay_metrics_key(summary, "entrance_zone_m", 50.0, source);
}

/// The x of a run's entrances besides the main one: summary.json's (or {"config": ...}'s)
/// config.entrances[].x_m; none when absent (runs made before entrances existed).
inline std::vector<double> replay_entrance_x_m(const nlohmann::ordered_json& summary,
                                               const std::string& source) {
  std::vector<double> xs;
  const auto config = summary.find("config");
  if (config == summary.end() || !config->is_object()) return xs;
  const auto entrances = config->find("entrances");
  if (entrances == config->end() || entrances->is_null()) return xs;
  if (!entrances->is_array())
    throw ReplayInputError(source + ": config.entrances = " + entrances->dump() +
                           ": allowed an array of entrances");
  for (std::size_t i = 0; i < entrances->size(); ++i) {
    const auto& e = (*entrances)[i];
    const std::string key = source + ": config.entrances[" + std::to_string(i) + "].x_m";
    if (!e.is_object() || !e.contains("x_m"))
      throw ReplayInputError(key + ": missing: allowed a finite number >= 0 (m)");
    const auto& x = e["x_m"];
    if (!x.is_number() || !std::isfinite(x.get<double>()) || x.get<double>() < 0.0)
      throw ReplayInputError(key + " = " + x.dump() + ": allowed a finite number >= 0 (m)");
    xs.push_back(x.get<double>());
  }
  return xs;
}

/// Records a run for its replay (the highway binary's --replay): observe every step, then
/// write() once the run is done.
class ReplayRecorder final : public StepObserver {
 public:
  ReplayRecorder(const HighwayConfig& c, std::size_t every)
      : builder_({.every = every,
                  .gap_threshold_m = replay_gap_threshold_m(
                      nlohmann::ordered_json{{"config", highway::to_json(c)}}, "configuration"),
                  .entrance_zone_m = c.simulation.metrics.entrance_zone_m,
                  .entrance_x_m = entrance_xs(c)}) {}

  void on_step(const StepView& view) override {
    const RingBuffer<AgentState>& agents = *view.agents;
    scratch_.resize(agents.size());
    for (std::size_t i = 0; i < agents.size(); ++i) {
      const AgentState& a = agents[i];
      const lanefree::Vehicle& v = a.vehicle;
      scratch_[i] = {.id = v.id,
                     .x_m = v.px_m,
                     .y_m = v.py_m,
                     .vx_mps = v.vx_mps,
                     .vy_mps = v.vy_mps,
                     .ax_mps2 = a.ax_mps2,
                     .ay_mps2 = a.ay_mps2,
                     .action = a.action,
                     .desired_speed_mps = v.desired_speed_mps,
                     .length_m = v.length_m,
                     .width_m = v.width_m,
                     .controller = a.controller};
    }
    builder_.add_step(view.step, view.time_s, scratch_);
  }

  const ReplayBuilder& builder() const noexcept { return builder_; }

 private:
  static std::vector<double> entrance_xs(const HighwayConfig& c) {
    std::vector<double> xs;
    for (const EntranceConfig& e : c.simulation.entrances) xs.push_back(e.x_m);
    return xs;
  }

  ReplayBuilder builder_;
  std::vector<ReplayVehicle> scratch_;
};

/// Writes the replay HTML of one or two runs (each ReplayBuilder::to_json) to `file`, under a
/// temporary name renamed when complete. Returns the file's size in bytes.
inline std::uintmax_t write_replay_html(const std::filesystem::path& file,
                                        const std::vector<nlohmann::ordered_json>& runs) {
  nlohmann::ordered_json data = {{"format", "lfmcts-replay"},
                                 {"format_version", 1},
                                 {"generator", std::string("lfmcts ") + lfmcts::version_string},
                                 {"action_names", lanefree::action_names},
                                 {"runs", runs}};
  // ASCII only, and no "<" (so no "</script>"): "<" appears only inside JSON strings.
  std::string text = data.dump(-1, ' ', true, nlohmann::json::error_handler_t::replace);
  std::string safe;
  safe.reserve(text.size());
  for (const char ch : text) {
    if (ch == '<')
      safe += "\\u003c";
    else
      safe += ch;
  }
  const std::string_view html = replay::viewer_page();
  const std::string_view marker = replay::viewer_data_marker;
  const std::size_t at = html.find(marker);
  if (at == std::string_view::npos) throw std::logic_error("replay viewer template has no marker");
  const std::filesystem::path dir = file.has_parent_path() ? file.parent_path() : ".";
  AtomicFile out(dir, file.filename().string());
  out.write(html.substr(0, at));
  out.write(safe);
  out.write(html.substr(at + marker.size()));
  out.commit();
  return std::filesystem::file_size(file);
}

/// A file size for people: "734 kB", "12.3 MB".
inline std::string replay_size_text(std::uintmax_t bytes) {
  char buf[32];
  if (bytes < 1000000)
    std::snprintf(buf, sizeof buf, "%.0f kB", static_cast<double>(bytes) / 1e3);
  else
    std::snprintf(buf, sizeof buf, "%.1f MB", static_cast<double>(bytes) / 1e6);
  return buf;
}

namespace detail {

/// The columns of trajectories.csv a replay needs, in the highway's order.
inline constexpr std::array<std::string_view, 11> replay_columns{
    "time_s",  "id",      "x_m",  "y_m",    "vx_mps",           "vy_mps",
    "ax_mps2", "ay_mps2", "step", "action", "desired_speed_mps"};

inline std::vector<std::string_view> split_csv(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    fields.push_back(line.substr(start, comma == std::string_view::npos ? comma : comma - start));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return fields;
}

template <class T>
bool parse_field(std::string_view s, T& out) {
  const char* end = s.data() + s.size();
  const auto [ptr, ec] = std::from_chars(s.data(), end, out);
  if constexpr (std::is_floating_point_v<T>)
    if (ec == std::errc() && !std::isfinite(out)) return false;
  return ec == std::errc() && ptr == end && !s.empty();
}

/// A number at summary[key] (or summary[key][sub]) or a ReplayInputError naming it.
inline double summary_number(const nlohmann::ordered_json& j, const std::string& source,
                             std::initializer_list<const char*> path) {
  const nlohmann::ordered_json* node = &j;
  std::string key;
  for (const char* p : path) {
    key += key.empty() ? p : cat(".", p);
    if (!node->is_object() || !node->contains(p))
      throw ReplayInputError(
          cat(source, ": ", key, " is missing: allowed a summary.json written by highway --out"));
    node = &(*node)[p];
  }
  if (!node->is_number())
    throw ReplayInputError(cat(source, ": ", key, " = ", node->dump(), ": allowed a number"));
  return node->get<double>();
}

}  // namespace detail

/// Reads a finished run (DIR/trajectories.csv and DIR/summary.json, as highway --out writes
/// them) into a replay. Throws ReplayInputError for a missing or malformed file, a missing
/// column, an empty CSV, or a summary.json that does not describe that CSV (its vehicle_steps
/// and mean_speed_mps must be those of the rows, its scripted vehicles those of step 0).
inline ReplayBuilder read_replay_run(const std::filesystem::path& dir, std::size_t every,
                                     nlohmann::ordered_json* summary_out = nullptr) {
  using detail::cat;
  using json = nlohmann::ordered_json;
  const std::string summary_path = (dir / "summary.json").string();
  const std::string csv_path = (dir / "trajectories.csv").string();
  if (!std::filesystem::is_directory(dir))
    throw ReplayInputError(cat(dir.string(), ": not a directory: allowed a run directory ",
                               "(highway --out DIR) with trajectories.csv and summary.json"));
  std::ifstream summary_in(summary_path, std::ios::binary);
  if (!summary_in)
    throw ReplayInputError(
        cat(summary_path, ": cannot open: allowed the summary.json of a finished highway run"));
  json summary;
  try {
    summary = json::parse(summary_in);
  } catch (const nlohmann::json::parse_error& e) {
    std::string what = e.what();
    const auto pos = what.find("] ");
    if (pos != std::string::npos) what = what.substr(pos + 2);
    throw ReplayInputError(cat(summary_path, ": malformed JSON: ", what));
  }
  if (!summary.is_object() || !summary.contains("config") || !summary["config"].is_object())
    throw ReplayInputError(cat(summary_path, ": no \"config\" object: allowed a summary.json ",
                               "written by highway --out"));
  const json& config = summary["config"];
  // output.every > 1 and gzip (written by later versions) are not read here: say so.
  if (const auto o = config.find("output"); o != config.end() && o->is_object()) {
    if (const auto e = o->find("every"); e != o->end() && e->is_number() && *e != 1)
      throw ReplayInputError(
          cat(summary_path, ": config.output.every = ", e->dump(),
              ": allowed 1 (a replay needs every step of trajectories.csv; ",
              "use highway --replay FILE.html --replay-every K during the run)"));
  }
  if (!std::filesystem::exists(csv_path) && std::filesystem::exists(csv_path + ".gz"))
    throw ReplayInputError(cat(csv_path, ".gz: gzip-compressed (output.compress = \"gzip\"): ",
                               "allowed an uncompressed trajectories.csv (gunzip it first)"));
  const double time_step_s =
      detail::summary_number(summary, summary_path, {"config", "simulation", "time_step_s"});
  const double road_length_m =
      detail::summary_number(summary, summary_path, {"config", "road", "length_m"});
  // The road's cross-section: road.width_m, or (a road whose width varies) road.profile.
  if (const auto road = config.find("road");
      road != config.end() && road->is_object() && road->contains("profile")) {
    const json& profile = (*road)["profile"];
    if (!profile.is_array() || profile.size() < 2)
      throw ReplayInputError(cat(summary_path, ": config.road.profile = ", profile.dump(),
                                 ": allowed an array of at least two points"));
    for (const json& p : profile)
      for (const char* k : {"x_m", "right_m", "left_m"})
        if (!p.is_object() || !p.contains(k) || !p[k].is_number())
          throw ReplayInputError(cat(summary_path, ": config.road.profile[].", k,
                                     ": allowed a number in every point"));
  } else {
    detail::summary_number(summary, summary_path, {"config", "road", "width_m"});
  }
  const double vehicle_steps = detail::summary_number(summary, summary_path, {"vehicle_steps"});
  const double length_default =
      detail::summary_number(summary, summary_path, {"config", "demand", "vehicle_length_m"});
  const double width_default =
      detail::summary_number(summary, summary_path, {"config", "demand", "vehicle_width_m"});
  // Scripted vehicles: their sizes and controllers, and their state at step 0 (those that
  // appear later, appear_s > 0, are checked for their sizes only).
  struct Scripted {
    double x, y, vx, length, width;
    Controller controller;
    bool seen = false;
  };
  std::unordered_map<std::uint32_t, Scripted> scripted;
  if (const auto vs = config.find("vehicles"); vs != config.end()) {
    if (!vs->is_array())
      throw ReplayInputError(cat(summary_path, ": config.vehicles = ", vs->dump(),
                                 ": allowed an array of vehicle objects"));
    for (std::size_t i = 0; i < vs->size(); ++i) {
      const json& v = (*vs)[i];
      const std::string key = cat("config.vehicles[", std::to_string(i), "]");
      auto num = [&](const char* k) {
        if (!v.is_object() || !v.contains(k) || !v[k].is_number())
          throw ReplayInputError(cat(summary_path, ": ", key, ".", k, ": allowed a number"));
        return v[k].get<double>();
      };
      Scripted s{num("x_m"),      num("y_m"),     num("vx_mps"),
                 num("length_m"), num("width_m"), Controller::planner};
      if (v.contains("controller") && v["controller"].is_string()) {
        const std::string name = v["controller"].get<std::string>();
        bool known = false;
        for (const auto& [n, c] : detail::controller_names)  // the configuration's own table
          if (name == n) {
            s.controller = c;
            known = true;
          }
        if (!known)
          throw ReplayInputError(cat(summary_path, ": ", key, ".controller = \"", name,
                                     "\": allowed planner, constant or scripted"));
      }
      if (v.contains("appear_s") && v["appear_s"].is_number() && v["appear_s"].get<double>() > 0)
        s.seen = true;  // no row at step 0 to compare
      scripted[static_cast<std::uint32_t>(num("id"))] = s;
    }
  }
  ReplayBuilder builder({.every = every,
                         .gap_threshold_m = replay_gap_threshold_m(summary, summary_path),
                         .entrance_zone_m = replay_entrance_zone_m(summary, summary_path),
                         .entrance_x_m = replay_entrance_x_m(summary, summary_path)});

  std::ifstream in(csv_path, std::ios::binary);
  if (!in)
    throw ReplayInputError(cat(csv_path, ": cannot open: allowed the trajectories.csv of a run ",
                               "(highway --out DIR with output.trajectories true)"));
  std::string line;
  if (!std::getline(in, line) || line.empty() || line == "\r")
    throw ReplayInputError(cat(csv_path, ": empty (no header line): allowed a header ",
                               "time_s,id,x_m,... and one row per vehicle and step"));
  if (!line.empty() && line.back() == '\r') line.pop_back();
  const std::vector<std::string_view> header = detail::split_csv(line);
  std::array<std::size_t, detail::replay_columns.size()> column{};
  std::string missing;
  for (std::size_t c = 0; c < detail::replay_columns.size(); ++c) {
    const auto it = std::find(header.begin(), header.end(), detail::replay_columns[c]);
    if (it == header.end())
      missing += cat(missing.empty() ? "" : ", ", detail::replay_columns[c]);
    else
      column[c] = static_cast<std::size_t>(it - header.begin());
  }
  if (!missing.empty()) {
    std::string all;
    for (const std::string_view c : detail::replay_columns) all += cat(all.empty() ? "" : ",", c);
    throw ReplayInputError(cat(csv_path, ": missing column",
                               missing.find(',') == std::string::npos ? " " : "s ", missing,
                               ": allowed a header with ", all));
  }

  std::vector<ReplayVehicle> step_rows;
  std::uint64_t current_step = 0, rows = 0, line_no = 1;
  double current_time = 0.0, vx_sum = 0.0;
  auto flush = [&] {
    if (!step_rows.empty()) builder.add_step(current_step, current_time, step_rows);
    step_rows.clear();
  };
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    const std::vector<std::string_view> f = detail::split_csv(line);
    const std::string where = cat(csv_path, " line ", std::to_string(line_no));
    if (f.size() != header.size())
      throw ReplayInputError(cat(where, ": ", std::to_string(f.size()), " fields: allowed ",
                                 std::to_string(header.size()), " (one per header column)"));
    double num[11];
    std::uint64_t step = 0, id = 0;
    long long action = 0;
    for (std::size_t c = 0; c < detail::replay_columns.size(); ++c) {
      const std::string_view s = f[column[c]];
      const bool ok = c == 1   ? detail::parse_field(s, id) && id <= 0xffffffffull
                      : c == 8 ? detail::parse_field(s, step)
                      : c == 9 ? detail::parse_field(s, action) && action >= -1 && action < 128
                               : detail::parse_field(s, num[c]);
      if (!ok)
        throw ReplayInputError(cat(where, ": ", detail::replay_columns[c], " = \"", s, "\": ",
                                   c == 1   ? "allowed an unsigned 32-bit integer"
                                   : c == 8 ? "allowed an unsigned integer"
                                   : c == 9 ? "allowed an integer from -1 to 127"
                                            : "allowed a finite number"));
    }
    if (rows > 0 && step < current_step)
      throw ReplayInputError(cat(where, ": step ", std::to_string(step), " after step ",
                                 std::to_string(current_step), ": allowed rows in step order"));
    if (std::abs(num[0] - static_cast<double>(step) * time_step_s) > 0.0051)
      throw ReplayInputError(cat(where, ": time_s = ", f[column[0]], " at step ",
                                 std::to_string(step), ": allowed step x ",
                                 detail::num(time_step_s), " s (config.simulation.time_step_s of ",
                                 summary_path, "): a summary of another run?"));
    if (rows == 0 || step != current_step) {
      flush();
      current_step = step;
      current_time = static_cast<double>(step) * time_step_s;
    }
    ReplayVehicle v{.id = static_cast<std::uint32_t>(id),
                    .x_m = num[2],
                    .y_m = num[3],
                    .vx_mps = num[4],
                    .vy_mps = num[5],
                    .ax_mps2 = num[6],
                    .ay_mps2 = num[7],
                    .action = static_cast<std::int32_t>(action),
                    .desired_speed_mps = num[10],
                    .length_m = length_default,
                    .width_m = width_default,
                    .controller = Controller::planner};
    if (const auto s = scripted.find(v.id); s != scripted.end()) {
      v.length_m = s->second.length;
      v.width_m = s->second.width;
      v.controller = s->second.controller;
      if (step == 0) {
        s->second.seen = true;
        if (std::abs(v.x_m - s->second.x) > 1e-3 || std::abs(v.y_m - s->second.y) > 1e-3 ||
            std::abs(v.vx_mps - s->second.vx) > 1e-3)
          throw ReplayInputError(cat(summary_path, ": config.vehicles id ", std::to_string(v.id),
                                     " starts elsewhere than in ", csv_path,
                                     " (step 0): allowed the summary.json of the same run"));
      }
    }
    if (v.x_m > road_length_m + 1e-6 || v.x_m < -1e-6)
      throw ReplayInputError(cat(where, ": x_m = ", f[column[2]], ": allowed 0 .. ",
                                 detail::num(road_length_m), " (config.road.length_m of ",
                                 summary_path, "): a summary of another run?"));
    step_rows.push_back(v);
    vx_sum += v.vx_mps;
    ++rows;
  }
  if (rows == 0)
    throw ReplayInputError(cat(csv_path, ": no rows after the header: allowed one row per ",
                               "vehicle and step (a run with no vehicle has nothing to replay)"));
  flush();
  if (static_cast<double>(rows) != vehicle_steps)
    throw ReplayInputError(cat(summary_path, ": vehicle_steps = ", detail::num(vehicle_steps),
                               " but ", csv_path, " has ", std::to_string(rows),
                               " rows: allowed the summary.json of the same run"));
  if (summary.contains("mean_speed_mps") && summary["mean_speed_mps"].is_number()) {
    const double mean = vx_sum / static_cast<double>(rows);
    const double expected = summary["mean_speed_mps"].get<double>();
    if (std::abs(mean - expected) > 1e-3)
      throw ReplayInputError(cat(summary_path, ": mean_speed_mps = ", detail::num(expected),
                                 " but the rows of ", csv_path, " average ", detail::num(mean),
                                 " m/s: allowed the summary.json of the same run"));
  }
  for (const auto& [id, s] : scripted)
    if (!s.seen)
      throw ReplayInputError(cat(summary_path, ": config.vehicles id ", std::to_string(id),
                                 " has no row at step 0 in ", csv_path,
                                 ": allowed the summary.json of the same run"));
  if (summary_out) *summary_out = std::move(summary);
  return builder;
}

}  // namespace lfmcts::highway
