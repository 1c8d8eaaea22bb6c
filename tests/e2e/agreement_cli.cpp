// End-to-end tests of the agreement tool (apps/agreement.cpp).
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "e2e_support.hpp"

namespace {
const std::string agreement = LFMCTS_AGREEMENT_BINARY;

nlohmann::json run_json(const std::string& args, const std::string& tag) {
  const fs::path out = scratch("agreement_" + tag) / "result.json";
  const Result r = run_program(agreement, args + " --json " + out.string(), tag);
  INFO(r.err);
  REQUIRE(r.status == 0);
  return nlohmann::json::parse(slurp(out));
}
}  // namespace

TEST_CASE("agreement: neutral rollouts make the search a function of the scene", "[e2e]") {
  // No random number is drawn anywhere, so every repeat picks the same root action.
  const auto j = run_json(
      "--random-scenes 20 --repeats 3 --iterations 200 --set planner.rollout_policy=neutral",
      "neutral");
  CHECK(j["agreement_ceiling"] == 1.0);
  CHECK(j["scenes"] == 20);
  // Random rollouts do not: some scene gets different choices.
  const auto u = run_json("--random-scenes 20 --repeats 3 --iterations 200", "uniform");
  CHECK(u["agreement_ceiling"].get<double>() < 1.0);
  CHECK(u["agreement_ceiling"].get<double>() >= 1.0 / 3.0);
}

TEST_CASE("agreement: normalised Q stops root actions from locking in", "[e2e]") {
  const std::string base = "--random-scenes 60 --repeats 2 --iterations 1000 --threads 2";
  const auto raw = run_json(base, "lock_raw");
  const auto norm = run_json(base + " --set planner.normalize_q=true", "lock_norm");
  // With UCT c = 1 on raw Q, a crash-scale early draw starves an action in many scenes.
  CHECK(raw["scenes_with_lock_in"].get<double>() > 0.2);
  CHECK(norm["scenes_with_lock_in"].get<double>() < 0.05);
}

TEST_CASE("agreement: saved scenes give the same result, on any thread count", "[e2e]") {
  const fs::path d = scratch("agreement_scenes");
  const std::string scenes = (d / "scenes.json").string();
  const auto a =
      run_json("--random-scenes 10 --repeats 3 --iterations 100 --save-scenes " + scenes, "save");
  const auto b =
      run_json("--scenes " + scenes + " --repeats 3 --iterations 100 --threads 2", "load");
  CHECK(a["agreement_ceiling"] == b["agreement_ceiling"]);
  CHECK(a["q_gap_mean"] == b["q_gap_mean"]);
  CHECK(a["top_visit_fraction"] == b["top_visit_fraction"]);
}

TEST_CASE("agreement: scenes sampled from a run", "[e2e]") {
  const auto j =
      run_json("--sample-flow 9400 --scene-count 12 --repeats 2 --iterations 50", "sampled");
  CHECK(j["scenes"] == 12);
  CHECK(j["scene_source"].get<std::string>().find("run of mcts-nudging at 9400") == 0);
}

TEST_CASE("agreement: bad input exits 2 with one line naming the flag or key", "[e2e]") {
  struct Case {
    const char* name;
    std::string args;
    std::string expected;
  };
  const fs::path bad = scratch("agreement_bad") / "bad.json";
  std::ofstream(bad) << "{\"scenes\": 3}";
  const Case cases[] = {
      {"nn", "--planner nn --random-scenes 2",
       "--planner = \"nn\": allowed a planner that searches"},
      {"repeats", "--random-scenes 2 --repeats 1", "--repeats"},
      {"scenes_file", "--scenes /nonexistent.json", "--scenes = /nonexistent.json"},
      {"scenes_format", "--scenes " + bad.string(), "allowed a JSON file written by --save-scenes"},
      {"key", "--random-scenes 2 --set planner.uct=1", "unknown key planner.uct"},
      {"flow", "--sample-flow 0", "demand.flow_veh_per_h = 0"},
  };
  for (const Case& c : cases) {
    INFO(c.name);
    const Result r = run_program(agreement, c.args, std::string("agreement_") + c.name);
    INFO(r.err);
    CHECK(r.status == 2);
    CHECK(r.err.find(c.expected) != std::string::npos);
    CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
    CHECK(r.out.empty());
  }
}
