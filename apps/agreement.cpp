// How reproducible the search's choices are: the agreement ceiling of its labels, and how often
// exploration locks a root action out.
//
//   agreement [--config FILE] [--set KEY=VALUE ...] [--planner NAME] [--iterations N]
//             [--scenes FILE | --random-scenes N] [--scene-count N] [--sample-flow VEH_PER_H]
//             [--repeats R] [--seed S] [--threads T] [--save-scenes FILE] [--json FILE]
//
// Scenes: by default sampled from a highway run of the configuration itself (what self-play
// would record): after a 20 s warm-up, every vehicle's scene at every 20th step until
// --scene-count scenes (default 200) are collected. --random-scenes N draws N scenes instead:
// an ego at x = 250 m with 4 to 16 neighbours within 50 m, speeds and desired speeds in
// [25, 35) m/s, lateral positions uniform on the road, no overlaps. --scenes FILE reads scenes
// saved by --save-scenes, so several search configurations can be compared on the same scenes.
//
// Each scene is searched --repeats times (default 10) with seeds derive_seed(seed, scene, r).
// Reported (means over scenes, and over searches where per search):
//   agreement_ceiling   how often the scene's most common root action recurs: the best top-1
//                       accuracy any predictor of one search's choice can reach on these
//                       labels (an estimate from R repeats; it is biased up by about 1/R for
//                       scenes whose choices are spread evenly);
//   top_visit_fraction  the largest root visit fraction;
//   q_gap               Q of the best root child minus the second best (visited children);
//   locked_in_share     the share of searches in which a root child that is not terminal has
//                       5 visits or fewer at the end.
// Exit status: 0, 2 for bad input (one line naming the flag or key).
#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <cstdio>
#include <exception>
#include <fstream>
#include <iostream>
#include <lfmcts/highway/highway.hpp>
#include <lfmcts/lanefree/domain.hpp>
#include <mutex>
#include <string>
#include <vector>

namespace hw = lfmcts::highway;
namespace lf = lfmcts::lanefree;
using json = nlohmann::ordered_json;

namespace {

struct StoredScene {
  lf::Vehicle ego{};
  std::vector<lf::Vehicle> neighbours{};
};

json vehicle_json(const lf::Vehicle& v) {
  return {{"id", v.id},
          {"x_m", v.px_m},
          {"y_m", v.py_m},
          {"vx_mps", v.vx_mps},
          {"vy_mps", v.vy_mps},
          {"desired_speed_mps", v.desired_speed_mps},
          {"length_m", v.length_m},
          {"width_m", v.width_m}};
}

lf::Vehicle vehicle_from(const json& j, const std::string& where) {
  lf::Vehicle v;
  try {
    v.id = j.at("id").get<std::uint32_t>();
    v.px_m = j.at("x_m").get<double>();
    v.py_m = j.at("y_m").get<double>();
    v.vx_mps = j.at("vx_mps").get<double>();
    v.vy_mps = j.at("vy_mps").get<double>();
    v.desired_speed_mps = j.at("desired_speed_mps").get<double>();
    v.length_m = j.at("length_m").get<double>();
    v.width_m = j.at("width_m").get<double>();
  } catch (const std::exception& e) {
    throw hw::ConfigError(where +
                          ": allowed a vehicle object with id, x_m, y_m, vx_mps, vy_mps, "
                          "desired_speed_mps, length_m, width_m (" +
                          e.what() + ")");
  }
  return v;
}

std::vector<StoredScene> load_scenes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw hw::ConfigError("--scenes = " + path + ": allowed a readable scenes file");
  const json doc = json::parse(in, nullptr, false);
  if (doc.is_discarded() || !doc.is_object() || !doc.contains("scenes") ||
      !doc["scenes"].is_array() || doc["scenes"].empty())
    throw hw::ConfigError("--scenes = " + path +
                          ": allowed a JSON file written by --save-scenes (\"scenes\": [...])");
  std::vector<StoredScene> scenes;
  for (std::size_t i = 0; i < doc["scenes"].size(); ++i) {
    const json& s = doc["scenes"][i];
    const std::string where = path + ": scenes[" + std::to_string(i) + "]";
    if (!s.is_object() || !s.contains("ego") || !s.contains("neighbours") ||
        !s["neighbours"].is_array())
      throw hw::ConfigError(where + ": allowed {\"ego\": {...}, \"neighbours\": [...]}");
    StoredScene scene{vehicle_from(s["ego"], where + ".ego"), {}};
    for (const json& n : s["neighbours"]) scene.neighbours.push_back(vehicle_from(n, where));
    scenes.push_back(std::move(scene));
  }
  return scenes;
}

