#pragma once
/// @file writers.hpp
/// Output files of a highway run. Each is written whole under a temporary name in the output
/// directory (".<name>.partial") and renamed to its final name only once complete, so a failed
/// run leaves nothing that looks complete; summary.json is renamed last. The streamed files go
/// through an OutputSink (lfmcts/output_sink.hpp): an AtomicFile, or a GzipFile
/// (gzip_stream.hpp, needs zlib) for trajectories.csv.gz and fcd.xml.gz; they can keep every
/// K-th step only (output.every).
///
///   trajectories.csv  time_s,id,x_m,y_m,vx_mps,vy_mps,ax_mps2,ay_mps2,step,action,
///                     desired_speed_mps: one row per vehicle and step (state at time_s, the
///                     accelerations chosen then; action = lanefree action index, -1 if none)
///   fcd.xml           SUMO FCD export: <timestep time> of <vehicle id x y angle type speed pos
///                     lane slope/>; x, y of the front bumper centre (as SUMO writes them),
///                     angle in degrees clockwise from north (+y), 90 = along the road
///   trips.csv         one row per vehicle (see write_trips_csv)
///   summary.json      metrics, effective configuration and library version
///
/// Rows are formatted with std::to_chars (locale-independent, exact) into large stdio buffers.

#include <fcntl.h>
#include <unistd.h>

#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>

#include "../output_sink.hpp"
#include "metrics.hpp"
#include "simulator.hpp"

namespace lfmcts::highway {

/// A file written under a temporary name and renamed on commit(); removed if never committed.
class AtomicFile final : public OutputSink {
 public:
  AtomicFile(std::filesystem::path dir, std::string name)
      : final_(dir / name), temp_(dir / ("." + name + ".partial")) {
    // A fixed temporary name, never followed: whatever is there (a file left by a killed run,
    // a planted symlink) is unlinked, and the new file is created exclusively.
    std::error_code ignored;
    std::filesystem::remove(temp_, ignored);
    const int fd =
        ::open(temp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
    if (fd >= 0) {
      file_ = ::fdopen(fd, "wb");
      if (!file_) ::close(fd);
    }
    if (!file_)
      throw std::runtime_error(
          detail::cat("cannot create ", temp_.string(), ": ",
                      std::error_code(errno, std::generic_category()).message()));
    buffer_ = std::make_unique<char[]>(buffer_size);
    std::setvbuf(file_, buffer_.get(), _IOFBF, buffer_size);
  }
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  ~AtomicFile() {
    if (file_) std::fclose(file_);
    if (!committed_) {
      std::error_code ec;
      std::filesystem::remove(temp_, ec);
    }
  }

  void write(std::string_view text) override {
    if (std::fwrite(text.data(), 1, text.size(), file_) != text.size()) fail("write");
  }

  /// Flushes, closes and renames to the final name.
  void commit() override {
    if (std::fflush(file_) != 0) fail("flush");
    const int rc = std::fclose(file_);
    file_ = nullptr;
    if (rc != 0) fail("close");
    std::filesystem::rename(temp_, final_);
    committed_ = true;
  }

  const std::filesystem::path& path() const noexcept override { return final_; }

 private:
  static constexpr std::size_t buffer_size = std::size_t{1} << 20;
  [[noreturn]] void fail(const char* what) {
    throw std::runtime_error(
        detail::cat("cannot ", what, " ", temp_.string(), ": ",
                    std::error_code(errno, std::generic_category()).message()));
  }
  std::filesystem::path final_;
  std::filesystem::path temp_;
  std::FILE* file_ = nullptr;
  std::unique_ptr<char[]> buffer_;
  bool committed_ = false;
};

/// Opens output file `name` (its final name) in `dir` as a sink.
using SinkMaker = std::function<std::unique_ptr<OutputSink>(const std::filesystem::path& dir,
                                                            const std::string& name)>;

/// The plain SinkMaker: an AtomicFile.
inline std::unique_ptr<OutputSink> plain_sink(const std::filesystem::path& dir,
                                              const std::string& name) {
  return std::make_unique<AtomicFile>(dir, name);
}

namespace detail {
/// Appends fixed-point numbers and text to a line buffer without allocating. Every append is
/// bounded: a number that does not fit in fixed notation (|v| >= 1e15, far beyond any value
/// the validated configurations can reach) is written in shortest round-trip scientific form,
/// a non-finite one as "nan", "inf" or "-inf", and a line that would overflow the buffer
/// throws std::length_error instead of writing past it.
class LineBuilder {
 public:
  void fixed(double v, int precision) {
    if (v == 0.0) v = 0.0;  // no "-0.000"
    if (!std::isfinite(v)) {
      text(std::isnan(v) ? "nan" : (v > 0.0 ? "inf" : "-inf"));
      return;
    }
    const auto r = std::fabs(v) < 1e15 ? std::to_chars(buf_ + pos_, buf_ + sizeof buf_, v,
                                                       std::chars_format::fixed, precision)
                                       : std::to_chars(buf_ + pos_, buf_ + sizeof buf_, v);
    advance(r);
  }
  void integer(long long v) { advance(std::to_chars(buf_ + pos_, buf_ + sizeof buf_, v)); }
  void text(std::string_view s) {
    if (s.size() > sizeof buf_ - pos_) overflow();
    s.copy(buf_ + pos_, s.size());
    pos_ += s.size();
  }
  void clear() { pos_ = 0; }
  std::string_view view() const { return {buf_, pos_}; }

