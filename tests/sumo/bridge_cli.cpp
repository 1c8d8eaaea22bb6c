// End-to-end tests of sumo_bridge against Debian's SUMO 1.15: a generated highway, a scripted
// collision, and every kind of failure (bad input, no SUMO, SUMO killed mid-run).
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "../e2e/e2e_support.hpp"
#include "lfmcts/highway/writers.hpp"

namespace {

const std::string bridge = LFMCTS_SUMO_BRIDGE_BINARY;

/// The header line of the simulator's trips.csv (highway::write_trips_csv, no trips).
std::string simulator_trips_header() {
  struct Sink final : lfmcts::OutputSink {
    std::string text;
    std::filesystem::path none;
    void write(std::string_view s) override { text += s; }
    void commit() override {}
    const std::filesystem::path& path() const noexcept override { return none; }
  } sink;
  lfmcts::highway::write_trips_csv(sink, {}, 500.0);
  return sink.text.substr(0, sink.text.find('\n'));
}

Result run_bridge(const std::string& args, const std::string& tag) {
  return run_program(bridge, args, tag);
}

/// Regular files anywhere below `dir` (none means nothing was left behind).
std::vector<fs::path> files_below(const fs::path& dir) {
  std::vector<fs::path> out;
  if (!fs::exists(dir)) return out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) out.push_back(e.path());
  return out;
}

std::size_t lines(const std::string& text) {
  std::size_t n = 0;
  for (char c : text) n += c == '\n' ? 1 : 0;
  return n;
}

double attribute(const std::string& line, const std::string& name) {
  const std::string key = " " + name + "=\"";
  const std::size_t at = line.find(key);
  REQUIRE(at != std::string::npos);
  return std::stod(line.substr(at + key.size()));
}

std::string text_attribute(const std::string& line, const std::string& name) {
  const std::string key = " " + name + "=\"";
  const std::size_t at = line.find(key) + key.size();
  return line.substr(at, line.find('"', at) - at);
}

struct Front {
  double x, y;
};

/// SUMO's FCD output: (time in steps, vehicle id) -> front bumper position.
std::map<std::pair<long, std::string>, Front> read_fcd(const fs::path& file, double step_s) {
  std::map<std::pair<long, std::string>, Front> out;
  std::ifstream in(file);
  std::string line;
  long step = -1;
  while (std::getline(in, line)) {
    if (line.find("<timestep ") != std::string::npos)
      step = std::lround(attribute(line, "time") / step_s);
    else if (line.find("<vehicle ") != std::string::npos)
      out[{step, text_attribute(line, "id")}] = {attribute(line, "x"), attribute(line, "y")};
  }
  return out;
}

std::string write_file(const std::string& name, const std::string& text) {
  const fs::path p = scratch("file_" + name) / name;
  std::ofstream(p) << text;
  return p.string();
}

}  // namespace

