// A replay of finished highway runs: one self-contained HTML file from a run directory's
// trajectories.csv and summary.json (highway --out DIR), or two runs stacked on one clock.
//
//   replay RUN_DIR [RUN_DIR_2] --out FILE.html [--every K]
//
// Exit status: 0 written; 2 bad input (one line on stderr naming the file, line or key and
// what is allowed; nothing is written); 1 a failure while writing (no complete-looking file).
// docs/highway.md, section Replay, describes the view.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <lfmcts/replay/replay.hpp>
#include <string>
#include <vector>

namespace hw = lfmcts::highway;

int main(int argc, char** argv) {
  CLI::App app{"Self-contained HTML replay of one or two finished highway runs"};
  app.option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  std::vector<std::string> runs;
  std::string out;
  std::size_t every = 1;
  app.add_option("runs", runs,
                 "run directories (highway --out DIR): one, or two to compare on one clock")
      ->required()
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  app.add_option("--out", out, "the HTML file to write")->required();
  app.add_option("--every", every, "keep every K-th step (and every step with an event)")
      ->check(CLI::Range(std::size_t{1}, std::size_t{1000000}));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);
    std::fprintf(stderr, "replay: %s\n", e.what());
    return 2;
  }

  if (runs.size() > 2) {
    std::fprintf(stderr, "replay: %zu run directories given: allowed one, or two to compare\n",
                 runs.size());
    return 2;
  }
  std::vector<nlohmann::ordered_json> data;
  std::size_t frames = 0, rows = 0;
  try {
    const std::filesystem::path p(out);
    const std::filesystem::path dir = p.has_parent_path() ? p.parent_path() : ".";
    if (!p.has_filename() || !std::filesystem::is_directory(dir) ||
        std::filesystem::is_directory(p))
      throw hw::ReplayInputError("--out = " + out +
                                 ": allowed a file name in an existing directory");
    for (const std::string& run : runs) {
      nlohmann::ordered_json summary;
      const hw::ReplayBuilder builder = hw::read_replay_run(run, every, &summary);
      frames += builder.frames();
      rows += builder.rows();
      data.push_back(builder.to_json(summary));
    }
  } catch (const hw::ReplayInputError& e) {
    std::fprintf(stderr, "replay: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "replay: cannot read the runs: %s\n", e.what());
    return 1;
  }
  try {
    const std::uintmax_t bytes = hw::write_replay_html(out, data);
    std::printf("replay %s: %zu run%s, %zu frames, %zu vehicle rows, %s; open it in a browser\n",
                out.c_str(), runs.size(), runs.size() == 1 ? "" : "s", frames, rows,
                hw::replay_size_text(bytes).c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "replay: cannot write %s: %s\n", out.c_str(), e.what());
    return 1;
  }
  return 0;
}
