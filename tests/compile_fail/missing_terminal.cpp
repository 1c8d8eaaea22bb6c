// EXPECT: must have `bool is_terminal\(const State&\) const`
#include <lfmcts/core/search.hpp>
struct NoTerminal {
  struct State {};
  static constexpr std::size_t action_count = 2;
  State step(const State& s, lfmcts::Action) const { return s; }
  double evaluate(const State&, lfmcts::DefaultRng&) const { return 0.0; }
};
lfmcts::Search<NoTerminal> search;
