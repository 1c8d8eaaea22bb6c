// Output volume (issue 11): output.every, gzip-compressed files (GzipFile, gzip_sink), and the
// files a run writes with them.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <catch2/catch.hpp>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "helpers.hpp"

#if LFMCTS_HAVE_ZLIB
#include <zlib.h>

#include <lfmcts/highway/gzip_stream.hpp>
#include <lfmcts/nn/dataset_gz.hpp>
#endif

using namespace hwtest;
namespace fs = std::filesystem;
using Catch::Contains;

namespace {

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

/// The step column (the 9th) of a trajectories.csv row.
std::uint64_t step_of(const std::string& row) {
  std::size_t at = 0;
  for (int comma = 0; comma < 8; ++comma) at = row.find(',', at) + 1;
  return std::stoull(row.substr(at, row.find(',', at) - at));
}

/// trajectories.csv text with only the rows of steps 0, k, 2k, ... (and the header).
std::string keep_every_csv(const std::string& text, std::uint64_t k) {
  const std::vector<std::string> lines = lines_of(text);
  std::string out = lines.at(0) + "\n";
  for (std::size_t i = 1; i < lines.size(); ++i)
    if (step_of(lines[i]) % k == 0) out += lines[i] + "\n";
  return out;
}

/// fcd.xml text with only the <timestep> blocks of steps 0, k, 2k, ... (one block per step).
std::string keep_every_fcd(const std::string& text, std::uint64_t k) {
  const std::string open = "    <timestep ";
  std::size_t at = text.find(open);
  std::string out = text.substr(0, at);
  for (std::uint64_t step = 0; at != std::string::npos; ++step) {
    std::size_t next = text.find(open, at + 1);
    const std::size_t end = next == std::string::npos ? text.find("</fcd-export>") : next;
    if (step % k == 0) out += text.substr(at, end - at);
    if (next == std::string::npos) out += text.substr(end);
    at = next;
  }
  return out;
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

/// Inflow at 9400 veh/h, mcts-nudging at 10 iterations, one thread.
hw::HighwayConfig traffic(double duration_s) {
  hw::HighwayConfig c;
  c.simulation.duration_s = duration_s;
  c.simulation.demand.flow_veh_per_h = 9400.0;
  c.simulation.seed = 5;
  c.planner.config.search.iterations = 10;
  hw::resolve(c, hw::planner_registry());
  return c;
}

/// summary.json without what depends on the machine (times) or on the output keys.
nlohmann::json comparable_summary(const fs::path& dir) {
  nlohmann::json j = nlohmann::json::parse(slurp(dir / "summary.json"));
  for (const char* key : {"wall_time_s", "realtime_factor", "mean_decision_us", "p99_decision_us"})
    j.erase(key);
  j["config"].erase("output");
  return j;
}

bool has_temporaries(const fs::path& dir) {
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().front() == '.') return true;
  return false;
}

#if LFMCTS_HAVE_ZLIB
/// The decompressed bytes of a gzip stream (zlib's inflate; every member).
std::string gunzip(const std::string& bytes) {
  z_stream z{};
  REQUIRE(inflateInit2(&z, 15 + 16) == Z_OK);
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(bytes.data()));
  z.avail_in = static_cast<uInt>(bytes.size());
  std::string out;
  char buffer[1 << 16];
  int rc = Z_OK;
  do {
    z.next_out = reinterpret_cast<Bytef*>(buffer);
    z.avail_out = sizeof buffer;
    rc = inflate(&z, Z_NO_FLUSH);
    REQUIRE((rc == Z_OK || rc == Z_STREAM_END));
    out.append(buffer, sizeof buffer - z.avail_out);
  } while (rc != Z_STREAM_END);
  CHECK(z.avail_in == 0);  // nothing after the one member
  inflateEnd(&z);
  return out;
}
#endif

}  // namespace

