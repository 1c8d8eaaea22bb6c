#pragma once
/// @file runner.hpp
/// One complete highway run from a resolved configuration: the simulator, its planners, the
/// output files and a progress line; what the highway binary and the benchmark call.

#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include "../replay/replay.hpp"
#include "../version.hpp"
#include "config.hpp"
#include "planners.hpp"
#include "recorder.hpp"
#include "simulator.hpp"
#include "writers.hpp"

namespace lfmcts::highway {

/// How a run reports and what it writes.
struct RunOptions {
  std::optional<std::filesystem::path> out_dir{};  ///< write the output files here
  std::FILE* progress = nullptr;  ///< progress line ("\r"-updated) here every ~0.5 s wall
  /// Record every searched decision (features, action, root visits) into this dataset file.
  std::optional<std::filesystem::path> record_dataset{};
  /// Write a replay of the run (replay.hpp) to this HTML file, keeping every replay_every-th
  /// step (and every step with an event).
  std::optional<std::filesystem::path> replay_file{};
  std::size_t replay_every = 1;
  /// Checked before every step: when it holds a signal number (set by a SIGINT / SIGTERM
  /// handler), the run stops after the current step (see run_highway).
  const std::atomic<int>* stop_signal = nullptr;
  /// Opens the gzip-compressed files: output.compress = "gzip" (trajectories.csv.gz, fcd.xml.gz,
  /// dataset.csv.gz) and a record_dataset whose name ends in ".gz". Set it to gzip_sink of
  /// gzip_stream.hpp (which needs zlib); left unset, a run that needs it is refused
  /// (std::invalid_argument) before anything is written.
  SinkMaker gzip_sink{};
};

/// What a run returns.
struct RunResult {
  RunMetrics metrics{};
  std::vector<Trip> trips{};
  std::uint64_t recorded_decisions = 0;  ///< records written to RunOptions::record_dataset
  std::uintmax_t replay_bytes = 0;       ///< size of RunOptions::replay_file
  /// Files of an earlier run removed from RunOptions::out_dir at the start.
  std::vector<std::filesystem::path> removed_files{};
  /// The signal that stopped the run early (RunOptions::stop_signal), 0 if it ran to the end.
  int interrupted_by = 0;
};

/// The files a run owns in its output directory (final names; temporaries are ".NAME.partial"),
/// plain and compressed: a run removes the other form too, so a gzip run never leaves an
/// earlier run's trajectories.csv beside its trajectories.csv.gz, nor the other way round.
inline constexpr const char* output_file_names[] = {
    "summary.json", "trips.csv",  "trajectories.csv", "trajectories.csv.gz",
    "fcd.xml",      "fcd.xml.gz", "dataset.csv",      "dataset.csv.gz"};

/// The name of a streamed output file ("trajectories.csv", "fcd.xml", "dataset.csv") as
/// written with `compress`: "NAME" or "NAME.gz".
inline std::string output_name(std::string_view name, Compression compress) {
  return detail::cat(name, compress == Compression::gzip ? ".gz" : "");
}

/// Whether a --record file is gzip-compressed: exactly when its name ends in ".gz" (whatever
/// output.compress says: the name tells what the file holds).
inline bool is_gzip_name(const std::filesystem::path& file) {
  return file.extension() == ".gz";
}

/// Removes every file a run owns from `dir`, final and temporary (an earlier run's, which this
/// run would otherwise leave beside its own, or a killed run's temporaries); returns the final
/// files that were there.
inline std::vector<std::filesystem::path> remove_previous_outputs(
    const std::filesystem::path& dir) {
  std::vector<std::filesystem::path> removed;
  for (const char* name : output_file_names) {
    std::error_code ec;
    if (std::filesystem::remove(dir / name, ec)) removed.push_back(dir / name);
    std::filesystem::remove(dir / (std::string(".") + name + ".partial"), ec);
  }
  return removed;
}

/// summary.json's content: metrics, planner kind, version, effective configuration.
inline nlohmann::ordered_json summary_json(const RunMetrics& m, const HighwayConfig& c) {
  nlohmann::ordered_json j = metrics_json(m);
  j["planner"] = c.planner.kind;
  j["version"] = lfmcts::version_string;
  j["config"] = to_json(c);
  return j;
}

/// The output files of one run (RunOptions' out_dir, record_dataset and replay_file), attached
/// to its simulator as observers before the first step and committed after the last. What
/// run_highway() writes; the Python environments write the same for each episode.
class RunOutputs {
 public:
  /// Throws std::invalid_argument, before anything is touched, for outputs this configuration
  /// and these options cannot make: output.dataset without a folder or file, gzip without
  /// RunOptions::gzip_sink.
  static void check(const HighwayConfig& c, const RunOptions& options) {
    (void)dataset_target(c, options);
  }

