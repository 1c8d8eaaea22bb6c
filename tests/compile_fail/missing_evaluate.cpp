// EXPECT: must have `double evaluate\(const State&, Rng&\) const`
#include <lfmcts/core/search.hpp>
struct NoEvaluate {
  struct State {};
  static constexpr std::size_t action_count = 2;
  State step(const State& s, lfmcts::Action) const { return s; }
  bool is_terminal(const State&) const { return false; }
};
lfmcts::Search<NoEvaluate> search;
