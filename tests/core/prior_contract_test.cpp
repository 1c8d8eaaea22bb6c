// The prior contract: every P(s, a) a provider writes must be finite and >= 0 (the priors need
// not sum to 1). Anything else is rejected with std::invalid_argument naming the action and the
// value, before selection acts on it. This file is also built into test_core_assertions, with
// _GLIBCXX_ASSERTIONS, where reading an unset optional would abort.
#include <catch2/catch.hpp>
#include <cmath>
#include <lfmcts/core/core.hpp>
#include <limits>
#include <string>
#include <vector>

#include "toy_domains.hpp"

namespace {
template <class P>
void run_with(float bad, std::size_t at_depth, lfmcts::SearchConfig config = {}) {
  lfmcts::Search<toy::Corridor, P> search(config);
  lfmcts::DefaultRng rng(1);
  search.run(toy::Corridor{}, {}, rng,
             lfmcts::CallablePrior([&](const toy::Corridor::State& s, std::span<float> out) {
               out[0] = 0.25f;
               out[1] = 0.25f;
               out[2] = static_cast<std::size_t>(s.steps) == at_depth ? bad : 0.5f;
             }));
}
}  // namespace

TEMPLATE_TEST_CASE("non-finite and negative priors are rejected, naming the action and value",
                   "[prior][contract]", lfmcts::Uct, lfmcts::PuctVariant4, lfmcts::PuctAlphaZero) {
  using Catch::Matchers::Contains;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  for (const lfmcts::SearchConfig& config :
       {lfmcts::SearchConfig{.iterations = 200},
        lfmcts::SearchConfig{.iterations = 200, .fpu = lfmcts::Fpu::fixed(0.0)},
        lfmcts::SearchConfig{.iterations = 200, .fpu = lfmcts::Fpu::relative(0.0)}}) {
    for (std::size_t depth : {0u, 1u}) {
      INFO("depth " << depth);
      CHECK_THROWS_WITH(run_with<TestType>(nan, depth, config),
                        Contains("P(s, a = 2) = nan") && Contains("finite and >= 0"));
      CHECK_THROWS_WITH(run_with<TestType>(inf, depth, config), Contains("P(s, a = 2) = inf"));
      CHECK_THROWS_WITH(run_with<TestType>(-inf, depth, config), Contains("= -inf"));
      CHECK_THROWS_WITH(run_with<TestType>(-0.5f, depth, config), Contains("= -0.5"));
      CHECK_THROWS_WITH(run_with<TestType>(-2.0f, depth, config), Contains("= -2"));
      CHECK_THROWS_AS(run_with<TestType>(nan, depth, config), std::invalid_argument);
    }
    // Zero, and priors that do not sum to 1, are fine.
    CHECK_NOTHROW(run_with<TestType>(0.0f, 0, config));
    CHECK_NOTHROW(run_with<TestType>(7.5f, 0, config));
  }
}

TEST_CASE("after a rejected prior, the same Search object searches normally", "[prior][contract]") {
  lfmcts::Search<toy::Corridor> search(lfmcts::SearchConfig{.iterations = 300});
  lfmcts::DefaultRng rng(1);
  CHECK_THROWS(search.run(toy::Corridor{}, {}, rng, lfmcts::CallablePrior([](const auto&) {
                            return std::vector<float>{0.5f, std::nanf(""), 0.5f};
                          })));
  lfmcts::DefaultRng again(3);
  CHECK(search.run(toy::Corridor{}, {}, again).iterations == 300);
}