  /// check()s, removes an earlier run's files from out_dir (removed_files()), opens the
  /// streams and attaches them to `sim` (which must outlive this object's use of it).
  RunOutputs(const HighwayConfig& c, const RunOptions& options, Simulator& sim)
      : config_(&c), out_dir_(options.out_dir) {
    const auto [dataset_path, dataset_gzip] = dataset_target(c, options);
    if (out_dir_) {
      std::filesystem::create_directories(*out_dir_);
      removed_ = remove_previous_outputs(*out_dir_);
      const SinkMaker& open =
          c.output.compress == Compression::gzip ? options.gzip_sink : SinkMaker(plain_sink);
      if (c.output.trajectories) {
        csv_ = std::make_unique<TrajectoryCsvWriter>(
            open(*out_dir_, output_name("trajectories.csv", c.output.compress)), c.output.every);
        sim.add_observer(csv_.get());
      }
      if (c.output.fcd) {
        fcd_ =
            std::make_unique<FcdWriter>(open(*out_dir_, output_name("fcd.xml", c.output.compress)),
                                        c.planner.kind, c.output.every);
        sim.add_observer(fcd_.get());
      }
    }
    if (dataset_path) {
      if (dataset_gzip) {
        const std::filesystem::path dir =
            dataset_path->has_parent_path() ? dataset_path->parent_path() : ".";
        recorder_ = std::make_unique<DatasetRecorder>(
            options.gzip_sink(dir, dataset_path->filename().string()), c.planner.config.mdp,
            sim.workers(), to_json(c).dump(), output_feature_set(c));
      } else {
        recorder_ =
            std::make_unique<DatasetRecorder>(*dataset_path, c.planner.config.mdp, sim.workers(),
                                              to_json(c).dump(), output_feature_set(c));
      }
      sim.set_decision_observer(recorder_.get());
      sim.add_observer(recorder_.get());
    }
    if (options.replay_file) {
      replay_file_ = options.replay_file;
      replay_ = std::make_unique<ReplayRecorder>(c, options.replay_every);
      sim.add_observer(replay_.get());
    }
  }

  /// The final files of an earlier run that the constructor removed from out_dir.
  std::vector<std::filesystem::path>& removed_files() noexcept { return removed_; }

  /// After the run's last step: commits the streams, the dataset and the replay, writes
  /// trips.csv and summary.json ("complete": true) into result (metrics and trips from sim).
  void finish(const Simulator& sim, RunResult& result) {
    result.metrics = sim.metrics();
    result.trips.assign(sim.trips().begin(), sim.trips().end());
    if (recorder_) {
      recorder_->commit();
      result.recorded_decisions = recorder_->records();
    }
    // The summary as written to summary.json; the replay embeds the same one.
    nlohmann::ordered_json j = summary_json(result.metrics, *config_);
    j["complete"] = true;
    if (replay_)
      result.replay_bytes = write_replay_html(*replay_file_, {replay_->builder().to_json(j)});
    if (out_dir_) {
      if (csv_) csv_->commit();
      if (fcd_) fcd_->commit();
      AtomicFile trips(*out_dir_, "trips.csv");
      std::vector<std::string> names;  // entrance columns only with entrances besides main
      if (!config_->simulation.entrances.empty()) {
        names.push_back("main");
        for (const EntranceConfig& e : config_->simulation.entrances) names.push_back(e.name);
      }
      write_trips_csv(trips, result.trips, config_->simulation.road.length_m, {},
                      std::span<const std::string>(names));
      trips.commit();
      write_summary(j);
    }
  }

  /// A run stopped before its end: the streamed files and the dataset are incomplete, so they
  /// are not committed (their temporaries go with their writers); summary.json says so, with
  /// "complete": false and `reason`.
  void abandon(const Simulator& sim, const std::string& reason) {
    if (!out_dir_) return;
    nlohmann::ordered_json j = summary_json(sim.metrics(), *config_);
    j["complete"] = false;
    j["reason"] = reason;
    write_summary(j);
  }