 private:
  void advance(std::to_chars_result r) {
    if (r.ec != std::errc{}) overflow();
    pos_ = static_cast<std::size_t>(r.ptr - buf_);
  }
  [[noreturn]] static void overflow() {
    throw std::length_error("output line longer than 512 bytes (a value out of range)");
  }
  char buf_[512];
  std::size_t pos_ = 0;
};
/// A JSON number, or null for NaN and infinities (undefined measures).
inline nlohmann::ordered_json number_or_null(double v) {
  if (std::isfinite(v)) return v;
  return nullptr;
}
/// The safety measures of the whole road (SafetyMetrics) or of one split (ZoneSafety): the same
/// fields. With metrics.safety = false (`measured` false) only the counts of overlaps are known.
template <class Measures>
nlohmann::ordered_json safety_measures_json(bool measured, std::uint64_t collisions,
                                            const Measures& z) {
  if (!measured)
    return {{"collisions", collisions}, {"collision_pair_steps", z.collision_pair_steps}};
  return {{"collisions", collisions},
          {"collision_pair_steps", z.collision_pair_steps},
          {"gap_collisions", z.gap_collisions},
          {"ttc_events", z.ttc_events},
          {"min_ttc_s", number_or_null(z.min_ttc_s)},
          {"tet_s", z.tet_s},
          {"tit_s2", z.tit_s2},
          {"min_gap_m", number_or_null(z.min_gap_m)},
          {"gap_p01_m", number_or_null(z.gaps.quantile_m(0.01))},
          {"gap_p05_m", number_or_null(z.gaps.quantile_m(0.05))},
          {"gap_samples", z.gaps.count()}};
}
/// The zones of a split, keyed by zone name.
inline nlohmann::ordered_json zones_json(bool measured,
                                         const std::array<ZoneSafety, zone_count>& zones) {
  nlohmann::ordered_json out;
  for (std::size_t z = 0; z < zone_count; ++z)
    out[zone_names[z]] = safety_measures_json(measured, zones[z].collisions, zones[z]);
  return out;
}
}  // namespace detail

/// Streams trajectories.csv during the run.
class TrajectoryCsvWriter final : public StepObserver {
 public:
  /// Writes `file` (e.g. trajectories.csv.gz), keeping steps 0, every, 2 every, ... (every >= 1).
  explicit TrajectoryCsvWriter(std::unique_ptr<OutputSink> file, std::uint64_t every = 1)
      : file_(std::move(file)), every_(every) {
    if (every_ < 1) throw std::invalid_argument("TrajectoryCsvWriter: every must be >= 1");
    file_->write("time_s,id,x_m,y_m,vx_mps,vy_mps,ax_mps2,ay_mps2,step,action,desired_speed_mps\n");
  }
  /// Writes dir/trajectories.csv, every step.
  explicit TrajectoryCsvWriter(const std::filesystem::path& dir)
      : TrajectoryCsvWriter(std::make_unique<AtomicFile>(dir, "trajectories.csv")) {}
  void on_step(const StepView& view) override {
    if (view.step % every_ != 0) return;
    const RingBuffer<AgentState>& agents = *view.agents;
    for (std::size_t i = 0; i < agents.size(); ++i) {
      const AgentState& a = agents[i];
      const lanefree::Vehicle& v = a.vehicle;
      line_.clear();
      line_.fixed(view.time_s, 2);
      line_.text(",");
      line_.integer(v.id);
      line_.text(",");
      line_.fixed(v.px_m, 4);
      line_.text(",");
      line_.fixed(v.py_m, 4);
      line_.text(",");
      line_.fixed(v.vx_mps, 4);
      line_.text(",");
      line_.fixed(v.vy_mps, 4);
      line_.text(",");
      line_.fixed(a.ax_mps2, 2);
      line_.text(",");
      line_.fixed(a.ay_mps2, 2);
      line_.text(",");
      line_.integer(static_cast<long long>(view.step));
      line_.text(",");
      line_.integer(a.action);
      line_.text(",");
      line_.fixed(v.desired_speed_mps, 4);
      line_.text("\n");
      file_->write(line_.view());
    }
  }
  void commit() { file_->commit(); }
  const std::filesystem::path& path() const noexcept { return file_->path(); }

