#include <lfmcts/lfmcts.hpp>
#if LFMCTS_HAVE_ZLIB
#include <lfmcts/highway/gzip_stream.hpp>
#include <lfmcts/nn/dataset_gz.hpp>
#endif
int odr_b() {
  return 0;
}
