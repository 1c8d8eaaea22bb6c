// Tests of nn/dataset.hpp: exact round trip, atomic writes, and bad files rejected with the
// line, column and what was expected.
#include <lfmcts/nn/dataset.hpp>
#include <lfmcts/nn/rng.hpp>

#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include <unistd.h>

using namespace lfmcts::nn;
namespace fs = std::filesystem;

namespace {

fs::path scratch_dir() {
  // One folder per process: ctest runs each test case as a process of its own, in parallel.
  const fs::path dir =
      fs::temp_directory_path() / ("lfmcts_nn_test_dataset_" + std::to_string(getpid()));
  fs::create_directories(dir);
  return dir;
}

Dataset random_dataset(Eigen::Index n, Eigen::Index features, Eigen::Index actions) {
  Rng rng(17);
  Dataset data;
  data.features.resize(features, n);
  data.visits.resize(actions, n);
  for (Eigen::Index j = 0; j < n; ++j) {
    for (Eigen::Index i = 0; i < features; ++i)
      data.features(i, j) = static_cast<float>(rng.uniform(-1e3, 1e3) * rng.uniform());
    double sum = 0;
    for (Eigen::Index a = 0; a < actions; ++a) sum += data.visits(a, j) = float(rng.uniform());
    data.visits.col(j) /= static_cast<float>(sum);
    data.actions.push_back(static_cast<int>(rng.index(static_cast<std::uint64_t>(actions))));
  }
  data.features(0, 0) = 1e-30f;
  data.features(1, 0) = -0.0f;
  return data;
}

std::string good_text() {
  return dataset_header_line(2, 3) + "\n" + dataset_column_line(2, 3) + "\n" +
         "0.5,-1,2,0.25,0.25,0.5\n" + "3,4,0,1,0,0\n";
}

void expect_bad(const std::string& text, const std::string& needle,
                const DatasetExpectations& expect = {}) {
  const fs::path path = scratch_dir() / "bad.csv";
  std::ofstream(path, std::ios::binary) << text;
  INFO("expected a message containing: " << needle);
  CHECK_THROWS_AS(read_dataset(path, expect), DatasetError);
  CHECK_THROWS_WITH(read_dataset(path, expect), Catch::Contains(needle));
}

}  // namespace

TEST_CASE("dataset: header lines", "[nn][dataset]") {
  CHECK(dataset_header_line(62, 15) == "# lfmcts-dataset v1 features=62 actions=15");
  CHECK(dataset_column_line(2, 3) == "f0,f1,action,p0,p1,p2");
}

TEST_CASE("dataset: write then read is exact", "[nn][dataset]") {
  const Dataset data = random_dataset(50, 62, 15);
  const fs::path path = scratch_dir() / "data.csv";
  write_dataset(path, data);
  const Dataset back = read_dataset(path, {.feature_count = 62, .action_count = 15});
  REQUIRE(back.size() == 50);
  CHECK(back.features == data.features);
  CHECK(back.visits == data.visits);
  CHECK(back.actions == data.actions);
  CHECK(std::signbit(back.features(1, 0)));

  Dataset both = back;
  both.append(data);
  CHECK(both.size() == 100);
  CHECK(both.features.rightCols(50) == data.features);
}

TEST_CASE("dataset: the writer renames on close and discards without it", "[nn][dataset]") {
  const fs::path path = scratch_dir() / "writer.csv";
  fs::remove(path);
  const float f[2] = {1.0f, 2.0f};
  const float p[3] = {0.5f, 0.5f, 0.0f};
  {
    DatasetWriter writer(path, 2, 3);
    writer.append(f, 1, p);
    CHECK_FALSE(fs::exists(path));  // still in the temporary file
  }
  CHECK_FALSE(fs::exists(path));
  for (const auto& entry : fs::directory_iterator(scratch_dir()))
    CHECK(entry.path().filename().string().find("writer.csv.tmp-") == std::string::npos);
  DatasetWriter writer(path, 2, 3);
  writer.append(f, 1, p);
  writer.append(f, 2, p);
  CHECK_THROWS_WITH(writer.append(f, 3, p), Catch::Contains("action 3 is not in [0, 3)"));
  const float bad_p[3] = {0.5f, 0.1f, 0.0f};
  CHECK_THROWS_WITH(writer.append(f, 0, bad_p), Catch::Contains("sum to"));
  writer.close();
  CHECK(writer.records() == 2);
  CHECK(read_dataset(path).size() == 2);
}

