#pragma once
/// @file dataset.hpp
/// Self-play records (features, chosen action, root visit distribution, and in version 2 the
/// root's per-action Q and value) and their file format.
///
/// File format "lfmcts-dataset v1", UTF-8 text, one record per line, comma separated:
///
///   # lfmcts-dataset v1 features=62 actions=15
///   f0,f1,...,f61,action,p0,...,p14
///   <62 numbers>,<action index>,<15 numbers>
///
/// Line 1 names the format and the sizes F and A; line 2 is the column header, exactly as
/// shown for those sizes; every further line is a record: F finite numbers, an integer action in
/// [0, A), and A visit fractions in [0, 1] summing to 1 within 1e-3. Numbers are written as the
/// shortest decimal that reparses to the same float32 (std::to_chars), so a round trip is exact.
/// "\r\n" line ends are accepted; blank lines are not.
///
/// Version 2 adds a line with the configuration of the search that made the labels, and per
/// record the root Q of every action (0 for an unvisited action) and the root value:
///
///   # lfmcts-dataset v2 features=62 actions=15
///   # config <one line of JSON, or nothing>
///   f0,...,f61,action,p0,...,p14,q0,...,q14,value
///   <62 numbers>,<action index>,<15 numbers>,<15 finite numbers>,<a finite number>
///
/// Files can be gzip-compressed (highway --gzip writes dataset.csv.gz): a DatasetWriter writes
/// into any OutputSink (a GzipFile of highway/gzip_stream.hpp), and read_dataset_gz /
/// read_dataset_any of nn/dataset_gz.hpp read them; both need zlib and are kept out of this
/// header, whose read_dataset refuses a gzip file with a message that says so.
///
/// Thread safety: a Dataset is a plain value; a DatasetWriter is used by one thread at a time.

#include <Eigen/Core>
#include <lfmcts/input.hpp>
#include <lfmcts/output_sink.hpp>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <istream>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

namespace lfmcts::nn {

/// A dataset file that cannot be read, with the file, line and column at fault in the message.
class DatasetError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Records in memory, one column per record.
struct Dataset {
  Eigen::MatrixXf features;  ///< F x n, the network inputs
  std::vector<int> actions;  ///< n, the action chosen by the search (the hard label)
  Eigen::MatrixXf visits;    ///< A x n, root visit fractions (the soft target), columns sum to 1
  /// Version 2 only (empty otherwise): A x n root Q of each action (0 when unvisited), the mean
  /// backed-up reward of the root's child.
  Eigen::MatrixXf q;
  /// Version 2 only (empty otherwise): n root values, the mean backed-up reward of the root.
  Eigen::VectorXf values;
  /// Version 2: the search configuration that made the labels (JSON text; may be empty).
  std::string config_json;

  /// True when the records carry root Q and values (version 2).
  bool has_values() const noexcept { return values.size() == size() && size() > 0; }

  /// Number of records n.
  Eigen::Index size() const noexcept { return features.cols(); }
  /// Number of features F.
  Eigen::Index feature_count() const noexcept { return features.rows(); }
  /// Number of actions A.
  Eigen::Index action_count() const noexcept { return visits.rows(); }

  /// Records whose visit distribution is the one-hot vector of the label (for hard-label data).
  static Dataset from_labels(Eigen::MatrixXf features, std::vector<int> labels,
                             Eigen::Index action_count) {
    if (static_cast<Eigen::Index>(labels.size()) != features.cols())
      throw std::invalid_argument("Dataset::from_labels: " + std::to_string(labels.size()) +
                                  " labels for " + std::to_string(features.cols()) + " records");
    Dataset data{std::move(features), std::move(labels), {}, {}, {}, {}};
    data.visits = Eigen::MatrixXf::Zero(action_count, data.size());
    for (Eigen::Index j = 0; j < data.size(); ++j) {
      const int a = data.actions[static_cast<std::size_t>(j)];
      if (a < 0 || a >= action_count)
        throw std::invalid_argument("Dataset::from_labels: label " + std::to_string(a) +
                                    " of record " + std::to_string(j) + " is not in [0, " +
                                    std::to_string(action_count) + ")");
      data.visits(a, j) = 1.0f;
    }
    return data;
  }

