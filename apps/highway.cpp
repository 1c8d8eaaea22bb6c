// The open-highway simulator (paper section 4): every vehicle an MCTS agent.
//
//   highway [--config FILE] [--planner NAME] [--iterations N] [--flow VEH_PER_H]
//           [--duration S] [--seed N] [--threads N] [--model FILE] [--prior-form NAME]
//           [--on-collision continue|remove] [--collision-gap M] [--ttc-threshold S]
//           [--accumulation final_state|discounted_path] [--discount G]
//           [--rollout-policy uniform|neutral] [--rollout-depth N] [--uct-c C]
//           [--normalize-q true|false] [--output-every K] [--no-trajectories] [--no-fcd]
//           [--gzip] [--set KEY=VALUE ...]
//           [--record FILE] [--out DIR] [--replay FILE.html [--replay-every K]] [--quiet]
//           [--print-config]
//
// gzip output (--gzip, --record FILE.gz) needs zlib: built with LFMCTS_HAVE_ZLIB = 1
// (CMake's LFMCTS_WITH_ZLIB); without it such a run is refused as bad input.
//
// Flags override the file; --set overrides any key (applied after the file, before the
// named flags). Exit status: 0 done, 2 bad input (one line on stderr naming the key
// or flag), 1 a failure during the run. docs/highway.md describes the model, keys and files.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <charconv>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <iostream>
#include <lfmcts/highway/highway.hpp>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

#include "run_flags.hpp"

#ifndef LFMCTS_HAVE_ZLIB
#define LFMCTS_HAVE_ZLIB 0
#endif
#if LFMCTS_HAVE_ZLIB
#include <lfmcts/highway/gzip_stream.hpp>
#endif

namespace hw = lfmcts::highway;

