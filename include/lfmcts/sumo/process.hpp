#pragma once
/// @file process.hpp
/// The SUMO process the bridge drives: found on PATH (or given as a path), started with
/// fork/exec so that its pid, exit status and messages are ours, its stdout and stderr going to
/// a log file, killed with the bridge (PR_SET_PDEATHSIG). libtraci's own Simulation::start runs
/// SUMO through a shell in the background, which hides all three.
///
/// POSIX (Linux) only, like SUMO's Debian packages.

#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <stdexcept>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

#include "scenario.hpp"

namespace lfmcts::sumo {

using fs_path = std::filesystem::path;

/// SUMO ended, refused its input or could not be reached: one line saying which and why.
class SumoFailure : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The executable `name` resolves to: itself when it holds a '/', else the first match on PATH.
/// Throws BadInput naming `flag` when there is none.
inline std::string find_executable(const std::string& name, const std::string& flag) {
  auto executable = [](const std::string& p) {
    struct stat st {};
    return ::stat(p.c_str(), &st) == 0 && S_ISREG(st.st_mode) && ::access(p.c_str(), X_OK) == 0;
  };
  if (name.find('/') != std::string::npos) {
    if (executable(name)) return name;
    throw BadInput(flag + " = " + name +
                   ": no executable file there; allowed a SUMO binary (sumo or sumo-gui, "
                   "Debian package sumo)");
  }
  const char* path = std::getenv("PATH");
  std::string dirs = path ? path : "";
  std::size_t start = 0;
  while (start <= dirs.size()) {
    const std::size_t end = std::min(dirs.find(':', start), dirs.size());
    const std::string dir = dirs.substr(start, end - start);
    const std::string candidate = (dir.empty() ? std::string(".") : dir) + "/" + name;
    if (executable(candidate)) return candidate;
    start = end + 1;
  }
  throw BadInput(flag + " = " + name +
                 ": not found on PATH; allowed a SUMO binary name or path (install Debian's "
                 "sumo package: scripts/install-deps.sh)");
}

/// A TCP port that was free a moment ago (bound to port 0 and released).
inline int free_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) throw SumoFailure("cannot create a socket to find a free port for TraCI");
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;
  socklen_t len = sizeof addr;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 ||
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len) != 0) {
    ::close(fd);
    throw SumoFailure("cannot find a free TCP port for TraCI");
  }
  const int port = ntohs(addr.sin_port);
  ::close(fd);
  return port;
}

/// A running SUMO. The destructor kills it (SIGKILL) if it still runs and reaps it.
class SumoProcess {
 public:
  /// Starts `binary` with `args` (argv[1..]); stdin from /dev/null, stdout and stderr appended
  /// to `log`. Throws SumoFailure when fork fails; a failing exec shows as exit status 127.
  SumoProcess(const std::string& binary, const std::vector<std::string>& args,
              std::filesystem::path log)
      : log_(std::move(log)) {
    std::vector<std::string> argv_storage;
    argv_storage.push_back(binary);
    argv_storage.insert(argv_storage.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (std::string& a : argv_storage) argv.push_back(a.data());
    argv.push_back(nullptr);
    // SUMO warns on every start without SUMO_HOME (and cannot validate XML): point it at the
    // data next to the binary (Debian: /usr/bin/sumo -> /usr/share/sumo) when it is unset.
    std::vector<std::string> env_storage;
    // environ: declared by <unistd.h> (glibc with _GNU_SOURCE, which g++ and clang++ define
    // for C++), so this header declares nothing of the process's itself.
    for (char** e = environ; *e; ++e) env_storage.emplace_back(*e);
    const fs_path home = fs_path(binary).parent_path().parent_path() / "share" / "sumo";
    std::error_code ec;
    if (!std::getenv("SUMO_HOME") && std::filesystem::is_directory(home, ec))
      env_storage.push_back("SUMO_HOME=" + home.string());
    std::vector<char*> envp;
    for (std::string& e : env_storage) envp.push_back(e.data());
    envp.push_back(nullptr);
    const int log_fd = ::open(log_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (log_fd < 0)
      throw SumoFailure("cannot create the SUMO log " + log_.string() + ": " +
                        std::strerror(errno));
    const pid_t parent = ::getpid();
    pid_ = ::fork();
    if (pid_ < 0) {
      ::close(log_fd);
      throw SumoFailure(std::string("cannot start SUMO: fork failed: ") + std::strerror(errno));
    }
    if (pid_ == 0) {
      // Child: only async-signal-safe calls until exec.
      ::prctl(PR_SET_PDEATHSIG, SIGKILL);
      if (::getppid() != parent) ::_exit(126);
      const int null_fd = ::open("/dev/null", O_RDONLY);
      if (null_fd >= 0) ::dup2(null_fd, 0);
      ::dup2(log_fd, 1);
      ::dup2(log_fd, 2);
      ::execve(argv[0], argv.data(), envp.data());
      ::_exit(127);
    }
    ::close(log_fd);
  }
  SumoProcess(const SumoProcess&) = delete;
  SumoProcess& operator=(const SumoProcess&) = delete;
  ~SumoProcess() { kill(); }

  pid_t pid() const noexcept { return pid_; }

  /// Null while SUMO runs; once it has ended, how ("exited with status 1", "was killed by
  /// signal 9 (Killed)"). Never blocks.
  std::optional<std::string> ended() {
    if (!status_) {
      int status = 0;
      const pid_t r = ::waitpid(pid_, &status, WNOHANG);
      if (r == 0) return std::nullopt;
      status_ = r == pid_ ? status : 0;
    }
    return describe(*status_);
  }

  /// Waits up to `timeout` for SUMO to end by itself; true if it did.
  bool wait_for_exit(std::chrono::milliseconds timeout) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (!ended()) {
      if (std::chrono::steady_clock::now() >= until) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return true;
  }

  /// Exit status 0?
  bool succeeded() { return ended() && WIFEXITED(*status_) && WEXITSTATUS(*status_) == 0; }

  /// Kills SUMO (SIGKILL) if it runs, and reaps it.
  void kill() {
    if (pid_ <= 0 || ended()) return;
    ::kill(pid_, SIGKILL);
    int status = 0;
    if (::waitpid(pid_, &status, 0) == pid_) status_ = status;
  }

  /// SUMO's most telling message: its first "Error: ..." line, else its last non-empty line,
  /// else "" (the log is read as written so far).
  std::string message() const {
    std::ifstream in(log_);
    std::string line, last, error;
    while (std::getline(in, line)) {
      while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
      if (line.empty()) continue;
      if (error.empty() && line.rfind("Error:", 0) == 0) error = line;
      last = line;
    }
    return error.empty() ? last : error;
  }

  const std::filesystem::path& log() const noexcept { return log_; }

 private:
  static std::string describe(int status) {
    if (WIFEXITED(status)) {
      if (WEXITSTATUS(status) == 127) return "could not be executed (exit status 127)";
      return "exited with status " + std::to_string(WEXITSTATUS(status));
    }
    if (WIFSIGNALED(status))
      return "was killed by signal " + std::to_string(WTERMSIG(status)) + " (" +
             ::strsignal(WTERMSIG(status)) + ")";
    return "ended (wait status " + std::to_string(status) + ")";
  }

  std::filesystem::path log_;
  pid_t pid_ = -1;
  std::optional<int> status_{};
};

}  // namespace lfmcts::sumo
