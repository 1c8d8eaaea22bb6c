// EXPECT: the selection policy must have
#include <lfmcts/core/search.hpp>
struct Fine {
  struct State {};
  static constexpr std::size_t action_count = 2;
  State step(const State& s, lfmcts::Action) const { return s; }
  bool is_terminal(const State&) const { return false; }
  double evaluate(const State&, lfmcts::DefaultRng&) const { return 0.0; }
};
struct NoScore {};
lfmcts::Search<Fine, NoScore> search;
