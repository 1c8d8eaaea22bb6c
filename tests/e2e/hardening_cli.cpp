// Issue 11 end to end: output paths checked first, no stale or mixed outputs, temporaries never
// followed, SIGINT / SIGTERM stop cleanly.
#include <signal.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <thread>

#include "e2e_support.hpp"

TEST_CASE("hardening e2e: bad paths and seeds are exit 2 before any work", "[e2e][hardening]") {
  const fs::path d = scratch("hard_paths");
  std::ofstream(d / "a_file") << "x";
  fs::create_directories(d / "a_dir");
  struct Case {
    const char* name;
    std::string flags;
    std::string expected;
  };
  const Case cases[] = {
      {"out_is_file", "--out " + (d / "a_file").string(), "exists and is not a directory"},
      {"out_uncreatable", "--out " + (d / "a_file" / "sub").string(), "cannot be created"},
      {"record_dir", "--record " + (d / "a_dir").string(), "--record = "},
      {"record_no_parent", "--record " + (d / "nowhere" / "x.csv").string(), "not a directory"},
      {"seed_negative", "--seed -1", "--seed = -1: allowed an integer 0 .. 18446744073709551615"},
      {"seed_too_big", "--seed 18446744073709551616", "--seed = 18446744073709551616"},
      {"config_dev_zero", "--config /dev/zero", "larger than the limit of 16 MiB"},
      {"config_dir", "--config " + d.string(), "is a directory"},
      {"flow_huge", "--set demand.flow_veh_per_h=1e308", "demand.flow_veh_per_h = 1e+308"},
      {"iterations_key", "--set planner.iterations=10000000000",
       "planner.iterations = 10000000000: allowed 0 .. 1000000000"},
      {"budget_key", "--set planner.time_budget_s=1e300", "planner.time_budget_s = 1e+300"},
      {"duration_digits", "--duration -1", "--duration: Value -1 is not a number of seconds > 0"},
      {"deep_set", "--set planner.uct_c=" + std::string(5000, '[') + std::string(5000, ']'),
       "nesting deeper than 64"},
  };
  for (const Case& c : cases) {
    INFO(c.name);
    const Result r = run(c.flags + " --duration 1 --quiet", c.name);
    INFO(r.err);
    CHECK(r.status == 2);
    CHECK(r.err.find(c.expected) != std::string::npos);
    CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
    CHECK(r.out.empty());
  }
  CHECK(fs::is_empty(d / "a_dir"));
}

TEST_CASE("hardening e2e: a run removes the earlier run's files it does not write",
          "[e2e][hardening]") {
  const fs::path out = scratch("hard_stale");
  Result r = run("--duration 1 --flow 2000 --iterations 5 --quiet --out " + out.string(), "stale1");
  REQUIRE(r.status == 0);
  REQUIRE(fs::exists(out / "trajectories.csv"));
  REQUIRE(fs::exists(out / "fcd.xml"));
  r =
      run("--duration 1 --flow 2000 --iterations 5 --quiet --set output.trajectories=false "
          "--set output.fcd=false --out " +
              out.string(),
          "stale2");
  INFO(r.err);
  REQUIRE(r.status == 0);
  CHECK(fs::exists(out / "summary.json"));
  CHECK(fs::exists(out / "trips.csv"));
  CHECK_FALSE(fs::exists(out / "trajectories.csv"));
  CHECK_FALSE(fs::exists(out / "fcd.xml"));
  CHECK(r.err.find("removed " + (out / "trajectories.csv").string()) != std::string::npos);
  CHECK(summary_of(out)["complete"] == true);
}

TEST_CASE("hardening e2e: a planted .partial symlink is not followed", "[e2e][hardening]") {
  const fs::path out = scratch("hard_symlink");
  const fs::path victim = scratch("hard_victim") / "precious.txt";
  std::ofstream(victim) << "keep me\n";
  for (const char* name : {".trips.csv.partial", ".summary.json.partial",
                           ".trajectories.csv.partial", ".fcd.xml.partial"})
    fs::create_symlink(victim, out / name);
  const Result r =
      run("--duration 1 --flow 2000 --iterations 5 --quiet --out " + out.string(), "symlink");
  INFO(r.err);
  REQUIRE(r.status == 0);
  CHECK(slurp(victim) == "keep me\n");
  CHECK(fs::is_regular_file(fs::symlink_status(out / "trips.csv")));
  CHECK_FALSE(has_temporaries(out));
}

TEST_CASE("hardening e2e: SIGINT and SIGTERM stop the run cleanly", "[e2e][hardening]") {
  for (const int sig : {SIGINT, SIGTERM}) {
    INFO("signal " << sig);
    const fs::path out = scratch("hard_signal_" + std::to_string(sig));
    const fs::path rec = out / "record.csv";
    const pid_t pid =
        spawn(binary, {"--duration", "3600", "--flow", "9400", "--iterations", "50", "--quiet",
                       "--record", rec.string(), "--out", (out / "run").string()});
    REQUIRE(pid > 0);
    // Wait until the run is under way (its temporaries exist), then interrupt it.
    for (int i = 0; i < 300 && !fs::exists(out / "run" / ".trajectories.csv.partial"); ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    kill(pid, sig);
    CHECK(exit_status_of(pid) == 128 + sig);
    const nlohmann::json s = summary_of(out / "run");
    CHECK(s["complete"] == false);
    CHECK(s["reason"].get<std::string>().find("interrupted by signal") != std::string::npos);
    CHECK_FALSE(fs::exists(out / "run" / "trajectories.csv"));
    CHECK_FALSE(fs::exists(out / "run" / "fcd.xml"));
    CHECK_FALSE(fs::exists(rec));
    CHECK_FALSE(has_temporaries(out / "run"));
    CHECK_FALSE(has_temporaries(out));
  }
}
