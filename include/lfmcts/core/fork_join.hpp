#pragma once
/// @file fork_join.hpp
/// A fork-join team of threads kept between runs, for the parallel searches
/// (RootParallelSearch, TreeParallelSearch): run(task) calls task(i) for i = 0 .. size-1,
/// task(0) on the calling thread and task(1) .. task(size-1) on threads that the team started
/// once, at its first run, and keeps until it is destroyed. A decision of a few hundred
/// microseconds then does not pay for starting and joining threads every time
/// (bench/core_search.cpp measures both).
///
/// Contract: task(i) must not throw (the searches catch inside their tasks and rethrow after
/// the join); run() returns when every task(i) has returned, and everything the tasks wrote
/// happens-before that return (the team's mutex orders it). One run at a time: run() is not
/// reentrant and not for concurrent callers. Destroying the team stops and joins its threads.
///
/// Linking: starts std::threads; link Threads::Threads.

#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <stop_token>
#include <thread>
#include <vector>

namespace lfmcts::detail {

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
  void start() {
    threads_.reserve(size_ - 1);
    try {
      for (std::size_t i = 1; i < size_; ++i)
        threads_.emplace_back([this, i](std::stop_token stop) { member(i, stop); });
    } catch (...) {
      // A thread could not start: stop and join the started ones (they wait on their stop
      // token), so that the next run starts the whole team again instead of waiting for
      // members that do not exist.
      threads_.clear();
      throw;
    }
  }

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
