#pragma once
/// @file run_files.hpp
/// The files of one bridge run (bridge.hpp), committed only when the run succeeds:
///   - SUMO's outputs (fcd.xml, tripinfo.xml, statistics.xml, collisions.xml), which SUMO writes
///     under temporary names in out_dir (".fcd.xml.partial", ...), renamed at the end; without
///     out_dir only the collisions, into the scratch directory, for the bridge to read;
///   - the scratch directory: the generated scenario and SUMO's log (out_dir/.scenario.partial,
///     or a directory under the system's temporary one), copied to out_dir/scenario and
///     out_dir/sumo.log at the end, then removed;
///   - the bridge's own files: trajectories.csv (its writer commits itself), trips.csv in the
///     simulator's columns (highway::write_trips_csv), sumo_ids.csv, and summary.json last.
/// A failed run leaves no output file behind (remove_partials()).

#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include <unistd.h>
#include <nlohmann/json.hpp>

#include "../highway/metrics.hpp"
#include "../highway/writers.hpp"

namespace lfmcts::sumo {

/// Where one bridge run writes (see the file comment).
class RunFiles {
 public:
  /// `out_dir`: the run's directory, or none (nothing is kept). `fcd`, `trajectories`: the
  /// configuration's output.fcd and output.trajectories. `generated`: the scenario is the
  /// generated highway (copied to out_dir/scenario), not a .sumocfg.
  RunFiles(std::optional<std::filesystem::path> out_dir, bool fcd, bool trajectories,
           bool generated)
      : out_dir_(std::move(out_dir)),
        fcd_(fcd),
        trajectories_(trajectories),
        generated_(generated) {}

  const std::optional<std::filesystem::path>& out_dir() const noexcept { return out_dir_; }
  const std::filesystem::path& scratch_dir() const noexcept { return scratch_dir_; }

  /// Creates out_dir and a fresh scratch directory, and removes an earlier run's summary.json
  /// and the files that this run does not write (they would sit beside its summary).
  void prepare() {
    namespace fs = std::filesystem;
    std::error_code ec;
    if (out_dir_) {
      fs::create_directories(*out_dir_);
      fs::remove(*out_dir_ / "summary.json", ec);
      if (!fcd_) fs::remove(*out_dir_ / "fcd.xml", ec);
      if (!trajectories_) fs::remove(*out_dir_ / "trajectories.csv", ec);
      scratch_dir_ = *out_dir_ / ".scenario.partial";
    } else {
      scratch_dir_ =
          fs::temp_directory_path() / ("lfmcts_sumo_" + std::to_string(::getpid()) + "_" +
                                       std::to_string(reinterpret_cast<std::uintptr_t>(this)));
    }
    fs::remove_all(scratch_dir_, ec);
    fs::create_directories(scratch_dir_);
  }

  /// Where SUMO writes output `name`: its temporary name in out_dir, or (collisions only) the
  /// scratch directory.
  std::filesystem::path output_path(const std::string& name) const {
    return std::filesystem::absolute(out_dir_ ? partial(name) : scratch_dir_ / name);
  }

  /// SUMO's options for the outputs it writes: "--fcd-output", path, ...
  std::vector<std::string> sumo_output_arguments() const {
    std::vector<std::string> a;
    for (const Output& s : outputs)
      if (writes(s)) a.insert(a.end(), {s.option, output_path(s.name).string()});
    return a;
  }

  /// On success: renames SUMO's outputs, commits `csv` (if any), copies the generated scenario
  /// and SUMO's log, writes trips.csv (the trips, their drivers' names as the controller
  /// column) and sumo_ids.csv, then summary.json, last. Removes the scratch directory.
  void commit(highway::TrajectoryCsvWriter* csv, const std::vector<highway::Trip>& trips,
              const std::vector<const char*>& drivers, const std::vector<std::string>& sumo_ids,
              double road_length_m, const nlohmann::ordered_json& summary) {
    namespace fs = std::filesystem;
    for (const Output& s : outputs) {
      if (!writes(s)) continue;
      if (!fs::exists(partial(s.name)))
        throw std::runtime_error(std::string("SUMO wrote no ") + s.name + " (" + s.option + ")");
      fs::rename(partial(s.name), *out_dir_ / s.name);
    }
    if (csv) csv->commit();
    if (generated_) {
      const fs::path scenario = *out_dir_ / "scenario";
      std::error_code ec;
      fs::remove_all(scenario, ec);
      fs::create_directories(scenario);
      for (const char* f : {"highway.net.xml", "highway.rou.xml", "highway.sumocfg"})
        fs::copy_file(scratch_dir_ / f, scenario / f);
    }
    fs::copy_file(scratch_dir_ / "sumo.log", *out_dir_ / "sumo.log",
                  fs::copy_options::overwrite_existing);
    highway::AtomicFile trips_file(*out_dir_, "trips.csv");
    highway::AtomicFile ids_file(*out_dir_, "sumo_ids.csv");
    highway::write_trips_csv(trips_file, trips, road_length_m, drivers);
    ids_file.write("id,sumo_id\n");
    highway::detail::LineBuilder line;
    for (std::size_t i = 0; i < trips.size(); ++i) {
      line.clear();
      line.integer(trips[i].id);
      line.text(",");
      line.text(sumo_ids[i]);
      line.text("\n");
      ids_file.write(line.view());
    }
    trips_file.commit();
    ids_file.commit();
    highway::AtomicFile summary_file(*out_dir_, "summary.json");
    summary_file.write(summary.dump(2));
    summary_file.write("\n");
    summary_file.commit();
    remove_scratch();
  }

  /// Removes the scratch directory (after a run without out_dir, or a committed one).
  void remove_scratch() noexcept {
    std::error_code ec;
    if (!scratch_dir_.empty()) std::filesystem::remove_all(scratch_dir_, ec);
  }

  /// On a failure: removes SUMO's temporary outputs and the scratch directory.
  void remove_partials() noexcept {
    std::error_code ec;
    if (out_dir_)
      for (const Output& s : outputs) std::filesystem::remove(partial(s.name), ec);
    remove_scratch();
  }

 private:
  struct Output {
    const char* option;
    const char* name;
  };
  static constexpr Output outputs[] = {{"--fcd-output", "fcd.xml"},
                                       {"--tripinfo-output", "tripinfo.xml"},
                                       {"--statistic-output", "statistics.xml"},
                                       {"--collision-output", "collisions.xml"}};

  std::filesystem::path partial(const std::string& name) const {
    return *out_dir_ / ("." + name + ".partial");
  }

  /// Whether SUMO writes output `s`: all four into out_dir, except fcd.xml with output.fcd
  /// false; without out_dir only the collisions, which the bridge reads.
  bool writes(const Output& s) const {
    const std::string_view name = s.name;
    if (!out_dir_) return name == "collisions.xml";
    return name != "fcd.xml" || fcd_;
  }

  std::optional<std::filesystem::path> out_dir_;
  bool fcd_, trajectories_, generated_;
  std::filesystem::path scratch_dir_;
};

}  // namespace lfmcts::sumo
