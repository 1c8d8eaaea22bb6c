// End-to-end tests of the highway binary: short runs, its files, and every kind of bad input.
#include <sys/wait.h>

#include <unistd.h>

#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include "e2e_support.hpp"

TEST_CASE("a short run writes summary.json, trips.csv, trajectories.csv and fcd.xml", "[e2e]") {
  const fs::path out = scratch("short");
  const Result r =
      run("--flow 9400 --duration 4 --iterations 30 --threads 2 --quiet --out " + out.string(),
          "short");
  INFO(r.err);
  REQUIRE(r.status == 0);
  CHECK(r.err.empty());  // --quiet, and stderr is not a terminal anyway
  CHECK(r.out.find("collisions") != std::string::npos);
  CHECK(r.out.find((out / "summary.json").string()) != std::string::npos);
  const auto s = summary_of(out);
  for (const char* key :
       {"collisions", "boundary_events", "mean_speed_mps", "mean_delay_s", "vehicles_entered",
        "vehicles_exited", "insertion_backlog", "decisions", "mean_decision_us", "p99_decision_us",
        "wall_time_s", "realtime_factor", "config", "version"})
    CHECK(s.contains(key));
  CHECK(s["vehicles_entered"].get<int>() == 10);  // arrivals at 0, 0.383, ... <= 3.75 s
  CHECK(s["config"]["planner"]["iterations"] == 30);
  CHECK(s["config"]["simulation"]["duration_s"] == 4.0);
  CHECK(s["decisions"].get<int>() > 0);
  CHECK(
      slurp(out / "trajectories.csv").rfind("time_s,id,x_m,y_m,vx_mps,vy_mps,ax_mps2,ay_mps2", 0) ==
      0);
  CHECK(slurp(out / "trips.csv").rfind("id,", 0) == 0);
  CHECK(slurp(out / "fcd.xml").find("</fcd-export>") != std::string::npos);
}

TEST_CASE("same seed on 1 and 2 threads: identical metrics and trajectories", "[e2e]") {
  const fs::path one = scratch("threads1");
  const fs::path two = scratch("threads2");
  const std::string common = "--flow 12000 --duration 6 --iterations 40 --seed 7 --quiet ";
  REQUIRE(run(common + "--threads 1 --out " + one.string(), "t1").status == 0);
  REQUIRE(run(common + "--threads 2 --out " + two.string(), "t2").status == 0);
  const auto a = summary_of(one);
  const auto b = summary_of(two);
  for (const char* key : {"collisions", "boundary_events", "mean_speed_mps", "mean_delay_s",
                          "vehicles_entered", "vehicles_exited", "insertion_backlog",
                          "max_insertion_backlog", "decisions", "vehicle_steps", "trees"})
    CHECK(a[key] == b[key]);
  CHECK(a["trees"]["decisions"] == a["decisions"]);  // every MCTS decision searched
  CHECK(slurp(one / "trajectories.csv") == slurp(two / "trajectories.csv"));
  CHECK(slurp(one / "trips.csv") == slurp(two / "trips.csv"));
  CHECK(slurp(one / "fcd.xml") == slurp(two / "fcd.xml"));
}

TEST_CASE("print-config shows the effective configuration, flags override the file", "[e2e]") {
  const fs::path cfg = write_config("print", R"({"demand": {"flow_veh_per_h": 5400},
                                                 "planner": {"iterations": 10}})");
  const Result r =
      run("--config " + cfg.string() + " --iterations 77 --planner mcts --print-config", "print");
  REQUIRE(r.status == 0);
  const auto j = nlohmann::json::parse(r.out);
  CHECK(j["demand"]["flow_veh_per_h"] == 5400.0);
  CHECK(j["planner"]["iterations"] == 77);
  CHECK(j["planner"]["kind"] == "mcts");
  CHECK(j["planner"]["nudging"] == false);
  // The printed configuration is itself a valid configuration file.
  const fs::path again = write_config("print_again", r.out);
  const Result r2 = run("--config " + again.string() + " --print-config", "print2");
  REQUIRE(r2.status == 0);
  CHECK(nlohmann::json::parse(r2.out) == j);
}

TEST_CASE("scripted scenarios run, nudging avoids the fast vehicle behind", "[e2e]") {
  const fs::path out = scratch("fast_behind");
  const Result r = run(
      "--config " + scenarios + "fast_vehicle_behind.json --quiet --out " + out.string(), "fast");
  REQUIRE(r.status == 0);
  CHECK(summary_of(out)["collisions"] == 0);
  const fs::path slow = scratch("slow_ahead");
  REQUIRE(run("--config " + scenarios + "slow_vehicle_ahead.json --quiet --out " + slow.string(),
              "slow")
              .status == 0);
  CHECK(summary_of(slow)["collisions"] == 0);
  const fs::path paper = scratch("paper");
  REQUIRE(run("--config " + scenarios +
                  "paper_trajectories.json --duration 2 --iterations 50 --quiet --out " +
                  paper.string(),
              "paper")
              .status == 0);
  const std::string traj = slurp(paper / "trajectories.csv");
  for (const char* row : {"\n0.00,40,", "\n0.00,42,", "\n0.00,43,"})
    CHECK(traj.find(row) != std::string::npos);
}

