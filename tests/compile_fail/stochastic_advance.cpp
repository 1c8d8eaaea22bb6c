// EXPECT: call advance\(action, observed_state\)
// ERRORS: 1
// In an open-loop tree the new root's state is not known to the search: advance(action) alone
// is refused, and the message names the overload that takes the observed state.
#include <lfmcts/core/search.hpp>
struct Coin {
  struct State {
    int arm = -1;
  };
  static constexpr std::size_t action_count = 2;
  State step(const State&, lfmcts::Action a, lfmcts::DefaultRng&) const {
    return {static_cast<int>(a)};
  }
  bool is_terminal(const State& s) const { return s.arm >= 0; }
  double evaluate(const State&, lfmcts::DefaultRng&) const { return 0.0; }
};
int main() {
  lfmcts::Search<Coin> search;
  lfmcts::DefaultRng rng(1);
  search.run(Coin{}, {}, rng);
  search.advance(0);
  return 0;
}
