#pragma once
/// @file config.hpp
/// The highway binary's JSON configuration <-> structs, with validation that names the key.
///
/// Sections: road, simulation, demand, planner, reward, metrics, output and an optional vehicles
/// array (scripted scenarios); every key is optional and defaults to the library's struct defaults
/// (SimulationConfig, DemandConfig, lanefree::PlannerConfig / MdpParams / SearchConfig), so no
/// number is repeated here. Unknown keys, wrong types and out-of-range values throw ConfigError
/// with a one-line message "<key> = <value>: allowed <what>". docs/highway.md lists every key.
///
/// Two keys feed two structs: simulation.time_step_s is both the simulator's step and the MDP's
/// T, planner.visibility_m both the planner's visibility and the simulator's view range.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <sstream>
#include <string>
#include <string_view>

#include "../input.hpp"
#include "planners.hpp"
#include "simulator.hpp"

namespace lfmcts::highway {

/// How the streamed output files are stored.
enum class Compression : std::uint8_t {
  none,  ///< trajectories.csv, fcd.xml, dataset.csv
  gzip,  ///< trajectories.csv.gz, fcd.xml.gz, dataset.csv.gz (gzip_stream.hpp, needs zlib)
};

/// The largest output.every.
inline constexpr std::uint64_t max_output_every = 1'000'000;

/// What is written next to summary.json with --out.
struct OutputConfig {
  bool trajectories = true;  ///< trajectories.csv
  bool fcd = true;           ///< fcd.xml (SUMO FCD export)
  /// dataset.csv: every searched decision as a network training record (nn dataset v2: the
  /// features, chosen action, visit distribution, root Q and value); needs an output folder.
  bool dataset = false;
  /// trajectories.csv and fcd.xml keep steps 0, every, 2 every, ... only (1 .. max_output_every);
  /// summary.json, trips.csv, the metrics and the dataset cover every step.
  std::uint64_t every = 1;
  /// gzip: trajectories.csv.gz, fcd.xml.gz and dataset.csv.gz instead.
  Compression compress = Compression::none;
};

/// The whole configuration of one highway run.
struct HighwayConfig {
  SimulationConfig simulation{};
  PlannerSettings planner{};
  OutputConfig output{};
  std::string description{};
  /// planner.nudging as given in the file, if it was; it must agree with the kind.
  std::optional<bool> requested_nudging{};
};

namespace detail {

using json = nlohmann::ordered_json;

inline std::string show(const json& v) {
  std::string s = v.dump();
  if (s.size() > 60) s = cat(std::string_view(s).substr(0, 57), "...");
  return s;
}

inline std::string join(std::span<const std::string_view> names) {
  std::string out;
  for (std::string_view n : names) (out += out.empty() ? "" : ", ") += n;
  return out;
}

inline void check_object(const json& obj, const std::string& path,
                         std::span<const std::string_view> allowed) {
  if (!obj.is_object()) config_fail(path, show(obj), cat("an object with keys ", join(allowed)));
  for (auto it = obj.begin(); it != obj.end(); ++it)
    if (std::find(allowed.begin(), allowed.end(), it.key()) == allowed.end())
      throw ConfigError(cat("unknown key ", path, path.empty() ? "" : ".", it.key(),
                            ": allowed keys", path.empty() ? "" : " in ", path, ": ",
                            join(allowed)));
}

inline void check_object(const json& obj, const std::string& path,
                         std::initializer_list<std::string_view> allowed) {
  check_object(obj, path, std::span<const std::string_view>(allowed.begin(), allowed.size()));
}

inline const json* member(const json& obj, const char* key) {
  const auto it = obj.find(key);
  return it == obj.end() ? nullptr : &*it;
}

inline void read(const json& obj, const std::string& path, const char* key, double& out) {
  if (const json* v = member(obj, key)) {
    if (!v->is_number()) config_fail(path + "." + key, show(*v), "a number");
    out = v->get<double>();
  }
}

inline void read(const json& obj, const std::string& path, const char* key, bool& out) {
  if (const json* v = member(obj, key)) {
    if (!v->is_boolean()) config_fail(path + "." + key, show(*v), "true or false");
    out = v->get<bool>();
  }
}

inline void read(const json& obj, const std::string& path, const char* key, std::string& out) {
  if (const json* v = member(obj, key)) {
    if (!v->is_string()) config_fail(path + "." + key, show(*v), "a string");
    out = v->get<std::string>();
  }
}

template <class Unsigned>
void read_unsigned(const json& obj, const std::string& path, const char* key, Unsigned& out) {
  if (const json* v = member(obj, key)) {
    const std::string what =
        cat("an integer 0 .. ", std::to_string(std::numeric_limits<Unsigned>::max()));
    if (!v->is_number_integer()) config_fail(path + "." + key, show(*v), what);
    if (v->is_number_unsigned()) {
      const auto u = v->get<std::uint64_t>();
      if (u > std::numeric_limits<Unsigned>::max()) config_fail(path + "." + key, show(*v), what);
      out = static_cast<Unsigned>(u);
    } else {
      if (v->get<std::int64_t>() < 0) config_fail(path + "." + key, show(*v), what);
      out = static_cast<Unsigned>(v->get<std::int64_t>());
    }
  }
}

template <class Enum, std::size_t N>
void read_enum(const json& obj, const std::string& path, const char* key, Enum& out,
               const std::pair<const char*, Enum> (&names)[N]) {
  const json* v = member(obj, key);
  if (!v) return;
  for (const auto& [name, value] : names) {
    if (v->is_string() && v->get<std::string>() == name) {
      out = value;
      return;
    }
  }
  config_fail(path + "." + key, show(*v), "one of " + quoted_names(names, ", "));
}

/// Reads an optional number: null unsets it, a number sets it, an absent key leaves it.
/// Returns whether the key was there.
inline bool read_optional(const json& obj, const std::string& path, const char* key,
                          std::optional<double>& out) {
  const json* f = member(obj, key);
  if (f == nullptr) return false;
  if (f->is_null()) {
    out.reset();
  } else {
    double v = 0.0;
    read(obj, path, key, v);
    out = v;
  }
  return true;
}

inline constexpr std::pair<const char*, ProfileAxis> profile_axis_names[] = {
    {"time", ProfileAxis::time}, {"distance", ProfileAxis::distance}};

inline constexpr std::pair<const char*, ArrivalProcess> arrival_names[] = {
    {"equally_spaced", ArrivalProcess::equally_spaced}, {"poisson", ArrivalProcess::poisson}};

inline constexpr std::pair<const char*, RootActionRule> root_action_names[] = {
    {"most_visits", RootActionRule::most_visits}, {"max_q", RootActionRule::max_q}};
inline constexpr std::pair<const char*, lanefree::PolicyKind> policy_names[] = {
    {"uct", lanefree::PolicyKind::uct},
    {"puct_variant_4", lanefree::PolicyKind::puct_variant_4},
    {"puct_alphazero", lanefree::PolicyKind::puct_alphazero}};
using lfmcts::fpu_mode_names;  // the core's table (core/config.hpp)
inline constexpr std::pair<const char*, lanefree::PriorForm> prior_form_names[] = {
    {"memoized", lanefree::PriorForm::memoized},
    {"batched", lanefree::PriorForm::batched},
    {"precomputed", lanefree::PriorForm::precomputed}};
inline constexpr std::pair<const char*, lanefree::LeafEvaluation> leaf_evaluation_names[] = {
    {"rollout", lanefree::LeafEvaluation::rollout},
    {"network", lanefree::LeafEvaluation::network},
    {"mixed", lanefree::LeafEvaluation::mixed}};

inline constexpr std::pair<const char*, Compression> compression_names[] = {
    {"none", Compression::none}, {"gzip", Compression::gzip}};

/// What output.every allows.
inline constexpr const char* output_every_allowed =
    "an integer 1 .. 1000000 (trajectories.csv and fcd.xml keep steps 0, K, 2K, ...)";

// collision_action_names and full_road_action_names sit beside their enums in metrics.hpp.
inline constexpr std::pair<const char*, lanefree::RewardAccumulation> accumulation_names[] = {
    {"final_state", lanefree::RewardAccumulation::final_state},
    {"discounted_path", lanefree::RewardAccumulation::discounted_path}};
inline constexpr std::pair<const char*, lanefree::RolloutPolicy> rollout_policy_names[] = {
    {"uniform", lanefree::RolloutPolicy::uniform}, {"neutral", lanefree::RolloutPolicy::neutral}};

inline constexpr std::array<std::string_view, 12> reward_keys = {
    "collision_constant_d",   "speed_epsilon_mps",    "field_weight_alpha",
    "collision_weight_beta",  "speed_weight_c",       "field_range_dmax_m",
    "field_standstill_gap_m", "field_time_headway_s", "field_closing_time_s",
    "field_lateral_margin_m", "accumulation",         "discount"};

/// Rewrites a library validation message ("MdpParams.rollout_depth = ...") to the JSON key.
inline std::string to_json_key(std::string message) {
  for (const char* prefix : {"MdpParams.", "SearchConfig.", "PlannerConfig."}) {
    if (message.rfind(prefix, 0) != 0) continue;
    message.erase(0, std::string_view(prefix).size());
    const std::string field = message.substr(0, message.find(' '));
    std::string section = "planner.";
    if (field == "time_step_s") section = "simulation.";
    if (std::find(reward_keys.begin(), reward_keys.end(), field) != reward_keys.end())
      section = "reward.";
    return section + message;
  }
  return message;
}

inline lanefree::Vehicle default_vehicle() {
  return lanefree::Vehicle{};
}

}  // namespace detail

/// Builds a configuration from a parsed JSON document (ConfigError on bad keys, types, values;
/// range checks happen in resolve()).
inline HighwayConfig parse_config(const nlohmann::ordered_json& root) {
  using namespace detail;
  HighwayConfig c;
  check_object(root, "",
               {"description", "road", "simulation", "demand", "planner", "reward", "metrics",
                "output", "vehicles"});
  read(root, "", "description", c.description);
  SimulationConfig& sim = c.simulation;
  if (const json* road = member(root, "road")) {
    check_object(*road, "road", {"length_m", "width_m"});
    read(*road, "road", "length_m", sim.road.length_m);
    read(*road, "road", "width_m", sim.road.width_m);
  }
  if (const json* s = member(root, "simulation")) {
    check_object(
        *s, "simulation",
        {"time_step_s", "duration_s", "seed", "capacity", "threads", "on_collision", "on_full"});
    read(*s, "simulation", "time_step_s", sim.time_step_s);
    read(*s, "simulation", "duration_s", sim.duration_s);
    read_unsigned(*s, "simulation", "seed", sim.seed);
    read_unsigned(*s, "simulation", "capacity", sim.capacity);
    read_unsigned(*s, "simulation", "threads", sim.threads);
    read_enum(*s, "simulation", "on_collision", sim.on_collision, collision_action_names);
    read_enum(*s, "simulation", "on_full", sim.on_full, full_road_action_names);
  }
  if (const json* d = member(root, "demand")) {
    DemandConfig& dm = sim.demand;
    check_object(*d, "demand",
                 {"flow_veh_per_h", "arrival", "departure_speed_mps", "desired_speed_range_mps",
                  "longitudinal_gap_m", "lateral_gap_m", "vehicle_length_m", "vehicle_width_m",
                  "insertion", "reaction_time_s", "entry_speed", "lateral_choice"});
    read(*d, "demand", "flow_veh_per_h", dm.flow_veh_per_h);
    read_enum(*d, "demand", "arrival", dm.arrival, arrival_names);
    read(*d, "demand", "departure_speed_mps", dm.departure_speed_mps);
    if (const json* r = member(*d, "desired_speed_range_mps")) {
      if (!r->is_array() || r->size() != 2 || !(*r)[0].is_number() || !(*r)[1].is_number())
        config_fail("demand.desired_speed_range_mps", show(*r), "[lo, hi], two numbers (m/s)");
      dm.desired_speed_min_mps = (*r)[0].get<double>();
      dm.desired_speed_max_mps = (*r)[1].get<double>();
    }
    read(*d, "demand", "longitudinal_gap_m", dm.longitudinal_gap_m);
    read(*d, "demand", "lateral_gap_m", dm.lateral_gap_m);
    read(*d, "demand", "vehicle_length_m", dm.vehicle_length_m);
    read(*d, "demand", "vehicle_width_m", dm.vehicle_width_m);
    read_enum(*d, "demand", "insertion", dm.insertion, insertion_rule_names);
    read(*d, "demand", "reaction_time_s", dm.reaction_time_s);
    read_enum(*d, "demand", "entry_speed", dm.entry_speed, entry_speed_names);
    read_enum(*d, "demand", "lateral_choice", dm.lateral_choice, lateral_choice_names);
  }
  lanefree::PlannerConfig& pc = c.planner.config;
  if (const json* p = member(root, "planner")) {
    check_object(*p, "planner",
                 {"kind",
                  "model",
                  "iterations",
                  "time_budget_s",
                  "expansion_threshold",
                  "max_nodes",
                  "root_action",
                  "first_play_urgency",
                  "fpu_mode",
                  "fpu_reduction",
                  "fpu_floor",
                  "full_widening_visits",
                  "prior_mix",
                  "policy",
                  "uct_c",
                  "puct_c_b",
                  "puct_c_pb",
                  "alphazero_c",
                  "rollout_depth",
                  "rollout_policy",
                  "normalize_q",
                  "visibility_m",
                  "nudging",
                  "prior_form",
                  "prior_depth",
                  "leaf_evaluation",
                  "value_mix",
                  "tree_reuse",
                  "tree_reuse_position_m",
                  "tree_reuse_speed_mps",
                  "avoid_dead_ends"});
    read(*p, "planner", "kind", c.planner.kind);
    read(*p, "planner", "model", c.planner.model_path);
    read_unsigned(*p, "planner", "iterations", pc.search.iterations);
    read(*p, "planner", "time_budget_s", pc.search.time_budget_s);
    read_unsigned(*p, "planner", "expansion_threshold", pc.search.expansion_threshold);
    read_unsigned(*p, "planner", "max_nodes", pc.search.max_nodes);
    read_enum(*p, "planner", "root_action", pc.search.root_action, root_action_names);
    FpuKeys& fpu = c.planner.fpu;
    read_optional(*p, "planner", "first_play_urgency", fpu.first_play_urgency);
    fpu.mode_given =
        member(*p, "fpu_mode") != nullptr || member(*p, "first_play_urgency") != nullptr;
    fpu.reduction_given = member(*p, "fpu_reduction") != nullptr;
    read_enum(*p, "planner", "fpu_mode", fpu.mode, fpu_mode_names);
    read(*p, "planner", "fpu_reduction", fpu.reduction);
    read_unsigned(*p, "planner", "full_widening_visits", pc.search.full_widening_visits);
    c.planner.full_widening_given = member(*p, "full_widening_visits") != nullptr;
    read(*p, "planner", "prior_mix", pc.search.prior_mix);
    fpu.floor_given = read_optional(*p, "planner", "fpu_floor", fpu.floor);
    read_enum(*p, "planner", "policy", pc.policy, policy_names);
    read(*p, "planner", "uct_c", pc.uct_c);
    read(*p, "planner", "puct_c_b", pc.puct_c_b);
    read(*p, "planner", "puct_c_pb", pc.puct_c_pb);
    read(*p, "planner", "alphazero_c", pc.alphazero_c);
    read_unsigned(*p, "planner", "rollout_depth", pc.mdp.rollout_depth);
    read_enum(*p, "planner", "rollout_policy", pc.mdp.rollout_policy, rollout_policy_names);
    read(*p, "planner", "normalize_q", pc.search.normalize_q);
    read_enum(*p, "planner", "prior_form", c.planner.prior_form, prior_form_names);
    read_unsigned(*p, "planner", "prior_depth", c.planner.prior_depth);
    read_enum(*p, "planner", "leaf_evaluation", c.planner.leaf_evaluation, leaf_evaluation_names);
    read(*p, "planner", "value_mix", c.planner.value_mix);
    read(*p, "planner", "tree_reuse", pc.tree_reuse.enabled);
    read(*p, "planner", "tree_reuse_position_m", pc.tree_reuse.position_tolerance_m);
    read(*p, "planner", "tree_reuse_speed_mps", pc.tree_reuse.speed_tolerance_mps);
    read(*p, "planner", "avoid_dead_ends", pc.avoid_dead_ends);
    read(*p, "planner", "visibility_m", pc.mdp.visibility_m);
    if (member(*p, "nudging")) {
      bool nudging = false;
      read(*p, "planner", "nudging", nudging);
      c.requested_nudging = nudging;
    }
  }
  if (const json* r = member(root, "reward")) {
    check_object(*r, "reward", reward_keys);
    lanefree::MdpParams& m = pc.mdp;
    read(*r, "reward", "collision_constant_d", m.collision_constant_d);
    read(*r, "reward", "speed_epsilon_mps", m.speed_epsilon_mps);
    read(*r, "reward", "field_weight_alpha", m.field_weight_alpha);
    read(*r, "reward", "collision_weight_beta", m.collision_weight_beta);
    read(*r, "reward", "speed_weight_c", m.speed_weight_c);
    read(*r, "reward", "field_range_dmax_m", m.field_range_dmax_m);
    read(*r, "reward", "field_standstill_gap_m", m.field_standstill_gap_m);
    read(*r, "reward", "field_time_headway_s", m.field_time_headway_s);
    read(*r, "reward", "field_closing_time_s", m.field_closing_time_s);
    read(*r, "reward", "field_lateral_margin_m", m.field_lateral_margin_m);
    read_enum(*r, "reward", "accumulation", m.accumulation, accumulation_names);
    read(*r, "reward", "discount", m.discount);
  }
  if (const json* mt = member(root, "metrics")) {
    MetricsConfig& mc = sim.metrics;
    check_object(*mt, "metrics",
                 {"safety", "collision_gap_m", "ttc_threshold_s", "entrance_zone_m"});
    read(*mt, "metrics", "safety", mc.safety);
    read(*mt, "metrics", "collision_gap_m", mc.collision_gap_m);
    read(*mt, "metrics", "ttc_threshold_s", mc.ttc_threshold_s);
    read(*mt, "metrics", "entrance_zone_m", mc.entrance_zone_m);
  }
  if (const json* o = member(root, "output")) {
    check_object(*o, "output", {"trajectories", "fcd", "dataset", "every", "compress"});
    read(*o, "output", "trajectories", c.output.trajectories);
    read(*o, "output", "fcd", c.output.fcd);
    read(*o, "output", "dataset", c.output.dataset);
    if (const json* e = member(*o, "every")) {
      if (!e->is_number_unsigned() || e->get<std::uint64_t>() < 1 ||
          e->get<std::uint64_t>() > max_output_every)
        config_fail("output.every", show(*e), output_every_allowed);
      c.output.every = e->get<std::uint64_t>();
    }
    read_enum(*o, "output", "compress", c.output.compress, compression_names);
  }
  if (const json* vs = member(root, "vehicles")) {
    if (!vs->is_array()) config_fail("vehicles", show(*vs), "an array of vehicle objects");
    for (std::size_t i = 0; i < vs->size(); ++i) {
      const json& v = (*vs)[i];
      const std::string path = cat("vehicles[", std::to_string(i), "]");
      check_object(v, path,
                   {"id", "x_m", "y_m", "vx_mps", "vy_mps", "desired_speed_mps", "length_m",
                    "width_m", "controller", "appear_s", "leave_s", "profile"});
      for (const char* required : {"id", "x_m", "y_m", "vx_mps"})
        if (!member(v, required))
          config_fail(path + "." + required, "(missing)",
                      "a value: id, x_m, y_m and vx_mps are required for every vehicle");
      ScriptedVehicle s;
      s.vehicle = default_vehicle();
      read_unsigned(v, path, "id", s.vehicle.id);
      read(v, path, "x_m", s.vehicle.px_m);
      read(v, path, "y_m", s.vehicle.py_m);
      read(v, path, "vx_mps", s.vehicle.vx_mps);
      read(v, path, "vy_mps", s.vehicle.vy_mps);
      read(v, path, "desired_speed_mps", s.vehicle.desired_speed_mps);
      read(v, path, "length_m", s.vehicle.length_m);
      read(v, path, "width_m", s.vehicle.width_m);
      read_enum(v, path, "controller", s.controller, controller_names);
      read(v, path, "appear_s", s.schedule.appear_s);
      if (const json* l = member(v, "leave_s"); l != nullptr && !l->is_null())
        read(v, path, "leave_s", s.schedule.leave_s);
      if (const json* pr = member(v, "profile")) {
        const std::string ppath = path + ".profile";
        check_object(*pr, ppath, {"over", "points"});
        read_enum(*pr, ppath, "over", s.schedule.over, profile_axis_names);
        const json* pts = member(*pr, "points");
        if (pts == nullptr || !pts->is_array())
          config_fail(ppath + ".points", pts == nullptr ? "(missing)" : show(*pts),
                      "an array of points {at, vx_mps, vy_mps}");
        for (std::size_t k = 0; k < pts->size(); ++k) {
          const json& pt = (*pts)[k];
          const std::string kpath = cat(ppath, ".points[", std::to_string(k), "]");
          check_object(pt, kpath, {"at", "vx_mps", "vy_mps"});
          if (!member(pt, "at")) config_fail(kpath + ".at", "(missing)", "a number (s or m)");
          ProfilePoint point;
          read(pt, kpath, "at", point.at);
          for (const auto& [key, field] : {std::pair{"vx_mps", &ProfilePoint::vx_mps},
                                           std::pair{"vy_mps", &ProfilePoint::vy_mps}})
            if (member(pt, key)) {
              double x = 0.0;
              read(pt, kpath, key, x);
              point.*field = x;
            }
          s.schedule.points.push_back(point);
        }
      }
      sim.vehicles.push_back(s);
    }
  }
  return c;
}

/// Parses JSON text; malformed JSON is a ConfigError with line and column.
inline nlohmann::ordered_json parse_config_json(const std::string& text, const std::string& source);
inline HighwayConfig parse_config_text(const std::string& text, const std::string& source) {
  return parse_config(parse_config_json(text, source));
}

/// Parses JSON text into a document; malformed JSON is a ConfigError with line and column.
inline nlohmann::ordered_json parse_config_json(const std::string& text,
                                                const std::string& source) {
  // An iterative pre-check first: nesting depth, duplicate keys, out-of-range numbers.
  if (const std::string problem = input::json_problem(text); !problem.empty())
    throw ConfigError(source + ": " + problem);
  try {
    return nlohmann::ordered_json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    std::string what = e.what();
    const auto pos = what.find("] ");  // drop nlohmann's "[json.exception.parse_error.101] "
    if (pos != std::string::npos) what = what.substr(pos + 2);
    throw ConfigError(source + ": malformed JSON: " + what);
  }
}

/// Reads a configuration file into a JSON document (not yet checked: see parse_config).
inline nlohmann::ordered_json load_config_json(const std::string& path) {
  std::string text;
  if (const std::string problem =
          input::read_file_bounded(path, input::FileLimits::max_config_bytes, text);
      !problem.empty())
    throw ConfigError("--config = " + path + ": allowed a readable JSON file of at most " +
                      input::byte_text(input::FileLimits::max_config_bytes) + " (" + problem + ")");
  return parse_config_json(text, path);
}

/// Reads and parses a configuration file.
inline HighwayConfig load_config_file(const std::string& path) {
  return parse_config(load_config_json(path));
}

/// Applies one override "section.key=value" (the highway binary's --set) to a configuration
/// document. The value is read as JSON (a number, true/false, null, a quoted string, an array or
/// an object) and otherwise taken as a string, so `planner.policy=uct` works unquoted. The key
/// itself is checked by parse_config afterwards, like any key of a file.
inline void apply_override(nlohmann::ordered_json& root, const std::string& assignment) {
  const auto eq = assignment.find('=');
  const std::string key = assignment.substr(0, eq);
  if (eq == std::string::npos || key.empty() || key.front() == '.' || key.back() == '.' ||
      key.find("..") != std::string::npos)
    throw ConfigError("--set " + assignment +
                      ": allowed KEY=VALUE with KEY a dotted path such as planner.uct_c");
  const std::string text = assignment.substr(eq + 1);
  const std::string problem = input::json_problem(text);
  if (problem.find("nesting") != std::string::npos || problem.find("duplicate") == 0)
    throw ConfigError("--set " + key + ": " + problem);
  nlohmann::ordered_json value =
      problem.empty() ? nlohmann::ordered_json::parse(text, nullptr, false)
                      : nlohmann::ordered_json(nlohmann::ordered_json::value_t::discarded);
  if (value.is_discarded()) value = text;
  if (!root.is_object()) root = nlohmann::ordered_json::object();
  nlohmann::ordered_json* node = &root;
  std::size_t begin = 0;
  for (;;) {
    const auto dot = key.find('.', begin);
    const std::string part = key.substr(begin, dot == std::string::npos ? dot : dot - begin);
    if (dot == std::string::npos) {
      (*node)[part] = std::move(value);
      return;
    }
    nlohmann::ordered_json& child = (*node)[part];
    if (child.is_null()) child = nlohmann::ordered_json::object();
    if (!child.is_object())
      throw ConfigError("--set " + assignment + ": " + key.substr(0, dot) +
                        " is not a section (an object) in the configuration");
    node = &child;
    begin = dot + 1;
  }
}

/// The largest planner.prior_depth (the precomputed prior batch's depth K).
inline constexpr std::size_t max_prior_depth = 5;

/// Applies what the planner kind implies, keeps the shared keys in step and validates the
/// whole configuration (ConfigError naming the JSON key).
inline void resolve(HighwayConfig& c, const PlannerRegistry& registry) {
  const PlannerEntry& entry = registry.at(c.planner.kind);
  c.planner.config.mdp.time_step_s = c.simulation.time_step_s;
  if (entry.prepare) entry.prepare(c.planner);
  if (c.requested_nudging && *c.requested_nudging != c.planner.config.mdp.nudging)
    detail::config_fail("planner.nudging", *c.requested_nudging ? "true" : "false",
                        std::string(c.planner.config.mdp.nudging ? "true" : "false") +
                            " with planner.kind = \"" + c.planner.kind +
                            "\" (the kind decides; e.g. \"mcts\" is front only, "
                            "\"mcts-nudging\" isotropic) or leave it out");
  c.simulation.view_range_m = c.planner.config.mdp.visibility_m;
  if (entry.needs_model && c.planner.model_path.empty())
    detail::config_fail(
        "planner.model", "\"\"",
        "a model file: planner kind \"" + c.planner.kind + "\" needs one (--model FILE)");
  if (c.planner.leaf_evaluation != lanefree::LeafEvaluation::rollout) {
    const char* name = detail::enum_name(c.planner.leaf_evaluation, detail::leaf_evaluation_names);
    if (c.planner.kind != "nn-mcts")
      detail::config_fail("planner.leaf_evaluation", std::string("\"") + name + "\"",
                          "\"rollout\" with planner.kind = \"" + c.planner.kind +
                              "\" (only nn-mcts has a network to evaluate leaves with)");
    if (c.planner.prior_form != lanefree::PriorForm::memoized)
      detail::config_fail("planner.leaf_evaluation", std::string("\"") + name + "\"",
                          std::string("\"rollout\" with planner.prior_form = \"") +
                              detail::enum_name(c.planner.prior_form, detail::prior_form_names) +
                              "\" (the network's values come with the memoized form)");
  }
  if (c.planner.config.tree_reuse.enabled && c.planner.kind != "mcts" &&
      c.planner.kind != "mcts-nudging")
    detail::config_fail("planner.tree_reuse", "true",
                        "false with planner.kind = \"" + c.planner.kind +
                            "\" (tree reuse is for mcts and mcts-nudging)");
  for (const auto& [key, v] :
       {std::pair{"planner.tree_reuse_position_m",
                  c.planner.config.tree_reuse.position_tolerance_m},
        std::pair{"planner.tree_reuse_speed_mps", c.planner.config.tree_reuse.speed_tolerance_mps}})
    if (!(std::isfinite(v) && v >= 0.0 && v <= 100.0))
      detail::config_fail(key, detail::num(v), "a number in [0, 100]");
  if (!(c.planner.value_mix >= 0.0 && c.planner.value_mix <= 1.0))
    detail::config_fail("planner.value_mix", detail::num(c.planner.value_mix),
                        "a number in [0, 1] (the network's weight in mixed leaf evaluation)");
  if (c.output.every < 1 || c.output.every > max_output_every)
    detail::config_fail("output.every", std::to_string(c.output.every),
                        detail::output_every_allowed);
  if (c.planner.prior_depth > max_prior_depth)
    detail::config_fail("planner.prior_depth", std::to_string(c.planner.prior_depth),
                        "0 .. 5 (the precomputed batch holds every state of depth < K: 3616 at "
                        "K = 4, 54241 at 5, 813616 at 6)");
  // The flags' own limits hold for the file's values too.
  if (c.planner.config.search.iterations > 1'000'000'000)
    detail::config_fail("planner.iterations", std::to_string(c.planner.config.search.iterations),
                        "0 .. 1000000000 (0: no limit, with a time budget)");
  if (c.planner.config.search.time_budget_s > 3600.0)
    detail::config_fail("planner.time_budget_s", detail::num(c.planner.config.search.time_budget_s),
                        "0 .. 3600 s per decision");
  if (!input::is_utf8(c.planner.model_path))
    detail::config_fail("planner.model", "(a path that is not UTF-8)",
                        "a path in UTF-8 (it is written to summary.json)");
  c.simulation.validate();
  try {
    c.planner.apply_fpu();
    c.planner.config.validate();
  } catch (const std::invalid_argument& e) {
    throw ConfigError(detail::to_json_key(e.what()));
  }
}

/// The configuration as JSON, every key present (the effective configuration).
inline nlohmann::ordered_json to_json(const HighwayConfig& c) {
  using detail::enum_name;
  using json = nlohmann::ordered_json;
  const SimulationConfig& s = c.simulation;
  const DemandConfig& d = s.demand;
  const lanefree::PlannerConfig& p = c.planner.config;
  const lanefree::MdpParams& m = p.mdp;
  json j;
  if (!c.description.empty()) j["description"] = c.description;
  j["road"] = {{"length_m", s.road.length_m}, {"width_m", s.road.width_m}};
  j["simulation"] = {{"time_step_s", s.time_step_s},
                     {"duration_s", s.duration_s},
                     {"seed", s.seed},
                     {"capacity", s.capacity},
                     {"threads", s.threads},
                     {"on_collision", enum_name(s.on_collision, detail::collision_action_names)},
                     {"on_full", enum_name(s.on_full, detail::full_road_action_names)}};
  j["demand"] = {{"flow_veh_per_h", d.flow_veh_per_h},
                 {"arrival", enum_name(d.arrival, detail::arrival_names)},
                 {"departure_speed_mps", d.departure_speed_mps},
                 {"desired_speed_range_mps", {d.desired_speed_min_mps, d.desired_speed_max_mps}},
                 {"longitudinal_gap_m", d.longitudinal_gap_m},
                 {"lateral_gap_m", d.lateral_gap_m},
                 {"vehicle_length_m", d.vehicle_length_m},
                 {"vehicle_width_m", d.vehicle_width_m},
                 {"insertion", enum_name(d.insertion, detail::insertion_rule_names)},
                 {"reaction_time_s", d.reaction_time_s},
                 {"entry_speed", enum_name(d.entry_speed, detail::entry_speed_names)},
                 {"lateral_choice", enum_name(d.lateral_choice, detail::lateral_choice_names)}};
  json planner = {
      {"kind", c.planner.kind},
      {"model", c.planner.model_path},
      {"iterations", p.search.iterations},
      {"time_budget_s", p.search.time_budget_s},
      {"expansion_threshold", p.search.expansion_threshold},
      {"max_nodes", p.search.max_nodes},
      {"root_action", enum_name(p.search.root_action, detail::root_action_names)},
      {"first_play_urgency", nullptr},
      {"fpu_mode", enum_name(c.planner.fpu.mode, detail::fpu_mode_names)},
      {"fpu_reduction", c.planner.fpu.reduction},
      {"fpu_floor", nullptr},
      {"full_widening_visits", p.search.full_widening_visits},
      {"prior_mix", p.search.prior_mix},
      {"policy", enum_name(p.policy, detail::policy_names)},
      {"uct_c", p.uct_c},
      {"puct_c_b", p.puct_c_b},
      {"puct_c_pb", p.puct_c_pb},
      {"alphazero_c", p.alphazero_c},
      {"rollout_depth", m.rollout_depth},
      {"rollout_policy", enum_name(m.rollout_policy, detail::rollout_policy_names)},
      {"normalize_q", p.search.normalize_q},
      {"visibility_m", m.visibility_m},
      {"nudging", m.nudging},
      {"prior_form", enum_name(c.planner.prior_form, detail::prior_form_names)},
      {"prior_depth", c.planner.prior_depth},
      {"leaf_evaluation", enum_name(c.planner.leaf_evaluation, detail::leaf_evaluation_names)},
      {"value_mix", c.planner.value_mix},
      {"tree_reuse", p.tree_reuse.enabled},
      {"tree_reuse_position_m", p.tree_reuse.position_tolerance_m},
      {"tree_reuse_speed_mps", p.tree_reuse.speed_tolerance_mps},
      {"avoid_dead_ends", p.avoid_dead_ends}};
  if (c.planner.fpu.first_play_urgency)
    planner["first_play_urgency"] = *c.planner.fpu.first_play_urgency;
  if (c.planner.fpu.floor) planner["fpu_floor"] = *c.planner.fpu.floor;
  j["planner"] = planner;
  j["reward"] = {{"collision_constant_d", m.collision_constant_d},
                 {"speed_epsilon_mps", m.speed_epsilon_mps},
                 {"field_weight_alpha", m.field_weight_alpha},
                 {"collision_weight_beta", m.collision_weight_beta},
                 {"speed_weight_c", m.speed_weight_c},
                 {"field_range_dmax_m", m.field_range_dmax_m},
                 {"field_standstill_gap_m", m.field_standstill_gap_m},
                 {"field_time_headway_s", m.field_time_headway_s},
                 {"field_closing_time_s", m.field_closing_time_s},
                 {"field_lateral_margin_m", m.field_lateral_margin_m},
                 {"accumulation", enum_name(m.accumulation, detail::accumulation_names)},
                 {"discount", m.discount}};
  j["metrics"] = {{"safety", s.metrics.safety},
                  {"collision_gap_m", s.metrics.collision_gap_m},
                  {"ttc_threshold_s", s.metrics.ttc_threshold_s},
                  {"entrance_zone_m", s.metrics.entrance_zone_m}};
  j["output"] = {{"trajectories", c.output.trajectories},
                 {"fcd", c.output.fcd},
                 {"dataset", c.output.dataset},
                 {"every", c.output.every},
                 {"compress", enum_name(c.output.compress, detail::compression_names)}};
  json vehicles = json::array();
  for (const ScriptedVehicle& v : s.vehicles) {
    json one = {{"id", v.vehicle.id},
                {"x_m", v.vehicle.px_m},
                {"y_m", v.vehicle.py_m},
                {"vx_mps", v.vehicle.vx_mps},
                {"vy_mps", v.vehicle.vy_mps},
                {"desired_speed_mps", v.vehicle.desired_speed_mps},
                {"length_m", v.vehicle.length_m},
                {"width_m", v.vehicle.width_m},
                {"controller", enum_name(v.controller, detail::controller_names)}};
    // The schedule's keys only where they differ from the defaults, so that a run without
    // schedules prints the configuration it printed before they existed.
    const Schedule& sc = v.schedule;
    if (sc.appear_s != 0.0) one["appear_s"] = sc.appear_s;
    if (std::isfinite(sc.leave_s)) one["leave_s"] = sc.leave_s;
    if (!sc.points.empty()) {
      json points = json::array();
      for (const ProfilePoint& point : sc.points) {
        json pt = {{"at", point.at}};
        if (point.vx_mps) pt["vx_mps"] = *point.vx_mps;
        if (point.vy_mps) pt["vy_mps"] = *point.vy_mps;
        points.push_back(pt);
      }
      one["profile"] = {{"over", enum_name(sc.over, detail::profile_axis_names)},
                        {"points", points}};
    }
    vehicles.push_back(one);
  }
  j["vehicles"] = vehicles;
  return j;
}

}  // namespace lfmcts::highway