  /// Appends the records of `other`, which must have the same F and A.
  void append(const Dataset& other) {
    if (size() == 0 && features.rows() == 0) {
      *this = other;
      return;
    }
    if (other.feature_count() != feature_count() || other.action_count() != action_count())
      throw std::invalid_argument(
          "Dataset::append: sizes F=" + std::to_string(other.feature_count()) +
          " A=" + std::to_string(other.action_count()) + " do not match F=" +
          std::to_string(feature_count()) + " A=" + std::to_string(action_count()));
    const Eigen::Index n = size();
    // Q and values stay only when both sides have them.
    const bool keep_values = has_values() && other.has_values();
    features.conservativeResize(Eigen::NoChange, n + other.size());
    features.rightCols(other.size()) = other.features;
    visits.conservativeResize(Eigen::NoChange, n + other.size());
    visits.rightCols(other.size()) = other.visits;
    if (keep_values) {
      q.conservativeResize(Eigen::NoChange, n + other.size());
      q.rightCols(other.size()) = other.q;
      values.conservativeResize(n + other.size());
      values.tail(other.size()) = other.values;
    } else {
      q.resize(0, 0);
      values.resize(0);
    }
    if (config_json != other.config_json) config_json.clear();
    actions.insert(actions.end(), other.actions.begin(), other.actions.end());
  }
};

/// Sizes a caller requires of a dataset file (unset: any).
struct DatasetExpectations {
  std::optional<Eigen::Index> feature_count = std::nullopt;  ///< F, e.g. 62
  std::optional<Eigen::Index> action_count = std::nullopt;   ///< A, e.g. 15
};

/// Line 1 of a dataset file with F features and A actions, in format version 1 or 2.
inline std::string dataset_header_line(Eigen::Index features, Eigen::Index actions,
                                       int version = 1) {
  return "# lfmcts-dataset v" + std::to_string(version) + " features=" + std::to_string(features) +
         " actions=" + std::to_string(actions);
}

/// The column header: f0..f{F-1},action,p0..p{A-1}, and in version 2 ,q0..q{A-1},value.
inline std::string dataset_column_line(Eigen::Index features, Eigen::Index actions,
                                       int version = 1) {
  // Appends piece by piece: `"f" + std::to_string(i)` trips GCC 12's -Wrestrict false positive.
  std::string line;
  for (Eigen::Index i = 0; i < features; ++i) {
    line += 'f';
    line += std::to_string(i);
    line += ',';
  }
  line += "action";
  for (Eigen::Index a = 0; a < actions; ++a) {
    line += ",p";
    line += std::to_string(a);
  }
  if (version >= 2) {
    for (Eigen::Index a = 0; a < actions; ++a) {
      line += ",q";
      line += std::to_string(a);
    }
    line += ",value";
  }
  return line;
}

/// What a DatasetWriter writes: format version 1 (features, action, visits) or 2 (also the
/// root Q and value per record, and the search configuration in the header).
struct DatasetFormat {
  int version = 1;          ///< 1 or 2
  std::string config_json;  ///< version 2: one line of JSON (no line break), or empty
};

/// The largest F and A a dataset header may declare (the column header line is built from them).
inline constexpr long long max_dataset_width = 65536;

/// Tolerance on the sum of a record's visit fractions.
inline constexpr double visit_sum_tolerance = 1e-3;

/// Writes records to `<path>.tmp-*` and renames it to `path` on close(), or into an OutputSink
/// (which names its own temporary, e.g. a gzip-compressed file); a writer destroyed without
/// close() removes its temporary file, so `path` is never half-written.
class DatasetWriter {
 public:
  /// Opens the temporary file and writes the header lines; throws DatasetError on failure and
  /// std::invalid_argument on bad sizes or format.
  DatasetWriter(std::filesystem::path path, Eigen::Index feature_count, Eigen::Index action_count,
                DatasetFormat format = {})
      : path_(std::move(path)),
        features_(feature_count),
        actions_(action_count),
        version_(format.version) {
    check(format);
    tmp_ = path_;
    tmp_ += ".tmp-" + std::to_string(std::chrono::steady_clock::now().time_since_epoch().count());
    out_.open(tmp_, std::ios::binary | std::ios::trunc);
    if (!out_) throw DatasetError("dataset file " + tmp_.string() + ": cannot create");
    write_header(format);
  }
  /// The same into `sink`: close() commits it, and a writer destroyed without close() destroys
  /// it uncommitted.
  DatasetWriter(std::unique_ptr<OutputSink> sink, Eigen::Index feature_count,
                Eigen::Index action_count, DatasetFormat format = {})
      : path_(sink ? sink->path() : std::filesystem::path()),
        features_(feature_count),
        actions_(action_count),
        version_(format.version),
        sink_(std::move(sink)) {
    if (!sink_) throw std::invalid_argument("DatasetWriter: no output sink");
    check(format);
    write_header(format);
  }
  DatasetWriter(const DatasetWriter&) = delete;
  DatasetWriter& operator=(const DatasetWriter&) = delete;
  ~DatasetWriter() {
    if (open_ && !sink_) {
      out_.close();
      std::error_code ignored;
      std::filesystem::remove(tmp_, ignored);
    }
  }

