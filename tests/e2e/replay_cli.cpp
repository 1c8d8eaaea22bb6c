// End-to-end tests of replays: highway --replay, the replay converter, and its bad inputs.
#include <algorithm>
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "e2e_support.hpp"

namespace {

const std::string replay_binary = LFMCTS_REPLAY_BINARY;

Result replay(const std::string& args, const std::string& tag) {
  return run_program(replay_binary, args, tag);
}

/// The data JSON inside a replay HTML file.
nlohmann::json replay_data(const fs::path& html_file) {
  const std::string html = slurp(html_file);
  const std::string open = "<script type=\"application/json\" id=\"lfmcts-replay-data\">";
  const auto a = html.find(open);
  REQUIRE(a != std::string::npos);
  const auto e = html.find("</script>", a);
  return nlohmann::json::parse(html.substr(a + open.size(), e - a - open.size()));
}

// Vehicle 2 (30 m/s) drives through vehicle 1 (20 m/s): constant vehicles, one collision.
const char* collision_scene = R"({"simulation": {"duration_s": 4}, "demand": {"flow_veh_per_h": 0},
  "vehicles": [
    {"id": 1, "x_m": 100, "y_m": 5.0, "vx_mps": 20, "desired_speed_mps": 20, "controller": "constant"},
    {"id": 2, "x_m": 80, "y_m": 5.5, "vx_mps": 30, "desired_speed_mps": 30, "controller": "constant"}]})";

/// A short run with inflow, its files in a fresh directory.
fs::path short_run(const std::string& name, const std::string& extra = "") {
  const fs::path out = scratch(name);
  const Result r = run(
      "--flow 9400 --duration 3 --iterations 10 --quiet --out " + out.string() + " " + extra, name);
  INFO(r.err);
  REQUIRE(r.status == 0);
  return out;
}

fs::path copy_run(const fs::path& from, const std::string& name) {
  const fs::path to = scratch(name);
  for (const char* f : {"summary.json", "trajectories.csv"})
    fs::copy_file(from / f, to / f, fs::copy_options::overwrite_existing);
  return to;
}

/// Bad input: exit 2, one line naming what is wrong, no output file and no temporary.
void check_bad(const Result& r, const fs::path& out_file, const std::vector<std::string>& names) {
  INFO(r.err);
  CHECK(r.status == 2);
  REQUIRE(!r.err.empty());
  CHECK(r.err.back() == '\n');
  CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
  for (const std::string& n : names) CHECK(r.err.find(n) != std::string::npos);
  CHECK_FALSE(fs::exists(out_file));
  if (fs::is_directory(out_file.parent_path()))
    for (const auto& entry : fs::directory_iterator(out_file.parent_path()))
      CHECK(entry.path().filename().string().find(".partial") == std::string::npos);
}

}  // namespace

TEST_CASE("highway --replay writes the replay, and the converter finds the same events",
          "[e2e][replay]") {
  const fs::path cfg = write_config("replay_collision", collision_scene);
  const fs::path out = scratch("replay_run");
  const fs::path html = out / "replay.html";
  const Result r = run(
      "--config " + cfg.string() + " --quiet --out " + out.string() + " --replay " + html.string(),
      "replay_run");
  INFO(r.err);
  REQUIRE(r.status == 0);
  CHECK(r.out.find("replay              " + html.string()) != std::string::npos);
  const nlohmann::json direct = replay_data(html);
  REQUIRE(direct["runs"].size() == 1);
  const nlohmann::json& run0 = direct["runs"][0];
  CHECK(run0["summary"]["collisions"] == 1);
  CHECK(run0["counts"]["collisions"] == 1);
  CHECK(run0["counts"]["gap_collisions"] == 1);
  CHECK(run0["summary"]["safety"]["gap_collisions"] == 1);
  CHECK(run0["counts"]["frames"] == 16);
  REQUIRE(run0["events"].size() == 2);
  CHECK(run0["events"][1]["kind"] == "collision");
  CHECK(run0["events"][1]["time_s"] == 1.75);
  CHECK(run0["events"][1]["rear_id"] == 2);
  CHECK(run0["events"][1]["front_id"] == 1);

  const fs::path conv = scratch("replay_conv") / "conv.html";
  const Result c = replay(out.string() + " --out " + conv.string(), "replay_conv");
  INFO(c.err);
  REQUIRE(c.status == 0);
  CHECK(c.out.find(conv.string()) != std::string::npos);
  const nlohmann::json converted = replay_data(conv);
  CHECK(converted["runs"][0]["events"] == run0["events"]);
  CHECK(converted["runs"][0]["counts"] == run0["counts"]);
  CHECK(converted["runs"][0]["summary"] == run0["summary"]);
}

