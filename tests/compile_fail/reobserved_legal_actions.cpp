// EXPECT: with legal_actions\(\) use advance\(action\)
// ERRORS: 1
// advance(domain, action, observed) derives the kept states again, but the kept children were
// expanded under the old states' legal actions: a domain with legal_actions() is refused.
#include <lfmcts/core/search.hpp>
#include <span>
struct Gate {
  struct State {
    int steps = 0;
  };
  static constexpr std::size_t action_count = 2;
  State step(const State& s, lfmcts::Action) const { return {s.steps + 1}; }
  bool is_terminal(const State& s) const { return s.steps >= 3; }
  double evaluate(const State&, lfmcts::DefaultRng&) const { return 0.0; }
  void legal_actions(const State& s, std::span<bool> legal) const { legal[1] = s.steps == 0; }
};
int main() {
  lfmcts::Search<Gate> search;
  lfmcts::DefaultRng rng(1);
  search.run(Gate{}, {}, rng);
  search.advance(Gate{}, 0, Gate::State{1});
}
