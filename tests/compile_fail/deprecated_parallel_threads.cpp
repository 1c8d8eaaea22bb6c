// EXPECT: use TreeParallelSearch\(config, ParallelConfig\{\.threads = T, \.virtual_loss = v\}
// FLAGS: -Werror=deprecated-declarations
// The tree-parallel search's positional thread count and virtual loss still compile for one
// release, with a warning that names the aggregate that replaces them.
#include <lfmcts/core/tree_parallel.hpp>
struct Line {
  struct State {
    int at = 0;
  };
  static constexpr std::size_t action_count = 2;
  State step(const State& s, lfmcts::Action a) const { return {s.at + static_cast<int>(a)}; }
  bool is_terminal(const State& s) const { return s.at >= 3; }
  double evaluate(const State& s, lfmcts::DefaultRng&) const { return s.at >= 3 ? 1.0 : 0.0; }
};
int main() {
  lfmcts::TreeParallelSearch<Line> search(lfmcts::SearchConfig{.iterations = 10}, 2, -1.0);
  return search.threads() == 2 ? 0 : 1;
}