TEST_CASE("output: output.every keeps steps 0, K, 2K, ... of trajectories.csv and fcd.xml only",
          "[highway][output]") {
  const fs::path all = fresh_dir("every1");
  const fs::path sparse = fresh_dir("every3");
  hw::HighwayConfig c = traffic(4.0);  // steps 0 .. 15
  hw::run_highway(c, hw::planner_registry(), {.out_dir = all});
  c.output.every = 3;
  hw::run_highway(c, hw::planner_registry(), {.out_dir = sparse});

  const std::string traj = slurp(sparse / "trajectories.csv");
  CHECK(traj == keep_every_csv(slurp(all / "trajectories.csv"), 3));
  std::set<std::uint64_t> steps;
  const std::vector<std::string> rows = lines_of(traj);
  for (std::size_t i = 1; i < rows.size(); ++i) steps.insert(step_of(rows[i]));
  CHECK(steps == std::set<std::uint64_t>{0, 3, 6, 9, 12, 15});
  CHECK(rows.size() > 30);  // vehicles on the road: the comparison is not of empty files

  const std::string fcd = slurp(sparse / "fcd.xml");
  CHECK(fcd == keep_every_fcd(slurp(all / "fcd.xml"), 3));
  CHECK(count(fcd, "<timestep ") == 6);
  CHECK(fcd.find("<timestep time=\"0.75\">") != std::string::npos);  // step 3
  CHECK(fcd.find("<timestep time=\"0.25\">") == std::string::npos);  // step 1
  CHECK(fcd.substr(fcd.size() - 14) == "</fcd-export>\n");

  // Everything else covers every step.
  CHECK(slurp(sparse / "trips.csv") == slurp(all / "trips.csv"));
  CHECK(comparable_summary(sparse) == comparable_summary(all));
  CHECK(nlohmann::json::parse(slurp(sparse / "summary.json"))["config"]["output"]["every"] == 3);

  // K beyond the run: step 0 only.
  c.output.every = 1000;
  hw::run_highway(c, hw::planner_registry(), {.out_dir = sparse});
  const std::vector<std::string> first = lines_of(slurp(sparse / "trajectories.csv"));
  REQUIRE(first.size() > 1);
  for (std::size_t i = 1; i < first.size(); ++i) CHECK(step_of(first[i]) == 0);
  CHECK(count(slurp(sparse / "fcd.xml"), "<timestep ") == 1);
  fs::remove_all(all);
  fs::remove_all(sparse);
}

TEST_CASE("output: the streamed writers refuse every = 0", "[highway][output]") {
  const fs::path d = fresh_dir("every0");
  CHECK_THROWS_WITH(hw::TrajectoryCsvWriter(std::make_unique<hw::AtomicFile>(d, "t.csv"), 0),
                    Contains("every must be >= 1"));
  CHECK_THROWS_WITH(hw::FcdWriter(std::make_unique<hw::AtomicFile>(d, "f.xml"), "x", 0),
                    Contains("every must be >= 1"));
  CHECK(fs::is_empty(d));  // their temporaries went with them
  fs::remove_all(d);
}

TEST_CASE("output: a run without a gzip sink refuses gzip before anything is written",
          "[highway][output]") {
  const fs::path d = fresh_dir("no_sink");
  std::ofstream(d / "trajectories.csv") << "stale\n";
  hw::HighwayConfig c = traffic(1.0);
  c.output.compress = hw::Compression::gzip;
  CHECK_THROWS_WITH(hw::run_highway(c, hw::planner_registry(), {.out_dir = d}),
                    Contains("output.compress = \"gzip\"") && Contains("allowed \"none\""));
  c.output.compress = hw::Compression::none;
  CHECK_THROWS_WITH(
      hw::run_highway(c, hw::planner_registry(), {.out_dir = d, .record_dataset = d / "r.csv.gz"}),
      Contains("--record = " + (d / "r.csv.gz").string()) && Contains("without .gz"));
  CHECK(slurp(d / "trajectories.csv") == "stale\n");  // untouched
  CHECK(std::distance(fs::directory_iterator(d), fs::directory_iterator()) == 1);
  fs::remove_all(d);
}

TEST_CASE("output: a run removes the plain and the .gz files of an earlier run",
          "[highway][output]") {
  const fs::path d = fresh_dir("stale");
  const std::vector<std::string> names = {"trajectories.csv", "trajectories.csv.gz",
                                          "fcd.xml",          "fcd.xml.gz",
                                          "dataset.csv",      "dataset.csv.gz"};
  for (const std::string& n : names) {
    std::ofstream(d / n) << "old\n";
    std::ofstream(d / ("." + n + ".partial")) << "old\n";
  }
  const std::vector<fs::path> removed = hw::remove_previous_outputs(d);
  CHECK(removed.size() == names.size());
  CHECK(fs::is_empty(d));
  fs::remove_all(d);
}

#if LFMCTS_HAVE_ZLIB