namespace {

std::atomic<int> stop_signal{0};  // set by SIGINT / SIGTERM: finish the step, then stop
extern "C" void on_stop_signal(int sig) {
  stop_signal.store(sig);
  std::signal(sig, SIG_DFL);  // a second one ends the program at once
}

/// Why `dir` cannot be the output directory (creating it if missing), or "".
std::string out_dir_problem(const std::string& dir) {
  std::error_code ec;
  const auto st = std::filesystem::status(dir, ec);
  if (std::filesystem::exists(st) && !std::filesystem::is_directory(st))
    return "exists and is not a directory";
  if (!std::filesystem::exists(st)) {
    std::filesystem::create_directories(dir, ec);
    if (ec) return "cannot be created (" + ec.message() + ")";
  }
  if (::access(dir.c_str(), W_OK | X_OK) != 0) return "is not writable";
  return "";
}

/// Why `file` cannot be an output file (written under a temporary name in its folder), or "".
std::string out_file_problem(const std::string& file) {
  const std::filesystem::path p(file);
  std::error_code ec;
  if (std::filesystem::is_directory(p, ec)) return "is a directory";
  const std::filesystem::path parent = p.has_parent_path() ? p.parent_path() : ".";
  if (!std::filesystem::is_directory(parent, ec))
    return "is in " + parent.string() + ", which is not a directory";
  if (::access(parent.c_str(), W_OK | X_OK) != 0)
    return "is in " + parent.string() + ", which is not writable";
  return "";
}

void print_summary(const hw::RunMetrics& m, const hw::HighwayConfig& c,
                   const std::string& out_dir) {
  const auto& s = c.simulation;
  std::printf(
      "highway %s: planner %s (%llu iterations), %.0f veh/h, %.0f s simulated, seed %llu, "
      "%zu thread%s\n",
      lfmcts::version_string, c.planner.kind.c_str(),
      static_cast<unsigned long long>(c.planner.config.search.iterations), s.demand.flow_veh_per_h,
      m.simulated_time_s, static_cast<unsigned long long>(s.seed), s.threads,
      s.threads == 1 ? "" : "s");
  std::printf("  collisions          %llu\n", static_cast<unsigned long long>(m.collisions));
  const hw::SafetyMetrics& sm = m.safety;
  if (sm.measured) {
    std::printf("  gap collisions      %llu (gap < %.2f m), %llu overlap pair-steps\n",
                static_cast<unsigned long long>(sm.gap_collisions), s.metrics.collision_gap_m,
                static_cast<unsigned long long>(sm.collision_pair_steps));
    std::printf(
        "  TTC                 %llu events (< %.2f s), min %.3f s, TET %.2f s, TIT %.3f s^2\n",
        static_cast<unsigned long long>(sm.ttc_events), s.metrics.ttc_threshold_s, sm.min_ttc_s,
        sm.tet_s, sm.tit_s2);
    std::printf("  leader gaps         min %.3f m, p1 %.2f m, p5 %.2f m\n", sm.min_gap_m,
                sm.gaps.quantile_m(0.01), sm.gaps.quantile_m(0.05));
    const hw::ZoneSafety& e = sm.zones[0];
    const hw::ZoneSafety& r = sm.zones[1];
    std::printf(
        "  by zone             %s %.0f m): %llu collisions, %llu gap collisions, %llu "
        "TTC events; rest of the road: %llu, %llu, %llu\n",
        s.entrances.empty() ? "entrance (x <" : "entrance zones (behind each entrance,",
        sm.entrance_zone_m, static_cast<unsigned long long>(e.collisions),
        static_cast<unsigned long long>(e.gap_collisions),
        static_cast<unsigned long long>(e.ttc_events),
        static_cast<unsigned long long>(r.collisions),
        static_cast<unsigned long long>(r.gap_collisions),
        static_cast<unsigned long long>(r.ttc_events));
  }
  std::printf("  conflicts at birth  %llu (insertion \"%s\")\n",
              static_cast<unsigned long long>(sm.conflicts_at_birth),
              hw::detail::enum_name(s.demand.insertion, hw::detail::insertion_rule_names));
  std::printf("  boundary events     %llu\n", static_cast<unsigned long long>(m.boundary_events));
  std::printf("  mean speed          %.3f m/s\n", m.mean_speed_mps());
  std::printf("  mean delay          %.3f s (over %llu exited vehicles)\n", m.mean_delay_s(),
              static_cast<unsigned long long>(m.vehicles_exited));
  std::printf(
      "  vehicles            %llu entered, %llu scripted, %llu exited, %llu on the road, %llu "
      "removed",
      static_cast<unsigned long long>(m.vehicles_entered),
      static_cast<unsigned long long>(m.scripted_vehicles),
      static_cast<unsigned long long>(m.vehicles_exited),
      static_cast<unsigned long long>(m.vehicles_on_road),
      static_cast<unsigned long long>(m.vehicles_removed));
  if (m.vehicles_left + m.vehicles_pending > 0)
    std::printf(", %llu left on schedule, %llu still to appear",
                static_cast<unsigned long long>(m.vehicles_left),
                static_cast<unsigned long long>(m.vehicles_pending));
  std::printf("\n");
  double total_demand = s.demand.flow_veh_per_h;
  for (const hw::EntranceConfig& e : s.entrances) total_demand += e.demand.flow_veh_per_h;
  std::printf(
      "  inflow              %.0f veh/h of a demand of %.0f veh/h: %llu of %llu arrivals "
      "served (%.1f %%)",
      m.inflow_veh_per_h(), total_demand, static_cast<unsigned long long>(m.vehicles_entered),
      static_cast<unsigned long long>(m.arrivals),
      m.arrivals == 0 ? 100.0 : 100.0 * m.served_share());
  if (m.slowed_entries > 0)
    std::printf(", %llu below the departure speed",
                static_cast<unsigned long long>(m.slowed_entries));
  std::printf("\n");
  if (m.entrances.size() > 1)
    for (std::size_t k = 0; k < m.entrances.size(); ++k) {
      const hw::EntranceMetrics& e = m.entrances[k];
      std::printf("  entrance %-10s x = %.0f m: %llu entered, %llu exited, %llu waiting",
                  e.name.c_str(), e.x_m, static_cast<unsigned long long>(e.vehicles_entered),
                  static_cast<unsigned long long>(e.vehicles_exited),
                  static_cast<unsigned long long>(e.insertion_backlog));
      if (e.merges)
        std::printf("; by x = %.0f m %llu merged, %llu not", e.merge_by_m,
                    static_cast<unsigned long long>(e.merged),
                    static_cast<unsigned long long>(e.not_merged));
      if (k < m.safety.by_entrance.size()) {
        const hw::ZoneSafety& es = m.safety.by_entrance[k].all;
        std::printf("; as the rear vehicle: %llu collisions",
                    static_cast<unsigned long long>(es.collisions));
        if (m.safety.measured)  // without the safety measures only overlaps are counted
          std::printf(", %llu gap collisions, %llu TTC events",
                      static_cast<unsigned long long>(es.gap_collisions),
                      static_cast<unsigned long long>(es.ttc_events));
      }
      std::printf("\n");
    }
  std::printf("  insertion backlog   %llu at the end, %llu at most\n",
              static_cast<unsigned long long>(m.insertion_backlog),
              static_cast<unsigned long long>(m.max_insertion_backlog));
  if (!std::isnan(m.road_full_at_s))
    std::printf(
        "  road full           at t = %.2f s (%zu vehicles, simulation.capacity): the run "
        "stopped there, %.0f of %.0f s simulated (simulation.on_full = \"stop\")\n",
        m.road_full_at_s, s.capacity, m.simulated_time_s, s.duration_s);
  std::printf("  decisions           %llu, mean %.1f us, p99 %.1f us\n",
              static_cast<unsigned long long>(m.decisions()), m.decision_us.mean_us(),
              m.decision_us.quantile_us(0.99));
  std::printf("  wall time           %.2f s, real-time factor %.2fx\n", m.wall_time_s,
              m.realtime_factor());
  if (!out_dir.empty()) {
    const std::filesystem::path d(out_dir);
    std::printf("  output              %s", (d / "summary.json").c_str());
    std::printf(", %s", (d / "trips.csv").c_str());
    const hw::Compression z = c.output.compress;
    if (c.output.trajectories)
      std::printf(", %s", (d / hw::output_name("trajectories.csv", z)).c_str());
    if (c.output.fcd) std::printf(", %s", (d / hw::output_name("fcd.xml", z)).c_str());
    if (c.output.every > 1 && (c.output.trajectories || c.output.fcd))
      std::printf(" (steps 0, %llu, %llu, ...)", static_cast<unsigned long long>(c.output.every),
                  static_cast<unsigned long long>(2 * c.output.every));
    std::printf("\n");
  } else {
    std::printf("  output              none (use --out DIR)\n");
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Open-highway lane-free traffic simulator: every vehicle plans with MCTS"};
  app.option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);  // last wins
  run_flags::RunFlags flags;
  std::string out_dir, record, replay;
  std::size_t replay_every = 1;
  bool quiet = false, print_config = false;
  flags.add(app, "JSON configuration file (docs/highway.md)",
            "demand flow (veh/h), 0 inserts nothing");
  app.add_option("--record", record,
                 "record every searched decision (62 features, action, root visits) into this "
                 "dataset file, for training; gzip-compressed when FILE ends in .gz");
  app.add_option("--out", out_dir,
                 "write summary.json, trips.csv, trajectories.csv, fcd.xml here (.csv.gz, .xml.gz "
                 "with --gzip)");
  app.add_option("--replay", replay,
                 "write a self-contained HTML replay of the run to this file (open it in a "
                 "browser)");
  auto* replay_every_opt =
      app.add_option("--replay-every", replay_every, "the replay keeps every K-th step (K >= 1)")
          ->check(CLI::Range(std::size_t{1}, std::size_t{1000000}));
  app.add_flag("--quiet", quiet, "no progress line");
  app.add_flag("--print-config", print_config, "print the effective configuration and exit");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);
    std::fprintf(stderr, "highway: %s\n", e.what());
    return 2;
  }

  hw::HighwayConfig config;
  try {
    const hw::PlannerRegistry& registry = hw::planner_registry();
    config = flags.resolve(registry);
    if (*replay_every_opt && replay.empty())
      throw std::invalid_argument("--replay-every = " + std::to_string(replay_every) +
                                  ": allowed only with --replay FILE.html");
    if (!replay.empty()) {
      const std::filesystem::path p(replay);
      const std::filesystem::path dir = p.has_parent_path() ? p.parent_path() : ".";
      if (!p.has_filename() || !std::filesystem::is_directory(dir))
        throw std::invalid_argument("--replay = " + replay +
                                    ": allowed a file name in an existing directory");
    }
    if (print_config) {
      std::cout << hw::to_json(config).dump(2) << '\n';
      return 0;
    }
    // Make one planner up front so that a bad model file is bad input, not a failed run.
    (void)hw::make_checked_planner(registry, config.planner);
    // The output paths, before any work.
    if (!out_dir.empty())
      if (const std::string p = out_dir_problem(out_dir); !p.empty())
        throw std::invalid_argument("--out = " + out_dir + ": " + p +
                                    "; allowed a directory that can be created and written");
    if (!record.empty())
      if (const std::string p = out_file_problem(record); !p.empty())
        throw std::invalid_argument("--record = " + record + ": " + p +
                                    "; allowed a file name in a writable directory");
    if (!LFMCTS_HAVE_ZLIB) {
      const bool streams = !out_dir.empty() && (config.output.trajectories || config.output.fcd ||
                                                (config.output.dataset && record.empty()));
      if (config.output.compress == hw::Compression::gzip && streams)
        throw std::invalid_argument(
            "output.compress = \"gzip\" (--gzip): this highway was built without zlib "
            "(LFMCTS_WITH_ZLIB=OFF); allowed \"none\"");
      if (!record.empty() && hw::is_gzip_name(record))
        throw std::invalid_argument("--record = " + record +
                                    ": a .gz file needs zlib, which this highway was built "
                                    "without (LFMCTS_WITH_ZLIB=OFF); allowed a name without .gz");
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "highway: %s\n", e.what());
    return 2;
  }

  if (config.output.dataset && out_dir.empty() && record.empty()) {
    std::fprintf(stderr,
                 "highway: output.dataset = true needs --out DIR (it writes DIR/dataset.csv) or "
                 "--record FILE\n");
    return 2;
  }
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
  try {
    hw::RunOptions options;
    if (!out_dir.empty()) options.out_dir = out_dir;
    if (!record.empty()) options.record_dataset = record;
    if (!replay.empty()) {
      options.replay_file = replay;
      options.replay_every = replay_every;
    }
    if (!quiet && isatty(fileno(stderr))) options.progress = stderr;
    options.stop_signal = &stop_signal;
#if LFMCTS_HAVE_ZLIB
    options.gzip_sink = hw::gzip_sink;
#endif
    const hw::RunResult result = hw::run_highway(config, hw::planner_registry(), options);
    for (const auto& f : result.removed_files)
      std::fprintf(stderr, "highway: removed %s of an earlier run\n", f.c_str());
    if (result.interrupted_by != 0) {
      std::fprintf(stderr, "highway: interrupted by signal %d after %.2f s simulated%s\n",
                   result.interrupted_by, result.metrics.simulated_time_s,
                   out_dir.empty() ? "" : "; summary.json marked \"complete\": false");
      return 128 + result.interrupted_by;
    }
    print_summary(result.metrics, config, out_dir);
    if (!record.empty() || config.output.dataset)
      std::printf("  dataset             %s (%llu decisions)\n",
                  record.empty() ? (std::filesystem::path(out_dir) /
                                    hw::output_name("dataset.csv", config.output.compress))
                                       .c_str()
                                 : record.c_str(),
                  static_cast<unsigned long long>(result.recorded_decisions));
    if (!replay.empty())
      std::printf("  replay              %s (%s; open it in a browser)\n", replay.c_str(),
                  hw::replay_size_text(result.replay_bytes).c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "highway: run failed: %s\n", e.what());
    return 1;
  }
  return 0;
}