 private:
  /// Where the dataset goes (RunOptions::record_dataset, or out_dir/dataset.csv for
  /// output.dataset) and whether it is gzip-compressed; the checks of check().
  static std::pair<std::optional<std::filesystem::path>, bool> dataset_target(
      const HighwayConfig& c, const RunOptions& options) {
    std::optional<std::filesystem::path> dataset_path = options.record_dataset;
    bool dataset_gzip = dataset_path && is_gzip_name(*dataset_path);
    if (!dataset_path && c.output.dataset) {
      if (!options.out_dir)
        throw std::invalid_argument(
            "output.dataset = true needs an output folder (--out DIR: it writes "
            "DIR/dataset.csv) or a dataset file (--record FILE)");
      dataset_path = *options.out_dir / output_name("dataset.csv", c.output.compress);
      dataset_gzip = c.output.compress == Compression::gzip;
    }
    const bool streams_gzip = options.out_dir && c.output.compress == Compression::gzip &&
                              (c.output.trajectories || c.output.fcd);
    if ((streams_gzip || dataset_gzip) && !options.gzip_sink)
      throw std::invalid_argument(
          dataset_gzip && !streams_gzip
              ? detail::cat("--record = ", dataset_path->string(),
                            ": a .gz file needs gzip compression, which this program was built "
                            "without (RunOptions::gzip_sink unset); allowed a name without .gz")
              : "output.compress = \"gzip\": this program was built without gzip compression "
                "(RunOptions::gzip_sink unset); allowed \"none\"");
    return {dataset_path, dataset_gzip};
  }

  void write_summary(const nlohmann::ordered_json& j) {
    AtomicFile summary(*out_dir_, "summary.json");
    summary.write(j.dump(2));
    summary.write("\n");
    summary.commit();
  }

  const HighwayConfig* config_;
  std::optional<std::filesystem::path> out_dir_;
  std::optional<std::filesystem::path> replay_file_;
  std::vector<std::filesystem::path> removed_;
  std::unique_ptr<TrajectoryCsvWriter> csv_;
  std::unique_ptr<FcdWriter> fcd_;
  std::unique_ptr<DatasetRecorder> recorder_;
  std::unique_ptr<ReplayRecorder> replay_;
};

/// Runs a resolved configuration (see resolve()) to its end. Throws on failure, and then leaves
/// no output file that looks complete: every file of an earlier run in out_dir (summary.json,
/// trips.csv, trajectories.csv, fcd.xml, dataset.csv, their .gz forms and their temporaries)
/// is removed first.
inline RunResult run_highway(const HighwayConfig& c, const PlannerRegistry& registry,
                             const RunOptions& options = {}) {
  RunOutputs::check(c, options);
  Simulator sim(c.simulation, planner_maker(registry, c.planner));
  RunOutputs outputs(c, options, sim);
  using clock = std::chrono::steady_clock;
  const auto start = clock::now();
  auto last_report = start;
  int interrupted_by = 0;
  auto progress = [&](const Simulator& s) {
    if (!options.progress) return;
    const auto now = clock::now();
    if (now - last_report < std::chrono::milliseconds(500) && !s.done()) return;
    last_report = now;
    const double wall_s = std::chrono::duration<double>(now - start).count();
    const double sim_s = s.time_s();
    const double rtf = wall_s > 0.0 ? sim_s / wall_s : 0.0;
    const double left_s =
        static_cast<double>(s.total_steps() - s.steps_done()) * s.config().time_step_s;
    const double eta_s = rtf > 0.0 ? left_s / rtf : 0.0;
    const RunMetrics m = s.metrics();
    std::fprintf(options.progress,
                 "\rt = %7.1f / %.0f s  vehicles %4zu  collisions %5llu  RTF %6.2fx  ETA %5.0f s ",
                 sim_s, static_cast<double>(s.total_steps()) * s.config().time_step_s,
                 s.agents().size(), static_cast<unsigned long long>(m.collisions), rtf, eta_s);
    if (s.done()) std::fputc('\n', options.progress);
    std::fflush(options.progress);
  };
  while (!sim.done()) {
    if (options.stop_signal && (interrupted_by = options.stop_signal->load()) != 0) break;
    sim.step();
    progress(sim);
  }
  RunResult result;
  result.interrupted_by = interrupted_by;
  result.removed_files = std::move(outputs.removed_files());
  if (interrupted_by != 0) {
    result.metrics = sim.metrics();
    result.trips.assign(sim.trips().begin(), sim.trips().end());
    if (options.out_dir && options.progress) std::fputc('\n', options.progress);
    outputs.abandon(sim, detail::cat("interrupted by signal ", std::to_string(interrupted_by),
                                     " after ", std::to_string(sim.steps_done()), " of ",
                                     std::to_string(sim.total_steps()), " steps"));
    return result;
  }
  outputs.finish(sim, result);
  return result;
}

}  // namespace lfmcts::highway
