// Output volume (issue 11) end to end: --output-every, --no-trajectories, --no-fcd, --gzip and
// --record FILE.gz, checked against a plain run of the same seed; `gzip -dc` decompresses.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "e2e_support.hpp"

#ifndef LFMCTS_HAVE_ZLIB
#define LFMCTS_HAVE_ZLIB 0
#endif

namespace {

const std::string common =
    "--flow 12000 --duration 5 --iterations 20 --seed 11 --threads 2 --quiet ";

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

/// The rows of trajectories.csv text whose step column is a multiple of k (and the header).
std::string keep_every_csv(const std::string& text, std::uint64_t k) {
  const std::vector<std::string> lines = lines_of(text);
  std::string out = lines.at(0) + "\n";
  for (std::size_t i = 1; i < lines.size(); ++i) {
    std::size_t at = 0;
    for (int comma = 0; comma < 8; ++comma) at = lines[i].find(',', at) + 1;
    if (std::stoull(lines[i].substr(at)) % k == 0) out += lines[i] + "\n";
  }
  return out;
}

/// The times of fcd.xml's <timestep> elements, in order.
std::vector<std::string> fcd_times(const std::string& text) {
  std::vector<std::string> times;
  const std::string open = "<timestep time=\"";
  for (auto at = text.find(open); at != std::string::npos; at = text.find(open, at + 1))
    times.push_back(
        text.substr(at + open.size(), text.find('"', at + open.size()) - at - open.size()));
  return times;
}

/// One <timestep> element's text, by its time.
std::string fcd_step(const std::string& text, const std::string& time) {
  const auto at = text.find("<timestep time=\"" + time + "\">");
  REQUIRE(at != std::string::npos);
  return text.substr(at, text.find("</timestep>", at) - at);
}

}  // namespace

TEST_CASE("output e2e: --output-every K keeps steps 0, K, 2K, ... and nothing else changes",
          "[e2e][output]") {
  const fs::path all = scratch("out_every1");
  const fs::path sparse = scratch("out_every4");
  REQUIRE(run(common + "--out " + all.string(), "every1").status == 0);
  const Result r = run(common + "--output-every 4 --out " + sparse.string(), "every4");
  INFO(r.err);
  REQUIRE(r.status == 0);
  CHECK(r.out.find("(steps 0, 4, 8, ...)") != std::string::npos);
  const std::string full = slurp(all / "trajectories.csv");
  const std::string part = slurp(sparse / "trajectories.csv");
  CHECK(lines_of(part).size() > 30);
  CHECK(part == keep_every_csv(full, 4));
  const std::string fcd = slurp(sparse / "fcd.xml");
  CHECK(fcd_times(fcd) == std::vector<std::string>{"0.00", "1.00", "2.00", "3.00", "4.00"});
  for (const char* t : {"0.00", "1.00", "4.00"})
    CHECK(fcd_step(fcd, t) == fcd_step(slurp(all / "fcd.xml"), t));
  CHECK(slurp(sparse / "trips.csv") == slurp(all / "trips.csv"));
  const auto a = summary_of(all);
  const auto b = summary_of(sparse);
  for (const char* key : {"collisions", "mean_speed_mps", "mean_delay_s", "vehicles_entered",
                          "vehicles_exited", "decisions", "vehicle_steps", "steps", "safety"})
    CHECK(a[key] == b[key]);
  CHECK(b["config"]["output"]["every"] == 4);
  CHECK(a["config"]["output"]["every"] == 1);
}

TEST_CASE("output e2e: the output keys round-trip through --print-config", "[e2e][output]") {
  const Result r = run("--output-every 7 --no-fcd --gzip --print-config", "print_output");
  REQUIRE(r.status == 0);
  const auto j = nlohmann::json::parse(r.out);
  CHECK(j["output"] == nlohmann::json::parse(R"({"trajectories": true, "fcd": false,
      "dataset": false, "every": 7, "compress": "gzip", "features": "model"})"));
  const fs::path again = write_config("print_output_again", r.out);
  const Result r2 = run("--config " + again.string() + " --print-config", "print_output2");
  REQUIRE(r2.status == 0);
  CHECK(nlohmann::json::parse(r2.out) == j);
}