/// A file written whole under a temporary name next to `path` (hw::AtomicFile).
hw::AtomicFile atomic_file(const std::string& path) {
  const std::filesystem::path p(path);
  return hw::AtomicFile(p.parent_path().empty() ? std::filesystem::path(".") : p.parent_path(),
                        p.filename().string());
}

void save_scenes(const std::string& path, const std::vector<StoredScene>& scenes,
                 const std::string& source) {
  json doc;
  doc["source"] = source;
  doc["scenes"] = json::array();
  for (const StoredScene& s : scenes) {
    json n = json::array();
    for (const lf::Vehicle& v : s.neighbours) n.push_back(vehicle_json(v));
    doc["scenes"].push_back({{"ego", vehicle_json(s.ego)}, {"neighbours", n}});
  }
  hw::AtomicFile file = atomic_file(path);
  file.write(doc.dump(1));
  file.write("\n");
  file.commit();
}

/// Records the scenes of every vehicle at the sampled steps of a run.
class SceneSampler final : public hw::DecisionObserver {
 public:
  SceneSampler(std::size_t workers, std::uint64_t first_step, std::uint64_t every)
      : buffers_(workers), first_step_(first_step), every_(every) {}
  void on_decision(std::size_t worker, std::uint64_t step, const lf::Scene& scene,
                   const hw::AgentDecision&) override {
    if (step < first_step_ || (step - first_step_) % every_ != 0) return;
    StoredScene s{scene.ego, {scene.neighbours.begin(), scene.neighbours.end()}};
    buffers_[worker].push_back({step, std::move(s)});
  }
  /// Every recorded scene, ordered by step and ego id (the same on any thread count).
  std::vector<StoredScene> take() {
    std::vector<std::pair<std::uint64_t, StoredScene>> all;
    for (auto& b : buffers_)
      for (auto& e : b) all.push_back(std::move(e));
    std::sort(all.begin(), all.end(), [](const auto& a, const auto& b) {
      return a.first != b.first ? a.first < b.first : a.second.ego.id < b.second.ego.id;
    });
    std::vector<StoredScene> out;
    for (auto& e : all) out.push_back(std::move(e.second));
    return out;
  }

 private:
  std::vector<std::vector<std::pair<std::uint64_t, StoredScene>>> buffers_;
  std::uint64_t first_step_;
  std::uint64_t every_;
};

std::vector<StoredScene> sample_run(hw::HighwayConfig c, std::size_t count) {
  constexpr double warm_up_s = 20.0;
  constexpr std::uint64_t every_steps = 20;
  const auto first_step = static_cast<std::uint64_t>(warm_up_s / c.simulation.time_step_s);
  // Stopped once enough scenes are in; as long as the sanity limits allow (steps, vehicles).
  const double flow = c.simulation.demand.flow_veh_per_h;
  c.simulation.duration_s =
      std::min(1e7, 0.5 * hw::SimulationLimits::max_steps * c.simulation.time_step_s);
  if (flow > 0.0)
    c.simulation.duration_s = std::min(
        c.simulation.duration_s, 0.99 * hw::SimulationLimits::max_vehicles_per_run * 3600.0 / flow);
  hw::Simulator sim(c.simulation, hw::planner_maker(hw::planner_registry(), c.planner));
  SceneSampler sampler(sim.workers(), first_step, every_steps);
  sim.set_decision_observer(&sampler);
  std::vector<StoredScene> scenes;
  while (scenes.size() < count) {
    for (std::uint64_t k = 0; k < every_steps; ++k) sim.step();
    for (StoredScene& s : sampler.take()) scenes.push_back(std::move(s));
    if (sim.done() || (sim.time_s() > 3600.0 && scenes.empty()))
      throw std::runtime_error("too few vehicles to sample in the run (flow too low?)");
  }
  scenes.resize(count);
  return scenes;
}