TEST_CASE("output: a GzipFile is one gzip stream of exactly its bytes, complete only on commit",
          "[highway][output][gzip]") {
  const fs::path d = fresh_dir("gzipfile");
  // 3 MB of CSV-like text, handed over in pieces from 0 bytes to beyond the 256 KiB buffer.
  std::string text;
  std::uint64_t x = 88172645463325252ull;
  while (text.size() < 3'000'000) {
    x ^= x << 13, x ^= x >> 7, x ^= x << 17;
    text += std::to_string(x % 100000) + "," + std::to_string(x % 977) + ".25,step\n";
  }
  const std::size_t pieces[] = {1, 0, 7, 100, 4096, 300'000, 262'144, 13};
  auto write_all = [&](hw::GzipFile& f) {
    std::size_t at = 0;
    for (std::size_t k = 0; at < text.size(); ++k) {
      const std::size_t n = std::min(pieces[k % std::size(pieces)], text.size() - at);
      f.write(std::string_view(text).substr(at, n));
      at += n;
    }
  };
  {
    hw::GzipFile f(d, "x.csv.gz");
    write_all(f);
    CHECK(fs::exists(d / ".x.csv.gz.partial"));
    CHECK_FALSE(fs::exists(d / "x.csv.gz"));
    f.commit();
    CHECK(f.path() == d / "x.csv.gz");
  }
  const std::string gz = slurp(d / "x.csv.gz");
  CHECK(gz.size() < text.size() / 2);
  CHECK(gunzip(gz) == text);
  // RFC 1952 header: magic, deflate, no flags, modification time 0: the bytes depend on the
  // content only.
  REQUIRE(gz.size() > 10);
  CHECK(gz.substr(0, 8) == std::string("\x1f\x8b\x08\x00\x00\x00\x00\x00", 8));
  {
    hw::GzipFile again(d, "y.csv.gz");
    write_all(again);
    again.commit();
  }
  CHECK(slurp(d / "y.csv.gz") == gz);
  {
    hw::GzipFile empty(d, "empty.gz");
    empty.commit();
  }
  CHECK(gunzip(slurp(d / "empty.gz")).empty());
  {
    hw::GzipFile dropped(d, "dropped.csv.gz");
    write_all(dropped);
  }  // never committed
  CHECK_FALSE(fs::exists(d / "dropped.csv.gz"));
  CHECK_FALSE(has_temporaries(d));
  fs::remove_all(d);
}

TEST_CASE("output: a gzip run's files decompress to the plain run's bytes",
          "[highway][output][gzip]") {
  const fs::path plain = fresh_dir("plain");
  const fs::path gz = fresh_dir("gz");
  hw::HighwayConfig c = traffic(3.0);
  c.output.dataset = true;
  hw::run_highway(c, hw::planner_registry(), {.out_dir = plain});
  c.output.compress = hw::Compression::gzip;
  const hw::RunResult r =
      hw::run_highway(c, hw::planner_registry(), {.out_dir = gz, .gzip_sink = hw::gzip_sink});
  CHECK(r.recorded_decisions > 30);
  for (const char* name : {"trajectories.csv", "fcd.xml", "dataset.csv"}) {
    INFO(name);
    CHECK_FALSE(fs::exists(gz / name));
    CHECK_FALSE(fs::exists(plain / (std::string(name) + ".gz")));
  }
  CHECK(gunzip(slurp(gz / "trajectories.csv.gz")) == slurp(plain / "trajectories.csv"));
  CHECK(gunzip(slurp(gz / "fcd.xml.gz")) == slurp(plain / "fcd.xml"));
  // The dataset's header holds the run's configuration, which says how it was stored.
  std::string dataset = gunzip(slurp(gz / "dataset.csv.gz"));
  const std::string said = R"("compress":"gzip")";
  REQUIRE(dataset.find(said) != std::string::npos);
  dataset.replace(dataset.find(said), said.size(), R"("compress":"none")");
  CHECK(dataset == slurp(plain / "dataset.csv"));
  // And the nn reader reads it back.
  const lfmcts::nn::Dataset a = lfmcts::nn::read_dataset_gz(gz / "dataset.csv.gz");
  const lfmcts::nn::Dataset b = lfmcts::nn::read_dataset(plain / "dataset.csv");
  CHECK(a.size() == static_cast<Eigen::Index>(r.recorded_decisions));
  CHECK(a.features == b.features);
  CHECK(a.actions == b.actions);
  CHECK(a.q == b.q);
  CHECK(slurp(gz / "trips.csv") == slurp(plain / "trips.csv"));
  CHECK_FALSE(has_temporaries(gz));
  fs::remove_all(plain);
  fs::remove_all(gz);
}

TEST_CASE("output: an interrupted gzip run leaves no .gz file", "[highway][output][gzip]") {
  const fs::path d = fresh_dir("interrupted");
  hw::HighwayConfig c = traffic(2.0);
  c.output.compress = hw::Compression::gzip;
  c.output.dataset = true;
  const std::atomic<int> stop{15};
  const hw::RunResult r = hw::run_highway(c, hw::planner_registry(),
                                          {.out_dir = d,
                                           .record_dataset = d / "r.csv.gz",
                                           .stop_signal = &stop,
                                           .gzip_sink = hw::gzip_sink});
  CHECK(r.interrupted_by == 15);
  CHECK(nlohmann::json::parse(slurp(d / "summary.json"))["complete"] == false);
  for (const auto& e : fs::directory_iterator(d)) {
    const std::string name = e.path().filename().string();
    INFO(name);
    CHECK(name.find(".gz") == std::string::npos);
    CHECK(name.front() != '.');
  }
  fs::remove_all(d);
}

#endif  // LFMCTS_HAVE_ZLIB
