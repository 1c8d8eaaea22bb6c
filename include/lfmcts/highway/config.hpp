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
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

#include "../input.hpp"
#include "planners.hpp"
#include "simulator.hpp"

namespace lfmcts::highway {

/// How the streamed output files are stored.
enum class Compression : std::uint8_t {
  none,  ///< trajectories.csv, fcd.xml, dataset.csv
  gzip,  ///< trajectories.csv.gz, fcd.xml.gz, dataset.csv.gz (gzip_stream.hpp, needs zlib)
};

/// Which network inputs a recorded dataset and the Python environment's observations hold.
enum class FeatureChoice : std::uint8_t {
  model,       ///< the set of the planner's network model (nn-mcts, nn), else the paper's
  paper,       ///< the paper's 62 (lanefree::FeatureSet::paper)
  boundaries,  ///< the 62 and the 6 boundary distances (lanefree::FeatureSet::boundaries)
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
  /// The inputs dataset.csv records and the Python environment observes (output_feature_set).
  FeatureChoice features = FeatureChoice::model;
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

/// A [lo, hi] pair of numbers at `key` (the caller checks lo <= hi with its other limits);
/// fails with `allowed` for anything else.
inline std::pair<double, double> read_pair(const json& v, const std::string& key,
                                           const char* allowed) {
  if (!v.is_array() || v.size() != 2 || !v[0].is_number() || !v[1].is_number())
    config_fail(key, show(v), allowed);
  return {v[0].get<double>(), v[1].get<double>()};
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
using nn::precision_names;  // the network's table (nn/mlp.hpp)
inline constexpr std::pair<const char*, lanefree::LeafEvaluation> leaf_evaluation_names[] = {
    {"rollout", lanefree::LeafEvaluation::rollout},
    {"network", lanefree::LeafEvaluation::network},
    {"mixed", lanefree::LeafEvaluation::mixed}};

inline constexpr std::pair<const char*, Compression> compression_names[] = {
    {"none", Compression::none}, {"gzip", Compression::gzip}};
inline constexpr std::pair<const char*, FeatureChoice> feature_choice_names[] = {
    {"model", FeatureChoice::model},
    {"paper", FeatureChoice::paper},
    {"boundaries", FeatureChoice::boundaries}};

/// What output.every allows.
inline constexpr const char* output_every_allowed =
    "an integer 1 .. 1000000 (trajectories.csv and fcd.xml keep steps 0, K, 2K, ...)";

// collision_action_names and full_road_action_names sit beside their enums in metrics.hpp.
inline constexpr std::pair<const char*, lanefree::RewardAccumulation> accumulation_names[] = {
    {"final_state", lanefree::RewardAccumulation::final_state},
    {"discounted_path", lanefree::RewardAccumulation::discounted_path}};
inline constexpr std::pair<const char*, lanefree::LookaheadAnchor> lookahead_anchor_names[] = {
    {"state", lanefree::LookaheadAnchor::state}, {"root", lanefree::LookaheadAnchor::root}};
inline constexpr std::pair<const char*, lanefree::RolloutPolicy> rollout_policy_names[] = {
    {"uniform", lanefree::RolloutPolicy::uniform}, {"neutral", lanefree::RolloutPolicy::neutral}};

inline lanefree::Vehicle default_vehicle() {
  return lanefree::Vehicle{};
}

}  // namespace detail

namespace detail {

// ---------------------------------------------------------------------------------------------
// The configuration keys, declared once. Each section is a table of keys in the order to_json
// writes them: a key's name and where its value lives in the section's target, a HighwayConfig
// (or, for the scripted vehicles' keys vehicles[].*, a ScriptedVehicle): `at`, a generic
// lambda that returns a reference to the field, const or not. The parser derives the
// section's allowed keys from the table and reads each key by its field's type (a number, an
// unsigned integer, a bool, a string, or an enumeration with its name table); to_json writes
// it back the same way. The few keys whose reading says more than their field (flags of what
// was given, a pair of numbers, a bound, null accepted) or that to_json writes only where they
// differ from the default are `custom` entries with their own read and print. Validation of
// ranges is resolve()'s; tests/highway/config.cpp checks that every key of the tables is
// documented in docs/highway.md.

template <class At>
struct Key {
  const char* name;
  At at;
};
template <class At, class Enum, std::size_t N>
struct EnumKey {
  const char* name;
  At at;
  const std::pair<const char*, Enum> (&names)[N];
};
template <class Read, class Print>
struct CustomKey {
  const char* name;
  Read read;    // void(const json& section, const std::string& path, Target&)
  Print print;  // json(const Target&), omitted() for a key to_json leaves out
};

template <class At>
constexpr Key<At> key(const char* name, At at) {
  return {name, at};
}
template <class At, class Enum, std::size_t N>
constexpr EnumKey<At, Enum, N> key(const char* name, At at,
                                   const std::pair<const char*, Enum> (&names)[N]) {
  return {name, at, names};
}
template <class Read, class Print>
constexpr CustomKey<Read, Print> custom(const char* name, Read read, Print print) {
  return {name, read, print};
}

/// What a custom key's print returns for a key that to_json leaves out (print_section skips it).
inline json omitted() {
  return json(json::value_t::discarded);
}

template <class At, class Target>
void read_key(const json& obj, const std::string& path, const Key<At>& k, Target& c) {
  auto& field = k.at(c);
  using F = std::remove_cvref_t<decltype(field)>;
  if constexpr (std::is_same_v<F, double> || std::is_same_v<F, bool> ||
                std::is_same_v<F, std::string>)
    read(obj, path, k.name, field);
  else if constexpr (std::is_unsigned_v<F>)
    read_unsigned(obj, path, k.name, field);
  else
    static_assert(std::is_same_v<F, double>, "a configuration key of an unsupported type");
}
template <class At, class Enum, std::size_t N, class Target>
void read_key(const json& obj, const std::string& path, const EnumKey<At, Enum, N>& k, Target& c) {
  read_enum(obj, path, k.name, k.at(c), k.names);
}
template <class Read, class Print, class Target>
void read_key(const json& obj, const std::string& path, const CustomKey<Read, Print>& k,
              Target& c) {
  k.read(obj, path, c);
}

template <class At, class Target>
json print_key(const Key<At>& k, const Target& c) {
  return json(k.at(c));
}
template <class At, class Enum, std::size_t N, class Target>
json print_key(const EnumKey<At, Enum, N>& k, const Target& c) {
  return json(enum_name(k.at(c), k.names));
}
template <class Read, class Print, class Target>
json print_key(const CustomKey<Read, Print>& k, const Target& c) {
  return k.print(c);
}

/// A section's key names, in the table's order.
template <class... K>
std::vector<std::string_view> key_names(const std::tuple<K...>& keys) {
  return std::apply([](const auto&... k) { return std::vector<std::string_view>{k.name...}; },
                    keys);
}

/// Checks that `obj` (at `path`) is an object with no key outside the table (ConfigError).
template <class... K>
void check_keys(const json& obj, const std::string& path, const std::tuple<K...>& keys) {
  const std::vector<std::string_view> allowed = key_names(keys);
  check_object(obj, path, std::span<const std::string_view>(allowed));
}

/// Reads the table's keys present in `obj` (at `path`, checked by check_keys) into `c`: bad
/// values are a ConfigError naming the key.
template <class... K, class Target>
void read_keys(const json& obj, const std::string& path, const std::tuple<K...>& keys, Target& c) {
  std::apply([&](const auto&... k) { (read_key(obj, path, k, c), ...); }, keys);
}

/// Reads section `name` of `root` (if present) by its table: unknown keys and bad values are a
/// ConfigError naming the key.
template <class... K, class Target>
void read_section(const json& root, const char* name, const std::tuple<K...>& keys, Target& c) {
  const json* s = member(root, name);
  if (s == nullptr) return;
  check_keys(*s, name, keys);
  read_keys(*s, name, keys, c);
}

/// The table's keys of `c` as JSON, in the table's order: every key but those a custom print
/// leaves out (omitted()).
template <class... K, class Target>
json print_section(const std::tuple<K...>& keys, const Target& c) {
  json out = json::object();
  auto put = [&](const auto& k) {
    json v = print_key(k, c);
    if (!v.is_discarded()) out[k.name] = std::move(v);
  };
  std::apply([&](const auto&... k) { (put(k), ...); }, keys);
  return out;
}

/// road.profile as points {x_m, right_m, left_m} (ConfigError naming the bad one).
inline void read_road_profile(const json& road, const std::string& path, lanefree::Road& out) {
  const json* pr = member(road, "profile");
  if (pr == nullptr || pr->is_null()) return;
  const std::string ppath = path + ".profile";
  if (!pr->is_array())
    config_fail(ppath, show(*pr), "an array of points {x_m, right_m, left_m}, or null");
  std::vector<lanefree::RoadPoint> points;
  for (std::size_t k = 0; k < pr->size(); ++k) {
    const json& pt = (*pr)[k];
    const std::string kpath = cat(ppath, "[", std::to_string(k), "]");
    check_object(pt, kpath, {"x_m", "right_m", "left_m"});
    lanefree::RoadPoint p;
    for (const auto& [name, field] : {std::pair{"x_m", &lanefree::RoadPoint::x_m},
                                      std::pair{"right_m", &lanefree::RoadPoint::right_m},
                                      std::pair{"left_m", &lanefree::RoadPoint::left_m}}) {
      if (!member(pt, name)) config_fail(kpath + "." + name, "(missing)", "a number (m)");
      read(pt, kpath, name, p.*field);
    }
    points.push_back(p);
  }
  if (points.empty())
    config_fail(ppath, "[]", "at least two points {x_m, right_m, left_m}, or null");
  out.profile = std::make_shared<const lanefree::RoadProfile>(std::move(points));
}

inline const auto road_keys = std::tuple{
    key(
        "length_m", [](auto& c) -> auto& { return c.simulation.road.length_m; }),
    custom(
        "width_m",
        [](const json& r, const std::string& path, HighwayConfig& c) {
          read(r, path, "width_m", c.simulation.road.width_m);
          const json* pr = member(r, "profile");
          if (member(r, "width_m") != nullptr && pr != nullptr && !pr->is_null())
            config_fail(path + ".width_m", show(*member(r, "width_m")),
                        "no width with road.profile (the profile gives the boundaries): one "
                        "of the two");
        },
        [](const HighwayConfig& c) {
          return c.simulation.road.profile ? omitted() : json(c.simulation.road.width_m);
        }),
    custom(
        "profile",
        [](const json& r, const std::string& path, HighwayConfig& c) {
          read_road_profile(r, path, c.simulation.road);
        },
        [](const HighwayConfig& c) -> json {
          if (!c.simulation.road.profile) return omitted();
          json points = json::array();
          for (const lanefree::RoadPoint& p : c.simulation.road.profile->points())
            points.push_back({{"x_m", p.x_m}, {"right_m", p.right_m}, {"left_m", p.left_m}});
          return points;
        })};

inline const auto simulation_keys = std::tuple{
    key(
        "time_step_s", [](auto& c) -> auto& { return c.simulation.time_step_s; }),
    key(
        "duration_s", [](auto& c) -> auto& { return c.simulation.duration_s; }),
    key(
        "seed", [](auto& c) -> auto& { return c.simulation.seed; }),
    key(
        "capacity", [](auto& c) -> auto& { return c.simulation.capacity; }),
    key(
        "threads", [](auto& c) -> auto& { return c.simulation.threads; }),
    key(
        "on_collision", [](auto& c) -> auto& { return c.simulation.on_collision; },
        collision_action_names),
    key(
        "on_full", [](auto& c) -> auto& { return c.simulation.on_full; }, full_road_action_names)};

/// The keys of a demand (section demand, and entrances[].demand): a DemandConfig.
inline const auto demand_keys = std::tuple{
    key(
        "flow_veh_per_h", [](auto& c) -> auto& { return c.flow_veh_per_h; }),
    key(
        "arrival", [](auto& c) -> auto& { return c.arrival; }, arrival_names),
    key(
        "departure_speed_mps", [](auto& c) -> auto& { return c.departure_speed_mps; }),
    custom(
        "desired_speed_range_mps",
        [](const json& d, const std::string& path, DemandConfig& c) {
          if (const json* r = member(d, "desired_speed_range_mps")) {
            std::tie(c.desired_speed_min_mps, c.desired_speed_max_mps) =
                read_pair(*r, path + ".desired_speed_range_mps", "[lo, hi], two numbers (m/s)");
          }
        },
        [](const DemandConfig& c) {
          return json::array({c.desired_speed_min_mps, c.desired_speed_max_mps});
        }),
    key(
        "longitudinal_gap_m", [](auto& c) -> auto& { return c.longitudinal_gap_m; }),
    key(
        "lateral_gap_m", [](auto& c) -> auto& { return c.lateral_gap_m; }),
    key(
        "vehicle_length_m", [](auto& c) -> auto& { return c.vehicle_length_m; }),
    key(
        "vehicle_width_m", [](auto& c) -> auto& { return c.vehicle_width_m; }),
    key(
        "insertion", [](auto& c) -> auto& { return c.insertion; }, insertion_rule_names),
    key(
        "reaction_time_s", [](auto& c) -> auto& { return c.reaction_time_s; }),
    key(
        "entry_speed", [](auto& c) -> auto& { return c.entry_speed; }, entry_speed_names),
    key(
        "lateral_choice", [](auto& c) -> auto& { return c.lateral_choice; }, lateral_choice_names)};

/// A JSON number, or null for an unset optional.
inline json optional_number(const std::optional<double>& v) {
  return v ? json(*v) : json(nullptr);
}

inline const auto planner_keys = std::tuple{
    key(
        "kind", [](auto& c) -> auto& { return c.planner.kind; }),
    key(
        "model", [](auto& c) -> auto& { return c.planner.model_path; }),
    key(
        "iterations", [](auto& c) -> auto& { return c.planner.config.search.iterations; }),
    key(
        "time_budget_s", [](auto& c) -> auto& { return c.planner.config.search.time_budget_s; }),
    key(
        "expansion_threshold",
        [](auto& c) -> auto& { return c.planner.config.search.expansion_threshold; }),
    key(
        "max_nodes", [](auto& c) -> auto& { return c.planner.config.search.max_nodes; }),
    key(
        "root_action", [](auto& c) -> auto& { return c.planner.config.search.root_action; },
        root_action_names),
    custom(
        "first_play_urgency",
        [](const json& p, const std::string& path, HighwayConfig& c) {
          if (read_optional(p, path, "first_play_urgency", c.planner.fpu.first_play_urgency))
            c.planner.fpu.mode_given = true;
        },
        [](const HighwayConfig& c) { return optional_number(c.planner.fpu.first_play_urgency); }),
    custom(
        "fpu_mode",
        [](const json& p, const std::string& path, HighwayConfig& c) {
          if (member(p, "fpu_mode") != nullptr) c.planner.fpu.mode_given = true;
          read_enum(p, path, "fpu_mode", c.planner.fpu.mode, fpu_mode_names);
        },
        [](const HighwayConfig& c) { return json(enum_name(c.planner.fpu.mode, fpu_mode_names)); }),
    custom(
        "fpu_reduction",
        [](const json& p, const std::string& path, HighwayConfig& c) {
          c.planner.fpu.reduction_given = member(p, "fpu_reduction") != nullptr;
          read(p, path, "fpu_reduction", c.planner.fpu.reduction);
        },
        [](const HighwayConfig& c) { return json(c.planner.fpu.reduction); }),
    custom(
        "fpu_floor",
        [](const json& p, const std::string& path, HighwayConfig& c) {
          c.planner.fpu.floor_given = read_optional(p, path, "fpu_floor", c.planner.fpu.floor);
        },
        [](const HighwayConfig& c) { return optional_number(c.planner.fpu.floor); }),
    custom(
        "full_widening_visits",
        [](const json& p, const std::string& path, HighwayConfig& c) {
          read_unsigned(p, path, "full_widening_visits",
                        c.planner.config.search.full_widening_visits);
          c.planner.full_widening_given = member(p, "full_widening_visits") != nullptr;
        },
        [](const HighwayConfig& c) { return json(c.planner.config.search.full_widening_visits); }),
    key(
        "prior_mix", [](auto& c) -> auto& { return c.planner.config.search.prior_mix; }),
    key(
        "avoid_proven_losses",
        [](auto& c) -> auto& { return c.planner.config.search.avoid_proven_losses; }),
    key(
        "policy", [](auto& c) -> auto& { return c.planner.config.policy; }, policy_names),
    key(
        "uct_c", [](auto& c) -> auto& { return c.planner.config.uct_c; }),
    key(
        "puct_c_b", [](auto& c) -> auto& { return c.planner.config.puct_c_b; }),
    key(
        "puct_c_pb", [](auto& c) -> auto& { return c.planner.config.puct_c_pb; }),
    key(
        "alphazero_c", [](auto& c) -> auto& { return c.planner.config.alphazero_c; }),
    key(
        "rollout_depth", [](auto& c) -> auto& { return c.planner.config.mdp.rollout_depth; }),
    key(
        "rollout_policy", [](auto& c) -> auto& { return c.planner.config.mdp.rollout_policy; },
        rollout_policy_names),
    key(
        "normalize_q", [](auto& c) -> auto& { return c.planner.config.search.normalize_q; }),
    key(
        "visibility_m", [](auto& c) -> auto& { return c.planner.config.mdp.visibility_m; }),
    custom(
        "nudging",
        [](const json& p, const std::string& path, HighwayConfig& c) {
          if (member(p, "nudging")) {
            bool nudging = false;
            read(p, path, "nudging", nudging);
            c.requested_nudging = nudging;
          }
        },
        [](const HighwayConfig& c) { return json(c.planner.config.mdp.nudging); }),
    key(
        "prior_form", [](auto& c) -> auto& { return c.planner.prior_form; }, prior_form_names),
    key(
        "prior_depth", [](auto& c) -> auto& { return c.planner.prior_depth; }),
    key(
        "network_precision", [](auto& c) -> auto& { return c.planner.network_precision; },
        precision_names),
    key(
        "leaf_evaluation", [](auto& c) -> auto& { return c.planner.leaf_evaluation; },
        leaf_evaluation_names),
    key(
        "value_mix", [](auto& c) -> auto& { return c.planner.value_mix; }),
    key(
        "tree_reuse", [](auto& c) -> auto& { return c.planner.config.tree_reuse.enabled; }),
    key(
        "tree_reuse_position_m",
        [](auto& c) -> auto& { return c.planner.config.tree_reuse.position_tolerance_m; }),
    key(
        "tree_reuse_speed_mps",
        [](auto& c) -> auto& { return c.planner.config.tree_reuse.speed_tolerance_mps; }),
    key(
        "avoid_dead_ends", [](auto& c) -> auto& { return c.planner.config.avoid_dead_ends; }),
    key(
        "vehicle_batch", [](auto& c) -> auto& { return c.simulation.vehicle_batch; })};

inline const auto reward_key_table = std::tuple{
    key(
        "collision_constant_d",
        [](auto& c) -> auto& { return c.planner.config.mdp.collision_constant_d; }),
    key(
        "speed_epsilon_mps",
        [](auto& c) -> auto& { return c.planner.config.mdp.speed_epsilon_mps; }),
    key(
        "field_weight_alpha",
        [](auto& c) -> auto& { return c.planner.config.mdp.field_weight_alpha; }),
    key(
        "collision_weight_beta",
        [](auto& c) -> auto& { return c.planner.config.mdp.collision_weight_beta; }),
    key(
        "speed_weight_c", [](auto& c) -> auto& { return c.planner.config.mdp.speed_weight_c; }),
    key(
        "field_range_dmax_m",
        [](auto& c) -> auto& { return c.planner.config.mdp.field_range_dmax_m; }),
    key(
        "field_standstill_gap_m",
        [](auto& c) -> auto& { return c.planner.config.mdp.field_standstill_gap_m; }),
    key(
        "field_time_headway_s",
        [](auto& c) -> auto& { return c.planner.config.mdp.field_time_headway_s; }),
    key(
        "field_closing_time_s",
        [](auto& c) -> auto& { return c.planner.config.mdp.field_closing_time_s; }),
    key(
        "field_lateral_margin_m",
        [](auto& c) -> auto& { return c.planner.config.mdp.field_lateral_margin_m; }),
    key(
        "accumulation", [](auto& c) -> auto& { return c.planner.config.mdp.accumulation; },
        accumulation_names),
    key(
        "discount", [](auto& c) -> auto& { return c.planner.config.mdp.discount; }),
    key(
        "boundary_lookahead_s",
        [](auto& c) -> auto& { return c.planner.config.mdp.boundary_lookahead_s; }),
    key(
        "boundary_lookahead_from",
        [](auto& c) -> auto& { return c.planner.config.mdp.boundary_lookahead_from; },
        lookahead_anchor_names)};

inline const auto metrics_keys = std::tuple{
    key(
        "safety", [](auto& c) -> auto& { return c.simulation.metrics.safety; }),
    key(
        "collision_gap_m", [](auto& c) -> auto& { return c.simulation.metrics.collision_gap_m; }),
    key(
        "ttc_threshold_s", [](auto& c) -> auto& { return c.simulation.metrics.ttc_threshold_s; }),
    key(
        "entrance_zone_m", [](auto& c) -> auto& { return c.simulation.metrics.entrance_zone_m; })};

inline const auto output_keys = std::tuple{
    key(
        "trajectories", [](auto& c) -> auto& { return c.output.trajectories; }),
    key(
        "fcd", [](auto& c) -> auto& { return c.output.fcd; }),
    key(
        "dataset", [](auto& c) -> auto& { return c.output.dataset; }),
    custom(
        "every",
        [](const json& o, const std::string&, HighwayConfig& c) {
          if (const json* e = member(o, "every")) {
            if (!e->is_number_unsigned() || e->get<std::uint64_t>() < 1 ||
                e->get<std::uint64_t>() > max_output_every)
              config_fail("output.every", show(*e), output_every_allowed);
            c.output.every = e->get<std::uint64_t>();
          }
        },
        [](const HighwayConfig& c) { return json(c.output.every); }),
    key(
        "compress", [](auto& c) -> auto& { return c.output.compress; }, compression_names),
    key(
        "features", [](auto& c) -> auto& { return c.output.features; }, feature_choice_names)};

/// Reads a scripted vehicle's `profile` (if present) into its schedule.
inline void read_profile(const json& v, const std::string& path, Schedule& schedule) {
  const json* pr = member(v, "profile");
  if (pr == nullptr) return;
  const std::string ppath = path + ".profile";
  check_object(*pr, ppath, {"over", "points"});
  read_enum(*pr, ppath, "over", schedule.over, profile_axis_names);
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
    for (const auto& [key, field] :
         {std::pair{"vx_mps", &ProfilePoint::vx_mps}, std::pair{"vy_mps", &ProfilePoint::vy_mps}})
      if (member(pt, key)) {
        double x = 0.0;
        read(pt, kpath, key, x);
        point.*field = x;
      }
    schedule.points.push_back(point);
  }
}

/// A schedule's profile as JSON; omitted() when it has no point.
inline json print_profile(const Schedule& schedule) {
  if (schedule.points.empty()) return omitted();
  json points = json::array();
  for (const ProfilePoint& point : schedule.points) {
    json pt = {{"at", point.at}};
    if (point.vx_mps) pt["vx_mps"] = *point.vx_mps;
    if (point.vy_mps) pt["vy_mps"] = *point.vy_mps;
    points.push_back(pt);
  }
  return {{"over", enum_name(schedule.over, profile_axis_names)}, {"points", points}};
}

/// The keys of one scripted vehicle, vehicles[i] (a ScriptedVehicle); id, x_m, y_m and vx_mps
/// are required (parse_config). to_json writes the schedule's keys only where they differ from
/// the defaults, so that a run without schedules prints the configuration it printed before
/// they existed; leave_s may be null, never (its default).
inline const auto vehicle_keys = std::tuple{
    key(
        "id", [](auto& s) -> auto& { return s.vehicle.id; }),
    key(
        "x_m", [](auto& s) -> auto& { return s.vehicle.px_m; }),
    key(
        "y_m", [](auto& s) -> auto& { return s.vehicle.py_m; }),
    key(
        "vx_mps", [](auto& s) -> auto& { return s.vehicle.vx_mps; }),
    key(
        "vy_mps", [](auto& s) -> auto& { return s.vehicle.vy_mps; }),
    key(
        "desired_speed_mps", [](auto& s) -> auto& { return s.vehicle.desired_speed_mps; }),
    key(
        "length_m", [](auto& s) -> auto& { return s.vehicle.length_m; }),
    key(
        "width_m", [](auto& s) -> auto& { return s.vehicle.width_m; }),
    key(
        "controller", [](auto& s) -> auto& { return s.controller; }, controller_names),
    custom(
        "appear_s",
        [](const json& v, const std::string& path, ScriptedVehicle& s) {
          read(v, path, "appear_s", s.schedule.appear_s);
        },
        [](const ScriptedVehicle& s) {
          return s.schedule.appear_s != 0.0 ? json(s.schedule.appear_s) : omitted();
        }),
    custom(
        "leave_s",
        [](const json& v, const std::string& path, ScriptedVehicle& s) {
          if (const json* l = member(v, "leave_s"); l != nullptr && !l->is_null())
            read(v, path, "leave_s", s.schedule.leave_s);
        },
        [](const ScriptedVehicle& s) {
          return std::isfinite(s.schedule.leave_s) ? json(s.schedule.leave_s) : omitted();
        }),
    custom(
        "profile",
        [](const json& v, const std::string& path, ScriptedVehicle& s) {
          read_profile(v, path, s.schedule);
        },
        [](const ScriptedVehicle& s) { return print_profile(s.schedule); })};

/// The keys of one entrance, entrances[i] (an EntranceConfig); name, x_m and
/// demand.flow_veh_per_h are required (parse_config).
inline const auto entrance_keys = std::tuple{
    key(
        "name", [](auto& e) -> auto& { return e.name; }),
    key(
        "x_m", [](auto& e) -> auto& { return e.x_m; }),
    custom(
        "y_range_m",
        [](const json& e, const std::string& path, EntranceConfig& c) {
          const json* r = member(e, "y_range_m");
          if (r == nullptr || r->is_null()) return;
          const auto [lo, hi] =
              read_pair(*r, path + ".y_range_m",
                        "[lo, hi], two numbers (m), or null (the road's cross-section there)");
          c.y_range_m = lanefree::LateralBounds{lo, hi};
        },
        [](const EntranceConfig& c) {
          return c.y_range_m ? json::array({c.y_range_m->lo_m, c.y_range_m->hi_m}) : json(nullptr);
        }),
    custom(
        "merge_by_m",
        [](const json& e, const std::string& path, EntranceConfig& c) {
          read_optional(e, path, "merge_by_m", c.merge_by_m);
        },
        [](const EntranceConfig& c) { return optional_number(c.merge_by_m); }),
    custom(
        "demand",
        [](const json& e, const std::string& path, EntranceConfig& c) {
          const json* d = member(e, "demand");
          const std::string dpath = path + ".demand";
          if (d == nullptr || !d->is_object() || member(*d, "flow_veh_per_h") == nullptr)
            config_fail(dpath + ".flow_veh_per_h", "(missing)",
                        "a number (veh/h): every entrance has its own demand");
          check_keys(*d, dpath, demand_keys);
          read_keys(*d, dpath, demand_keys, c.demand);
        },
        [](const EntranceConfig& c) { return print_section(demand_keys, c.demand); })};

/// Rewrites a library validation message ("MdpParams.rollout_depth = ...") to the JSON key.
inline std::string to_json_key(std::string message) {
  for (const char* prefix : {"MdpParams.", "SearchConfig.", "PlannerConfig."}) {
    if (message.rfind(prefix, 0) != 0) continue;
    message.erase(0, std::string_view(prefix).size());
    const std::string field = message.substr(0, message.find(' '));
    std::string section = "planner.";
    if (field == "time_step_s") section = "simulation.";
    const std::vector<std::string_view> reward = key_names(reward_key_table);
    if (std::find(reward.begin(), reward.end(), field) != reward.end()) section = "reward.";
    return section + message;
  }
  return message;
}

}  // namespace detail

/// Every key of the configuration's sections as "section.key" (the key tables' order); the
/// vehicles' keys are "vehicles[].key". For documentation checks and tools.
inline std::vector<std::string> config_keys() {
  std::vector<std::string> out;
  auto add = [&](const char* section, const auto& table) {
    for (std::string_view k : detail::key_names(table))
      out.push_back(std::string(section) + "." + std::string(k));
  };
  add("road", detail::road_keys);
  add("simulation", detail::simulation_keys);
  add("demand", detail::demand_keys);
  add("planner", detail::planner_keys);
  add("reward", detail::reward_key_table);
  add("metrics", detail::metrics_keys);
  add("output", detail::output_keys);
  add("vehicles[]", detail::vehicle_keys);
  add("entrances[]", detail::entrance_keys);
  return out;
}

/// Builds a configuration from a parsed JSON document (ConfigError on bad keys, types, values;
/// range checks happen in resolve()).
inline HighwayConfig parse_config(const nlohmann::ordered_json& root) {
  using namespace detail;
  HighwayConfig c;
  check_object(root, "",
               {"description", "road", "simulation", "demand", "planner", "reward", "metrics",
                "output", "vehicles", "entrances"});
  read(root, "", "description", c.description);
  SimulationConfig& sim = c.simulation;
  read_section(root, "road", road_keys, c);
  read_section(root, "simulation", simulation_keys, c);
  read_section(root, "demand", demand_keys, c.simulation.demand);
  read_section(root, "planner", planner_keys, c);
  read_section(root, "reward", reward_key_table, c);
  read_section(root, "metrics", metrics_keys, c);
  read_section(root, "output", output_keys, c);
  if (const json* vs = member(root, "vehicles")) {
    if (!vs->is_array()) config_fail("vehicles", show(*vs), "an array of vehicle objects");
    for (std::size_t i = 0; i < vs->size(); ++i) {
      const json& v = (*vs)[i];
      const std::string path = cat("vehicles[", std::to_string(i), "]");
      check_keys(v, path, vehicle_keys);
      for (const char* required : {"id", "x_m", "y_m", "vx_mps"})
        if (!member(v, required))
          config_fail(path + "." + required, "(missing)",
                      "a value: id, x_m, y_m and vx_mps are required for every vehicle");
      ScriptedVehicle s;
      s.vehicle = default_vehicle();
      read_keys(v, path, vehicle_keys, s);
      sim.vehicles.push_back(s);
    }
  }
  if (const json* es = member(root, "entrances")) {
    if (!es->is_array()) config_fail("entrances", show(*es), "an array of entrance objects");
    for (std::size_t i = 0; i < es->size(); ++i) {
      const json& e = (*es)[i];
      const std::string path = cat("entrances[", std::to_string(i), "]");
      check_keys(e, path, entrance_keys);
      for (const char* required : {"name", "x_m"})
        if (!member(e, required))
          config_fail(path + "." + required, "(missing)",
                      "a value: name, x_m and demand are required for every entrance");
      EntranceConfig entrance;
      read_keys(e, path, entrance_keys, entrance);
      sim.entrances.push_back(std::move(entrance));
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
  if (c.planner.network_precision != nn::Precision::float32) {
    if (!entry.needs_model)
      detail::config_fail("planner.network_precision", "\"bf16\"",
                          "\"float32\" with planner.kind = \"" + c.planner.kind +
                              "\" (only nn-mcts and nn run a network)");
    if (!nn::precision_supported(c.planner.network_precision))
      detail::config_fail("planner.network_precision", "\"bf16\"",
                          "\"float32\" on this machine, which has no AVX-512 BF16");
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
  using json = nlohmann::ordered_json;
  json j;
  if (!c.description.empty()) j["description"] = c.description;
  j["road"] = detail::print_section(detail::road_keys, c);
  j["simulation"] = detail::print_section(detail::simulation_keys, c);
  j["demand"] = detail::print_section(detail::demand_keys, c.simulation.demand);
  j["planner"] = detail::print_section(detail::planner_keys, c);
  j["reward"] = detail::print_section(detail::reward_key_table, c);
  j["metrics"] = detail::print_section(detail::metrics_keys, c);
  j["output"] = detail::print_section(detail::output_keys, c);
  json vehicles = json::array();
  for (const ScriptedVehicle& v : c.simulation.vehicles)
    vehicles.push_back(detail::print_section(detail::vehicle_keys, v));
  j["vehicles"] = vehicles;
  if (!c.simulation.entrances.empty()) {
    json entrances = json::array();
    for (const EntranceConfig& e : c.simulation.entrances)
      entrances.push_back(detail::print_section(detail::entrance_keys, e));
    j["entrances"] = entrances;
  }
  return j;
}

/// The inputs that output.features asks for, in a resolved configuration: "model" is the set
/// the network model of planner.model names (set for nn-mcts and nn: shared_model loads it,
/// once per process), or the paper's when there is no model. Throws what shared_model throws.
inline lanefree::FeatureSet output_feature_set(const HighwayConfig& c) {
  switch (c.output.features) {
    case FeatureChoice::paper:
      return lanefree::FeatureSet::paper;
    case FeatureChoice::boundaries:
      return lanefree::FeatureSet::boundaries;
    default:
      break;
  }
  if (c.planner.model_path.empty()) return lanefree::FeatureSet::paper;
  return lanefree::feature_set_of(*shared_model(c.planner.model_path, c.planner.network_precision));
}

}  // namespace lfmcts::highway