std::vector<StoredScene> random_scenes(std::size_t count, std::uint64_t seed,
                                       const lf::Road& road) {
  std::vector<StoredScene> scenes;
  for (std::size_t i = 0; i < count; ++i) {
    lfmcts::DefaultRng rng(lfmcts::derive_seed(seed, 0x5ce7e5ull, i));
    StoredScene s;
    s.ego.id = 0;
    s.ego.px_m = 250.0;
    s.ego.py_m = lfmcts::uniform_real(rng, 0.8, road.width_m - 0.8);
    s.ego.vx_mps = lfmcts::uniform_real(rng, 25.0, 35.0);
    s.ego.desired_speed_mps = lfmcts::uniform_real(rng, 25.0, 35.0);
    const std::size_t n = 4 + lfmcts::uniform_index(rng, 13);  // 4 .. 16
    std::uint32_t id = 1;
    for (int attempts = 0; s.neighbours.size() < n && attempts < 10000; ++attempts) {
      lf::Vehicle v;
      v.id = id;
      v.px_m = 250.0 + lfmcts::uniform_real(rng, -50.0, 50.0);
      v.py_m = lfmcts::uniform_real(rng, 0.8, road.width_m - 0.8);
      v.vx_mps = lfmcts::uniform_real(rng, 25.0, 35.0);
      v.desired_speed_mps = lfmcts::uniform_real(rng, 25.0, 35.0);
      bool free = !lf::vehicles_overlap(v, s.ego);
      for (const lf::Vehicle& o : s.neighbours) free = free && !lf::vehicles_overlap(v, o);
      if (!free) continue;
      s.neighbours.push_back(v);
      ++id;
    }
    scenes.push_back(std::move(s));
  }
  return scenes;
}

