#pragma once
// The run flags the highway binary and sumo_bridge share: --config and the flags that override
// it (planner, iterations, flow, duration, seed, threads, model, prior form), the shorthands
// for one key each (--on-collision, --collision-gap, ..., --normalize-q, --output-every), the
// switches that set one key each (--no-trajectories, --no-fcd, --gzip) and --set KEY=VALUE.
// Order: the file, then --set, then the shorthands and switches (all as one JSON document,
// checked by hw::parse_config, so their errors name the key), then the other flags. The result
// is resolved (hw::resolve), so a bad value throws with one line naming the flag or key.
#include <CLI/CLI.hpp>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <lfmcts/highway/highway.hpp>
#include <stdexcept>
#include <string>
#include <vector>

namespace run_flags {

namespace hw = lfmcts::highway;

/// A flag without a value that sets one configuration key to one value.
struct SwitchFlag {
  const char* flag;
  const char* assignment;  ///< KEY=VALUE, as --set takes it
  const char* help;
  bool given = false;
};

/// A flag that stands for one configuration key.
struct KeyFlag {
  const char* flag;
  const char* key;
  const char* help;
  std::string value{};
  CLI::Option* option = nullptr;
};

struct RunFlags {
  std::string config_path, planner, model, prior_form;
  std::vector<std::string> overrides;
  std::vector<KeyFlag> key_flags = {
      {"--on-collision", "simulation.on_collision",
       "what colliding vehicles do: continue (default) or remove"},
      {"--on-full", "simulation.on_full",
       "a vehicle due on a road that holds simulation.capacity: stop (default: the run ends "
       "there) or fail"},
      {"--collision-gap", "metrics.collision_gap_m",
       "bumper gap (m) below which a pair in lateral overlap is a gap collision (2.5)"},
      {"--ttc-threshold", "metrics.ttc_threshold_s",
       "time to collision (s) below which a pair is a TTC event (1.5)"},
      {"--insertion", "demand.insertion",
       "where a new vehicle may enter: safe (default: a secure gap to every vehicle it would "
       "follow) or gap (the earlier rule: 2.5 m free, whatever the speeds)"},
      {"--reaction-time", "demand.reaction_time_s",
       "reaction time (s) of the safe entrance's secure gap, 0 .. 10 (0.5)"},
      {"--entrance-zone", "metrics.entrance_zone_m",
       "the safety split: x below this (m) is the entrance zone (50)"},
      {"--accumulation", "reward.accumulation",
       "what a rollout backs up: final_state (default) or discounted_path"},
      {"--discount", "reward.discount", "discount of discounted_path, in (0, 1] (0.95)"},
      {"--rollout-policy", "planner.rollout_policy",
       "rollout actions: uniform (default) or neutral"},
      {"--rollout-depth", "planner.rollout_depth", "rollout steps past the leaf (6)"},
      {"--uct-c", "planner.uct_c", "UCT exploration constant (1)"},
      {"--normalize-q", "planner.normalize_q",
       "selection on Q normalised to the tree's value range: true or false (default)"},
      {"--output-every", "output.every",
       "trajectories.csv and fcd.xml keep steps 0, K, 2K, ... only, K in 1 .. 1000000 (1)"}};
  std::vector<SwitchFlag> switch_flags = {
      {"--no-trajectories", "output.trajectories=false", "write no trajectories.csv"},
      {"--no-fcd", "output.fcd=false", "write no fcd.xml"},
      {"--tree-reuse", "planner.tree_reuse=true",
       "mcts kinds: a vehicle's tree goes on to the next step when the scene is the predicted "
       "one (docs/highway.md)"},
      {"--gzip", "output.compress=gzip",
       "gzip-compress trajectories.csv.gz, fcd.xml.gz and dataset.csv.gz"}};
  std::uint64_t iterations = 0, seed = 0;
  std::string seed_text;
  double flow = 0.0, duration = 0.0;
  std::size_t threads = 1;
  CLI::Option *planner_opt = nullptr, *iterations_opt = nullptr, *flow_opt = nullptr,
              *duration_opt = nullptr, *seed_opt = nullptr, *threads_opt = nullptr,
              *model_opt = nullptr, *prior_opt = nullptr;