TEST_CASE("replay of two runs: mcts and mcts-nudging on one clock", "[e2e][replay]") {
  const std::string scene = scenarios + "fast_vehicle_behind.json";
  const fs::path a = scratch("replay_mcts");
  const fs::path b = scratch("replay_nudging");
  REQUIRE(run("--config " + scene + " --planner mcts --quiet --out " + a.string(), "rm").status ==
          0);
  REQUIRE(run("--config " + scene + " --quiet --out " + b.string(), "rn").status == 0);
  const fs::path cmp = scratch("replay_cmp") / "cmp.html";
  const Result r = replay(a.string() + " " + b.string() + " --out " + cmp.string(), "cmp");
  INFO(r.err);
  REQUIRE(r.status == 0);
  CHECK(r.out.find("2 runs") != std::string::npos);
  const nlohmann::json data = replay_data(cmp);
  REQUIRE(data["runs"].size() == 2);
  CHECK(data["runs"][0]["summary"]["planner"] == "mcts");
  CHECK(data["runs"][1]["summary"]["planner"] == "mcts-nudging");
  // Front-only MCTS does not see the fast vehicle behind and is hit; nudging gives way.
  CHECK(data["runs"][0]["counts"]["collisions"] == data["runs"][0]["summary"]["collisions"]);
  CHECK(data["runs"][0]["counts"]["collisions"].get<int>() >= 1);
  CHECK(data["runs"][1]["counts"]["collisions"] == 0);
}

TEST_CASE("replay-every keeps every K-th step and the steps with events", "[e2e][replay]") {
  const fs::path out = scratch("replay_every");
  const fs::path html = out / "r.html";
  const Result r = run("--flow 12000 --duration 10 --iterations 10 --quiet --replay " +
                           html.string() + " --replay-every 4",
                       "replay_every");
  INFO(r.err);
  REQUIRE(r.status == 0);
  const nlohmann::json run0 = replay_data(html)["runs"][0];
  CHECK(run0["every"] == 4);
  // The replay sees the states at t = 0, 0.25, ..., 9.75 s: those the simulator measures in a
  // 9.75 s run (at t = 0 and after each step's motion). No vehicle exits before 10 s (crossing
  // takes about 17 s), so its counts are that run's.
  CHECK(run0["summary"]["vehicles_exited"] == 0);
  const fs::path shorter = scratch("replay_every_shorter");
  REQUIRE(run("--flow 12000 --duration 9.75 --iterations 10 --quiet --out " + shorter.string(),
              "replay_every_shorter")
              .status == 0);
  const nlohmann::json short_summary = summary_of(shorter);
  CHECK(run0["counts"]["gap_collisions"] == short_summary["safety"]["gap_collisions"]);
  CHECK(run0["counts"]["collisions"] == short_summary["collisions"]);
  CHECK(run0["counts"]["gap_collisions"].get<int>() > 0);
  std::set<std::uint64_t> event_steps;
  for (const auto& e : run0["events"]) event_steps.insert(e["step"].get<std::uint64_t>());
  const auto frames = run0["counts"]["frames"].get<std::size_t>();
  CHECK(frames ==
        10 + event_steps.size() -
            static_cast<std::size_t>(std::count_if(event_steps.begin(), event_steps.end(),
                                                   [](std::uint64_t s) { return s % 4 == 0; })));
}