 private:
  std::unique_ptr<OutputSink> file_;
  std::uint64_t every_ = 1;
  detail::LineBuilder line_;
};

/// Streams fcd.xml (SUMO's FCD export format) during the run.
class FcdWriter final : public StepObserver {
 public:
  /// Writes `file` (e.g. fcd.xml.gz), keeping steps 0, every, 2 every, ... (every >= 1);
  /// `planner_type` is written as the type of planner-controlled vehicles.
  FcdWriter(std::unique_ptr<OutputSink> file, std::string planner_type, std::uint64_t every = 1)
      : file_(std::move(file)), planner_type_(std::move(planner_type)), every_(every) {
    if (every_ < 1) throw std::invalid_argument("FcdWriter: every must be >= 1");
    file_->write(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
        "<fcd-export xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
        "xsi:noNamespaceSchemaLocation=\"http://sumo.dlr.de/xsd/fcd_file.xsd\">\n");
  }
  /// Writes dir/fcd.xml, every step.
  FcdWriter(const std::filesystem::path& dir, std::string planner_type)
      : FcdWriter(std::make_unique<AtomicFile>(dir, "fcd.xml"), std::move(planner_type)) {}
  void on_step(const StepView& view) override {
    if (view.step % every_ != 0) return;
    line_.clear();
    line_.text("    <timestep time=\"");
    line_.fixed(view.time_s, 2);
    line_.text("\">\n");
    file_->write(line_.view());
    const RingBuffer<AgentState>& agents = *view.agents;
    for (std::size_t i = 0; i < agents.size(); ++i) {
      const AgentState& a = agents[i];
      const lanefree::Vehicle& v = a.vehicle;
      const double speed = std::hypot(v.vx_mps, v.vy_mps);
      // Heading from the velocity (along the road when standing still).
      const double heading = speed > 0.0 ? std::atan2(v.vy_mps, v.vx_mps) : 0.0;
      double angle_deg = 90.0 - heading * (180.0 / 3.14159265358979323846);
      if (angle_deg < 0.0) angle_deg += 360.0;
      const double front_x = v.px_m + 0.5 * v.length_m * std::cos(heading);
      const double front_y = v.py_m + 0.5 * v.length_m * std::sin(heading);
      line_.clear();
      line_.text("        <vehicle id=\"");
      line_.integer(v.id);
      line_.text("\" x=\"");
      line_.fixed(front_x, 2);
      line_.text("\" y=\"");
      line_.fixed(front_y, 2);
      line_.text("\" angle=\"");
      line_.fixed(angle_deg, 2);
      line_.text("\" type=\"");
      line_.text(a.controller == Controller::planner
                     ? std::string_view(planner_type_)
                     : std::string_view(detail::enum_name(a.controller, detail::controller_names)));
      line_.text("\" speed=\"");
      line_.fixed(speed, 2);
      line_.text("\" pos=\"");
      line_.fixed(v.px_m + 0.5 * v.length_m, 2);
      line_.text("\" lane=\"highway_0\" slope=\"0.00\"/>\n");
      file_->write(line_.view());
    }
    file_->write("    </timestep>\n");
  }
  void commit() {
    file_->write("</fcd-export>\n");
    file_->commit();
  }
  const std::filesystem::path& path() const noexcept { return file_->path(); }

