#include <lfmcts/lfmcts.hpp>
int odr_b() {
  return 0;
}