TEST_CASE("dataset: bad files name the line, column and expectation", "[nn][dataset]") {
  const fs::path path = scratch_dir() / "good.csv";
  std::ofstream(path, std::ios::binary) << good_text();
  CHECK(read_dataset(path).size() == 2);
  const std::string head = dataset_header_line(2, 3) + "\n" + dataset_column_line(2, 3) + "\n";

  CHECK_THROWS_WITH(read_dataset(scratch_dir() / "missing.csv"), Catch::Contains("cannot open"));
  expect_bad("", ":0: empty file");
  expect_bad("f0,f1\n", ":1: expected the header \"# lfmcts-dataset v<1 or 2> features=");
  expect_bad("# lfmcts-dataset v3 features=2 actions=3\n", ":1: expected the header");
  expect_bad("# lfmcts-dataset v1 features=2 actions=333333333\nf0,f1,action,p0\n",
             ":1: expected the header");  // found by fuzz_dataset: a huge column header
  expect_bad(dataset_header_line(2, 3) + "\n", ":1: missing the column header line");
  expect_bad(dataset_header_line(2, 3) + "\nf0,f1,label,p0,p1,p2\n", ":2: column header is not");
  expect_bad(good_text(), "file has features=2, expected 62", {.feature_count = 62});
  expect_bad(good_text(), "file has actions=3, expected 15", {.action_count = 15});
  expect_bad(head + "1,2,0,1,0\n", ":3:6: expected 6 values, got 5");
  expect_bad(head + "1,2,0,1,0,0,7\n", ":3:7: expected 6 values, the line has more");
  expect_bad(head + "1,x,0,1,0,0\n", ":3:2: column f1: expected a finite number, got \"x\"");
  expect_bad(head + "1,nan,0,1,0,0\n", ":3:2: column f1: expected a finite number");
  expect_bad(head + "1,2,3,1,0,0\n",
             ":3:3: column action: expected an integer in [0, 3), got \"3\"");
  expect_bad(head + "1,2,0.5,1,0,0\n",
             ":3:3: column action: expected an integer in [0, 3), got \"0.5\"");
  expect_bad(head + "1,2e,0,1,0,0\n", ":3:2: column f1: expected a finite number, got \"2e\"");
  expect_bad(head + "1,2,0,1.5,0,0\n", ":3:4: column p0: expected a visit fraction in [0, 1]");
  expect_bad(head + "1,2,0,0.5,0.2,0\n", ":3: visit fractions p0..p2 sum to 0.7");
  expect_bad(head + "1,2,0,1,0,0\n\n", ":4: blank line");
  // Windows line ends are fine.
  std::ofstream(path, std::ios::binary) << dataset_header_line(2, 3) << "\r\n"
                                        << dataset_column_line(2, 3) << "\r\n1,2,0,1,0,0\r\n";
  CHECK(read_dataset(path).size() == 1);
}

