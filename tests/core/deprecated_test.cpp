// The spellings kept for one release (docs/core.md, "Deprecated spellings"): the four FPU fields
// of SearchConfig, effective_fpu_mode() and the parallel searches' positional settings. They
// must compile (with a deprecation warning: tests/compile_fail/deprecated_*.cpp checks that) and
// mean what they always meant: the same trees as the new spellings, the same messages.
#if defined(__GNUC__)
#pragma GCC diagnostic ignored "-Wdeprecated-declarations"
#endif
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <lfmcts/core/core.hpp>
#include <lfmcts/core/root_parallel.hpp>
#include <lfmcts/core/tree_parallel.hpp>
#include <limits>
#include <optional>
#include <vector>

#include "toy_domains.hpp"

namespace {

using lfmcts::DefaultRng;
using lfmcts::Fpu;
using lfmcts::FpuMode;
using lfmcts::SearchConfig;

template <class P = lfmcts::PuctVariant4>
std::vector<lfmcts::NodeStats> tree_of(const SearchConfig& config, std::uint64_t seed) {
  lfmcts::Search<toy::Corridor, P> search(config);
  DefaultRng rng(seed);
  search.run(toy::Corridor{}, {}, rng, lfmcts::CallablePrior(toy::corridor_prior));
  const auto nodes = search.nodes();
  return {nodes.begin(), nodes.end()};
}

void require_same(const std::vector<lfmcts::NodeStats>& a,
                  const std::vector<lfmcts::NodeStats>& b) {
  REQUIRE(a.size() == b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    INFO("node " << i);
    CHECK(a[i].visits == b[i].visits);
    CHECK(a[i].value_sum == b[i].value_sum);
  }
}

}  // namespace

TEST_CASE("deprecated FPU fields: the same trees as the Fpu they spell", "[deprecated][fpu]") {
  for (const std::uint64_t seed : {1u, 2u}) {
    INFO("seed " << seed);
    // first_play_urgency alone always meant the fixed mode, and so does it with fpu_mode fixed.
    for (const double v : {0.0, 0.4, 1e9}) {
      INFO("fixed " << v);
      const auto expected = tree_of(SearchConfig{.iterations = 600, .fpu = Fpu::fixed(v)}, seed);
      require_same(tree_of(SearchConfig{.iterations = 600, .first_play_urgency = v}, seed),
                   expected);
      require_same(
          tree_of(
              SearchConfig{.iterations = 600, .first_play_urgency = v, .fpu_mode = FpuMode::fixed},
              seed),
          expected);
    }
    // Relative with a reduction, with and without a floor; set by assignment too.
    require_same(
        tree_of(
            SearchConfig{.iterations = 600, .fpu_mode = FpuMode::relative, .fpu_reduction = 0.2},
            seed),
        tree_of(SearchConfig{.iterations = 600, .fpu = Fpu::relative(0.2)}, seed));
    SearchConfig assigned{.iterations = 600};
    assigned.fpu_mode = FpuMode::relative;
    assigned.fpu_reduction = 0.1;
    assigned.fpu_floor = 0.0;
    CHECK(assigned.effective_fpu() == Fpu::relative(0.1, 0.0));
    require_same(tree_of(assigned, seed),
                 tree_of(SearchConfig{.iterations = 600, .fpu = Fpu::relative(0.1, 0.0)}, seed));
    // The relative tree differs from the default's, so the comparisons above can fail.
    const auto relative =
        tree_of(SearchConfig{.iterations = 600, .fpu = Fpu::relative(0.1, 0.0)}, seed);
    const auto plain = tree_of(SearchConfig{.iterations = 600}, seed);
    bool differ = relative.size() != plain.size();
    for (std::size_t i = 0; i < std::min(relative.size(), plain.size()); ++i)
      differ = differ || relative[i].visits != plain[i].visits;
    CHECK(differ);
  }
}

TEST_CASE("deprecated FPU fields: read back, effective_fpu_mode, and their messages",
          "[deprecated][fpu]") {
  using Catch::Matchers::Contains;
  const SearchConfig c{.first_play_urgency = 0.5, .fpu_mode = FpuMode::fixed};
  CHECK(c.fpu_mode == FpuMode::fixed);
  CHECK(static_cast<bool>(c.first_play_urgency));
  CHECK(*c.first_play_urgency == 0.5);
  CHECK(c.effective_fpu_mode() == FpuMode::fixed);
  CHECK(SearchConfig{.first_play_urgency = 0.5}.effective_fpu_mode() == FpuMode::fixed);
  CHECK(SearchConfig{}.effective_fpu_mode() == FpuMode::unvisited_first);
  CHECK_FALSE(static_cast<bool>(SearchConfig{}.fpu_floor));
  // The messages they always gave.
  CHECK_THROWS_WITH(
      (SearchConfig{.fpu_mode = FpuMode::fixed}.validate()),
      Contains("SearchConfig.first_play_urgency = unset") && Contains("fpu_mode = fixed"));
  CHECK_THROWS_WITH(
      (SearchConfig{.first_play_urgency = 0.0, .fpu_mode = FpuMode::relative}.validate()),
      Contains("first_play_urgency") && Contains("relative"));
  CHECK_THROWS_WITH((SearchConfig{.fpu_mode = FpuMode::relative, .fpu_reduction = -0.1}.validate()),
                    Contains("SearchConfig.fpu_reduction"));
  CHECK_THROWS_WITH((SearchConfig{.fpu_floor = 0.0}.validate()),
                    Contains("fpu_floor = 0") && Contains("unless fpu_mode = relative"));
  CHECK_THROWS_WITH((SearchConfig{.fpu_mode = static_cast<FpuMode>(7)}.validate()),
                    Contains("fpu_mode = 7"));
  // Both spellings at once: refused, naming the new field.
  CHECK_THROWS_WITH((SearchConfig{.fpu = Fpu::relative(0.1), .fpu_floor = 0.0}.validate()),
                    Contains("SearchConfig.fpu = relative(0.1)") && Contains("set only fpu"));
  CHECK_NOTHROW((SearchConfig{.fpu_mode = FpuMode::relative, .fpu_floor = -1.0}.validate()));
}

TEST_CASE("deprecated positional parallel settings: the same searches as ParallelConfig",
          "[deprecated][parallel]") {
  const toy::Corridor corridor;
  const SearchConfig config{.iterations = 2000};
  // Root parallelism is deterministic: the same merged result, bit for bit.
  lfmcts::RootParallelSearch<toy::Corridor> old_roots(config, 2);
  lfmcts::RootParallelSearch<toy::Corridor> new_roots(config, {.threads = 2});
  CHECK(old_roots.threads() == 2);
  const lfmcts::SearchResult a = old_roots.run(corridor, {}, 7);
  const lfmcts::SearchResult& b = new_roots.run(corridor, {}, 7);
  for (std::size_t i = 0; i < a.children.size(); ++i) {
    CHECK(a.children[i].visits == b.children[i].visits);
    CHECK(a.children[i].q == b.children[i].q);
  }
  // Tree parallelism: the settings arrive where the aggregate puts them.
  lfmcts::TreeParallelSearch<toy::Corridor> old_tree(config, 2, -1.0);
  CHECK(old_tree.threads() == 2);
  CHECK(old_tree.virtual_loss() == -1.0);
  CHECK(old_tree.run(corridor, {}, 3).iterations == 2000);
  CHECK_THROWS_WITH((lfmcts::TreeParallelSearch<toy::Corridor>(config, 2, std::nan(""))),
                    Catch::Matchers::Contains("ParallelConfig.virtual_loss = nan"));
}