TEST_CASE("output e2e: bad output.every and output.compress are exit 2 naming the key",
          "[e2e][output]") {
  struct Case {
    const char* name;
    std::string flags;
    std::string expected;
  };
  const std::string every = "allowed an integer 1 .. 1000000";
  const Case cases[] = {
      {"every_zero", "--output-every 0", "output.every = 0: " + every},
      {"every_big", "--output-every 1000001", "output.every = 1000001: " + every},
      {"every_negative", "--output-every -3", "output.every = -3: " + every},
      {"every_word", "--output-every often", "output.every = \"often\": " + every},
      {"every_set", "--set output.every=2.5", "output.every = 2.5: " + every},
      {"compress", "--set output.compress=zip",
       "output.compress = \"zip\": allowed one of \"none\", \"gzip\""},
      {"compress_bool", "--set output.compress=true",
       "output.compress = true: allowed one of \"none\", \"gzip\""},
  };
  for (const Case& c : cases) {
    INFO(c.name);
    const fs::path out = scratch(std::string("out_bad_") + c.name);
    const Result r = run(c.flags + " --duration 1 --quiet --out " + (out / "run").string(),
                         std::string("out_bad_") + c.name);
    INFO(r.err);
    CHECK(r.status == 2);
    CHECK(r.err.find(c.expected) != std::string::npos);
    CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
    CHECK(r.out.empty());
    CHECK_FALSE(fs::exists(out / "run" / "summary.json"));
  }
}

TEST_CASE("output e2e: --no-trajectories and --no-fcd write neither and remove stale ones",
          "[e2e][output]") {
  const fs::path out = scratch("out_none");
  REQUIRE(run(common + "--out " + out.string(), "none1").status == 0);
  REQUIRE(fs::exists(out / "trajectories.csv"));
  REQUIRE(fs::exists(out / "fcd.xml"));
  Result r = run(common + "--no-trajectories --out " + out.string(), "none2");
  INFO(r.err);
  REQUIRE(r.status == 0);
  CHECK_FALSE(fs::exists(out / "trajectories.csv"));
  CHECK(fs::exists(out / "fcd.xml"));
  CHECK(r.err.find("removed " + (out / "trajectories.csv").string()) != std::string::npos);
  CHECK(r.out.find("trajectories") == std::string::npos);
  CHECK(summary_of(out)["config"]["output"]["trajectories"] == false);
  r = run(common + "--no-fcd --no-trajectories --out " + out.string(), "none3");
  REQUIRE(r.status == 0);
  CHECK_FALSE(fs::exists(out / "fcd.xml"));
  CHECK_FALSE(fs::exists(out / "trajectories.csv"));
  CHECK(fs::exists(out / "trips.csv"));
  CHECK(summary_of(out)["complete"] == true);
}

#if LFMCTS_HAVE_ZLIB

