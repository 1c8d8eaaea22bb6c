#pragma once
/// @file fork_join.hpp
/// The project's one fork-join thread team, kept between runs: the parallel searches
/// (RootParallelSearch, TreeParallelSearch) use run(task), the highway's planning phase
/// (highway::ThreadPool, a thin owner of a team) parallel_for(count, body).
///
/// run(task) calls task(i) for i = 0 .. size-1, task(0) on the calling thread and task(1) ..
/// task(size-1) on threads that the team started once (at its first run, or at start()) and
/// keeps until it is destroyed. A decision of a few hundred microseconds then does not pay for
/// starting and joining threads every time (bench/core_search.cpp measures both).
/// parallel_for(count, body) runs body(member, index) for every index in [0, count) on the
/// team, handing the indices out one at a time through an atomic counter (costs that differ a
/// lot between indices balance best that way); the first exception a body throws stops the
/// hand-out and is rethrown on the calling thread once all members have returned.
///
/// Contract: task(i) must not throw (the searches catch inside their tasks and rethrow after
/// the join; parallel_for does the same for its bodies); run() returns when every task(i) has
/// returned, and everything the tasks wrote happens-before that return (the team's mutex orders
/// it). One run at a time: run() and parallel_for() are not reentrant and not for concurrent
/// callers. Idle members block on a condition variable; nothing spins. Destroying the team
/// stops and joins its threads.
///
/// Linking: starts std::threads; link Threads::Threads.

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <mutex>
#include <stop_token>
#include <system_error>
#include <thread>
#include <type_traits>
#include <vector>

namespace lfmcts::detail {

/// What ForkJoinTeam::start() throws when a thread cannot start (a process or container thread
/// limit): the system's error, and how many of the team's threads had started (and were then
/// stopped and joined).
struct ThreadStartError : std::system_error {
  ThreadStartError(const std::system_error& e, std::size_t started_threads)
      : std::system_error(e), started(started_threads) {}
  std::size_t started;
};

class ForkJoinTeam {
 public:
  /// A team of `size` (>= 1) members: the caller and size - 1 threads, started at the first run.
  explicit ForkJoinTeam(std::size_t size) : size_(size) {}
  ForkJoinTeam(const ForkJoinTeam&) = delete;
  ForkJoinTeam& operator=(const ForkJoinTeam&) = delete;
  ~ForkJoinTeam() = default;  // threads_ goes first: each jthread asks to stop and joins

  std::size_t size() const noexcept { return size_; }
  /// Threads started so far (0 before the first run with size > 1, then size - 1).
  std::size_t started_threads() const noexcept { return threads_.size(); }

  /// Starts the size - 1 threads now instead of at the first run (nothing once they run). A
  /// thread that cannot start: the started ones are stopped and joined, and ThreadStartError
  /// is thrown; a later start() or run() tries the whole team again.
  void start() {
    if (size_ == 1 || !threads_.empty()) return;
    threads_.reserve(size_ - 1);
    try {
      for (std::size_t i = 1; i < size_; ++i)
        threads_.emplace_back([this, i](std::stop_token stop) { member(i, stop); });
    } catch (const std::system_error& e) {
      // Stop and join the started ones (they wait on their stop token), so that the next run
      // starts the whole team again instead of waiting for members that do not exist.
      const std::size_t started = threads_.size();
      threads_.clear();
      throw ThreadStartError(e, started);
    } catch (...) {
      threads_.clear();
      throw;
    }
  }

  /// Runs body(member, index) for every index in [0, count), member in [0, size()), indices
  /// handed out one at a time; rethrows the first exception a body threw, after all members
  /// returned (the indices not yet handed out are then skipped).
  template <class Body>
  void parallel_for(std::size_t count, Body&& body) {
    if (count == 0) return;
    std::atomic<std::size_t> next{0};
    std::mutex error_mutex;
    std::exception_ptr error;
    auto task = [&](std::size_t member) {
      for (;;) {
        const std::size_t i = next.fetch_add(1, std::memory_order_relaxed);
        if (i >= count) return;
        try {
          body(member, i);
        } catch (...) {
          const std::lock_guard<std::mutex> lock(error_mutex);
          if (!error) error = std::current_exception();
          next.store(count, std::memory_order_relaxed);
        }
      }
    };
    run(task);
    if (error) std::rethrow_exception(error);
  }

  /// Calls task(i) for every member i, task(0) on this thread; returns once all have returned.
  template <class Task>
  void run(Task& task) {
    if (size_ == 1) {
      task(std::size_t{0});
      return;
    }
    if (threads_.empty()) start();
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      task_ = &task;
      call_ = [](void* t, std::size_t i) { (*static_cast<Task*>(t))(i); };
      pending_ = size_ - 1;
      ++generation_;
    }
    wake_.notify_all();
    task(std::size_t{0});
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, [this] { return pending_ == 0; });
    task_ = nullptr;
  }

 private:
  void member(std::size_t i, const std::stop_token& stop) {
    std::uint64_t seen = 0;
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) {
      if (!wake_.wait(lock, stop, [&] { return generation_ != seen; })) return;  // stopping
      seen = generation_;
      void* task = task_;
      void (*call)(void*, std::size_t) = call_;
      lock.unlock();
      call(task, i);
      lock.lock();
      if (--pending_ == 0) done_.notify_one();
    }
  }

  std::size_t size_;
  std::mutex mutex_;
  std::condition_variable_any wake_;  // members wait for a new generation (or a stop)
  std::condition_variable done_;      // the caller waits for pending_ == 0
  std::uint64_t generation_ = 0;      // one per run
  std::size_t pending_ = 0;           // members of this run still working
  void* task_ = nullptr;
  void (*call_)(void*, std::size_t) = nullptr;
  std::vector<std::jthread> threads_;  // last: destroyed (stopped and joined) first
};

}  // namespace lfmcts::detail
