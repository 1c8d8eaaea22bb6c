// EXPECT: COMPILES
// The control for the compile-fail tests: a complete domain compiles with the same command.
#include <lfmcts/core/search.hpp>
struct Complete {
  struct State {};
  static constexpr std::size_t action_count = 2;
  State step(const State& s, lfmcts::Action) const { return s; }
  bool is_terminal(const State&) const { return false; }
  double evaluate(const State&, lfmcts::DefaultRng&) const { return 0.0; }
};
lfmcts::Search<Complete> search;
