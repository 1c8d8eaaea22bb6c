#pragma once
/// @file gzip_stream.hpp
/// gzip-compressed output files (output.compress = "gzip"): a GzipFile deflates what it is given
/// into an AtomicFile, so a .gz file is written under its temporary name (".NAME.gz.partial",
/// O_EXCL | O_NOFOLLOW) and renamed only when complete, like every other output file.
///
/// Needs zlib (Debian zlib1g-dev; link ZLIB::ZLIB): this header is not part of highway.hpp or
/// lfmcts.hpp, and nothing else in the library includes it. Pass gzip_sink as
/// RunOptions::gzip_sink (runner.hpp) to let run_highway write .gz files.
///
/// The stream is one gzip member (RFC 1952) with no file name and modification time 0, so the
/// bytes depend on the content only: the same run gives the same .gz file, and `gzip -dc`
/// gives exactly the bytes the uncompressed run writes.

#include <zlib.h>

#include <algorithm>
#include <cstddef>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>

#include "../output_sink.hpp"
#include "writers.hpp"

namespace lfmcts::highway {

/// zlib's compression level of gzip_sink: 6, zlib's default (1 is faster, 9 smaller).
inline constexpr int gzip_level = 6;

/// A gzip-compressed output file: deflated into an AtomicFile named `name` (e.g.
/// "trajectories.csv.gz") in `dir`, which appears under that name only on commit().
class GzipFile final : public OutputSink {
 public:
  GzipFile(const std::filesystem::path& dir, std::string name, int level = gzip_level)
      : file_(dir, std::move(name)), out_(std::make_unique<unsigned char[]>(out_size)) {
    // windowBits 15 + 16: a gzip header and trailer around the deflate stream.
    if (::deflateInit2(&z_, level, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) != Z_OK)
      throw std::runtime_error(detail::cat("cannot start gzip compression of ",
                                           file_.path().string(), ": level ", std::to_string(level),
                                           ", allowed -1 .. 9"));
    started_ = true;
    in_.reserve(in_size);
  }
  GzipFile(const GzipFile&) = delete;
  GzipFile& operator=(const GzipFile&) = delete;
  /// Uncommitted, file_ removes its temporary.
  ~GzipFile() override {
    if (started_) ::deflateEnd(&z_);
  }

  /// Buffers `bytes` and compresses them in blocks of 256 KiB.
  void write(std::string_view bytes) override {
    if (!in_.empty() && in_.size() + bytes.size() > in_size) {
      deflate_bytes(in_, Z_NO_FLUSH);
      in_.clear();
    }
    if (bytes.size() >= in_size)
      deflate_bytes(bytes, Z_NO_FLUSH);
    else
      in_.append(bytes);
  }

  /// Compresses the rest, writes the gzip trailer and renames the file to its final name.
  void commit() override {
    deflate_bytes(in_, Z_FINISH);
    in_.clear();
    file_.commit();
  }

  const std::filesystem::path& path() const noexcept override { return file_.path(); }

 private:
  static constexpr std::size_t in_size = std::size_t{1} << 18;
  static constexpr std::size_t out_size = std::size_t{1} << 18;

  void deflate_bytes(std::string_view bytes, int flush) {
    const char* next = bytes.data();
    std::size_t left = bytes.size();
    for (;;) {
      // avail_in is an unsigned int: hand the bytes over in pieces of at most 1 GiB.
      const std::size_t piece = std::min<std::size_t>(left, std::size_t{1} << 30);
      z_.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(next));
      z_.avail_in = static_cast<uInt>(piece);
      const bool last = piece == left;
      const int mode = last ? flush : Z_NO_FLUSH;
      int rc = Z_OK;
      do {
        z_.next_out = out_.get();
        z_.avail_out = static_cast<uInt>(out_size);
        rc = ::deflate(&z_, mode);
        if (rc == Z_STREAM_ERROR)
          throw std::runtime_error(
              detail::cat("cannot compress ", file_.path().string(), ": zlib stream error"));
        file_.write(
            std::string_view(reinterpret_cast<const char*>(out_.get()), out_size - z_.avail_out));
      } while (z_.avail_out == 0 || (mode == Z_FINISH && rc != Z_STREAM_END));
      next += piece;
      left -= piece;
      if (last) return;
    }
  }

  AtomicFile file_;
  z_stream z_{};
  bool started_ = false;
  std::string in_;
  std::unique_ptr<unsigned char[]> out_;
};

/// The gzip SinkMaker (RunOptions::gzip_sink): a GzipFile named `name` in `dir`.
inline std::unique_ptr<OutputSink> gzip_sink(const std::filesystem::path& dir,
                                             const std::string& name) {
  return std::make_unique<GzipFile>(dir, name);
}

}  // namespace lfmcts::highway
