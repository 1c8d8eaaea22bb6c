// EXPECT: use RootParallelSearch\(config, ParallelConfig\{\.threads = T\}, policy\)
// FLAGS: -Werror=deprecated-declarations
// The root-parallel search's positional thread count still compiles for one release, with a
// warning that names the aggregate that replaces it.
#include <lfmcts/core/root_parallel.hpp>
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
  lfmcts::RootParallelSearch<Line> search(lfmcts::SearchConfig{.iterations = 10}, 2);
  return search.threads() == 2 ? 0 : 1;
}