TEST_CASE("output e2e: --gzip files decompress to the plain run's bytes", "[e2e][output]") {
  const fs::path plain = scratch("out_plain");
  const fs::path gz = scratch("out_gz");
  const fs::path rec = scratch("out_rec");
  REQUIRE(
      run(common + "--record " + (rec / "plain.csv").string() + " --out " + plain.string(), "plain")
          .status == 0);
  // --record FILE.gz compresses by its name (output.compress stays "none": the same header).
  const Result r = run(
      common + "--gzip --record " + (rec / "d.csv.gz").string() + " --out " + gz.string(), "gz");
  INFO(r.err);
  REQUIRE(r.status == 0);
  CHECK(r.out.find((gz / "trajectories.csv.gz").string()) != std::string::npos);
  CHECK(r.out.find((gz / "fcd.xml.gz").string()) != std::string::npos);
  CHECK_FALSE(fs::exists(gz / "trajectories.csv"));
  CHECK_FALSE(fs::exists(gz / "fcd.xml"));
  for (const char* name : {"trajectories.csv", "fcd.xml"}) {
    INFO(name);
    const Result d = run_program("gzip", "-dc " + (gz / (std::string(name) + ".gz")).string(),
                                 std::string("gunzip_") + name);
    REQUIRE(d.status == 0);
    CHECK(d.out.size() > 10000);
    CHECK(d.out == slurp(plain / name));
  }
  CHECK(slurp(gz / "trips.csv") == slurp(plain / "trips.csv"));
  CHECK(summary_of(gz)["config"]["output"]["compress"] == "gzip");
  // The dataset's header holds the run's configuration: the --gzip run's says "gzip".
  const Result d = run_program("gzip", "-dc " + (rec / "d.csv.gz").string(), "gunzip_rec");
  REQUIRE(d.status == 0);
  std::string text = d.out;
  const std::string said = R"("compress":"gzip")";
  REQUIRE(text.find(said) != std::string::npos);
  text.replace(text.find(said), said.size(), R"("compress":"none")");
  CHECK(text == slurp(rec / "plain.csv"));

  // Plain again into the gzip run's folder: the .gz files go, and the other way round.
  Result again = run(common + "--out " + gz.string(), "plain_again");
  REQUIRE(again.status == 0);
  CHECK(again.err.find("removed " + (gz / "trajectories.csv.gz").string()) != std::string::npos);
  CHECK_FALSE(fs::exists(gz / "trajectories.csv.gz"));
  CHECK_FALSE(fs::exists(gz / "fcd.xml.gz"));
  again = run(common + "--gzip --no-fcd --out " + gz.string(), "gz_again");
  REQUIRE(again.status == 0);
  CHECK(again.err.find("removed " + (gz / "trajectories.csv").string()) != std::string::npos);
  CHECK(fs::exists(gz / "trajectories.csv.gz"));
  CHECK_FALSE(fs::exists(gz / "trajectories.csv"));
  CHECK_FALSE(fs::exists(gz / "fcd.xml"));
  CHECK_FALSE(fs::exists(gz / "fcd.xml.gz"));
  again = run(common + "--gzip --no-trajectories --no-fcd --out " + gz.string(), "gz_none");
  REQUIRE(again.status == 0);
  CHECK(again.err.find("removed " + (gz / "trajectories.csv.gz").string()) != std::string::npos);
  CHECK_FALSE(fs::exists(gz / "trajectories.csv.gz"));
  for (const auto& e : fs::directory_iterator(gz))
    CHECK(e.path().filename().string().front() != '.');  // no temporaries
}

TEST_CASE("output e2e: a replay of a --gzip or --output-every run is refused, saying why",
          "[e2e][output]") {
  const fs::path gz = scratch("out_replay_gz");
  const fs::path sparse = scratch("out_replay_every");
  REQUIRE(run(common + "--gzip --out " + gz.string(), "replay_gz").status == 0);
  REQUIRE(run(common + "--output-every 2 --out " + sparse.string(), "replay_every").status == 0);
  const fs::path html = scratch("out_replay_html") / "r.html";
  Result r = run_program(LFMCTS_REPLAY_BINARY, gz.string() + " --out " + html.string(), "rgz");
  CHECK(r.status == 2);
  CHECK(r.err.find("trajectories.csv.gz: gzip-compressed") != std::string::npos);
  r = run_program(LFMCTS_REPLAY_BINARY, sparse.string() + " --out " + html.string(), "revery");
  CHECK(r.status == 2);
  CHECK(r.err.find("config.output.every = 2: allowed 1") != std::string::npos);
  CHECK_FALSE(fs::exists(html));
}

#else

TEST_CASE("output e2e: without zlib, --gzip and --record FILE.gz are exit 2", "[e2e][output]") {
  const fs::path out = scratch("out_nozlib");
  Result r = run(common + "--gzip --out " + out.string(), "nozlib");
  CHECK(r.status == 2);
  CHECK(r.err.find("output.compress = \"gzip\" (--gzip): this highway was built without zlib") !=
        std::string::npos);
  r = run(common + "--record " + (out / "d.csv.gz").string(), "nozlib_rec");
  CHECK(r.status == 2);
  CHECK(r.err.find("a .gz file needs zlib") != std::string::npos);
  CHECK(fs::is_empty(out));
}

#endif  // LFMCTS_HAVE_ZLIB
