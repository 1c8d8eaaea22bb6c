// End-to-end tests of the network planners (nn-mcts, nn) and of self-play recording, through
// the highway binary and the shipped model.
#include <catch2/catch.hpp>
#include <lfmcts/nn/dataset.hpp>

#include <algorithm>

#include "e2e_support.hpp"

namespace {
const std::string shipped_model = std::string(LFMCTS_SOURCE_DIR) + "/models/default.json";
// The first shipped model: version 1, no value head.
const std::string first_model = std::string(LFMCTS_SOURCE_DIR) + "/models/v1-hard-labels.json";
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
  // nn-mcts's defaults: relative first-play urgency; the shipped model has a value head, so
  // its leaves can be evaluated by the network.
  const fs::path out = scratch("nn_mcts_mixed");
  const Result r = run("--planner nn-mcts --set planner.leaf_evaluation=mixed " + short_run +
                           " --out " + out.string(),
                       "nn_mcts_mixed");
  INFO(r.err);
  REQUIRE(r.status == 0);
  const auto s = summary_of(out);
  CHECK(s["config"]["planner"]["leaf_evaluation"] == "mixed");
  CHECK(s["config"]["planner"]["fpu_mode"] == "relative");
  CHECK(s["config"]["planner"]["fpu_reduction"] == 0.1);
  CHECK(s["decisions"].get<long>() > 0);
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
    CHECK(text.rfind("# lfmcts-dataset v2 features=62 actions=15\n# config {", 0) == 0);
    // Version 2: root Q and value per record, and the run's configuration in the header.
    REQUIRE(set.has_values());
    const auto header = nlohmann::json::parse(set.config_json);
    CHECK(header["planner"]["kind"] == "mcts-nudging");
    CHECK(header["planner"]["iterations"] == 60);
    // The root value is a visit-weighted mean of the children's Q: between their extremes.
    for (Eigen::Index j = 0; j < set.size(); ++j) {
      float lo = 1e9f, hi = -1e9f;
      for (Eigen::Index a = 0; a < 15; ++a)
        if (set.visits(a, j) > 0) {
          lo = std::min(lo, set.q(a, j));
          hi = std::max(hi, set.q(a, j));
        }
      CHECK(set.values(j) >= lo - 1e-4f);
      CHECK(set.values(j) <= hi + 1e-4f);
    }
    if (threads == "2") {
      // Same records whatever the thread count; the header differs in simulation.threads.
      CHECK(text.substr(text.find("\nf0,")) == reference.substr(reference.find("\nf0,")));
    }
    if (reference.empty()) reference = text;
  }
}

TEST_CASE("output.dataset writes dataset.csv into the output folder, and needs one", "[e2e][nn]") {
  const fs::path dir = scratch("output_dataset");
  Result r = run(
      "--planner mcts-nudging " + short_run + " --set output.dataset=true --out " + dir.string(),
      "output_dataset");
  INFO(r.err);
  REQUIRE(r.status == 0);
  const auto set =
      lfmcts::nn::read_dataset(dir / "dataset.csv", {.feature_count = 62, .action_count = 15});
  CHECK(set.size() == summary_of(dir)["decisions"].get<long>());
  CHECK(set.has_values());
  r = run("--planner mcts-nudging " + short_run + " --set output.dataset=true", "no_out");
  CHECK(r.status == 2);
  CHECK(r.err.find("output.dataset = true needs --out DIR") != std::string::npos);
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
      {"--planner nn-mcts --model " + first_model + " --set planner.leaf_evaluation=network",
       "needs a network with a value head"},
      {"--planner mcts --set planner.leaf_evaluation=mixed", "planner.leaf_evaluation"},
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

TEST_CASE("the boundary inputs end to end: record, train a version 3 model, plan with it",
          "[e2e][nn]") {
  const std::string narrowing = scenarios + "narrowing.json";
  const fs::path dir = scratch("boundaries");
  const std::string brief = " --duration 6 --iterations 30 --quiet --seed 4";
  // Self-play that records the 68 inputs.
  Result r = run("--config " + narrowing + " --planner mcts-nudging" + brief +
                     " --set output.features=boundaries --record " + (dir / "data.csv").string(),
                 "boundaries_record");
  INFO(r.err);
  REQUIRE(r.status == 0);
  const auto data =
      lfmcts::nn::read_dataset(dir / "data.csv", {.feature_count = 68, .action_count = 15});
  REQUIRE(data.size() > 10);
  // Before the narrowing (x < 200 m) every record's distance to the left boundary at the ego
  // (feature 63) is 10.2 m minus the ego's y (feature 0); 50 m ahead it is never more.
  for (Eigen::Index j = 0; j < data.size(); ++j) {
    CHECK(data.features(63, j) == Approx(10.2f - data.features(0, j)).margin(1e-4));
    CHECK(data.features(67, j) <= data.features(63, j) + 1e-4f);
  }
  // nn_train makes a version 3 model that names its inputs.
  const fs::path model = dir / "model.json";
  r = run_program(nn_train_binary,
                  "--data " + (dir / "data.csv").string() + " --out " + model.string() +
                      " --epochs 1 --hidden 16 --seed 1 --quiet",
                  "boundaries_train");
  INFO(r.err);
  REQUIRE(r.status == 0);
  const auto doc = nlohmann::json::parse(slurp(model));
  CHECK(doc["version"] == 3);
  CHECK(doc["input_features"] == "boundaries");
  CHECK(doc["layer_sizes"][0] == 68);
  // Both network planners run with it, and a run that records takes the model's inputs.
  for (const std::string planner : {"nn", "nn-mcts"}) {
    const fs::path out = dir / planner;
    r = run("--config " + narrowing + " --planner " + planner + " --model " + model.string() +
                brief + " --out " + out.string() + " --record " + (out / "rec.csv").string(),
            "boundaries_" + planner);
    INFO(r.err);
    REQUIRE(r.status == 0);
    CHECK(summary_of(out)["planner"] == planner);
    CHECK(slurp(out / "rec.csv").rfind("# lfmcts-dataset v2 features=68 actions=15\n", 0) == 0);
  }
  // Files of the two sets do not mix, and other sets are refused.
  const fs::path paper = dir / "paper.csv";
  REQUIRE(
      run("--planner mcts-nudging" + brief + " --record " + paper.string(), "paper_rec").status ==
      0);
  r = run_program(nn_train_binary,
                  "--data " + (dir / "data.csv").string() + " --data " + paper.string() +
                      " --out " + (dir / "mixed.json").string() + " --epochs 1 --quiet",
                  "boundaries_mixed");
  CHECK(r.status == 2);
  CHECK(r.err.find("every file needs the first file's features") != std::string::npos);
  CHECK_FALSE(fs::exists(dir / "mixed.json"));
  r = run("--planner mcts-nudging" + brief + " --set output.features=lanes", "bad_features");
  CHECK(r.status == 2);
  CHECK(r.err.find("output.features") != std::string::npos);
  CHECK(r.err.find("\"model\", \"paper\", \"boundaries\"") != std::string::npos);
}