TEST_CASE(
    "30 s of the generated highway in SUMO: vehicles enter, are planned, exit, and SUMO "
    "puts them where our integrator predicts",
    "[sumo]") {
  const fs::path out = scratch("sumo_highway");
  const Result r = run_bridge(
      "--flow 9400 --duration 30 --iterations 30 --threads 2 --quiet --out " + out.string(),
      "highway");
  INFO(r.err);
  REQUIRE(r.status == 0);
  CHECK(r.err.empty());
  const auto s = summary_of(out);
  // The highway's metrics, and ours.
  for (const char* key :
       {"collisions", "mean_speed_mps", "mean_delay_s", "vehicles_entered", "vehicles_exited",
        "insertion_backlog", "decisions", "vehicle_steps", "collisions_from_positions", "safety",
        "prediction", "cost_per_step", "sumo", "config", "version"})
    CHECK(s.contains(key));
  const int entered = s["vehicles_entered"];
  CHECK(entered == s["arrivals"].get<int>());  // SUMO inserted the whole demand
  CHECK(entered == 78);                        // 9400 veh/h, departures up to t = 29.75 s
  CHECK(s["controlled_vehicles"].get<int>() == entered);
  CHECK(s["vehicles_exited"].get<int>() > 20);
  CHECK(s["decisions"] == s["vehicle_steps"]);  // every vehicle on the road planned every step
  CHECK(s["collisions"] == s["collisions_from_positions"]);
  CHECK(s["mean_speed_mps"].get<double>() > 25.0);
  // SUMO's state after each step is our prediction (TraCI doubles).
  CHECK(s["prediction"]["checked"].get<int>() > 3000);
  CHECK(s["prediction"]["max_abs_dx_m"].get<double>() < 1e-9);
  CHECK(s["prediction"]["max_abs_dy_m"].get<double>() < 1e-9);
  // And in SUMO's own FCD output (2 decimals): every row of trajectories.csv, integrated one
  // step with its accelerations, is where SUMO's FCD shows the vehicle's front a step later.
  const auto fcd = read_fcd(out / "fcd.xml", 0.25);
  std::ifstream csv(out / "trajectories.csv");
  std::string line;
  std::getline(csv, line);
  std::size_t checked = 0, moved_sideways = 0;
  while (std::getline(csv, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) f.push_back(cell);
    REQUIRE(f.size() == 11);
    const double t = std::stod(f[0]), x = std::stod(f[2]), y = std::stod(f[3]);
    const double vx = std::stod(f[4]), vy = std::stod(f[5]);
    const double ax = std::stod(f[6]), ay = std::stod(f[7]);
    const double x1 = x + vx * 0.25 + ax * 0.5 * 0.0625, y1 = y + vy * 0.25 + ay * 0.5 * 0.0625;
    if (x1 >= 500.0) continue;  // it leaves in this step
    const auto it = fcd.find({std::lround(t / 0.25) + 1, f[1]});
    REQUIRE(it != fcd.end());
    // trajectories.csv rounds to 4 decimals, SUMO's FCD to 2.
    CHECK(std::abs(it->second.x - (x1 + 1.75)) <= 0.005 + 2e-4);
    CHECK(std::abs(it->second.y - y1) <= 0.005 + 2e-4);
    ++checked;
    moved_sideways += vy != 0.0 ? 1 : 0;
  }
  CHECK(checked > 3000);
  CHECK(moved_sideways > 100);  // the check covers lateral motion too
  // SUMO's own outputs are there, and its trips are ours.
  const std::string tripinfo = slurp(out / "tripinfo.xml");
  std::size_t trips = 0;
  for (std::size_t at = tripinfo.find("<tripinfo "); at != std::string::npos;
       at = tripinfo.find("<tripinfo ", at + 1))
    ++trips;
  CHECK(trips == s["vehicles_exited"].get<std::size_t>());
  CHECK(slurp(out / "statistics.xml").find("<vehicles loaded=\"78\" inserted=\"78\"") !=
        std::string::npos);
  CHECK(fs::exists(out / "collisions.xml"));
  CHECK(fs::exists(out / "scenario" / "highway.sumocfg"));
  // trips.csv is the simulator's file, by the same writer; SUMO's names are in sumo_ids.csv.
  const std::string trips_csv = slurp(out / "trips.csv");
  CHECK(trips_csv.substr(0, trips_csv.find('\n')) == simulator_trips_header());
  CHECK(lines(trips_csv) == lines(slurp(out / "sumo_ids.csv")));
  CHECK(slurp(out / "sumo_ids.csv").rfind("id,sumo_id\n", 0) == 0);
  for (const auto& f : files_below(out))
    CHECK(f.filename().string().find(".partial") == std::string::npos);
}

TEST_CASE("the bridge counts its safety surrogates with the user's metrics.* thresholds",
          "[sumo]") {
  // The same 30 s at 12000 veh/h, counted with the default thresholds (2.5 m, 1.5 s) and with
  // wider ones: a wider gap or TTC threshold holds every pair the narrower one holds, and at
  // this density many more.
  auto run = [](const std::string& extra, const std::string& tag) {
    const fs::path out = scratch("sumo_thresholds_" + tag);
    const Result r = run_bridge(
        "--flow 12000 --duration 30 --iterations 10 --threads 2 --quiet "
        "--no-fcd --no-trajectories " +
            extra + " --out " + out.string(),
        tag);
    INFO(r.err);
    REQUIRE(r.status == 0);
    return summary_of(out)["safety"];
  };
  const auto narrow = run("", "default");
  const auto wide = run("--collision-gap 10 --ttc-threshold 4", "wide");
  CHECK(narrow["gap_threshold_m"] == 2.5);
  CHECK(narrow["ttc_threshold_s"] == 1.5);
  CHECK(wide["gap_threshold_m"] == 10.0);
  CHECK(wide["ttc_threshold_s"] == 4.0);
  CHECK(wide["gap_collisions"].get<int>() > narrow["gap_collisions"].get<int>());
  CHECK(wide["ttc_events"].get<int>() > narrow["ttc_events"].get<int>());
  CHECK(wide["collisions"] == narrow["collisions"]);  // overlaps do not depend on them
  // The simulator's measures, from the same monitor: TET, TIT and the zones, which add up.
  for (const auto* s : {&narrow, &wide}) {
    const auto& z = (*s)["zones"];
    CHECK((*s)["tet_s"].get<double>() > 0.0);
    CHECK((*s)["gap_samples"].get<int>() > 0);
    CHECK(z["entrance"]["gap_collisions"].get<int>() + z["road"]["gap_collisions"].get<int>() ==
          (*s)["gap_collisions"].get<int>());
    CHECK(z["entrance"]["ttc_events"].get<int>() + z["road"]["ttc_events"].get<int>() ==
          (*s)["ttc_events"].get<int>());
    CHECK((*s)["conflicts_at_birth"].is_null());  // SUMO inserts: not measured
  }
  CHECK(wide["tet_s"].get<double>() > narrow["tet_s"].get<double>());  // below 4 s, not 1.5 s
}