  /// Appends one record; throws std::invalid_argument on a wrong size, a non-finite feature, an
  /// action out of range or visit fractions that are not a distribution. A version 2 writer
  /// needs `q` (A finite values) and a finite `value`; a version 1 writer ignores them.
  void append(std::span<const float> features, int action, std::span<const float> visits,
              std::span<const float> q = {}, float value = 0.0f) {
    if (!open_) throw std::logic_error("DatasetWriter::append after close()");
    if (version_ == 2) {
      if (static_cast<Eigen::Index>(q.size()) != actions_)
        throw std::invalid_argument("DatasetWriter::append: got " + std::to_string(q.size()) +
                                    " root Q values, expected " + std::to_string(actions_) +
                                    " (format version 2)");
      for (float x : q)
        if (!std::isfinite(x))
          throw std::invalid_argument("DatasetWriter::append: non-finite root Q");
      if (!std::isfinite(value))
        throw std::invalid_argument("DatasetWriter::append: non-finite root value");
    }
    if (static_cast<Eigen::Index>(features.size()) != features_ ||
        static_cast<Eigen::Index>(visits.size()) != actions_)
      throw std::invalid_argument("DatasetWriter::append: got " + std::to_string(features.size()) +
                                  " features and " + std::to_string(visits.size()) +
                                  " visit fractions, expected " + std::to_string(features_) +
                                  " and " + std::to_string(actions_));
    if (action < 0 || action >= actions_)
      throw std::invalid_argument("DatasetWriter::append: action " + std::to_string(action) +
                                  " is not in [0, " + std::to_string(actions_) + ")");
    double sum = 0;
    for (float p : visits) {
      if (!(p >= 0.0f && p <= 1.0f))
        throw std::invalid_argument("DatasetWriter::append: visit fraction " + std::to_string(p) +
                                    " is not in [0, 1]");
      sum += p;
    }
    if (std::abs(sum - 1.0) > visit_sum_tolerance)
      throw std::invalid_argument("DatasetWriter::append: visit fractions sum to " +
                                  std::to_string(sum) + ", expected 1");
    line_.clear();
    for (float f : features) {
      if (!std::isfinite(f))
        throw std::invalid_argument("DatasetWriter::append: non-finite feature");
      put(f);
      line_ += ',';
    }
    line_ += std::to_string(action);
    for (float p : visits) {
      line_ += ',';
      put(p);
    }
    if (version_ == 2) {
      for (float x : q) {
        line_ += ',';
        put(x);
      }
      line_ += ',';
      put(value);
    }
    line_ += '\n';
    emit(line_);
    ++records_;
  }

