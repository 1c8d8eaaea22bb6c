// The simulator does not allocate per step in steady state: a counting global operator new,
// armed around steps after a warm-up.
#include <atomic>
#include <catch2/catch.hpp>
#include <cstdlib>
#include <new>
#include <vector>

#include "helpers.hpp"

namespace {
std::atomic<bool> counting{false};
std::atomic<long> allocations{0};
}  // namespace

#if defined(__SANITIZE_ADDRESS__)
// Under AddressSanitizer, which owns operator new, count through its allocation hooks instead.
// Declared by <sanitizer/allocator_interface.h>, which Debian's gcc does not ship; the runtime
// exports it.
extern "C" int __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void*,
                                                                             std::size_t),
                                                         void (*free_hook)(const volatile void*));
namespace {
void on_malloc(const volatile void*, std::size_t) {
  if (counting.load(std::memory_order_relaxed)) allocations.fetch_add(1);
}
void on_free(const volatile void*) {}
[[maybe_unused]] const int hooks_installed =
    __sanitizer_install_malloc_and_free_hooks(on_malloc, on_free);
}  // namespace
#else
void* operator new(std::size_t size) {
  if (counting.load(std::memory_order_relaxed)) allocations.fetch_add(1);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
#endif

using namespace hwtest;

std::vector<int> kept;  // global, so that its allocation cannot be elided

TEST_CASE("simulator: no allocation per step in steady state", "[highway][allocation]") {
  // The counter works: one allocation while armed is seen.
  allocations = 0;
  counting = true;
  kept.reserve(1000);
  counting = false;
  REQUIRE(allocations.load() >= 1);
  for (std::size_t threads : {1u, 2u}) {
    hw::SimulationConfig c;
    c.duration_s = 120.0;
    c.threads = threads;
    c.demand.flow_veh_per_h = 12000.0;
    hw::Simulator sim(c, maker<RandomAction>());
    while (sim.time_s() < 40.0) sim.step();  // the road fills, buffers reach their size
    allocations = 0;
    counting = true;
    while (!sim.done()) sim.step();
    counting = false;
    INFO("threads " << threads);
    CHECK(allocations.load() == 0);
    CHECK(sim.metrics().vehicles_exited > 0);
  }
}