TEST_CASE(
    "two SUMO vehicles on a collision course are one collision, under lfmcts control "
    "none",
    "[sumo]") {
  // A follower at 30 m/s 30 m behind a leader at 20 m/s, in the same line.
  auto scene = [](const char* follower) {
    return std::string(R"({"demand": {"flow_veh_per_h": 0}, "simulation": {"duration_s": 8},
      "vehicles": [{"id": 1, "x_m": 100, "y_m": 5.1, "vx_mps": 30, "desired_speed_mps": 30,
                    "controller": ")") +
           follower + R"("},
                   {"id": 2, "x_m": 130, "y_m": 5.2, "vx_mps": 20, "desired_speed_mps": 20,
                    "controller": "constant"}]})";
  };
  const fs::path crash = scratch("sumo_crash");
  const Result r1 = run_bridge("--config " + write_file("crash.json", scene("constant")) +
                                   " --quiet --out " + crash.string(),
                               "crash");
  INFO(r1.err);
  REQUIRE(r1.status == 0);
  const auto s1 = summary_of(crash);
  CHECK(s1["collisions"] == 1);  // SUMO lists the pair in 4 steps, both orders: one onset
  CHECK(s1["collisions_from_positions"] == 1);
  CHECK(s1["controlled_vehicles"] == 0);
  CHECK(slurp(crash / "collisions.xml").find("collider=\"1\" victim=\"2\"") != std::string::npos);
  // Both trips took part in the one collision (our rectangles' count, as in the simulator's
  // trips.csv): the follower's row, then the leader's.
  CHECK(slurp(crash / "trips.csv").find("\n1,constant,0.0000,100.0000,,30.0000,30.0000,,,1,") !=
        std::string::npos);
  CHECK(slurp(crash / "trips.csv").find("\n2,constant,0.0000,130.0000,,20.0000,20.0000,,,1,") !=
        std::string::npos);

  const fs::path avoid = scratch("sumo_avoid");
  const Result r2 = run_bridge("--config " + write_file("avoid.json", scene("planner")) +
                                   " --iterations 200 --quiet --out " + avoid.string(),
                               "avoid");
  INFO(r2.err);
  REQUIRE(r2.status == 0);
  const auto s2 = summary_of(avoid);
  CHECK(s2["controlled_vehicles"] == 1);
  CHECK(s2["collisions"] == 0);
  CHECK(s2["collisions_from_positions"] == 0);
  CHECK(s2["decisions"] == 32);  // 8 s of steps, vehicle 1 planned in each
}

