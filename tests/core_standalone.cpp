// Built against lfmcts::core alone (no Eigen, no nlohmann_json on the include path): the core
// must need only the standard library.
#include <lfmcts/core/core.hpp>
#include <lfmcts/core/fwd.hpp>
#include <lfmcts/core/root_parallel.hpp>
#include <lfmcts/core/tree_parallel.hpp>
int main() {
  return 0;
}
