#pragma once
/// @file thread_pool.hpp
/// The simulator's planning pool: `parallel_for(count, body)` runs body(worker, index) for every
/// index in [0, count) on `size()` workers (the calling thread is worker 0, so a pool of 1
/// spawns no thread) and returns when all are done. A thin owner of the core's fork-join team
/// (core/fork_join.hpp, which the parallel searches use too): indices are handed out one at a
/// time through an atomic counter (planning costs differ a lot between vehicles), idle helpers
/// block on a condition variable, and the first exception thrown by a body stops the hand-out
/// and is rethrown by parallel_for on the calling thread.
///
/// Thread safety: one thread at a time may call parallel_for; `worker` lets a body use
/// per-worker state (scratch buffers, planner objects) without locks.

#include <cstddef>
#include <stdexcept>
#include <string>
#include <utility>

#include "../core/fork_join.hpp"

namespace lfmcts::highway {

/// Fixed set of worker threads for repeated fork-join loops.
class ThreadPool {
 public:
  /// Starts `threads - 1` helper threads at once; threads must be >= 1. If a thread cannot be
  /// started (a process or container thread limit), the ones already started are stopped and
  /// joined and a std::runtime_error names how many could be started.
  explicit ThreadPool(std::size_t threads) : team_(checked(threads)) {
    try {
      team_.start();
    } catch (const lfmcts::detail::ThreadStartError& e) {
      throw std::runtime_error("cannot start planning thread " + std::to_string(e.started + 1) +
                               " of " + std::to_string(threads) + " (" + e.what() +
                               "): lower simulation.threads or the process's thread limit");
    }
  }

  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  /// Number of workers, the calling thread included.
  [[nodiscard]] std::size_t size() const noexcept { return team_.size(); }

  /// Runs body(worker, index) for index in [0, count); worker in [0, size()).
  template <class Body>
  void parallel_for(std::size_t count, Body&& body) {
    team_.parallel_for(count, std::forward<Body>(body));
  }

 private:
  static std::size_t checked(std::size_t threads) {
    if (threads == 0) throw std::invalid_argument("ThreadPool: threads must be >= 1");
    return threads;
  }

  lfmcts::detail::ForkJoinTeam team_;
};

}  // namespace lfmcts::highway
