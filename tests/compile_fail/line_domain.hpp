#pragma once
// A two-action toy domain for the compile_fail fixtures that need a valid one.
#include <lfmcts/core/domain.hpp>
#include <lfmcts/core/random.hpp>
struct Line {
  struct State {
    int at = 0;
  };
  static constexpr std::size_t action_count = 2;
  State step(const State& s, lfmcts::Action a) const { return {s.at + static_cast<int>(a)}; }
  bool is_terminal(const State& s) const { return s.at >= 3; }
  double evaluate(const State& s, lfmcts::DefaultRng&) const { return s.at >= 3 ? 1.0 : 0.0; }
};