TEST_CASE("bad input and a missing SUMO: one line, exit 2, nothing written", "[sumo]") {
  const std::string bad_cfg = write_file("bad.sumocfg", "this is not XML\n");
  const std::string no_net = write_file(
      "nonet.sumocfg",
      "<configuration><input><net-file value=\"missing.net.xml\"/></input></configuration>\n");
  const std::string scripted_cfg = write_file(
      "scripted.json",
      R"({"vehicles": [{"id": 1, "x_m": 100, "y_m": 5, "vx_mps": 20, "controller": "scripted",
                        "profile": {"points": [{"at": 0, "vx_mps": 0}]}}]})");
  const std::string appear_cfg = write_file(
      "appear.json",
      R"({"vehicles": [{"id": 1, "x_m": 100, "y_m": 5, "vx_mps": 0, "controller": "constant",
                        "appear_s": 2}]})");
  struct Case {
    std::string env, args, expect;
  };
  const std::vector<Case> cases = {
      {"", "--sumocfg " + bad_cfg, "--sumocfg = " + bad_cfg},
      {"", "--sumocfg " + no_net, "missing.net.xml"},
      {"", "--sumocfg /nonexistent/x.sumocfg", "--sumocfg = /nonexistent/x.sumocfg: no such file"},
      {"", "--sumo-binary /nonexistent/sumo", "--sumo-binary = /nonexistent/sumo: no executable"},
      {"env PATH=/nonexistent ", "", "--sumo-binary = sumo: not found on PATH"},
      {"", "--control vtype:x", "--control = \"vtype:x\": allowed all, none"},
      {"", "--sumo-share 2", "--sumo-share = 2: allowed 0 .. 1"},
      {"", "--sumocfg " + bad_cfg + " --edge nowhere", "--sumocfg = " + bad_cfg},
      // The highway's output keys the bridge cannot honour (SUMO writes fcd.xml itself).
      {"", "--output-every 2", "output.every = 2: allowed 1 in sumo_bridge"},
      {"", "--gzip", "output.compress = \"gzip\": allowed \"none\" in sumo_bridge"},
      {"", "--set output.dataset=true", "output.dataset = true: allowed false in sumo_bridge"},
      // Insertion is SUMO's own (safe); the simulator's other entrance rules are refused.
      {"", "--insertion gap", "demand.insertion = \"gap\": allowed \"safe\" in sumo_bridge"},
      {"", "--set demand.entry_speed=highest_safe",
       "demand.entry_speed = \"highest_safe\": allowed \"departure\" in sumo_bridge"},
      {"", "--set demand.lateral_choice=safest",
       "demand.lateral_choice = \"safest\": allowed \"uniform\" in sumo_bridge"},
      // Schedules are the highway simulator's.
      {"", "--config " + scripted_cfg,
       "vehicles[0].controller = \"scripted\": allowed \"planner\" or \"constant\""},
      {"", "--config " + appear_cfg, "vehicles[0].appear_s: allowed none in sumo_bridge"},
  };
  int k = 0;
  for (const Case& c : cases) {
    const fs::path out = scratch("sumo_bad" + std::to_string(k));
    const Result r =
        run_program(c.env + bridge, c.args + " --duration 5 --quiet --out " + out.string(),
                    "bad" + std::to_string(k++));
    INFO(c.args << "\n" << r.err);
    CHECK(r.status == 2);
    CHECK(lines(r.err) == 1);
    CHECK(r.err.rfind("sumo_bridge: ", 0) == 0);
    CHECK(r.err.find(c.expect) != std::string::npos);
    CHECK(r.out.empty());
    CHECK(files_below(out).empty());
  }
}

TEST_CASE("no fcd.xml or trajectories.csv with --no-fcd and --no-trajectories, stale ones removed",
          "[sumo]") {
  const fs::path out = scratch("sumo_no_fcd");
  std::ofstream(out / "fcd.xml") << "stale\n";
  std::ofstream(out / "trajectories.csv") << "stale\n";
  const Result r = run_bridge(
      "--flow 3600 --duration 5 --iterations 10 --no-fcd "
      "--no-trajectories --quiet --out " +
          out.string(),
      "no_fcd");
  INFO(r.err);
  REQUIRE(r.status == 0);
  CHECK_FALSE(fs::exists(out / "fcd.xml"));
  CHECK_FALSE(fs::exists(out / "trajectories.csv"));
  CHECK(r.out.find("fcd.xml") == std::string::npos);
  for (const char* kept : {"summary.json", "trips.csv", "tripinfo.xml", "statistics.xml",
                           "collisions.xml", "sumo.log"})
    CHECK(fs::exists(out / kept));
  CHECK(summary_of(out)["config"]["output"]["fcd"] == false);
  for (const auto& f : files_below(out))
    CHECK(f.filename().string().find(".partial") == std::string::npos);
}

