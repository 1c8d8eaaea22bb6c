// EXPECT: use TreeParallelSearch\(config, ParallelConfig\{\.threads = T, \.virtual_loss = v\}
// FLAGS: -Werror=deprecated-declarations
// The tree-parallel search's positional thread count and virtual loss still compile for one
// release, with a warning that names the aggregate that replaces them.
#include <lfmcts/core/tree_parallel.hpp>

#include "line_domain.hpp"
int main() {
  lfmcts::TreeParallelSearch<Line> search(lfmcts::SearchConfig{.iterations = 10}, 2, -1.0);
  return search.threads() == 2 ? 0 : 1;
}
