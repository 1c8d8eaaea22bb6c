// EXPECT: use RootParallelSearch\(config, ParallelConfig\{\.threads = T\}, policy\)
// FLAGS: -Werror=deprecated-declarations
// The root-parallel search's positional thread count still compiles for one release, with a
// warning that names the aggregate that replaces it.
#include <lfmcts/core/root_parallel.hpp>

#include "line_domain.hpp"
int main() {
  lfmcts::RootParallelSearch<Line> search(lfmcts::SearchConfig{.iterations = 10}, 2);
  return search.threads() == 2 ? 0 : 1;
}