 private:
  std::unique_ptr<OutputSink> file_;
  std::string planner_type_;
  std::uint64_t every_ = 1;
  detail::LineBuilder line_;
};

/// Writes trips.csv: id,controller,entry_time_s,entry_x_m,exit_time_s,desired_speed_mps,
/// mean_speed_mps,travel_time_s,delay_s,collisions,boundary_events,gap_collisions,ttc_events,
/// min_ttc_s,min_gap_m,removed_time_s,entry_speed_mps,entrance_collisions,
/// entrance_gap_collisions,entrance_ttc_events,conflict_at_birth,left_time_s (exit, travel time and
/// delay empty for vehicles that did not exit; min_ttc_s and min_gap_m empty when never measured;
/// removed_time_s empty unless the vehicle was taken off after a collision; the entrance_
/// counts are the part of the vehicle's events in the entrance zone; conflict_at_birth 0 or 1;
/// left_time_s set only for a scripted vehicle taken off at its schedule's leave time).
/// The one writer of the file: the SUMO bridge writes it too, with `controllers` naming each
/// trip's driver (row i gets controllers[i]; empty: each Trip's own controller). With
/// `entrance_names` (a run with entrances besides the main one: their names, the main one's
/// first) two more columns follow, entrance (the name; empty for a scripted vehicle) and merge
/// (merged, not_merged, pending for one still undecided; empty where the entrance has no
/// merge_by_m).
inline void write_trips_csv(OutputSink& file, std::span<const Trip> trips, double road_length_m,
                            std::span<const char* const> controllers = {},
                            std::span<const std::string> entrance_names = {}) {
  if (!controllers.empty() && controllers.size() != trips.size())
    throw std::invalid_argument("write_trips_csv: " + std::to_string(controllers.size()) +
                                " controller names for " + std::to_string(trips.size()) +
                                " trips; allowed none or one per trip");
  file.write(
      "id,controller,entry_time_s,entry_x_m,exit_time_s,desired_speed_mps,mean_speed_mps,"
      "travel_time_s,delay_s,collisions,boundary_events,gap_collisions,ttc_events,min_ttc_s,"
      "min_gap_m,removed_time_s,entry_speed_mps,entrance_collisions,entrance_gap_collisions,"
      "entrance_ttc_events,conflict_at_birth,left_time_s");
  file.write(entrance_names.empty() ? "\n" : ",entrance,merge\n");
  detail::LineBuilder line;
  for (std::size_t i = 0; i < trips.size(); ++i) {
    const Trip& t = trips[i];
    line.clear();
    line.integer(t.id);
    line.text(",");
    line.text(controllers.empty() ? detail::enum_name(t.controller, detail::controller_names)
                                  : controllers[i]);
    line.text(",");
    line.fixed(t.entry_time_s, 4);
    line.text(",");
    line.fixed(t.entry_x_m, 4);
    line.text(",");
    if (t.exited()) line.fixed(t.exit_time_s, 4);
    line.text(",");
    line.fixed(t.desired_speed_mps, 4);
    line.text(",");
    line.fixed(t.mean_speed_mps(), 4);
    line.text(",");
    if (t.exited()) line.fixed(t.exit_time_s - t.entry_time_s, 4);
    line.text(",");
    if (t.exited()) line.fixed(t.delay_s(road_length_m), 4);
    line.text(",");
    line.integer(t.collisions);
    line.text(",");
    line.integer(t.boundary_events);
    line.text(",");
    line.integer(t.gap_collisions);
    line.text(",");
    line.integer(t.ttc_events);
    line.text(",");
    if (std::isfinite(t.min_ttc_s)) line.fixed(t.min_ttc_s, 4);
    line.text(",");
    if (std::isfinite(t.min_gap_m)) line.fixed(t.min_gap_m, 4);
    line.text(",");
    if (t.removed()) line.fixed(t.removed_time_s, 4);
    line.text(",");
    line.fixed(t.entry_speed_mps, 4);
    line.text(",");
    line.integer(t.entrance_collisions);
    line.text(",");
    line.integer(t.entrance_gap_collisions);
    line.text(",");
    line.integer(t.entrance_ttc_events);
    line.text(t.conflict_at_birth ? ",1," : ",0,");
    if (!std::isnan(t.left_time_s)) line.fixed(t.left_time_s, 4);
    if (!entrance_names.empty()) {
      line.text(",");
      if (t.entrance >= 0 && static_cast<std::size_t>(t.entrance) < entrance_names.size())
        line.text(entrance_names[static_cast<std::size_t>(t.entrance)]);
      line.text(t.merge == MergeState::merged       ? ",merged"
                : t.merge == MergeState::not_merged ? ",not_merged"
                : t.merge == MergeState::pending    ? ",pending"
                                                    : ",");
    }
    line.text("\n");
    file.write(line.view());
  }
}

/// summary.json's entrances: one object per entrance, keyed by its name (the main one first).
inline nlohmann::ordered_json entrances_json(const RunMetrics& m) {
  nlohmann::ordered_json out = nlohmann::ordered_json::object();
  for (std::size_t k = 0; k < m.entrances.size(); ++k) {
    const EntranceMetrics& e = m.entrances[k];
    nlohmann::ordered_json j = {
        {"x_m", e.x_m},
        {"arrivals", e.arrivals},
        {"vehicles_entered", e.vehicles_entered},
        {"vehicles_exited", e.vehicles_exited},
        {"vehicles_removed", e.vehicles_removed},
        {"insertion_backlog", e.insertion_backlog},
        {"max_insertion_backlog", e.max_insertion_backlog},
        {"slowed_entries", e.slowed_entries},
        {"mean_speed_mps",
         detail::number_or_null(e.speed_samples == 0
                                    ? std::numeric_limits<double>::quiet_NaN()
                                    : e.vx_sum_mps / static_cast<double>(e.speed_samples))},
        {"mean_delay_s",
         detail::number_or_null(e.vehicles_exited == 0
                                    ? std::numeric_limits<double>::quiet_NaN()
                                    : e.delay_sum_s / static_cast<double>(e.vehicles_exited))},
        {"boundary_events", e.boundary_events},
        {"conflicts_at_birth", e.conflicts_at_birth},
        {"involved",
         {{"collisions", e.collisions},
          {"gap_collisions", e.gap_collisions},
          {"ttc_events", e.ttc_events},
          {"entrance_zone",
           {{"collisions", e.entrance_zone_collisions},
            {"gap_collisions", e.entrance_zone_gap_collisions},
            {"ttc_events", e.entrance_zone_ttc_events}}}}}};
    // The safety split by entrance (metrics.hpp, "Entrances"): pairs whose vehicle behind came
    // in here, and its followers' measures.
    if (k < m.safety.by_entrance.size()) {
      const EntranceSafety& es = m.safety.by_entrance[k];
      nlohmann::ordered_json s =
          detail::safety_measures_json(m.safety.measured, es.all.collisions, es.all);
      s["zones"] = detail::zones_json(m.safety.measured, es.zones);
      j["safety"] = std::move(s);
    }
    if (e.merges) {
      j["merge_by_m"] = e.merge_by_m;
      j["merged"] = e.merged;
      j["not_merged"] = e.not_merged;
    }
    out[e.name] = std::move(j);
  }
  return out;
}

/// The metrics of a run as JSON (NaN, i.e. undefined, becomes null).
inline nlohmann::ordered_json metrics_json(const RunMetrics& m) {
  const SafetyMetrics& sm = m.safety;
  nlohmann::ordered_json safety = detail::safety_measures_json(sm.measured, m.collisions, sm);
  nlohmann::ordered_json zones = detail::zones_json(sm.measured, sm.zones);
  safety["conflicts_at_birth"] = sm.conflicts_at_birth;
  safety["entrance_zone_m"] = sm.entrance_zone_m;
  safety["zones"] = zones;
  return {{"collisions", m.collisions},
          {"boundary_events", m.boundary_events},
          {"mean_speed_mps", detail::number_or_null(m.mean_speed_mps())},
          {"mean_delay_s", detail::number_or_null(m.mean_delay_s())},
          {"vehicles_entered", m.vehicles_entered},
          {"vehicles_exited", m.vehicles_exited},
          {"scripted_vehicles", m.scripted_vehicles},
          {"vehicles_on_road", m.vehicles_on_road},
          {"vehicles_removed", m.vehicles_removed},
          {"vehicles_left", m.vehicles_left},
          {"vehicles_placed", m.vehicles_placed},
          {"vehicles_pending", m.vehicles_pending},
          {"vehicles_balance", m.vehicles_balance()},
          {"arrivals", m.arrivals},
          {"insertion_backlog", m.insertion_backlog},
          {"max_insertion_backlog", m.max_insertion_backlog},
          {"inflow_veh_per_h", detail::number_or_null(m.inflow_veh_per_h())},
          {"served_share", detail::number_or_null(m.served_share())},
          {"slowed_entries", m.slowed_entries},
          {"vehicle_steps", m.vehicle_steps},
          {"steps", m.steps},
          {"simulated_time_s", m.simulated_time_s},
          {"road_full_at_s", detail::number_or_null(m.road_full_at_s)},
          {"decisions", m.decisions()},
          {"reused_decisions", m.reused_decisions},
          {"overruled_decisions", m.overruled_decisions},
          {"trees",
           {{"decisions", m.trees.decisions},
            {"mean_nodes", detail::number_or_null(m.trees.mean_nodes())},
            {"mean_max_depth", detail::number_or_null(m.trees.mean_max_depth())},
            {"max_depth", m.trees.max_depth}}},
          {"mean_decision_us", m.decision_us.mean_us()},
          {"p99_decision_us", m.decision_us.quantile_us(0.99)},
          {"decision_timing", m.amortised_decision_times ? "amortised" : "per_call"},
          {"wall_time_s", m.wall_time_s},
          {"realtime_factor", m.realtime_factor()},
          {"safety", safety},
          {"entrances", entrances_json(m)}};
}

}  // namespace lfmcts::highway
