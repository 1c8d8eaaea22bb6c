// Includes every public header; linked with odr_b.cpp to catch ODR mistakes (non-inline
// definitions in headers).
#include <lfmcts/lfmcts.hpp>
int odr_b();
int main() {
  return odr_b();
}