TEST_CASE("replay: bad inputs exit 2 with one line and write nothing", "[e2e][replay]") {
  const fs::path good = short_run("replay_good");
  const fs::path other = short_run("replay_other", "--seed 99");
  const fs::path out_dir = scratch("replay_bad_out");
  const fs::path out = out_dir / "r.html";
  const std::string to = " --out " + out.string();

  SECTION("missing columns") {
    const fs::path d = copy_run(good, "replay_bad_columns");
    std::ifstream in(good / "trajectories.csv");
    std::ofstream csv(d / "trajectories.csv");
    std::string line;
    while (std::getline(in, line)) {  // drop the 5th column, vx_mps
      std::vector<std::string> f;
      std::stringstream ss(line);
      std::string field;
      while (std::getline(ss, field, ',')) f.push_back(field);
      f.erase(f.begin() + 4);
      for (std::size_t i = 0; i < f.size(); ++i) csv << (i ? "," : "") << f[i];
      csv << '\n';
    }
    csv.close();
    check_bad(replay(d.string() + to, "b1"), out, {"trajectories.csv", "missing column vx_mps"});
  }
  SECTION("an empty CSV") {
    const fs::path d = copy_run(good, "replay_bad_empty");
    std::ofstream(d / "trajectories.csv").close();
    check_bad(replay(d.string() + to, "b2"), out, {"trajectories.csv", "empty"});
  }
  SECTION("a CSV with a header and no rows") {
    const fs::path d = copy_run(good, "replay_bad_header_only");
    std::ofstream(d / "trajectories.csv")
        << "time_s,id,x_m,y_m,vx_mps,vy_mps,ax_mps2,ay_mps2,step,action,desired_speed_mps\n";
    check_bad(replay(d.string() + to, "b3"), out, {"trajectories.csv", "no rows"});
  }
  SECTION("a summary of another run") {
    const fs::path d = copy_run(good, "replay_bad_other");
    fs::copy_file(other / "summary.json", d / "summary.json", fs::copy_options::overwrite_existing);
    check_bad(replay(d.string() + to, "b4"), out, {"summary.json", "the same run"});
  }
  SECTION("a summary that is not JSON") {
    const fs::path d = copy_run(good, "replay_bad_json");
    std::ofstream(d / "summary.json") << "{\"collisions\": 0,";
    check_bad(replay(d.string() + to, "b5"), out, {"summary.json", "malformed JSON"});
  }
  SECTION("a malformed number") {
    const fs::path d = copy_run(good, "replay_bad_number");
    std::string csv = slurp(good / "trajectories.csv");
    const auto second = csv.find('\n', csv.find('\n') + 1) + 1;  // third line
    const auto c1 = csv.find(',', second);
    const auto c2 = csv.find(',', c1 + 1);
    const auto c3 = csv.find(',', c2 + 1);
    csv.replace(c2 + 1, c3 - c2 - 1, "12.x");  // x_m
    std::ofstream(d / "trajectories.csv") << csv;
    check_bad(replay(d.string() + to, "b6"), out, {"line 3", "x_m = \"12.x\""});
  }
  SECTION("no run directory") {
    check_bad(replay((out_dir / "nothing").string() + to, "b7"), out, {"not a directory"});
  }
  SECTION("an output in a missing directory") {
    const fs::path missing = out_dir / "no" / "r.html";
    check_bad(replay(good.string() + " --out " + missing.string(), "b8"), missing, {"--out"});
  }
  SECTION("three runs") {
    check_bad(replay(good.string() + " " + good.string() + " " + good.string() + to, "b9"), out,
              {"3 run directories"});
  }
  SECTION("highway: --replay-every without --replay, --replay into a missing directory") {
    const fs::path run_out = out_dir / "run";
    check_bad(run("--duration 1 --replay-every 2 --out " + run_out.string(), "b10"),
              run_out / "summary.json", {"--replay-every"});
    check_bad(run("--duration 1 --replay " + (out_dir / "no" / "r.html").string() + " --out " +
                      run_out.string(),
                  "b11"),
              run_out / "summary.json", {"--replay"});
    CHECK_FALSE(fs::exists(run_out));
  }
}

TEST_CASE("replay: a run on a road with a profile and a ramp entrance", "[e2e][replay]") {
  // The replay reads road.profile instead of road.width_m and embeds the entrances, which the
  // viewer draws (the road's outline, the ramp's cross-section and its merge_by_m).
  const fs::path out = scratch("replay_ramp");
  const Result r = run("--config " LFMCTS_SOURCE_DIR
                       "/examples/scenarios/on_ramp.json "
                       "--duration 12 --iterations 10 --quiet --out " +
                           out.string(),
                       "replay_ramp");
  INFO(r.err);
  REQUIRE(r.status == 0);
  const Result c = replay(out.string() + " --out " + (out / "replay.html").string(), "ramp_html");
  INFO(c.err);
  REQUIRE(c.status == 0);
  const nlohmann::json data = replay_data(out / "replay.html");
  const nlohmann::json& cfg = data["runs"][0]["summary"]["config"];
  CHECK(cfg["road"]["profile"].size() == 5);
  CHECK_FALSE(cfg["road"].contains("width_m"));
  CHECK(cfg["entrances"][0]["name"] == "ramp");
  CHECK(data["runs"][0]["entrance_x_m"] == nlohmann::json::array({130.0}));  // its events' zone
  CHECK(slurp(out / "replay.html").find("function roadShape") != std::string::npos);
  // A profile that is not an array of points is refused, naming the key.
  const fs::path bad = copy_run(out, "replay_ramp_bad");
  nlohmann::ordered_json s = nlohmann::ordered_json::parse(slurp(bad / "summary.json"));
  s["config"]["road"]["profile"] = 3;
  std::ofstream(bad / "summary.json") << s.dump();
  const Result b = replay(bad.string() + " --out " + (bad / "replay.html").string(), "ramp_bad");
  CHECK(b.status == 2);
  CHECK(b.err.find("config.road.profile = 3: allowed an array of at least two points") !=
        std::string::npos);
}
