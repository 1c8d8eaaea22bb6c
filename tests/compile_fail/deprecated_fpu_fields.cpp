// EXPECT: fpu_reduction and fpu_floor are deprecated: use SearchConfig::fpu
// FLAGS: -Werror=deprecated-declarations
// The FPU fields of earlier versions still compile for one release, with a warning that names
// their replacement (tests/core/deprecated_test.cpp checks that they keep their meaning).
#include <lfmcts/core/config.hpp>
int main() {
  const lfmcts::SearchConfig config{.iterations = 10, .first_play_urgency = 0.5};
  return config.effective_fpu() == lfmcts::Fpu::fixed(0.5) ? 0 : 1;
}