TEST_CASE("SUMO killed mid-run: one line, exit 2, no summary.json", "[sumo]") {
  // A wrapper that records SUMO's pid and becomes SUMO.
  const fs::path dir = scratch("sumo_kill");
  const fs::path pid_file = dir / "sumo.pid";
  const fs::path wrapper = dir / "sumo-wrapper";
  std::ofstream(wrapper) << "#!/bin/sh\necho $$ > " << pid_file.string() << "\nexec sumo \"$@\"\n";
  fs::permissions(wrapper, fs::perms::owner_all);
  const fs::path out = dir / "out";
  const fs::path err = dir / "err";
  const std::string cmd = bridge + " --sumo-binary " + wrapper.string() +
                          " --duration 600 --iterations 30 --quiet --out " + out.string() +
                          " </dev/null >/dev/null 2>" + err.string();
  const pid_t child = fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  // Kill SUMO once the run is well under way: its FCD output has grown past 200 kB.
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  const fs::path fcd = out / ".fcd.xml.partial";
  std::error_code ec;
  while (std::chrono::steady_clock::now() < until &&
         !(fs::exists(pid_file) && fs::exists(fcd) && fs::file_size(fcd, ec) > 200000))
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  REQUIRE(fs::exists(pid_file));
  const pid_t sumo = std::stoi(slurp(pid_file));
  REQUIRE(kill(sumo, SIGKILL) == 0);
  int status = 0;
  REQUIRE(waitpid(child, &status, 0) == child);
  const std::string e = slurp(err);
  INFO(e);
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 2);
  CHECK(lines(e) == 1);
  CHECK(e.find("SUMO was killed by signal 9") != std::string::npos);
  CHECK(e.find("mid-run at t = ") != std::string::npos);
  CHECK(files_below(out).empty());
}

TEST_CASE("mixed traffic: lfmcts agents among SUMO's Krauss drivers, each driven by its own",
          "[sumo]") {
  const fs::path out = scratch("sumo_mixed");
  const Result r = run_bridge(
      "--duration 30 --iterations 30 --sumo-share 0.5 --quiet --out " + out.string(), "mixed");
  INFO(r.err);
  REQUIRE(r.status == 0);
  const auto s = summary_of(out);
  const int lfmcts = s["controlled_vehicles"], sumo = s["sumo_vehicles"];
  CHECK(lfmcts > 20);
  CHECK(sumo > 20);
  CHECK(lfmcts + sumo == s["vehicles_entered"].get<int>());
  CHECK(s["mean_speed_controlled_mps"].is_number());
  CHECK(s["mean_speed_sumo_mps"].is_number());
  CHECK(s["collisions"] == s["collisions_from_positions"]);
  CHECK(s["decisions"].get<int>() < s["vehicle_steps"].get<int>());  // SUMO's are not planned
  const std::string trips = slurp(out / "trips.csv");
  CHECK(trips.find(",planner,") != std::string::npos);
  CHECK(trips.find(",sumo,") != std::string::npos);
}

TEST_CASE("the on-ramp in SUMO: ramp vehicles depart on the acceleration lane, merge and exit",
          "[sumo]") {
  const fs::path out = scratch("sumo_ramp");
  const Result r = run_bridge("--config " + scenarios +
                                  "on_ramp.json --duration 40 --iterations 50 --quiet --no-fcd "
                                  "--out " +
                                  out.string(),
                              "ramp");
  INFO(r.err);
  REQUIRE(r.status == 0);
  const auto s = summary_of(out);
  CHECK(s["sumo"]["edges"] == nlohmann::json::array({"highway_0", "highway_1", "highway_2"}));
  CHECK(s["sumo"]["road_width_m"] == 10.2);  // the road's narrowest cross-section
  const auto& ramp = s["entrances"]["ramp"];
  CHECK(ramp["arrivals"] == 14);  // 1200 veh/h: arrivals at 0, 3, ..., 39 s
  CHECK(ramp["vehicles_entered"] == 14);
  CHECK(ramp["merged"].get<int>() >= 10);
  CHECK(ramp["not_merged"] == 0);
  CHECK(ramp["vehicles_exited"].get<int>() >= 5);
  CHECK(s["entrances"]["main"]["vehicles_entered"].get<int>() ==
        s["vehicles_entered"].get<int>() - 14);
  CHECK(s["collisions_from_positions"] == 0);
  CHECK(s["boundary_events"] == 0);
  // Placed across the joins of the chain, SUMO's positions are still our integrator's.
  CHECK(s["prediction"]["checked"].get<int>() > 2000);
  CHECK(s["prediction"]["max_abs_dx_m"].get<double>() < 1e-9);
  CHECK(s["prediction"]["max_abs_dy_m"].get<double>() < 1e-9);
  // Every ramp vehicle is first seen at x = 130 m on the acceleration area, [-3.4, 0] m (its
  // rectangle inside, moved there if SUMO put it partly off the road).
  std::ifstream csv(out / "trajectories.csv");
  std::string line;
  std::getline(csv, line);
  std::map<std::string, std::pair<double, double>> first;
  while (std::getline(csv, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) f.push_back(cell);
    first.emplace(f[1], std::pair{std::stod(f[2]), std::stod(f[3])});
  }
  int at_ramp = 0;
  for (const auto& [id, p] : first) {
    if (std::abs(p.first - 130.0) > 1e-6) continue;
    ++at_ramp;
    CHECK(p.second >= -3.4 + 0.8 - 1e-9);
    CHECK(p.second <= 0.0 - 0.8 + 1e-9);
  }
  CHECK(at_ramp == 14);
}

