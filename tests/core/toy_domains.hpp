#pragma once
// Small domains with known optima, shared by the core tests.
#include <array>
#include <cstdint>
#include <lfmcts/core/core.hpp>
#include <vector>

namespace toy {

/// A multi-armed bandit: the root chooses an arm, the arm's state is terminal, and each
/// evaluation draws a Bernoulli reward with the arm's mean. The action count is given at run time.
struct Bandit {
  struct State {
    int arm = -1;  // -1 at the root
  };
  std::vector<double> means;

  std::size_t action_count() const { return means.size(); }
  State step(const State&, lfmcts::Action a) const { return {static_cast<int>(a)}; }
  bool is_terminal(const State& s) const { return s.arm >= 0; }
  double evaluate(const State& s, lfmcts::DefaultRng& rng) const {
    if (s.arm < 0) return 0.0;
    return lfmcts::uniform_real01(rng) < means[static_cast<std::size_t>(s.arm)] ? 1.0 : 0.0;
  }
};

/// A one-dimensional corridor (as in examples/corridor.cpp): start at 0, goal at length-1,
/// actions left/stay/right, reward 1 - `step_cost` x steps on reaching the goal, else 0 (in
/// [0, 1], the range UCT's default constant is made for). The best first
/// step is right (action 2): worth 1 - 3 * 0.1 = 0.7 with the defaults, against 0.6 for the
/// others (left at the wall is a wasted step, like stay).
struct Corridor {
  struct State {
    int position = 0;
    int steps = 0;
    friend bool operator==(const State&, const State&) = default;
  };
  static constexpr std::size_t action_count = 3;
  int length = 4;
  int horizon = 10;
  double step_cost = 0.1;

  State step(const State& s, lfmcts::Action a) const {
    int next = s.position + static_cast<int>(a) - 1;
    if (next < 0) next = 0;
    if (next > length - 1) next = length - 1;
    return {next, s.steps + 1};
  }
  bool is_terminal(const State& s) const { return s.position == length - 1 || s.steps >= horizon; }
  double evaluate(const State& leaf, lfmcts::DefaultRng& rng) const {
    State s = leaf;
    while (!is_terminal(s)) s = step(s, static_cast<lfmcts::Action>(lfmcts::uniform_index(rng, 3)));
    return s.position == length - 1 ? 1.0 - step_cost * s.steps : 0.0;
  }
};

/// A deterministic fake network for the corridor: favours "right" more the closer to the goal,
/// and depends on the whole state so that a wrong lookup shows.
inline std::array<float, 3> corridor_prior(const Corridor::State& s) {
  const float right = 0.4f + 0.05f * static_cast<float>(s.position % 5);
  const float stay = 0.1f + 0.02f * static_cast<float>(s.steps % 4);
  return {1.0f - right - stay, stay, right};
}

/// A domain with one action only (an awkward case): a counter that ends at depth 3.
struct OneAction {
  struct State {
    int depth = 0;
  };
  static constexpr std::size_t action_count = 1;
  State step(const State& s, lfmcts::Action) const { return {s.depth + 1}; }
  bool is_terminal(const State& s) const { return s.depth >= 3; }
  double evaluate(const State& s, lfmcts::DefaultRng&) const { return s.depth; }
};

/// A tree of `actions` actions per node down to `depth`, whose leaves' rewards take only a few
/// values (so that many children have exactly equal means and visits: exact ties, which the
/// screening must pass on to the exact scores), plus, with `noise`, a random term 1e-15 wide
/// (near-ties below the screening's allowance).
struct TieTree {
  struct State {
    std::uint64_t path = 0;
    std::uint32_t depth = 0;
  };
  std::size_t actions = 15;
  std::uint32_t depth = 4;
  bool noise = false;
  double base = 0.0;  ///< added to every reward (large: normalised Q far from the raw means)

  std::size_t action_count() const { return actions; }
  State step(const State& s, lfmcts::Action a) const {
    return {s.path * 1000003u + a + 1, s.depth + 1};
  }
  bool is_terminal(const State& s) const { return s.depth >= depth; }
  double evaluate(const State& s, lfmcts::DefaultRng& rng) const {
    const double value = static_cast<double>((s.path * 0x9E3779B97F4A7C15ULL) >> 62) * 0.25;
    const double r = noise ? value + 1e-15 * lfmcts::uniform_real01(rng) : value;
    return base + r;
  }
};

/// The Bandit above with every reward r replaced by scale * r + offset (the same
/// random draws), a two-level tree so that inner nodes' Q values matter too.
struct ScaledBandit {
  struct State {
    int arm = -1;
    int depth = 0;
  };
  std::vector<double> means;
  double scale = 1.0;
  double offset = 0.0;

  std::size_t action_count() const { return means.size(); }
  State step(const State& s, lfmcts::Action a) const {
    return {s.arm < 0 ? static_cast<int>(a) : s.arm, s.depth + 1};
  }
  bool is_terminal(const State& s) const { return s.depth >= 2; }
  double evaluate(const State& s, lfmcts::DefaultRng& rng) const {
    if (s.arm < 0) return offset;
    const double r =
        lfmcts::uniform_real01(rng) < means[static_cast<std::size_t>(s.arm)] ? 1.0 : 0.0;
    return scale * r + offset;
  }
};

}  // namespace toy