TEST_CASE("bad input: exit 2, one line naming the key or flag, no summary.json", "[e2e]") {
  struct Case {
    const char* name;
    std::string config;  // file content, or empty for none
    std::string flags;
    std::string expected;  // in the message
  };
  const std::string vehicle = R"({"id": 1, "x_m": 60, "y_m": 5, "vx_mps": 25})";
  const Case cases[] = {
      {"malformed", "{\n  \"road\": {\"length_m\": 500,\n}", "", "line 3, column 1"},
      {"unknown_key", R"({"planner": {"iteration": 5}})", "", "unknown key planner.iteration"},
      {"unknown_section", R"({"sim": {}})", "", "unknown key sim"},
      {"wrong_type", R"({"simulation": {"seed": "one"}})", "", "simulation.seed = \"one\""},
      {"negative", R"({"demand": {"flow_veh_per_h": -5}})", "", "demand.flow_veh_per_h = -5"},
      {"zero_step", R"({"simulation": {"time_step_s": 0}})", "", "simulation.time_step_s = 0"},
      {"zero_length", R"({"road": {"length_m": 0}})", "", "road.length_m = 0"},
      {"outside", R"({"vehicles": [{"id": 1, "x_m": 60, "y_m": 9.9, "vx_mps": 25}]})", "",
       "vehicles[0].y_m = 9.9"},
      {"overlap",
       R"({"vehicles": [)" + vehicle + R"(, {"id": 2, "x_m": 61, "y_m": 5, "vx_mps": 25}]})", "",
       "overlaps vehicles[0]"},
      {"narrow_road", R"({"road": {"width_m": 1.2}})", "", "road.width_m = 1.2"},
      {"crossing_profile",
       R"({"road": {"profile": [{"x_m": 0, "right_m": 0, "left_m": 10.2},
                                {"x_m": 300, "right_m": 5, "left_m": 4}]}})",
       "", "road.profile[1].left_m = 4: allowed more than right_m = 5 m"},
      {"narrow_profile",
       R"({"road": {"profile": [{"x_m": 0, "right_m": 0, "left_m": 10.2},
                                {"x_m": 300, "right_m": 0, "left_m": 1.4}]}})",
       "", "road.profile = (narrowest 1.4 m)"},
      {"ramp_outside",
       R"({"entrances": [{"name": "ramp", "x_m": 130, "y_range_m": [-3.4, 0],
                          "demand": {"flow_veh_per_h": 600}}]})",
       "", "entrances[0].y_range_m = [-3.4, 0]: allowed a range within the road"},
      {"planner_key", R"({"planner": {"kind": "greedy"}})", "",
       "planner.kind = \"greedy\": allowed mcts, mcts-nudging"},
      {"planner_flag", "", "--planner greedy",
       "--planner = \"greedy\": allowed mcts, mcts-nudging"},
      {"threads_flag", "", "--threads 0", "--threads"},
      {"threads_key", R"({"simulation": {"threads": 0}})", "", "simulation.threads = 0"},
      {"iterations_flag", "", "--iterations -4", "--iterations"},
      {"duration_flag", "", "--duration 0", "--duration"},
      {"no_file", "", "--config /nonexistent/cfg.json", "--config = /nonexistent/cfg.json"},
      {"unknown_flag", "", "--speed 3", "--speed"},
      {"metrics_gap", R"({"metrics": {"collision_gap_m": -1}})", "",
       "metrics.collision_gap_m = -1: allowed 0 .. 100 m"},
      {"metrics_ttc", R"({"metrics": {"ttc_threshold_s": 0}})", "",
       "metrics.ttc_threshold_s = 0: allowed a number in (0, 60] s"},
      {"metrics_safety", R"({"metrics": {"safety": 1}})", "", "metrics.safety = 1"},
      {"metrics_key", R"({"metrics": {"gap_m": 2}})", "", "unknown key metrics.gap_m"},
      {"entrance_zone", R"({"metrics": {"entrance_zone_m": -5}})", "",
       "metrics.entrance_zone_m = -5: allowed 0 .. 1000000 m"},
      {"entrance_zone_flag", "", "--entrance-zone -1", "metrics.entrance_zone_m = -1"},
      {"insertion", R"({"demand": {"insertion": "free"}})", "",
       "demand.insertion = \"free\": allowed one of \"safe\", \"gap\""},
      {"insertion_flag", "", "--insertion sumo",
       "demand.insertion = \"sumo\": allowed one of \"safe\", \"gap\""},
      {"reaction_time", R"({"demand": {"reaction_time_s": -0.5}})", "",
       "demand.reaction_time_s = -0.5: allowed 0 .. 10 s"},
      {"reaction_time_flag", "", "--reaction-time 11", "demand.reaction_time_s = 11"},
      {"entry_speed", R"({"demand": {"entry_speed": "fast"}})", "",
       "demand.entry_speed = \"fast\": allowed one of \"departure\", \"highest_safe\""},
      {"lateral_choice", R"({"demand": {"lateral_choice": "left"}})", "",
       "demand.lateral_choice = \"left\": allowed one of \"uniform\", \"safest\""},
      {"on_collision", R"({"simulation": {"on_collision": "explode"}})", "",
       "simulation.on_collision = \"explode\": allowed one of \"continue\", \"remove\""},
      {"on_collision_flag", "", "--on-collision stop",
       "simulation.on_collision = \"stop\": allowed one of \"continue\", \"remove\""},
      {"on_full", R"({"simulation": {"on_full": "wait"}})", "",
       "simulation.on_full = \"wait\": allowed one of \"stop\", \"fail\""},
      {"on_full_flag", "", "--on-full continue",
       "simulation.on_full = \"continue\": allowed one of \"stop\", \"fail\""},
      {"accumulation", R"({"reward": {"accumulation": "sum"}})", "",
       "reward.accumulation = \"sum\": allowed one of \"final_state\", \"discounted_path\""},
      {"discount", "", "--discount 1.5", "reward.discount = 1.5"},
      {"lookahead_from", R"({"reward": {"boundary_lookahead_from": "tree"}})", "",
       "reward.boundary_lookahead_from = \"tree\": allowed one of \"state\", \"root\""},
      {"rollout_policy", "", "--rollout-policy greedy",
       "planner.rollout_policy = \"greedy\": allowed one of \"uniform\", \"neutral\""},
      {"normalize_q", "", "--normalize-q yes",
       "planner.normalize_q = \"yes\": allowed true or false"},
      {"set_syntax", "", "--set planner.uct_c", "--set planner.uct_c: allowed KEY=VALUE"},
      {"set_unknown", "", "--set planner.uct=0.3", "unknown key planner.uct"},
  };
  for (const Case& c : cases) {
    INFO(c.name);
    const fs::path out = scratch(std::string("bad_") + c.name);
    std::string args = c.flags + " --duration 1 --out " + (out / "run").string();
    if (std::string(c.name) == "duration_flag") args = c.flags + " --out " + (out / "run").string();
    if (!c.config.empty())
      args = "--config " + write_config(c.name, c.config).string() + " " + args;
    const Result r = run(args, c.name);
    INFO(r.err);
    CHECK(r.status == 2);
    CHECK(r.err.find(c.expected) != std::string::npos);
    CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
    CHECK_FALSE(fs::exists(out / "run" / "summary.json"));
    CHECK(r.out.empty());
  }
}

