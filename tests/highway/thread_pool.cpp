#include <atomic>
#include <catch2/catch.hpp>
#include <lfmcts/highway/thread_pool.hpp>
#include <stdexcept>
#include <string>
#include <vector>

using lfmcts::highway::ThreadPool;

TEST_CASE("thread pool: every index runs exactly once, on a valid worker", "[highway][pool]") {
  for (std::size_t threads : {1u, 2u, 4u}) {
    ThreadPool pool(threads);
    REQUIRE(pool.size() == threads);
    for (int round = 0; round < 50; ++round) {
      std::vector<std::atomic<int>> hits(97);
      std::atomic<bool> bad_worker{false};
      pool.parallel_for(hits.size(), [&](std::size_t worker, std::size_t i) {
        if (worker >= threads) bad_worker = true;
        hits[i].fetch_add(1);
      });
      for (auto& h : hits) REQUIRE(h.load() == 1);
      REQUIRE_FALSE(bad_worker.load());
    }
    pool.parallel_for(0, [](std::size_t, std::size_t) { FAIL("no index"); });
  }
}

TEST_CASE("thread pool: the first exception is rethrown, the pool stays usable",
          "[highway][pool]") {
  ThreadPool pool(3);
  REQUIRE_THROWS_WITH(pool.parallel_for(100,
                                        [](std::size_t, std::size_t i) {
                                          if (i == 17) throw std::runtime_error("boom 17");
                                        }),
                      "boom 17");
  std::atomic<int> n{0};
  pool.parallel_for(10, [&](std::size_t, std::size_t) { ++n; });
  CHECK(n.load() == 10);
  REQUIRE_THROWS(ThreadPool(0));
}

// "A thread that cannot start is an error, not a deadlock" is tests/thread_pool_limit.cpp: it
// needs a process of its own, and shows as skipped where the thread limit has no effect.