  /// Adds the flags to `app`; `config_help` and `flow_help` describe --config and --flow.
  void add(CLI::App& app, const std::string& config_help, const std::string& flow_help) {
    app.add_option("--config", config_path, config_help);
    planner_opt =
        app.add_option("--planner", planner, "planner kind: " + hw::planner_registry().names());
    iterations_opt = app.add_option("--iterations", iterations, "MCTS iterations per decision")
                         ->check(CLI::Range(std::uint64_t{1}, std::uint64_t{1000000000}));
    flow_opt = app.add_option("--flow", flow, flow_help)
                   ->check(CLI::Range(0.0, hw::SimulationLimits::max_flow_veh_per_h));
    // Not CLI::PositiveNumber: its message prints DBL_MAX in 309 digits.
    const CLI::Validator positive_seconds(
        [](std::string& text) -> std::string {
          double v = 0.0;
          const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
          if (r.ec != std::errc{} || r.ptr != text.data() + text.size() || !(v > 0.0) ||
              !std::isfinite(v))
            return "Value " + text + " is not a number of seconds > 0";
          return "";
        },
        "S > 0");
    duration_opt =
        app.add_option("--duration", duration, "simulated time (s)")->check(positive_seconds);
    seed_opt = app.add_option("--seed", seed_text, "run seed, 0 .. 18446744073709551615");
    threads_opt = app.add_option("--threads", threads, "planning threads (>= 1)")
                      ->check(CLI::Range(std::size_t{1}, std::size_t{1024}));
    model_opt = app.add_option(
        "--model", model, "network model file for nn-mcts and nn (default: the shipped model)");
    prior_opt = app.add_option("--prior-form", prior_form,
                               "how nn-mcts feeds the network to the search: memoized "
                               "(default), batched, precomputed");
    for (KeyFlag& f : key_flags)
      f.option = app.add_option(f.flag, f.value, std::string(f.help) + " [" + f.key + "]");
    for (SwitchFlag& f : switch_flags)
      app.add_flag(f.flag, f.given, std::string(f.help) + " [" + f.assignment + "]");
    app.add_option("--set", overrides,
                   "KEY=VALUE: set any configuration key, e.g. --set planner.uct_c=0.3 "
                   "(repeatable; docs/highway.md lists the keys)")
        ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  }

  /// The configuration file (if any) with the given flags applied, resolved.
  hw::HighwayConfig resolve(const hw::PlannerRegistry& registry) const {
    nlohmann::ordered_json document = nlohmann::ordered_json::object();
    if (!config_path.empty()) document = hw::load_config_json(config_path);
    for (const std::string& o : overrides) hw::apply_override(document, o);
    for (const KeyFlag& f : key_flags)
      if (*f.option) hw::apply_override(document, std::string(f.key) + "=" + f.value);
    for (const SwitchFlag& f : switch_flags)
      if (f.given) hw::apply_override(document, f.assignment);
    hw::HighwayConfig config = hw::parse_config(document);
    if (*planner_opt) {
      registry.at(planner, "--planner");
      config.planner.kind = planner;
    }
    if (*iterations_opt) config.planner.config.search.iterations = iterations;
    if (*flow_opt) config.simulation.demand.flow_veh_per_h = flow;
    if (*duration_opt) config.simulation.duration_s = duration;
    if (*seed_opt) {
      std::uint64_t value = 0;
      const char* const end = seed_text.data() + seed_text.size();
      const auto r = std::from_chars(seed_text.data(), end, value);
      if (seed_text.empty() || r.ec != std::errc{} || r.ptr != end)
        throw std::invalid_argument("--seed = " + seed_text +
                                    ": allowed an integer 0 .. 18446744073709551615");
      config.simulation.seed = value;
    }
    if (*threads_opt) config.simulation.threads = threads;
    if (*model_opt) config.planner.model_path = model;
    if (*prior_opt) {
      try {
        config.planner.prior_form = lfmcts::lanefree::parse_prior_form(prior_form);
      } catch (const std::invalid_argument&) {
        throw std::invalid_argument("--prior-form = \"" + prior_form +
                                    "\": allowed memoized, batched, precomputed");
      }
    }
    hw::resolve(config, registry);
    return config;
  }

  /// Whether the seed was given (by the flag or a configuration file).
  bool seed_given() const { return seed_opt->count() > 0 || !config_path.empty(); }
};

}  // namespace run_flags