TEST_CASE("a network whose road is several edges: --edge lists them, the road follows their lanes",
          "[sumo]") {
  // The generated narrowing's files, run as a user's scenario: three edges, the first and last
  // with a lane [6.8, 10.2] beside the core lane [0, 6.8].
  const fs::path gen = scratch("sumo_edges_generated");
  REQUIRE(run_bridge("--config " + scenarios +
                         "narrowing.json --duration 10 --control none --quiet --no-fcd --out " +
                         gen.string(),
                     "edges_gen")
              .status == 0);
  const std::string cfg = (gen / "scenario" / "highway.sumocfg").string();
  const fs::path out = scratch("sumo_edges");
  const Result r =
      run_bridge("--sumocfg " + cfg +
                     " --edge highway_0,highway_1,highway_2 --duration 10 --iterations 20 "
                     "--quiet --no-fcd --out " +
                     out.string(),
                 "edges");
  INFO(r.err);
  REQUIRE(r.status == 0);
  const auto s = summary_of(out);
  CHECK(s["sumo"]["edges"].size() == 3);
  CHECK(s["sumo"]["road_length_m"] == 1500.0);  // the whole chain, run-out included
  CHECK(s["sumo"]["road_width_m"] == 6.8);
  // The road: 10.2 m to the first join at 200 m, narrowed within the 0.5 m before it, 6.8 m to
  // the second join at 400 m, widened within the 0.5 m after it.
  const nlohmann::json expected = nlohmann::json::parse(R"([
      {"x_m": 0, "right_m": 0, "left_m": 10.2}, {"x_m": 199.5, "right_m": 0, "left_m": 10.2},
      {"x_m": 200, "right_m": 0, "left_m": 6.8}, {"x_m": 200.5, "right_m": 0, "left_m": 6.8},
      {"x_m": 399.5, "right_m": 0, "left_m": 6.8}, {"x_m": 400, "right_m": 0, "left_m": 6.8},
      {"x_m": 400.5, "right_m": 0, "left_m": 10.2}, {"x_m": 1500, "right_m": 0, "left_m": 10.2}])");
  REQUIRE(s["sumo"]["road_profile"].size() == expected.size());
  for (std::size_t k = 0; k < expected.size(); ++k)
    for (const char* key : {"x_m", "right_m", "left_m"})
      CHECK(s["sumo"]["road_profile"][k][key].get<double>() ==
            Approx(expected[k][key].get<double>()).margin(1e-9));
  CHECK(s["controlled_vehicles"].get<int>() > 5);
  CHECK(s["prediction"]["max_abs_dx_m"].get<double>() < 1e-9);
  // Edges that are not a chain, a missing one, and no --edge at all: one line, exit 2.
  for (const auto& [edges, message] :
       {std::pair{std::string(" --edge highway_0,highway_2"),
                  std::string("--edge = highway_0,highway_2: highway_2 does not follow "
                              "highway_0 along the road")},
        std::pair{std::string(" --edge highway_0,nope"),
                  std::string("--edge = highway_0,nope: \"nope\" is not an edge of the network")},
        std::pair{std::string(""),
                  std::string("--edge: required, the network has 3 edges (highway_0, "
                              "highway_1, highway_2)")}}) {
    const fs::path bad = scratch("sumo_edges_bad");
    const Result b = run_bridge(
        "--sumocfg " + cfg + edges + " --duration 5 --quiet --out " + bad.string(), "edges_bad");
    CHECK(b.status == 2);
    CHECK(b.err.find(message) != std::string::npos);
    CHECK(lines(b.err) == 1);
    CHECK(files_below(bad).empty());
  }
}
