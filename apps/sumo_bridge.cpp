// Drives real SUMO through libtraci with the lane-free planners (docs/sumo.md).
//
//   sumo_bridge [--sumocfg FILE] [--config FILE] [--planner NAME] [--iterations N]
//               [--flow VEH_PER_H] [--duration S] [--seed N] [--threads N] [--model FILE]
//               [--prior-form NAME] [--control FILTER] [--actuation place|accel] [--edge ID]
//               [--lateral-resolution M] [--runout M] [--sumo-share F] [--sumo-binary PATH]
//               [--gui] [--sumo-arg OPTION]... [--connect-timeout S] [--no-trajectories]
//               [--no-fcd] [--out DIR] [--quiet] [--print-config]
//
// --output-every and --gzip (shared with highway) are refused: SUMO writes fcd.xml itself; so is
// output.dataset = true (the bridge records no training data).
//
// Without --sumocfg it runs the generated open highway of the configuration (the highway
// binary's --config file and flags). Exit status: 0 done; 2 bad input or a SUMO failure (one
// line on stderr, no summary.json); 1 another failure during the run.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <iostream>
#include <lfmcts/highway/highway.hpp>
#include <lfmcts/sumo/sumo.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "run_flags.hpp"

namespace hw = lfmcts::highway;
namespace ls = lfmcts::sumo;

