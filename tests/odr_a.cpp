// Includes every public header (the gzip ones when built with zlib); linked with odr_b.cpp to
// catch ODR mistakes (non-inline definitions in headers).
#include <lfmcts/lfmcts.hpp>
#if LFMCTS_HAVE_ZLIB
#include <lfmcts/highway/gzip_stream.hpp>
#include <lfmcts/nn/dataset_gz.hpp>
#endif
int odr_b();
int main() {
  return odr_b();
}