TEST_CASE("dataset: version 2 keeps root Q, root value and the search configuration",
          "[nn][dataset]") {
  Dataset data = random_dataset(40, 5, 4);
  Rng rng(3);
  data.q.resize(4, 40);
  data.values.resize(40);
  for (Eigen::Index j = 0; j < 40; ++j) {
    for (Eigen::Index a = 0; a < 4; ++a) data.q(a, j) = static_cast<float>(rng.uniform(-12, 1));
    data.values(j) = static_cast<float>(rng.uniform(-12, 1));
  }
  data.q(2, 0) = 0.0f;  // an unvisited action
  data.config_json = R"({"planner":{"kind":"mcts-nudging","iterations":1000}})";
  REQUIRE(data.has_values());
  const fs::path path = scratch_dir() / "v2.csv";
  write_dataset(path, data);
  {
    std::ifstream in(path);
    std::string line1, line2, line3;
    std::getline(in, line1);
    std::getline(in, line2);
    std::getline(in, line3);
    CHECK(line1 == "# lfmcts-dataset v2 features=5 actions=4");
    CHECK(line2 == "# config " + data.config_json);
    CHECK(line3 == "f0,f1,f2,f3,f4,action,p0,p1,p2,p3,q0,q1,q2,q3,value");
  }
  const Dataset back = read_dataset(path);
  CHECK(back.features == data.features);
  CHECK(back.visits == data.visits);
  CHECK(back.actions == data.actions);
  CHECK(back.q == data.q);
  CHECK(back.values == data.values);
  CHECK(back.config_json == data.config_json);

  SECTION("appending version 1 records drops the values, keeping the records") {
    Dataset merged = back;
    merged.append(random_dataset(3, 5, 4));
    CHECK(merged.size() == 43);
    CHECK_FALSE(merged.has_values());
    CHECK(merged.config_json.empty());
    Dataset both = back;
    both.append(back);
    CHECK(both.has_values());
    CHECK(both.values.tail(40) == data.values);
    CHECK(both.config_json == data.config_json);
  }
  SECTION("a version 1 file reads without values") {
    const fs::path v1 = scratch_dir() / "v1.csv";
    write_dataset(v1, random_dataset(3, 5, 4));
    CHECK_FALSE(read_dataset(v1).has_values());
  }
  SECTION("the writer checks the version 2 fields") {
    DatasetWriter writer(scratch_dir() / "w.csv", 2, 3, DatasetFormat{2, "{}"});
    const std::vector<float> f{1, 2}, p{1, 0, 0}, q{0.5f, 0, -1}, q_short{0.5f};
    CHECK_THROWS_WITH(writer.append(f, 0, p, q_short, 0.0f),
                      Catch::Contains("got 1 root Q values, expected 3"));
    CHECK_THROWS_WITH(writer.append(f, 0, p, std::vector<float>{0, NAN, 0}, 0.0f),
                      Catch::Contains("non-finite root Q"));
    CHECK_THROWS_WITH(writer.append(f, 0, p, q, INFINITY),
                      Catch::Contains("non-finite root value"));
    writer.append(f, 0, p, q, -0.25f);
    CHECK(writer.records() == 1);
    CHECK_THROWS_WITH(DatasetWriter(scratch_dir() / "x.csv", 2, 3, DatasetFormat{3, ""}),
                      Catch::Contains("format version 3: allowed 1 or 2"));
    CHECK_THROWS_WITH(DatasetWriter(scratch_dir() / "x.csv", 2, 3, DatasetFormat{2, "{\n}"}),
                      Catch::Contains("one line"));
  }
  SECTION("bad version 2 files name the line, column and expectation") {
    const std::string head2 =
        dataset_header_line(2, 3, 2) + "\n# config {}\n" + dataset_column_line(2, 3, 2) + "\n";
    expect_bad(dataset_header_line(2, 3, 2) + "\n" + dataset_column_line(2, 3, 2) + "\n",
               ":2: expected the line \"# config <JSON>\"");
    expect_bad(dataset_header_line(2, 3, 2) + "\n# config {}\n" + dataset_column_line(2, 3) + "\n",
               ":3: column header is not \"f0,...,f1,action,p0,...,p2,q0,...,q2,value\"");
    expect_bad(head2 + "1,2,0,1,0,0,0.5,0,-1\n", ":4:10: expected 10 values, got 9");
    expect_bad(head2 + "1,2,0,1,0,0,0.5,x,-1,0\n",
               ":4:8: column q1: expected a finite number, got \"x\"");
    expect_bad(head2 + "1,2,0,1,0,0,0.5,0,-1,inf\n", ":4:10: column value: expected a finite");
    // Q and values are not visit fractions: any finite number is fine.
    const fs::path ok = scratch_dir() / "ok2.csv";
    std::ofstream(ok, std::ios::binary) << head2 << "1,2,0,1,0,0,-7.5,3,-1,-11\n";
    const Dataset d = read_dataset(ok);
    CHECK(d.values(0) == -11.0f);
    CHECK(d.q(0, 0) == -7.5f);
    CHECK(d.config_json == "{}");
  }
}
