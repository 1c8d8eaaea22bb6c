#pragma once
/// @file output_sink.hpp
/// Where the bytes of an output file go: the one interface the writers of nn/ (DatasetWriter)
/// and highway/ (the trajectory and FCD writers) write through. Implementations:
/// highway::AtomicFile (highway/writers.hpp: a plain file under a temporary name, renamed when
/// complete) and highway::GzipFile (highway/gzip_stream.hpp, needs zlib: the same, compressed on
/// the way). Standard library only.

#include <filesystem>
#include <string_view>

namespace lfmcts {

/// An output file being written. The file appears under its final name only in commit(); a sink
/// destroyed without commit() leaves nothing behind that looks complete.
class OutputSink {
 public:
  virtual ~OutputSink() = default;
  /// Appends bytes; throws std::runtime_error naming the file when they cannot be written.
  virtual void write(std::string_view bytes) = 0;
  /// Finishes the file under its final name; throws std::runtime_error when it cannot.
  virtual void commit() = 0;
  /// The final name.
  virtual const std::filesystem::path& path() const noexcept = 0;
};

}  // namespace lfmcts