namespace {

void print_summary(const ls::BridgeResult& r, const hw::HighwayConfig& c,
                   const ls::BridgeOptions& o) {
  const hw::RunMetrics& m = r.metrics;
  const ls::BridgeStats& s = r.stats;
  std::printf(
      "sumo_bridge %s with %s: planner %s (%llu iterations), %s, %s actuation, "
      "control %s, %.0f s simulated\n",
      lfmcts::version_string, r.sumo_version.c_str(), c.planner.kind.c_str(),
      static_cast<unsigned long long>(c.planner.config.search.iterations),
      o.sumocfg ? o.sumocfg->c_str() : "generated road", ls::actuation_name(o.actuation),
      o.control->str().c_str(), m.simulated_time_s);
  std::printf("  collisions          %llu (SUMO), %llu (from positions)\n",
              static_cast<unsigned long long>(m.collisions),
              static_cast<unsigned long long>(s.collisions_from_positions));
  std::printf("  gap collisions      %llu (gap < %.1f m), TTC < %.1f s events %llu\n",
              static_cast<unsigned long long>(m.safety.gap_collisions),
              c.simulation.metrics.collision_gap_m, c.simulation.metrics.ttc_threshold_s,
              static_cast<unsigned long long>(m.safety.ttc_events));
  std::printf(
      "  boundary events     %llu (partly off the road); inserted partly outside their "
      "entrance: %llu lfmcts (moved inside), %llu lfmcts (no room, left there), %llu SUMO's\n",
      static_cast<unsigned long long>(m.boundary_events),
      static_cast<unsigned long long>(s.moved_inside),
      static_cast<unsigned long long>(s.left_outside),
      static_cast<unsigned long long>(s.sumo_outside));
  for (const hw::EntranceMetrics& e : m.entrances) {
    if (m.entrances.size() < 2) break;
    std::printf("  entrance %-10s %llu entered, %llu exited", e.name.c_str(),
                static_cast<unsigned long long>(e.vehicles_entered),
                static_cast<unsigned long long>(e.vehicles_exited));
    if (e.merges)
      std::printf(", %llu merged, %llu not merged by x = %.0f m",
                  static_cast<unsigned long long>(e.merged),
                  static_cast<unsigned long long>(e.not_merged), e.merge_by_m);
    std::printf("\n");
  }
  std::printf("  mean speed          %.3f m/s\n", m.mean_speed_mps());
  std::printf("  mean delay          %.3f s (over %llu exited vehicles)\n", m.mean_delay_s(),
              static_cast<unsigned long long>(m.vehicles_exited));
  std::printf(
      "  vehicles            %llu entered (%llu lfmcts, %llu SUMO), %llu exited, "
      "%llu on the road, %llu waiting to enter\n",
      static_cast<unsigned long long>(m.vehicles_entered + m.scripted_vehicles),
      static_cast<unsigned long long>(s.controlled_vehicles),
      static_cast<unsigned long long>(s.sumo_vehicles),
      static_cast<unsigned long long>(m.vehicles_exited),
      static_cast<unsigned long long>(m.vehicles_on_road),
      static_cast<unsigned long long>(m.insertion_backlog));
  std::printf("  SUMO vs prediction  max |dx| %.3g m, max |dy| %.3g m over %llu vehicle-steps\n",
              s.dx_abs_max_m, s.dy_abs_max_m, static_cast<unsigned long long>(s.predictions));
  std::printf("  decisions           %llu, mean %.1f us, p99 %.1f us\n",
              static_cast<unsigned long long>(m.decisions()), m.decision_us.mean_us(),
              m.decision_us.quantile_us(0.99));
  std::printf(
      "  per step (median)   planning %.0f us, SUMO step %.0f us, bridge %.0f us, "
      "%.1f TraCI calls\n",
      s.plan_us.quantile_us(0.5), s.sumo_step_us.quantile_us(0.5), s.bridge_us.quantile_us(0.5),
      static_cast<double>(s.measured_traci_calls) /
          static_cast<double>(std::max<std::uint64_t>(s.measured_steps, 1)));
  std::printf("  wall time           %.2f s, real-time factor %.2fx\n", m.wall_time_s,
              m.realtime_factor());
  if (o.out_dir) {
    const std::filesystem::path& d = *o.out_dir;
    std::printf("  output              %s, %s", (d / "summary.json").c_str(),
                (d / "trips.csv").c_str());
    if (c.output.fcd) std::printf(", %s", (d / "fcd.xml").c_str());
    std::printf(", %s, %s", (d / "tripinfo.xml").c_str(), (d / "statistics.xml").c_str());
    if (c.output.trajectories) std::printf(", %s", (d / "trajectories.csv").c_str());
    std::printf("\n");
  } else {
    std::printf("  output              none (use --out DIR)\n");
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Drives SUMO through libtraci: vehicles under control plan with lane-free MCTS"};
  app.option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  run_flags::RunFlags flags;
  std::string sumocfg, control, actuation = "place", edge, binary, out_dir;
  std::vector<std::string> sumo_args;
  double lateral = 0.8, runout = 1000.0, share = 0.0, timeout = 60.0, taper_step = 100.0;
  bool gui = false, quiet = false, print_config = false;
  app.add_option("--sumocfg", sumocfg,
                 "SUMO configuration to run (default: the generated open highway)");
  flags.add(app,
            "the highway's JSON configuration (planner, duration, seed; road, demand and "
            "scripted vehicles of the generated highway)",
            "generated demand (veh/h), 0 inserts nothing");
  auto* control_opt = app.add_option("--control", control,
                                     "vehicles lfmcts drives: all, none, type:VTYPE or "
                                     "prefix:ID_PREFIX (default type:lfmcts generated, all "
                                     "with --sumocfg)");
  app.add_option("--actuation", actuation,
                 "place: moveToXY + setSpeed (our integrator); accel: setAcceleration + "
                 "changeSublane (SUMO's)")
      ->check(CLI::IsMember({"place", "accel"}));
  app.add_option("--edge", edge,
                 "the road's edges of a --sumocfg, in driving order, comma-separated (default: "
                 "its only edge)");
  app.add_option("--taper-step", taper_step,
                 "a generated road.profile's tapers become lane steps this long at most (m), "
                 "default 100");
  auto* lateral_opt =
      app.add_option("--lateral-resolution", lateral, "SUMO's sublane width (m), default 0.8");
  app.add_option("--runout", runout, "generated edge length beyond the road's end (m)");
  app.add_option("--sumo-share", share,
                 "fraction of generated vehicles driven by SUMO's models (type sumo)");
  app.add_option("--sumo-binary", binary, "SUMO binary, a name on PATH or a path (default sumo)");
  app.add_flag("--gui", gui, "run sumo-gui instead of sumo");
  app.add_option("--sumo-arg", sumo_args, "one more option for SUMO (repeat the flag)")
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll)
      ->allow_extra_args(false);
  app.add_option("--connect-timeout", timeout, "seconds to wait for SUMO's TraCI port")
      ->check(CLI::Range(0.1, 3600.0));
  app.add_option("--out", out_dir,
                 "write summary.json, trips.csv, trajectories.csv and SUMO's fcd.xml, "
                 "tripinfo.xml, statistics.xml here");
  app.add_flag("--quiet", quiet, "no progress line");
  app.add_flag("--print-config", print_config, "print the effective configuration and exit");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);
    std::fprintf(stderr, "sumo_bridge: %s\n", e.what());
    return 2;
  }

  hw::HighwayConfig config;
  ls::BridgeOptions options;
  std::unique_ptr<ls::Bridge> bridge;
  try {
    const hw::PlannerRegistry& registry = hw::planner_registry();
    config = flags.resolve(registry);
    if (print_config) {
      std::cout << hw::to_json(config).dump(2) << '\n';
      return 0;
    }
    if (!sumocfg.empty()) options.sumocfg = sumocfg;
    if (*control_opt) options.control = ls::ControlFilter::parse(control);
    options.actuation = actuation == "accel" ? ls::Actuation::accel : ls::Actuation::place;
    options.edge = edge;
    options.scenario.lateral_resolution_m = lateral;
    options.lateral_resolution_given = lateral_opt->count() > 0;
    options.scenario.runout_m = runout;
    options.scenario.taper_step_m = taper_step;
    options.scenario.sumo_share = share;
    options.sumo_binary = binary;
    options.gui = gui;
    options.sumo_args = sumo_args;
    options.connect_timeout_s = timeout;
    options.seed_given = flags.seed_given();
    if (!out_dir.empty()) options.out_dir = out_dir;
    if (!quiet && isatty(fileno(stderr))) options.progress = stderr;
    bridge = std::make_unique<ls::Bridge>(config, options, registry);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sumo_bridge: %s\n", e.what());
    return 2;
  }

  try {
    const ls::BridgeResult result = bridge->run();
    print_summary(result, bridge->config(), bridge->options());
  } catch (const ls::BadInput& e) {
    std::fprintf(stderr, "sumo_bridge: %s\n", e.what());
    return 2;
  } catch (const ls::SumoFailure& e) {
    std::fprintf(stderr, "sumo_bridge: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sumo_bridge: run failed: %s\n", e.what());
    return 1;
  }
  return 0;
}
