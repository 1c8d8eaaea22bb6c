// EXPECT: must have `State step\(const State&, lfmcts::Action\) const`
#include <lfmcts/core/search.hpp>
struct NoStep {
  struct State {};
  static constexpr std::size_t action_count = 2;
  bool is_terminal(const State&) const { return false; }
  double evaluate(const State&, lfmcts::DefaultRng&) const { return 0.0; }
};
lfmcts::Search<NoStep> search;