  /// Appends every record of `data` (sizes must match the writer's; a version 2 writer needs
  /// data with values).
  void append(const Dataset& data) {
    if (version_ == 2 && data.size() > 0 && !data.has_values())
      throw std::invalid_argument(
          "DatasetWriter::append: the records have no root Q and values (format version 2)");
    for (Eigen::Index j = 0; j < data.size(); ++j) {
      std::span<const float> q;
      float value = 0.0f;
      if (version_ == 2) {
        q = std::span<const float>(data.q.col(j).data(),
                                   static_cast<std::size_t>(data.action_count()));
        value = data.values(j);
      }
      append(std::span<const float>(data.features.col(j).data(),
                                    static_cast<std::size_t>(data.feature_count())),
             data.actions[static_cast<std::size_t>(j)],
             std::span<const float>(data.visits.col(j).data(),
                                    static_cast<std::size_t>(data.action_count())),
             q, value);
    }
  }

  /// Flushes, closes and renames the temporary file to the final path.
  void close() {
    if (!open_) return;
    if (sink_) {
      open_ = false;
      try {
        sink_->commit();
      } catch (const std::exception& e) {
        sink_.reset();  // removes its temporary
        throw DatasetError("dataset file " + path_.string() + ": cannot write: " + e.what());
      }
      return;
    }
    out_.flush();
    const bool ok = static_cast<bool>(out_);
    out_.close();
    open_ = false;
    std::error_code ec;
    if (ok) std::filesystem::rename(tmp_, path_, ec);
    if (!ok || ec) {
      std::error_code ignored;
      std::filesystem::remove(tmp_, ignored);
      throw DatasetError("dataset file " + path_.string() + ": cannot write" +
                         (ec ? ": " + ec.message() : std::string()));
    }
  }

  /// Records appended so far.
  std::size_t records() const noexcept { return records_; }
  /// The file's final name.
  const std::filesystem::path& path() const noexcept { return path_; }

 private:
  void check(const DatasetFormat& format) const {
    if (features_ < 1 || actions_ < 1)
      throw std::invalid_argument("DatasetWriter: feature_count and action_count must be >= 1");
    if (version_ != 1 && version_ != 2)
      throw std::invalid_argument("DatasetWriter: format version " + std::to_string(version_) +
                                  ": allowed 1 or 2");
    if (format.config_json.find_first_of("\r\n") != std::string::npos)
      throw std::invalid_argument("DatasetWriter: config_json must be one line (no line break)");
  }

  void write_header(const DatasetFormat& format) {
    // Appended piece by piece (GCC 12's -Wrestrict, see dataset_column_line).
    std::string header = dataset_header_line(features_, actions_, version_);
    header += '\n';
    if (version_ == 2) {
      header += "# config ";
      header += format.config_json;
      header += '\n';
    }
    header += dataset_column_line(features_, actions_, version_);
    header += '\n';
    emit(header);
  }

  void emit(std::string_view text) {
    if (sink_)
      sink_->write(text);
    else
      out_.write(text.data(), static_cast<std::streamsize>(text.size()));
  }

  void put(float value) {
    char buffer[32];
    const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
    line_.append(buffer, result.ptr);
  }

  std::filesystem::path path_, tmp_;
  Eigen::Index features_, actions_;
  int version_ = 1;
  std::ofstream out_;
  std::unique_ptr<OutputSink> sink_;  // instead of out_ and tmp_
  std::string line_;
  std::size_t records_ = 0;
  bool open_ = true;
};

/// Writes `data` to `path` (temporary file + rename): version 2 when it has values, else 1.
inline void write_dataset(const std::filesystem::path& path, const Dataset& data) {
  DatasetWriter writer(path, data.feature_count(), data.action_count(),
                       data.has_values() ? DatasetFormat{2, data.config_json} : DatasetFormat{});
  writer.append(data);
  writer.close();
}

/// Whether `path` starts with the gzip magic bytes 1f 8b (false when it cannot be read).
inline bool is_gzip_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  char magic[2] = {};
  return in.read(magic, 2) && magic[0] == '\x1f' && magic[1] == '\x8b';
}