TEST_CASE("a failed run leaves nothing that looks complete", "[e2e]") {
  const fs::path out = scratch("capacity");
  std::ofstream(out / "summary.json") << "{\"stale\": true}\n";  // from an earlier run
  const fs::path cfg =
      write_config("capacity", R"({"simulation": {"capacity": 4, "on_full": "fail"}})");
  const Result r =
      run("--config " + cfg.string() +
              " --flow 12000 --duration 30 --iterations 10 --quiet --out " + out.string(),
          "capacity");
  CHECK(r.status == 1);
  CHECK(r.err.find("simulation.capacity = 4 exceeded") != std::string::npos);
  CHECK_FALSE(fs::exists(out / "summary.json"));
  CHECK_FALSE(fs::exists(out / "trajectories.csv"));
  CHECK_FALSE(fs::exists(out / "fcd.xml"));
  CHECK_FALSE(fs::exists(out / "trips.csv"));
  for (const auto& e : fs::directory_iterator(out))
    CHECK(e.path().filename().string().front() != '.');  // temporaries removed
}

TEST_CASE("a road that fills ends the run, complete, saying when (on_full = stop)", "[e2e]") {
  const fs::path out = scratch("road_full");
  const fs::path cfg = write_config("road_full", R"({"simulation": {"capacity": 4}})");
  const Result r = run("--config " + cfg.string() +
                           " --flow 12000 --duration 30 --iterations 10 --out " + out.string(),
                       "road_full");
  CHECK(r.status == 0);
  CHECK(r.out.find("road full           at t = ") != std::string::npos);
  const nlohmann::json s = nlohmann::json::parse(std::ifstream(out / "summary.json"));
  CHECK(s.at("complete") == true);
  CHECK(s.at("vehicles_on_road") == 4);
  CHECK(s.at("config").at("simulation").at("on_full") == "stop");
  const double full = s.at("road_full_at_s").get<double>();
  CHECK(full > 0.0);
  CHECK(s.at("simulated_time_s").get<double>() == full + 0.25);
  CHECK(s.at("simulated_time_s").get<double>() < 30.0);
  CHECK(fs::exists(out / "trips.csv"));
}
