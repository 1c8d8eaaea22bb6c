// Tests of dataset files through an OutputSink and gzip-compressed (nn/dataset_gz.hpp): the
// writer's sink is committed only on close, read_dataset refuses gzip with a message that says
// so, read_dataset_gz reads exactly what the plain file holds and names corrupt streams.
#include <lfmcts/nn/dataset.hpp>

#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#if LFMCTS_HAVE_ZLIB
#include <zlib.h>

#include <lfmcts/nn/dataset_gz.hpp>
#endif

using namespace lfmcts::nn;
namespace fs = std::filesystem;

namespace {

fs::path scratch_dir() {
  // One folder per process: ctest runs each test case as a process of its own, in parallel.
  const fs::path dir =
      fs::temp_directory_path() / ("lfmcts_nn_test_dataset_gz_" + std::to_string(getpid()));
  fs::create_directories(dir);
  return dir;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Keeps the bytes in memory; says whether it was committed.
class MemorySink final : public lfmcts::OutputSink {
 public:
  MemorySink(std::string* text, bool* committed) : text_(text), committed_(committed) {}
  void write(std::string_view bytes) override { text_->append(bytes); }
  void commit() override { *committed_ = true; }
  const fs::path& path() const noexcept override { return path_; }

 private:
  std::string* text_;
  bool* committed_;
  fs::path path_ = "memory.csv";
};

const std::vector<float> f{1.5f, -2.0f}, p{0.25f, 0.75f, 0.0f}, q{0.5f, -1.0f, 0.0f};

}  // namespace

TEST_CASE("dataset: a writer into a sink writes the file's bytes and commits on close only",
          "[nn][dataset]") {
  const fs::path path = scratch_dir() / "plain.csv";
  {
    DatasetWriter plain(path, 2, 3, DatasetFormat{2, R"({"k":1})"});
    plain.append(f, 1, p, q, -0.5f);
    plain.append(f, 0, p, q, 0.25f);
    plain.close();
  }
  std::string text;
  bool committed = false;
  {
    DatasetWriter writer(std::make_unique<MemorySink>(&text, &committed), 2, 3,
                         DatasetFormat{2, R"({"k":1})"});
    CHECK(writer.path() == "memory.csv");
    writer.append(f, 1, p, q, -0.5f);
    writer.append(f, 0, p, q, 0.25f);
    CHECK_FALSE(committed);
    writer.close();
    CHECK(committed);
    CHECK(writer.records() == 2);
  }
  CHECK(text == slurp(path));
  std::string dropped_text;
  bool dropped = false;
  {
    DatasetWriter writer(std::make_unique<MemorySink>(&dropped_text, &dropped), 2, 3);
    writer.append(f, 1, p);
  }
  CHECK_FALSE(dropped);
  CHECK_THROWS_WITH(DatasetWriter(std::unique_ptr<lfmcts::OutputSink>(), 2, 3),
                    Catch::Contains("no output sink"));
}

TEST_CASE("dataset: read_dataset refuses a gzip file and says so", "[nn][dataset]") {
  const fs::path path = scratch_dir() / "looks.csv.gz";
  std::ofstream(path, std::ios::binary) << std::string("\x1f\x8b\x08\x00 not really", 15);
  CHECK(is_gzip_file(path));
  CHECK_THROWS_WITH(read_dataset(path), Catch::Contains("looks.csv.gz: is gzip-compressed") &&
                                            Catch::Contains("allowed an uncompressed"));
  const fs::path plain = scratch_dir() / "plain2.csv";
  std::ofstream(plain, std::ios::binary) << dataset_header_line(2, 3) << "\n";
  CHECK_FALSE(is_gzip_file(plain));
  CHECK_FALSE(is_gzip_file(scratch_dir() / "missing.csv"));
}

#if LFMCTS_HAVE_ZLIB

namespace {
/// `text` gzip-compressed into `path` (zlib's gzwrite, independent of the library's writer).
void write_gz(const fs::path& path, const std::string& text) {
  gzFile out = gzopen(path.c_str(), "wb");
  REQUIRE(out != nullptr);
  REQUIRE(gzwrite(out, text.data(), static_cast<unsigned>(text.size())) ==
          static_cast<int>(text.size()));
  REQUIRE(gzclose(out) == Z_OK);
}
}  // namespace

TEST_CASE("dataset: read_dataset_gz reads exactly what the plain file holds", "[nn][dataset]") {
  const fs::path plain = scratch_dir() / "v2.csv";
  {
    DatasetWriter w(plain, 2, 3, DatasetFormat{2, R"({"planner":{"iterations":30}})"});
    for (int k = 0; k < 5000; ++k) w.append(f, k % 3, p, q, static_cast<float>(k) * -0.001f);
    w.close();
  }
  const fs::path gz = scratch_dir() / "v2.csv.gz";
  write_gz(gz, slurp(plain));
  CHECK(is_gzip_file(gz));
  const Dataset a = read_dataset(plain);
  const Dataset b = read_dataset_gz(gz, {.feature_count = 2, .action_count = 3});
  REQUIRE(b.size() == 5000);
  CHECK(b.features == a.features);
  CHECK(b.visits == a.visits);
  CHECK(b.actions == a.actions);
  CHECK(b.q == a.q);
  CHECK(b.values == a.values);
  CHECK(b.config_json == a.config_json);
  CHECK(read_dataset_any(gz).size() == 5000);
  CHECK(read_dataset_any(plain).size() == 5000);
  CHECK_THROWS_WITH(read_dataset_gz(gz, {.feature_count = 62}),
                    Catch::Contains("v2.csv.gz:1: file has features=2, expected 62"));
}

TEST_CASE("dataset: a corrupt or truncated gzip file and bad text inside are named",
          "[nn][dataset]") {
  const std::string head = dataset_header_line(2, 3) + "\n" + dataset_column_line(2, 3) + "\n";
  const fs::path bad = scratch_dir() / "bad.csv.gz";
  write_gz(bad, head + "1,2,0,1,0,0\n1,2,0,1,0\n");
  CHECK_THROWS_WITH(read_dataset_any(bad), Catch::Contains("bad.csv.gz:4:6: expected 6 values"));

  std::string rows = head;
  for (int k = 0; k < 20000; ++k) rows += std::to_string(k) + ",2,0,1,0,0\n";
  const fs::path whole = scratch_dir() / "whole.csv.gz";
  write_gz(whole, rows);
  const std::string bytes = slurp(whole);
  const fs::path cut = scratch_dir() / "cut.csv.gz";
  std::ofstream(cut, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  CHECK_THROWS_AS(read_dataset_gz(cut), DatasetError);
  CHECK_THROWS_WITH(read_dataset_gz(cut),
                    Catch::Contains("cut.csv.gz: is not a readable gzip file"));
  std::string flipped = bytes;
  flipped[bytes.size() / 2] = static_cast<char>(flipped[bytes.size() / 2] ^ 0x55);
  const fs::path corrupt = scratch_dir() / "corrupt.csv.gz";
  std::ofstream(corrupt, std::ios::binary) << flipped;
  CHECK_THROWS_AS(read_dataset_gz(corrupt), DatasetError);
  CHECK(read_dataset_gz(whole).size() == 20000);
  CHECK_THROWS_WITH(read_dataset_gz(scratch_dir() / "missing.csv.gz"),
                    Catch::Contains("cannot open"));
}

#endif  // LFMCTS_HAVE_ZLIB
