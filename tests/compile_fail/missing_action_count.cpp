// EXPECT: must give its action count
#include <lfmcts/core/search.hpp>
struct NoActionCount {
  struct State {};
  State step(const State& s, lfmcts::Action) const { return s; }
  bool is_terminal(const State&) const { return false; }
  double evaluate(const State&, lfmcts::DefaultRng&) const { return 0.0; }
};
lfmcts::Search<NoActionCount> search;
