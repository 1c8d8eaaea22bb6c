#pragma once
/// @file connection.hpp
/// SUMO's process and its TraCI connection for one bridge run (bridge.hpp): start the process,
/// connect with retries until a timeout, turn a failing TraCI call into a SumoFailure that says
/// what happened to SUMO, close on success, kill on failure. And SigpipeBlock, which keeps a
/// dying SUMO's closed socket from killing the program without changing process-wide state.
///
/// Thread safety: one connection per process at a time (libtraci keeps one current one).

#include <libsumo/libtraci.h>
#include <signal.h>

#include <chrono>
#include <exception>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "../core/detail/format.hpp"
#include "../highway/simulator.hpp"
#include "process.hpp"

namespace lfmcts::sumo {

/// libtraci writes to a socket that a dying SUMO closes: the write must fail (EPIPE, then a
/// libtraci exception that the bridge reports), not kill the program. While it lives, this
/// blocks SIGPIPE in the calling thread only, the one that makes every TraCI call; on its end
/// it consumes a SIGPIPE raised meanwhile and restores the thread's mask. No process-wide state
/// (the signal's disposition) changes, so a program that embeds the bridge keeps its own.
class SigpipeBlock {
 public:
  SigpipeBlock() {
    ::sigemptyset(&pipe_);
    ::sigaddset(&pipe_, SIGPIPE);
    sigset_t pending;
    ::sigemptyset(&pending);
    ::sigpending(&pending);
    was_pending_ = ::sigismember(&pending, SIGPIPE) == 1;
    blocked_ = ::pthread_sigmask(SIG_BLOCK, &pipe_, &old_) == 0;
  }
  ~SigpipeBlock() {
    if (!blocked_) return;
    sigset_t pending;
    ::sigemptyset(&pending);
    if (!was_pending_ && ::sigpending(&pending) == 0 && ::sigismember(&pending, SIGPIPE) == 1) {
      const timespec now{0, 0};
      ::sigtimedwait(&pipe_, nullptr, &now);
    }
    ::pthread_sigmask(SIG_SETMASK, &old_, nullptr);
  }
  SigpipeBlock(const SigpipeBlock&) = delete;
  SigpipeBlock& operator=(const SigpipeBlock&) = delete;

 private:
  sigset_t pipe_{}, old_{};
  bool was_pending_ = false, blocked_ = false;
};

/// A SUMO process and the TraCI connection to it.
class SumoConnection {
 public:
  SumoConnection() = default;
  /// Sets the executable that open() starts (find_executable's result).
  void set_binary(std::string binary) { binary_ = std::move(binary); }
  SumoConnection(const SumoConnection&) = delete;
  SumoConnection& operator=(const SumoConnection&) = delete;
  ~SumoConnection() { abandon(); }

  const std::string& binary_path() const noexcept { return binary_; }
  /// SUMO's version, as TraCI reports it once connected.
  const std::string& version() const noexcept { return version_; }

  /// Starts SUMO with `args` (which must ask for TraCI on `port`; stdout and stderr to `log`)
  /// and connects, retrying every 20 ms for up to `timeout_s`. `input` names what SUMO was
  /// asked to run, for the message when it ends first. Throws SumoFailure.
  void open(const std::vector<std::string>& args, int port, const std::filesystem::path& log,
            double timeout_s, const std::string& input) {
    process_ = std::make_unique<SumoProcess>(binary_, args, log);
    static int connection_count = 0;
    label_ = "lfmcts" + std::to_string(++connection_count);
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (true) {
      if (const auto how = process_->ended())
        throw SumoFailure("SUMO (" + binary_ + ") " + *how + " before accepting TraCI; " + input +
                          last_message());
      try {
        libtraci::Simulation::init(port, 0, "localhost", label_);
        connected_ = true;
        break;
      } catch (const std::exception&) {
        if (std::chrono::steady_clock::now() >= until)
          throw SumoFailure("SUMO (" + binary_ + ") did not accept a TraCI connection on port " +
                            std::to_string(port) + " within " + lfmcts::detail::num(timeout_s) +
                            " s");
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
    }
    version_ = libtraci::Simulation::getVersion().second;
  }

  /// " (SUMO: its last message)", or "" when it said nothing.
  std::string last_message() const {
    if (!process_) return "";
    const std::string m = process_->message();
    return m.empty() ? "" : " (SUMO: " + m + ")";
  }

  /// Runs `f` (TraCI calls at simulated time t); a failure becomes a SumoFailure that says what
  /// happened to SUMO. SumoFailure, BadInput and highway::CapacityError pass as they are.
  template <class F>
  void guarded(double t, F&& f) {
    try {
      f();
    } catch (const SumoFailure&) {
      throw;
    } catch (const BadInput&) {
      throw;
    } catch (const highway::CapacityError&) {
      throw;
    } catch (const std::exception& e) {
      // Give a dying SUMO a moment to be reaped, then say what happened.
      if (process_) process_->wait_for_exit(std::chrono::milliseconds(500));
      const std::string at = " at t = " + lfmcts::detail::num(t) + " s";
      if (process_)
        if (const auto how = process_->ended())
          throw SumoFailure("SUMO " + *how + " mid-run" + at + last_message());
      throw SumoFailure("TraCI failed" + at + ": " + e.what() + last_message());
    }
  }

  /// Closes the connection (a TraCI call: run it under guarded()).
  void close(const char* reason) {
    libtraci::Simulation::close(reason);
    connected_ = false;
  }

  /// After close(): waits for SUMO to exit, and throws SumoFailure unless it did so within
  /// `timeout` with success.
  void wait_for_success(std::chrono::milliseconds timeout) {
    if (!process_->wait_for_exit(timeout))
      throw SumoFailure("SUMO did not exit within " + std::to_string(timeout.count() / 1000) +
                        " s after the end of the run");
    if (!process_->succeeded())
      throw SumoFailure("SUMO " + *process_->ended() + " at the end of the run" + last_message());
  }

  /// On a failure: closes the connection quietly and kills SUMO.
  void abandon() noexcept {
    if (connected_) {
      try {
        libtraci::Simulation::close("lfmcts bridge: failed");
      } catch (...) {
      }
      connected_ = false;
    }
    if (process_) process_->kill();
  }

 private:
  std::string binary_;
  std::unique_ptr<SumoProcess> process_;
  std::string label_;
  bool connected_ = false;
  std::string version_;
};

}  // namespace lfmcts::sumo
