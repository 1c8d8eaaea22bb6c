#pragma once
/// @file dataset_gz.hpp
/// Reads gzip-compressed dataset files (highway --gzip writes dataset.csv.gz, --record FILE.gz
/// too). Needs zlib (Debian zlib1g-dev; link ZLIB::ZLIB): this header is not part of nn.hpp or
/// lfmcts.hpp. The text inside is the format of dataset.hpp, checked the same way, with the same
/// limit (FileLimits::max_dataset_bytes) on the compressed file and on the text it holds.

#include <zlib.h>

#include <cstdint>
#include <filesystem>
#include <istream>
#include <streambuf>
#include <string>

#include "dataset.hpp"

namespace lfmcts::nn {

namespace detail {

/// The decompressed bytes of a gzip file (gzread), as an input stream buffer. Throws
/// DatasetError (through the stream, whose badbit rethrows) on a corrupt or truncated file and
/// past `max_bytes` of text.
class GzipInputBuffer final : public std::streambuf {
 public:
  GzipInputBuffer(const std::filesystem::path& path, std::uintmax_t max_bytes)
      : path_(path.string()), max_bytes_(max_bytes), file_(::gzopen(path.c_str(), "rb")) {
    if (!file_) throw DatasetError("dataset file " + path_ + ": cannot open");
  }
  GzipInputBuffer(const GzipInputBuffer&) = delete;
  GzipInputBuffer& operator=(const GzipInputBuffer&) = delete;
  ~GzipInputBuffer() override { ::gzclose(file_); }

 protected:
  int_type underflow() override {
    if (gptr() < egptr()) return traits_type::to_int_type(*gptr());
    const int n = ::gzread(file_, buffer_, sizeof buffer_);
    if (n < 0) {
      int code = 0;
      const char* what = ::gzerror(file_, &code);
      throw DatasetError("dataset file " + path_ + ": is not a readable gzip file (" +
                         std::string(what ? what : "zlib error") + ")");
    }
    if (n == 0) {
      int code = 0;
      const char* what = ::gzerror(file_, &code);
      if (code != Z_OK && code != Z_STREAM_END)  // a truncated file ends with an error
        throw DatasetError("dataset file " + path_ + ": is not a readable gzip file (" +
                           std::string(what ? what : "zlib error") + ")");
      return traits_type::eof();
    }
    total_ += static_cast<std::uintmax_t>(n);
    if (total_ > max_bytes_)
      throw DatasetError("dataset file " + path_ + ": decompresses to more than " +
                         input::byte_text(max_bytes_) + " (allowed at most " +
                         input::byte_text(max_bytes_) + " of dataset text)");
    setg(buffer_, buffer_, buffer_ + n);
    return traits_type::to_int_type(*gptr());
  }

 private:
  std::string path_;
  std::uintmax_t max_bytes_;
  gzFile file_;
  std::uintmax_t total_ = 0;
  char buffer_[1 << 16];
};

}  // namespace detail

/// Reads a gzip-compressed dataset file (a plain one too: gzread passes it through); throws
/// DatasetError with "file:line:column: what was expected", or naming a corrupt gzip stream.
inline Dataset read_dataset_gz(const std::filesystem::path& path,
                               const DatasetExpectations& expect = {}) {
  detail::check_dataset_file(path);
  detail::GzipInputBuffer buffer(path, input::FileLimits::max_dataset_bytes);
  std::istream in(&buffer);
  in.exceptions(std::ios::badbit);  // an exception of the buffer reaches the caller
  return detail::parse_dataset(in, path.string(), expect);
}

/// Reads a dataset file, gzip-compressed (by its first bytes, 1f 8b) or not.
inline Dataset read_dataset_any(const std::filesystem::path& path,
                                const DatasetExpectations& expect = {}) {
  return is_gzip_file(path) ? read_dataset_gz(path, expect) : read_dataset(path, expect);
}

}  // namespace lfmcts::nn