struct SceneStats {
  double modal_share = 0.0;
  double top_visit_fraction = 0.0;
  double q_gap = 0.0;
  double locked_in = 0.0;
  std::uint32_t modal_action = 0;
};

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Agreement ceiling and exploration lock-in of the lane-free search"};
  app.option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  std::string config_path, planner, scenes_path, save_path, json_path;
  std::vector<std::string> overrides;
  std::uint64_t iterations = 0, seed = 1;
  std::size_t random_count = 0, scene_count = 200, repeats = 10, threads = 1;
  double sample_flow = 0.0;
  app.add_option("--config", config_path, "highway configuration file (planner, reward, demand)");
  app.add_option("--set", overrides, "KEY=VALUE: set any configuration key (repeatable)")
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  auto* planner_opt = app.add_option("--planner", planner, "planner kind (a searching one)");
  auto* iterations_opt = app.add_option("--iterations", iterations, "search iterations")
                             ->check(CLI::Range(std::uint64_t{1}, std::uint64_t{100000000}));
  auto* scenes_opt = app.add_option("--scenes", scenes_path, "scenes file (from --save-scenes)");
  auto* random_opt = app.add_option("--random-scenes", random_count, "draw N random scenes")
                         ->check(CLI::Range(std::size_t{1}, std::size_t{1000000}));
  app.add_option("--scene-count", scene_count, "scenes sampled from a run (200)")
      ->check(CLI::Range(std::size_t{1}, std::size_t{1000000}));
  auto* flow_opt = app.add_option("--sample-flow", sample_flow,
                                  "demand flow of the sampled run (default: the config's)")
                       ->check(CLI::Range(0.0, 1.0e5));
  app.add_option("--repeats", repeats, "searches per scene (10)")
      ->check(CLI::Range(std::size_t{2}, std::size_t{100000}));
  app.add_option("--seed", seed, "seed of the scenes and the searches (1)");
  app.add_option("--threads", threads, "threads (results do not depend on it)")
      ->check(CLI::Range(std::size_t{1}, std::size_t{1024}));
  app.add_option("--save-scenes", save_path, "write the scenes used here");
  app.add_option("--json", json_path, "write the results as JSON here");
  random_opt->excludes(scenes_opt);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);
    std::fprintf(stderr, "agreement: %s\n", e.what());
    return 2;
  }

  hw::HighwayConfig config;
  std::vector<StoredScene> scenes;
  std::string source;
  try {
    json document = json::object();
    if (!config_path.empty()) document = hw::load_config_json(config_path);
    for (const std::string& o : overrides) hw::apply_override(document, o);
    config = hw::parse_config(document);
    const hw::PlannerRegistry& registry = hw::planner_registry();
    if (*planner_opt) {
      registry.at(planner, "--planner");
      config.planner.kind = planner;
    }
    if (config.planner.kind == "nn")
      throw hw::ConfigError(
          "--planner = \"nn\": allowed a planner that searches (mcts, "
          "mcts-nudging, nn-mcts)");
    if (*iterations_opt) config.planner.config.search.iterations = iterations;
    if (*flow_opt) config.simulation.demand.flow_veh_per_h = sample_flow;
    config.simulation.threads = threads;
    config.simulation.seed = seed;
    hw::resolve(config, registry);
    (void)registry.at(config.planner.kind).make(config.planner);  // a bad model is bad input
    if (*scenes_opt) {
      scenes = load_scenes(scenes_path);
      source = "file " + scenes_path;
    } else if (*random_opt) {
      scenes = random_scenes(random_count, seed, config.simulation.road);
      source = "random, seed " + std::to_string(seed);
    } else {
      if (config.simulation.demand.flow_veh_per_h <= 0.0)
        throw hw::ConfigError(
            "demand.flow_veh_per_h = 0: allowed a positive flow to sample "
            "scenes from (or --scenes / --random-scenes)");
      scenes = sample_run(config, scene_count);
      source = "run of " + config.planner.kind + " at " +
               std::to_string(static_cast<int>(config.simulation.demand.flow_veh_per_h)) +
               " veh/h, seed " + std::to_string(seed);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "agreement: %s\n", e.what());
    return 2;
  }

  try {
    if (!save_path.empty()) save_scenes(save_path, scenes, source);
    const hw::PlannerEntry& entry = hw::planner_registry().at(config.planner.kind);
    hw::ThreadPool pool(threads);
    std::vector<std::unique_ptr<hw::AgentPlanner>> planners;
    std::vector<lf::LaneFreeDomain> domains;
    for (std::size_t w = 0; w < pool.size(); ++w) {
      planners.push_back(entry.make(config.planner));
      domains.emplace_back(config.planner.config.mdp);
    }
    std::vector<SceneStats> stats(scenes.size());
    std::vector<std::vector<double>> gaps(scenes.size());
    pool.parallel_for(scenes.size(), [&](std::size_t worker, std::size_t i) {
      const StoredScene& s = scenes[i];
      const lf::Scene scene{s.ego, std::span<const lf::Vehicle>(s.neighbours),
                            config.simulation.road};
      // Which root children are terminal (collision or road exit after one step).
      lf::LaneFreeDomain& domain = domains[worker];
      const lf::NodeState root = domain.reset(scene);
      std::array<bool, lf::action_count> terminal{};
      for (std::size_t a = 0; a < lf::action_count; ++a)
        terminal[a] = domain.is_terminal(domain.step(root, static_cast<lfmcts::Action>(a)));
      std::array<std::uint32_t, lf::action_count> chosen{};
      SceneStats& st = stats[i];
      for (std::size_t r = 0; r < repeats; ++r) {
        lfmcts::DefaultRng rng(lfmcts::derive_seed(seed, 0xa9eeull, i, r));
        const hw::AgentDecision d = planners[worker]->decide(scene, rng);
        const lfmcts::SearchResult& res = *d.search;
        ++chosen[res.action];
        double best = -1e300, second = -1e300;
        std::uint64_t total = 0, top = 0;
        bool locked = false;
        for (const lfmcts::ChildStatistics& c : res.children) {
          total += c.visits;
          top = std::max<std::uint64_t>(top, c.visits);
          if (!terminal[c.action] && c.visits <= 5) locked = true;
          if (c.visits == 0) continue;
          if (c.q > best) {
            second = best;
            best = c.q;
          } else if (c.q > second) {
            second = c.q;
          }
        }
        st.top_visit_fraction += total ? static_cast<double>(top) / static_cast<double>(total) : 0;
        const double gap = second > -1e300 ? best - second : 0.0;
        st.q_gap += gap;
        gaps[i].push_back(gap);
        st.locked_in += locked ? 1.0 : 0.0;
      }
      const auto modal = std::max_element(chosen.begin(), chosen.end());
      st.modal_action = static_cast<std::uint32_t>(modal - chosen.begin());
      st.modal_share = static_cast<double>(*modal) / static_cast<double>(repeats);
      st.top_visit_fraction /= static_cast<double>(repeats);
      st.q_gap /= static_cast<double>(repeats);
      st.locked_in /= static_cast<double>(repeats);
    });
    double ceiling = 0, top = 0, gap = 0, locked = 0, locked_scenes = 0;
    std::vector<double> all_gaps;
    for (std::size_t i = 0; i < scenes.size(); ++i) {
      ceiling += stats[i].modal_share;
      top += stats[i].top_visit_fraction;
      gap += stats[i].q_gap;
      locked += stats[i].locked_in;
      locked_scenes += stats[i].locked_in > 0.0 ? 1.0 : 0.0;
      all_gaps.insert(all_gaps.end(), gaps[i].begin(), gaps[i].end());
    }
    const double n = static_cast<double>(scenes.size());
    json out;
    out["planner"] = config.planner.kind;
    out["iterations"] = config.planner.config.search.iterations;
    out["scenes"] = scenes.size();
    out["scene_source"] = source;
    out["repeats"] = repeats;
    out["agreement_ceiling"] = ceiling / n;
    out["top_visit_fraction"] = top / n;
    out["q_gap_mean"] = gap / n;
    out["q_gap_median"] = median(all_gaps);
    out["locked_in_share"] = locked / n;
    out["scenes_with_lock_in"] = locked_scenes / n;
    out["config"] = hw::to_json(config)["planner"];
    out["reward"] = hw::to_json(config)["reward"];
    std::printf(
        "agreement: %s, %llu iterations, %zu scenes (%s) x %zu searches\n"
        "  agreement ceiling   %.3f (share of searches choosing the scene's most common action)\n"
        "  top visit fraction  %.3f\n"
        "  Q gap best-second   mean %.4f, median %.4f\n"
        "  locked in           %.3f of searches (%.3f of scenes) have a non-terminal root child "
        "with <= 5 visits\n",
        config.planner.kind.c_str(),
        static_cast<unsigned long long>(config.planner.config.search.iterations), scenes.size(),
        source.c_str(), repeats, ceiling / n, top / n, gap / n, median(all_gaps), locked / n,
        locked_scenes / n);
    if (!json_path.empty()) {
      hw::AtomicFile file = atomic_file(json_path);
      file.write(out.dump(2));
      file.write("\n");
      file.commit();
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "agreement: failed: %s\n", e.what());
    return 1;
  }
  return 0;
}
