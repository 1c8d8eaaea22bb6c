// Golden trees: fingerprints of whole trees and results from fixed seeds, computed with the core
// as it was before the opt-in features of issue 14 (legal actions, relative first-play urgency,
// the AlphaZero policy, two players, tree reuse). A domain and a configuration that use none of
// them must search exactly as before, bit for bit; a changed fingerprint here means they do not.
#include <bit>
#include <catch2/catch.hpp>
#include <cstdint>
#include <lfmcts/core/core.hpp>
#include <vector>

#include "toy_domains.hpp"

namespace {

/// FNV-1a over explicit fields (not the struct's bytes, so that a change of layout alone does
/// not change the fingerprint).
struct Fnv {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  void add(std::uint64_t v) {
    for (int i = 0; i < 8; ++i) {
      h ^= (v >> (8 * i)) & 0xFF;
      h *= 0x100000001b3ULL;
    }
  }
  void add(double v) { add(std::bit_cast<std::uint64_t>(v)); }
  void add(float v) { add(static_cast<std::uint64_t>(std::bit_cast<std::uint32_t>(v))); }
};

template <class S>
std::uint64_t fingerprint(const S& search, const lfmcts::SearchResult& r) {
  Fnv f;
  for (const auto& n : search.nodes()) {
    f.add(n.value_sum);
    f.add(static_cast<std::uint64_t>(n.visits));
    f.add(static_cast<std::uint64_t>(n.first_child));
    f.add(static_cast<std::uint64_t>(n.parent));
    f.add(n.prior);
    f.add(static_cast<std::uint64_t>(n.action));
    f.add(static_cast<std::uint64_t>(n.child_count));
    f.add(static_cast<std::uint64_t>(n.depth));
    f.add(static_cast<std::uint64_t>(n.terminal));
  }
  f.add(static_cast<std::uint64_t>(r.action));
  for (const auto& c : r.children) {
    f.add(static_cast<std::uint64_t>(c.action));
    f.add(static_cast<std::uint64_t>(c.visits));
    f.add(c.q);
    f.add(c.prior);
  }
  for (const float v : r.visit_distribution) f.add(v);
  f.add(static_cast<std::uint64_t>(r.iterations));
  f.add(static_cast<std::uint64_t>(r.nodes));
  f.add(static_cast<std::uint64_t>(r.max_depth));
  f.add(static_cast<std::uint64_t>(r.stop_reason));
  return f.h;
}

template <class D, class P, class Prior = lfmcts::UniformPrior>
std::uint64_t golden(const D& domain, lfmcts::SearchConfig config, P policy, std::uint64_t seed,
                     Prior prior = {}) {
  lfmcts::Search<D, P> search(config, policy);
  lfmcts::DefaultRng rng(seed);
  const auto& r = search.run(domain, typename D::State{}, rng, prior);
  return fingerprint(search, r);
}

void check_golden(const char* name, std::uint64_t actual, std::uint64_t expected) {
  INFO(name << ": fingerprint 0x" << std::hex << actual << ", expected 0x" << expected);
  CHECK(actual == expected);
}

}  // namespace

TEST_CASE("golden trees: default searches are bit-identical to the pre-issue-14 core",
          "[search][golden]") {
  using lfmcts::PuctVariant4;
  using lfmcts::SearchConfig;
  using lfmcts::Uct;
  const toy::Corridor corridor;
  const toy::Bandit bandit{{0.2, 0.5, 0.8, 0.4, 0.6}};
  const auto corridor_prior =
      lfmcts::CallablePrior([](const toy::Corridor::State& s) { return toy::corridor_prior(s); });

  check_golden("corridor_uct", golden(corridor, SearchConfig{.iterations = 2000}, Uct{}, 5),
               0xbfdfc86f215937e0ULL);
  check_golden("corridor_puct_prior",
               golden(corridor, SearchConfig{.iterations = 1500, .expansion_threshold = 1},
                      PuctVariant4{.c_b = 0.5, .c_pb = 1.0}, 21, corridor_prior),
               0x2288386a5686043dULL);
  check_golden("corridor_fpu_normalized",
               golden(corridor,
                      SearchConfig{.iterations = 1000,
                                   .expansion_threshold = 2,
                                   .fpu = lfmcts::Fpu::fixed(0.3),
                                   .normalize_q = true},
                      PuctVariant4{}, 8, corridor_prior),
               0x47e9cabc78c4e731ULL);
  check_golden("corridor_threshold0_maxq",
               golden(corridor,
                      SearchConfig{.iterations = 700,
                                   .expansion_threshold = 0,
                                   .root_action = lfmcts::RootActionRule::max_q},
                      Uct{.c = 0.7}, 3),
               0xd8e5a15ef72cbd94ULL);
  check_golden("corridor_node_cap",
               golden(corridor, SearchConfig{.iterations = 100000, .max_nodes = 200}, Uct{}, 9),
               0xd726a5846a958694ULL);
  check_golden("bandit_uct", golden(bandit, SearchConfig{.iterations = 500}, Uct{}, 2),
               0xcb92765a02236019ULL);
  check_golden("bandit_fpu_puct",
               golden(bandit, SearchConfig{.iterations = 300, .fpu = lfmcts::Fpu::fixed(0.5)},
                      PuctVariant4{.c_b = 1.0, .c_pb = 2.0}, 4),
               0xb372cb63c83f311bULL);
}
