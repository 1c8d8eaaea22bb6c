#pragma once
// Helpers of the end-to-end tests: run the highway binary, scratch directories, file reading,
// programs started in the background (to be signalled).
#include <fcntl.h>
#include <sys/wait.h>

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

namespace fs = std::filesystem;

namespace e2e {

#ifdef LFMCTS_HIGHWAY_BINARY
inline const std::string binary = LFMCTS_HIGHWAY_BINARY;
#endif
#ifdef LFMCTS_NN_TRAIN_BINARY
inline const std::string nn_train_binary = LFMCTS_NN_TRAIN_BINARY;
#endif
inline const std::string scenarios = std::string(LFMCTS_SOURCE_DIR) + "/examples/scenarios/";

struct Result {
  int status = -1;
  std::string out;
  std::string err;
};

inline std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Removes every scratch directory when the test program ends.
struct Cleanup {
  std::vector<fs::path> dirs;
  ~Cleanup() {
    std::error_code ec;
    for (const auto& d : dirs) fs::remove_all(d, ec);
  }
};
inline Cleanup cleanup;

inline fs::path scratch(const std::string& name) {
  const fs::path d =
      fs::temp_directory_path() / ("lfmcts_e2e_" + std::to_string(getpid()) + "_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  cleanup.dirs.push_back(d);
  return d;
}

/// Runs `program` with `args` (shell words), stdin closed.
inline Result run_program(const std::string& program, const std::string& args,
                          const std::string& tag) {
  const fs::path d = scratch("io_" + tag);
  const std::string cmd =
      program + " " + args + " </dev/null >" + (d / "out").string() + " 2>" + (d / "err").string();
  const int raw = std::system(cmd.c_str());
  Result r;
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  r.out = slurp(d / "out");
  r.err = slurp(d / "err");
  return r;
}

/// Runs the highway binary with `args` (shell words), stdin closed.
#ifdef LFMCTS_HIGHWAY_BINARY
inline Result run(const std::string& args, const std::string& tag) {
  return run_program(binary, args, tag);
}
#endif

inline fs::path write_config(const std::string& name, const std::string& text) {
  const fs::path p = scratch("cfg_" + name) / "config.json";
  std::ofstream(p) << text;
  return p;
}

inline nlohmann::json summary_of(const fs::path& dir) {
  return nlohmann::json::parse(slurp(dir / "summary.json"));
}

/// Whether `dir` holds a temporary file: a dot file (the writers' .NAME.partial) or a name with
/// ".tmp" in it (write_file_atomically's NAME.tmp-STAMP) or ".partial".
inline bool has_temporaries(const fs::path& dir) {
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (name.front() == '.' || name.find(".tmp") != std::string::npos ||
        name.find(".partial") != std::string::npos)
      return true;
  }
  return false;
}

/// Starts `program` with `args` (argv[1..], not shell words) in the background, stdin from
/// /dev/null and stdout and stderr to the given files (/dev/null when empty). Returns its pid;
/// the caller ends it with exit_status_of().
inline pid_t spawn(const std::string& program, const std::vector<std::string>& args,
                   const fs::path& out = {}, const fs::path& err = {}) {
  // Everything the child needs is made before fork(): after it, only async-signal-safe calls.
  std::vector<char*> argv;
  argv.push_back(const_cast<char*>(program.c_str()));
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const std::string out_path = out.empty() ? "/dev/null" : out.string();
  const std::string err_path = err.empty() ? "/dev/null" : err.string();
  const pid_t pid = fork();
  if (pid == 0) {
    const int in_fd = ::open("/dev/null", O_RDONLY);
    const int out_fd = ::open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int err_fd = ::open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (in_fd < 0 || out_fd < 0 || err_fd < 0) _exit(126);
    dup2(in_fd, 0);
    dup2(out_fd, 1);
    dup2(err_fd, 2);
    execv(program.c_str(), argv.data());
    _exit(127);
  }
  return pid;
}

/// Waits for `pid` to end: its exit status, or -1 when it did not exit (killed by a signal).
inline int exit_status_of(pid_t pid) {
  int status = 0;
  if (waitpid(pid, &status, 0) != pid) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace e2e

using namespace e2e;  // NOLINT: test-only convenience
