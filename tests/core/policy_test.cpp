// Selection-policy formulas against hand computation.
#include <catch2/catch.hpp>
#include <cmath>
#include <lfmcts/core/core.hpp>
#include <lfmcts/core/policy.hpp>
#include <lfmcts/core/tree_parallel.hpp>

#include "toy_domains.hpp"

using lfmcts::PuctVariant4;
using lfmcts::SelectionStats;
using lfmcts::Uct;

TEST_CASE("Uct score is Q + C sqrt(ln N(s) / N(s,a))", "[policy]") {
  // N(s) = 20, N(s,a) = 5, Q = 0.3, C = 2: 0.3 + 2 * sqrt(ln 20 / 5).
  // ln 20 = 2.995732273553991; / 5 = 0.5991464547107982; sqrt = 0.7740455120409899; * 2.
  const SelectionStats s{.q = 0.3,
                         .log_parent_visits = std::log(20.0),
                         .parent_visits = 20,
                         .child_visits = 5,
                         .prior = 0.7f};
  const double expected = 0.3 + 2.0 * 0.7740455120409899;
  CHECK(Uct{.c = 2.0}.score(s) == Approx(expected).epsilon(1e-12));
  // The prior plays no part in UCT.
  SelectionStats other = s;
  other.prior = 0.0f;
  CHECK(Uct{.c = 2.0}.score(other) == Uct{.c = 2.0}.score(s));
  // C = 0 is pure exploitation.
  CHECK(Uct{.c = 0.0}.score(s) == 0.3);
}

TEST_CASE("PuctVariant4 score is Q + C_b sqrt(ln N(s)/N(s,a)) + C_pb P/(N(s,a)+1)", "[policy]") {
  // N(s) = 20, N(s,a) = 5, Q = 0.3, P = 0.5, C_b = 2, C_pb = 3:
  // 0.3 + 2 * 0.7740455120409899 + 3 * 0.5 / 6 = 0.3 + 1.5480910240819798 + 0.25.
  const SelectionStats s{.q = 0.3,
                         .log_parent_visits = std::log(20.0),
                         .parent_visits = 20,
                         .child_visits = 5,
                         .prior = 0.5f};
  CHECK(PuctVariant4{.c_b = 2.0, .c_pb = 3.0}.score(s) ==
        Approx(0.3 + 1.5480910240819798 + 0.25).epsilon(1e-12));
  // With C_pb = 0 it is UCT.
  CHECK(PuctVariant4{.c_b = 2.0, .c_pb = 0.0}.score(s) == Uct{.c = 2.0}.score(s));
  // The prior bonus decays as 1/(N(s,a)+1): at N(s,a) = 1, P = 0.5, C_pb = 1 it is 0.25.
  const SelectionStats one{
      .q = 0.0, .log_parent_visits = 0.0, .parent_visits = 1, .child_visits = 1, .prior = 0.5f};
  CHECK(PuctVariant4{.c_b = 1.0, .c_pb = 1.0}.score(one) == 0.25);
}

TEST_CASE("unvisited scores under first-play urgency", "[policy]") {
  const SelectionStats s{.q = 0.0,
                         .log_parent_visits = std::log(4.0),
                         .parent_visits = 4,
                         .child_visits = 0,
                         .prior = 0.25f};
  CHECK(Uct{}.unvisited_score(0.7, s) == 0.7);
  // PUCT keeps the prior bonus with N(s,a) = 0: 0.7 + 2 * 0.25.
  CHECK(PuctVariant4{.c_b = 1.0, .c_pb = 2.0}.unvisited_score(0.7, s) == 1.2);
}

TEST_CASE("PuctAlphaZero score is Q + C P sqrt(N(s)) / (1 + N(s,a))", "[policy]") {
  // N(s) = 20, N(s,a) = 5, Q = 0.3, P = 0.5, C = 2: 0.3 + 2 * 0.5 * sqrt(20) / 6.
  // sqrt(20) = 4.47213595499958; / 6 = 0.74535599249993.
  const SelectionStats s{.q = 0.3,
                         .log_parent_visits = std::log(20.0),
                         .parent_visits = 20,
                         .child_visits = 5,
                         .prior = 0.5f};
  const lfmcts::PuctAlphaZero az{.c = 2.0};
  CHECK(az.score(s) == Approx(1.04535599249993).epsilon(1e-12));
  // Unvisited, with first-play urgency 0.7: 0.7 + 2 * 0.5 * sqrt(20) / 1.
  SelectionStats u = s;
  u.child_visits = 0;
  CHECK(az.unvisited_score(0.7, u) == Approx(5.17213595499958).epsilon(1e-12));
  // N(s) = 0 (a parent's first selection) counts as 1, so the prior still orders the children.
  u.parent_visits = 0;
  u.log_parent_visits = 0.0;
  CHECK(az.unvisited_score(0.7, u) == Approx(1.7).epsilon(1e-12));
  // The default constant is MuZero's c_1.
  CHECK(lfmcts::PuctAlphaZero{}.c == 1.25);
}

TEST_CASE("policy constants that are not finite and >= 0 are refused, naming the field",
          "[policy]") {
  using Catch::Matchers::Contains;
  using lfmcts::PuctAlphaZero;
  using lfmcts::RootParallelSearch;
  using lfmcts::Search;
  using lfmcts::SearchConfig;
  using lfmcts::TreeParallelSearch;
  const double nan = std::nan("");
  const double inf = HUGE_VAL;
  for (const double bad : {nan, inf, -inf, -0.5}) {
    INFO("constant " << bad);
    CHECK_THROWS_WITH((Search<toy::Corridor, Uct>(SearchConfig{}, Uct{.c = bad})),
                      Contains("lfmcts::Uct.c = ") && Contains("allowed a finite number >= 0"));
    CHECK_THROWS_WITH((Search<toy::Corridor, PuctVariant4>(SearchConfig{},
                                                           PuctVariant4{.c_b = 1.0, .c_pb = bad})),
                      Contains("PuctVariant4.c_pb = "));
    CHECK_THROWS_WITH((Search<toy::Corridor, PuctVariant4>(SearchConfig{},
                                                           PuctVariant4{.c_b = bad, .c_pb = 1.0})),
                      Contains("PuctVariant4.c_b = "));
    CHECK_THROWS_WITH(
        (Search<toy::Corridor, PuctAlphaZero>(SearchConfig{}, PuctAlphaZero{.c = bad})),
        Contains("PuctAlphaZero.c = "));
    CHECK_THROWS_WITH((TreeParallelSearch<toy::Corridor, Uct>(SearchConfig{.iterations = 100},
                                                              {.threads = 2}, Uct{.c = bad})),
                      Contains("lfmcts::Uct.c = "));
    CHECK_THROWS_WITH((RootParallelSearch<toy::Corridor, Uct>(SearchConfig{.iterations = 100},
                                                              {.threads = 2}, Uct{.c = bad})),
                      Contains("lfmcts::Uct.c = "));
  }
  // 0 and large finite constants are allowed (0: pure exploitation).
  CHECK_NOTHROW((Search<toy::Corridor, Uct>(SearchConfig{}, Uct{.c = 0.0})));
  CHECK_NOTHROW(
      (Search<toy::Corridor, PuctVariant4>(SearchConfig{}, PuctVariant4{.c_b = 0.0, .c_pb = 1e6})));
}