namespace detail {

/// Throws DatasetError unless `path` is a regular file of at most max_dataset_bytes.
inline void check_dataset_file(const std::filesystem::path& path) {
  std::string problem = input::file_problem(path, input::FileLimits::max_dataset_bytes);
  std::error_code ec;
  if (problem.empty() && !std::filesystem::is_regular_file(path, ec))
    problem = "is not a regular file (a device or a pipe)";
  if (!problem.empty())
    throw DatasetError("dataset file " + path.string() + ": " + problem +
                       " (allowed a regular file of at most " +
                       input::byte_text(input::FileLimits::max_dataset_bytes) + ")");
}

/// Parses dataset text from `in`; `source` names it in the messages.
inline Dataset parse_dataset(std::istream& in, const std::string& source,
                             const DatasetExpectations& expect) {
  std::size_t line_no = 0;
  auto fail = [&](std::size_t column, const std::string& what) -> DatasetError {
    return DatasetError(source + ":" + std::to_string(line_no) +
                        (column ? ":" + std::to_string(column) : std::string()) + ": " + what);
  };
  std::string line;
  auto next_line = [&]() -> bool {
    if (!std::getline(in, line)) return false;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    return true;
  };

  if (!next_line()) throw fail(0, "empty file, expected the line \"# lfmcts-dataset v1 ...\"");
  if (line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);  // a UTF-8 BOM, as the JSON readers
  long long features = 0, actions = 0;
  int version = 0;
  {
    char tail = 0;
    if (std::sscanf(line.c_str(), "# lfmcts-dataset v%d features=%lld actions=%lld%c", &version,
                    &features, &actions, &tail) != 3 ||
        (version != 1 && version != 2) || features < 1 || actions < 1 ||
        features > max_dataset_width || actions > max_dataset_width)
      throw fail(
          0,
          "expected the header \"# lfmcts-dataset v<1 or 2> features=<F> actions=<A>\" with F "
          "and A in [1, 65536], "
          "got \"" +
              line.substr(0, 80) + "\"");
  }
  if (expect.feature_count && features != *expect.feature_count)
    throw fail(0, "file has features=" + std::to_string(features) + ", expected " +
                      std::to_string(*expect.feature_count));
  if (expect.action_count && actions != *expect.action_count)
    throw fail(0, "file has actions=" + std::to_string(actions) + ", expected " +
                      std::to_string(*expect.action_count));
  std::string config_json;
  if (version == 2) {
    if (!next_line() || line.rfind("# config", 0) != 0 || (line.size() > 8 && line[8] != ' '))
      throw fail(0, "expected the line \"# config <JSON>\" (format version 2)");
    config_json = line.size() > 9 ? line.substr(9) : std::string();
  }
  if (!next_line()) throw fail(0, "missing the column header line");
  if (line != dataset_column_line(features, actions, version))
    throw fail(0, "column header is not \"f0,...,f" + std::to_string(features - 1) +
                      ",action,p0,...,p" + std::to_string(actions - 1) +
                      (version == 2 ? ",q0,...,q" + std::to_string(actions - 1) + ",value"
                                    : std::string()) +
                      "\"");

  const auto n_visit_end = static_cast<std::size_t>(features + 1 + actions);
  const auto n_fields =
      n_visit_end + (version == 2 ? static_cast<std::size_t>(actions) + 1 : std::size_t{0});
  auto column_name = [&](std::size_t field) {
    const auto f = static_cast<std::size_t>(features);
    if (field < f) return "f" + std::to_string(field);
    if (field == f) return std::string("action");
    if (field < n_visit_end) return "p" + std::to_string(field - f - 1);
    if (field + 1 < n_fields) return "q" + std::to_string(field - n_visit_end);
    return std::string("value");
  };
  std::vector<float> values;  // record-major, grown once per record
  std::vector<int> labels;
  std::vector<float> record(n_fields);
  while (next_line()) {
    const char* p = line.data();
    const char* const end = line.data() + line.size();
    if (p == end)
      throw fail(0, "blank line, expected a record of " + std::to_string(n_fields) +
                        " comma-separated values");
    int action = 0;
    for (std::size_t field = 0; field < n_fields; ++field) {
      const std::size_t column = field + 1;
      if (field > 0) {
        if (p == end || *p != ',')
          throw fail(column, "expected " + std::to_string(n_fields) + " values, got " +
                                 std::to_string(field));
        ++p;
      }
      std::from_chars_result r;
      if (field == static_cast<std::size_t>(features)) {
        r = std::from_chars(p, end, action);
        if (r.ec != std::errc() || (r.ptr != end && *r.ptr != ',') || action < 0 ||
            action >= actions)
          throw fail(column, "column action: expected an integer in [0, " +
                                 std::to_string(actions) + "), got \"" +
                                 std::string(p, std::find(p, end, ',')) + "\"");
        record[field] = 0;
      } else {
        float value = 0;
        r = std::from_chars(p, end, value);
        if (r.ec != std::errc() || (r.ptr != end && *r.ptr != ',') || !std::isfinite(value))
          throw fail(column, "column " + column_name(field) + ": expected a finite number, got \"" +
                                 std::string(p, std::find(p, end, ',')) + "\"");
        if (field > static_cast<std::size_t>(features) && field < n_visit_end &&
            !(value >= 0.0f && value <= 1.0f))
          throw fail(column, "column " + column_name(field) +
                                 ": expected a visit fraction in [0, 1], got " +
                                 std::string(p, r.ptr));
        record[field] = value;
      }
      p = r.ptr;
    }
    if (p != end)
      throw fail(n_fields + 1,
                 "expected " + std::to_string(n_fields) + " values, the line has more");
    double sum = 0;
    for (std::size_t a = 0; a < static_cast<std::size_t>(actions); ++a)
      sum += record[static_cast<std::size_t>(features) + 1 + a];
    if (std::abs(sum - 1.0) > visit_sum_tolerance)
      throw fail(0, "visit fractions p0..p" + std::to_string(actions - 1) + " sum to " +
                        std::to_string(sum) + ", expected 1 (within 1e-3)");
    values.insert(values.end(), record.begin(), record.end());
    labels.push_back(action);
  }

  const auto n = static_cast<Eigen::Index>(labels.size());
  Dataset data;
  data.features.resize(features, n);
  data.visits.resize(actions, n);
  if (version == 2) {
    data.q.resize(actions, n);
    data.values.resize(n);
  }
  for (Eigen::Index j = 0; j < n; ++j) {
    const float* r = values.data() + static_cast<std::size_t>(j) * n_fields;
    for (Eigen::Index i = 0; i < features; ++i) data.features(i, j) = r[i];
    for (Eigen::Index a = 0; a < actions; ++a) data.visits(a, j) = r[features + 1 + a];
    if (version == 2) {
      for (Eigen::Index a = 0; a < actions; ++a) data.q(a, j) = r[n_visit_end + a];
      data.values(j) = r[n_fields - 1];
    }
  }
  data.actions = std::move(labels);
  data.config_json = std::move(config_json);
  return data;
}

}  // namespace detail

/// Reads a dataset file; throws DatasetError with "file:line:column: what was expected". A
/// gzip-compressed file is refused (read_dataset_any of nn/dataset_gz.hpp reads both).
inline Dataset read_dataset(const std::filesystem::path& path,
                            const DatasetExpectations& expect = {}) {
  detail::check_dataset_file(path);
  if (is_gzip_file(path))
    throw DatasetError("dataset file " + path.string() +
                       ": is gzip-compressed; allowed an uncompressed dataset file here "
                       "(read_dataset_any of lfmcts/nn/dataset_gz.hpp reads .gz files, which "
                       "needs zlib; or gunzip it first)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw DatasetError("dataset file " + path.string() + ": cannot open");
  return detail::parse_dataset(in, path.string(), expect);
}

}  // namespace lfmcts::nn
