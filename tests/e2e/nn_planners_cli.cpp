// End-to-end tests of the network planners (nn-mcts, nn) and of self-play recording, through
// the highway binary and the shipped model.
#include <catch2/catch.hpp>
#include <lfmcts/nn/dataset.hpp>

#include "e2e_support.hpp"

namespace {
const std::string shipped_model = std::string(LFMCTS_SOURCE_DIR) + "/models/default.json";
const std::string short_run = "--flow 9400 --duration 8 --iterations 60 --quiet --seed 5";
}  // namespace

TEST_CASE("nn and nn-mcts run end to end with the shipped model", "[e2e][nn]") {
  REQUIRE(fs::exists(shipped_model));
  for (const std::string planner : {"nn", "nn-mcts"}) {
    const fs::path out = scratch("nn_" + planner);
    const Result r =
        run("--planner " + planner + " " + short_run + " --out " + out.string(), "nn_" + planner);
    INFO(r.err);
    REQUIRE(r.status == 0);
    const auto s = summary_of(out);
    CHECK(s["planner"] == planner);
    CHECK(s["decisions"].get<long>() > 0);
    CHECK(s["config"]["planner"]["model"] == shipped_model);
    CHECK(s["config"]["planner"]["nudging"] == true);
  }
}

TEST_CASE("nn-mcts gives the same run with every prior form and on 1 or 2 threads", "[e2e][nn]") {
  std::string reference;
  for (const std::string form : {"memoized", "batched", "precomputed"}) {
    for (const std::string threads : {"1", "2"}) {
      const fs::path out = scratch("form_" + form + threads);
      const Result r = run("--planner nn-mcts --prior-form " + form + " --threads " + threads +
                               " " + short_run + " --out " + out.string(),
                           "form_" + form + threads);
      INFO(form << " on " << threads << " threads: " << r.err);
      REQUIRE(r.status == 0);
      CHECK(summary_of(out)["config"]["planner"]["prior_form"] == form);
      // Trajectories, not just the metrics: every vehicle's every step.
      const std::string trajectories = slurp(out / "trajectories.csv");
      REQUIRE(!trajectories.empty());
      if (reference.empty()) reference = trajectories;
      CHECK(trajectories == reference);
    }
  }
}

TEST_CASE("recording writes a dataset of every searched decision, the same on 1 or 2 threads",
          "[e2e][nn]") {
  std::string reference;
  for (const std::string threads : {"1", "2"}) {
    const fs::path dir = scratch("record" + threads);
    const fs::path data = dir / "selfplay.csv";
    const Result r = run("--planner mcts-nudging --threads " + threads + " " + short_run +
                             " --out " + dir.string() + " --record " + data.string(),
                         "record" + threads);
    INFO(r.err);
    REQUIRE(r.status == 0);
    const auto set = lfmcts::nn::read_dataset(data, {.feature_count = 62, .action_count = 15});
    CHECK(set.size() == summary_of(dir)["decisions"].get<long>());
    CHECK(r.out.find(data.string()) != std::string::npos);
    const std::string text = slurp(data);
    CHECK(text.rfind("# lfmcts-dataset v1 features=62 actions=15", 0) == 0);
    if (reference.empty()) reference = text;
    CHECK(text == reference);
  }
}

TEST_CASE("bad network inputs are rejected with exit status 2 and no output", "[e2e][nn]") {
  struct Case {
    std::string args, expect;
  };
  const fs::path truncated = scratch("bad_model") / "truncated.json";
  {
    const std::string full = slurp(shipped_model);
    std::ofstream(truncated) << full.substr(0, full.size() / 2);
  }
  const std::vector<Case> cases{
      {"--planner nn-mcts --prior-form eager", "--prior-form"},
      {"--planner nn --model /nonexistent/model.json", "/nonexistent/model.json"},
      {"--planner nn-mcts --model " + truncated.string(), "truncated.json"},
  };
  int k = 0;
  for (const Case& c : cases) {
    const fs::path out = scratch("bad_nn_" + std::to_string(k));
    const Result r =
        run(c.args + " " + short_run + " --out " + out.string(), "bad_nn_" + std::to_string(k++));
    INFO(c.args << " -> " << r.err);
    CHECK(r.status == 2);
    CHECK(r.err.find(c.expect) != std::string::npos);
    CHECK(!fs::exists(out / "summary.json"));
  }
}
