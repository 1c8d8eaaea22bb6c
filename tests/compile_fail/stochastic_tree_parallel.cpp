// EXPECT: TreeParallelSearch searches deterministic domains
// ERRORS: 1
// A stochastic step(state, action, rng) makes the search open-loop, which Search and
// RootParallelSearch do and TreeParallelSearch does not: the message says which to use.
#include <lfmcts/core/tree_parallel.hpp>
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
  lfmcts::TreeParallelSearch<Coin> search(lfmcts::SearchConfig{}, {.threads = 2});
  (void)search;
  return 0;
}
