// Iterations against time: for each planner and search budget, the decision time (median, p99),
// the iterations per second and the decision quality at that budget, measured as the agreement
// of the root action with a reference search of many more iterations (50000 by default) of the
// same planner, on a fixed set of recorded scenes (bench/data/scenes_9400.csv). The network alone
// (nn) does not search: it gets one row, scored against the mcts-nudging reference.
//
//   bench_iterations_vs_time [--scenes FILE] [--planners LIST] [--iterations LIST]
//                            [--reference N] [--repetitions R] [--model FILE] [--csv FILE]
//   bench_iterations_vs_time --record-scenes FILE [--count N]   (remakes the scene file)
//
// One thread, one planner object per planner and budget reused over the scenes (as a simulator
// worker does), one warm-up decision first. Each (scene, repetition) is one decision with its own
// seed; p99 is the nearest-rank 99th percentile of those decisions. Agreement: the share of
// decisions whose root action equals the reference's. q_loss: the mean, over the decisions, of
// the reference's Q of its own action minus its Q of the action taken (0 when they agree; small
// when the action is as good as the best by the reference's estimate). The reference is itself a
// stochastic search: a second one with another seed gives `reference_self_agreement`, the ceiling
// of exact agreement. iterations_per_s: iterations per decision / median decision time.
// Output: CSV on stdout (or --csv); scripts/plot_iterations_time.py draws it. docs/results.md.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <lfmcts/highway/highway.hpp>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace hw = lfmcts::highway;
namespace lf = lfmcts::lanefree;

namespace {

/// A recorded scene: the ego, the vehicles it saw, the road.
struct StoredScene {
  lf::Vehicle ego;
  std::vector<lf::Vehicle> others;
  lf::Road road;
  lf::Scene view() const { return {ego, others, road}; }
};

constexpr const char* scene_header =
    "scene,role,px_m,py_m,vx_mps,vy_mps,length_m,width_m,desired_speed_mps,id,road_length_m,"
    "road_width_m";

/// Records every 7th vehicle's scene at every 20th step (5 s) after 25 s.
class SceneRecorder final : public hw::DecisionObserver {
 public:
  explicit SceneRecorder(std::size_t count) : count_(count) {}
  void on_decision(std::size_t, std::uint64_t step, const lf::Scene& scene,
                   const hw::AgentDecision&) override {
    if (scenes.size() >= count_ || step < 100 || step % 20 != 0 || scene.ego.id % 7 != 0) return;
    scenes.push_back({scene.ego, {scene.neighbours.begin(), scene.neighbours.end()}, scene.road});
  }
  std::vector<StoredScene> scenes;

 private:
  std::size_t count_;
};

/// The scenes of a 9400 veh/h run of mcts-nudging at 200 iterations, seed 1.
std::vector<StoredScene> record_scenes(std::size_t count) {
  hw::HighwayConfig c;
  c.simulation.demand.flow_veh_per_h = 9400;
  c.simulation.duration_s = 120;
  c.simulation.seed = 1;
  c.planner.kind = "mcts-nudging";
  c.planner.config.search.iterations = 200;
  hw::resolve(c, hw::planner_registry());
  hw::Simulator sim(c.simulation, hw::planner_maker(hw::planner_registry(), c.planner));
  SceneRecorder recorder(count);
  sim.set_decision_observer(&recorder);
  while (!sim.done() && recorder.scenes.size() < count) sim.step();
  if (recorder.scenes.size() < count)
    throw std::runtime_error("--count = " + std::to_string(count) + ": the 120 s run gave only " +
                             std::to_string(recorder.scenes.size()) + " scenes");
  return recorder.scenes;
}

void write_vehicle(std::ostream& out, std::size_t scene, const char* role, const lf::Vehicle& v,
                   const lf::Road& road) {
  out << scene << ',' << role << ',' << v.px_m << ',' << v.py_m << ',' << v.vx_mps << ','
      << v.vy_mps << ',' << v.length_m << ',' << v.width_m << ',' << v.desired_speed_mps << ','
      << v.id << ',' << road.length_m << ',' << road.width_m << '\n';
}

void write_scenes(const std::string& path, const std::vector<StoredScene>& scenes) {
  std::ostringstream out;
  out.precision(17);
  out << scene_header << '\n';
  for (std::size_t i = 0; i < scenes.size(); ++i) {
    write_vehicle(out, i, "ego", scenes[i].ego, scenes[i].road);
    for (const lf::Vehicle& v : scenes[i].others) write_vehicle(out, i, "other", v, scenes[i].road);
  }
  const std::string tmp = path + ".partial";
  {
    std::ofstream f(tmp);
    f << out.str();
    if (!f) throw std::runtime_error("--record-scenes = " + path + ": cannot write");
  }
  std::filesystem::rename(tmp, path);
}

std::vector<StoredScene> read_scenes(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw std::invalid_argument("--scenes = " + path + ": no such file");
  std::string line;
  if (!std::getline(f, line) || line != scene_header)
    throw std::invalid_argument("--scenes = " + path + ": allowed a CSV with the header " +
                                scene_header);
  std::vector<StoredScene> scenes;
  std::size_t row = 1;
  while (std::getline(f, line)) {
    ++row;
    std::istringstream in(line);
    std::string cell;
    std::vector<std::string> cells;
    while (std::getline(in, cell, ',')) cells.push_back(cell);
    if (cells.size() != 12)
      throw std::invalid_argument("--scenes = " + path + ": row " + std::to_string(row) + " has " +
                                  std::to_string(cells.size()) + " cells: allowed 12");
    const std::size_t index = std::stoul(cells[0]);
    lf::Vehicle v{.px_m = std::stod(cells[2]),
                  .py_m = std::stod(cells[3]),
                  .vx_mps = std::stod(cells[4]),
                  .vy_mps = std::stod(cells[5]),
                  .length_m = std::stod(cells[6]),
                  .width_m = std::stod(cells[7]),
                  .desired_speed_mps = std::stod(cells[8]),
                  .id = static_cast<std::uint32_t>(std::stoul(cells[9]))};
    if (cells[1] == "ego") {
      if (index != scenes.size())
        throw std::invalid_argument("--scenes = " + path + ": row " + std::to_string(row) +
                                    ": scene " + cells[0] + " out of order");
      scenes.push_back(
          {v, {}, {.length_m = std::stod(cells[10]), .width_m = std::stod(cells[11])}});
    } else if (cells[1] == "other" && !scenes.empty() && index + 1 == scenes.size()) {
      scenes.back().others.push_back(v);
    } else {
      throw std::invalid_argument("--scenes = " + path + ": row " + std::to_string(row) +
                                  ": allowed role ego (starting a scene) or other (after its ego)");
    }
  }
  if (scenes.empty()) throw std::invalid_argument("--scenes = " + path + ": no scenes");
  return scenes;
}

std::unique_ptr<hw::AgentPlanner> make_planner(const std::string& kind, std::uint64_t iterations,
                                               const std::string& model) {
  const hw::PlannerEntry& entry = hw::planner_registry().at(kind, "--planners");
  hw::PlannerSettings s;
  s.kind = kind;
  s.model_path = model;
  s.config.search.iterations = iterations;
  if (entry.prepare) entry.prepare(s);
  s.apply_fpu();
  s.config.validate();
  return entry.make(s);
}

double percentile(std::vector<double> v, double q) {  // nearest rank
  std::sort(v.begin(), v.end());
  const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())));
  return v[std::clamp<std::size_t>(rank, 1, v.size()) - 1];
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream in(s);
  std::string part;
  while (std::getline(in, part, ',')) out.push_back(part);
  return out;
}

/// The reference search of every scene: its root action and the mean reward of each root child.
struct Reference {
  std::vector<std::int32_t> action;
  std::vector<std::vector<double>> q;
};

Reference reference_search(const std::string& kind, std::uint64_t iterations,
                           const std::string& model, const std::vector<StoredScene>& scenes,
                           std::uint64_t salt) {
  auto planner = make_planner(kind, iterations, model);
  Reference ref;
  for (std::size_t i = 0; i < scenes.size(); ++i) {
    lfmcts::DefaultRng rng(lfmcts::derive_seed(salt, i));
    const hw::AgentDecision d = planner->decide(scenes[i].view(), rng);
    ref.action.push_back(d.action);
    std::vector<double> q;
    for (const auto& child : d.search->children) q.push_back(child.q);
    ref.q.push_back(std::move(q));
  }
  return ref;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Decision time, iterations/s and agreement with a reference search, per budget"};
  std::string scenes_path = std::string(LFMCTS_SOURCE_DIR) + "/bench/data/scenes_9400.csv";
  std::string planners = "mcts,mcts-nudging,nn-mcts,nn";
  std::string budgets = "10,30,100,300,1000,3000,10000";
  std::string model, csv_path, record_path;
  std::uint64_t reference = 50000;
  std::size_t repetitions = 2, count = 24;
  app.add_option("--scenes", scenes_path, "recorded scenes (CSV)");
  app.add_option("--planners", planners, "comma-separated planner kinds");
  app.add_option("--iterations", budgets, "comma-separated iteration counts");
  app.add_option("--reference", reference, "iterations of the reference search")
      ->check(CLI::Range(std::uint64_t{1}, std::uint64_t{10000000}));
  app.add_option("--repetitions", repetitions, "decisions per scene and budget (seeds)")
      ->check(CLI::Range(std::size_t{1}, std::size_t{1000}));
  app.add_option("--model", model, "network model for nn-mcts and nn (default: the shipped one)");
  app.add_option("--csv", csv_path, "write the CSV here instead of stdout");
  app.add_option("--record-scenes", record_path,
                 "record --count scenes from a 9400 veh/h run into this file and exit");
  app.add_option("--count", count, "scenes to record")->check(CLI::Range(1, 10000));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);
    std::fprintf(stderr, "bench_iterations_vs_time: %s\n", e.what());
    return 2;
  }
  try {
    if (!record_path.empty()) {
      write_scenes(record_path, record_scenes(count));
      std::fprintf(stderr, "recorded %zu scenes in %s\n", count, record_path.c_str());
      return 0;
    }
    const std::vector<StoredScene> scenes = read_scenes(scenes_path);
    std::vector<std::uint64_t> iterations;
    for (const std::string& b : split(budgets)) {
      std::size_t used = 0;
      unsigned long long v = 0;
      try {
        v = std::stoull(b, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != b.size() || v == 0)
        throw std::invalid_argument("--iterations: \"" + b + "\": allowed integers >= 1");
      iterations.push_back(v);
    }
    const std::vector<std::string> kinds = split(planners);
    for (const std::string& k : kinds) (void)make_planner(k, 10, model);  // names, model

    std::ostringstream csv;
    csv << "planner,iterations,scenes,decisions,median_us,p99_us,mean_us,iterations_per_s,"
           "agreement,q_loss,reference,reference_iterations,reference_self_agreement\n";
    for (const std::string& kind : kinds) {
      const bool searches = kind != "nn";
      const std::string ref_kind = searches ? kind : "mcts-nudging";
      std::fprintf(stderr, "%s: reference searches (%llu iterations, %zu scenes, twice)\n",
                   kind.c_str(), static_cast<unsigned long long>(reference), scenes.size());
      const Reference ref = reference_search(ref_kind, reference, model, scenes, 0x5eed);
      const Reference ref2 = reference_search(ref_kind, reference, model, scenes, 0xa11ce);
      std::size_t same = 0;
      for (std::size_t i = 0; i < scenes.size(); ++i) same += ref.action[i] == ref2.action[i];
      const double self_agreement = static_cast<double>(same) / static_cast<double>(scenes.size());
      for (const std::uint64_t budget : searches ? iterations : std::vector<std::uint64_t>{0}) {
        auto planner = make_planner(kind, std::max<std::uint64_t>(budget, 1), model);
        {
          lfmcts::DefaultRng warm(7);
          (void)planner->decide(scenes.front().view(), warm);
        }
        std::vector<double> us;
        std::uint64_t done_iterations = 0, agree = 0;
        double q_loss = 0.0;
        for (std::size_t r = 0; r < repetitions; ++r)
          for (std::size_t i = 0; i < scenes.size(); ++i) {
            lfmcts::DefaultRng rng(lfmcts::derive_seed(r + 1, i));
            const lf::Scene view = scenes[i].view();
            const auto t0 = std::chrono::steady_clock::now();
            const hw::AgentDecision d = planner->decide(view, rng);
            const double s =
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            us.push_back(s * 1e6);
            if (d.search) done_iterations += d.search->iterations;
            agree += d.action == ref.action[i];
            const auto& q = ref.q[i];
            q_loss +=
                q[static_cast<std::size_t>(ref.action[i])] - q[static_cast<std::size_t>(d.action)];
          }
        const double n = static_cast<double>(us.size());
        double mean = 0.0;
        for (double v : us) mean += v / n;
        const double median = percentile(us, 0.5);
        csv << kind << ',' << (searches ? std::to_string(budget) : "") << ',' << scenes.size()
            << ',' << us.size() << ',' << median << ',' << percentile(us, 0.99) << ',' << mean
            << ',';
        if (searches) csv << static_cast<double>(done_iterations) / n / (median * 1e-6);
        csv << ',' << static_cast<double>(agree) / n << ',' << q_loss / n << ',' << ref_kind << ','
            << reference << ',' << self_agreement << '\n';
        std::fprintf(stderr, "  %s %s: median %.1f us, agreement %.2f\n", kind.c_str(),
                     searches ? std::to_string(budget).c_str() : "-", percentile(us, 0.5),
                     static_cast<double>(agree) / n);
      }
    }
    if (csv_path.empty()) {
      std::cout << csv.str();
    } else {
      const std::string tmp = csv_path + ".partial";
      {
        std::ofstream f(tmp);
        f << csv.str();
        if (!f) throw std::runtime_error("--csv = " + csv_path + ": cannot write");
      }
      std::filesystem::rename(tmp, csv_path);
    }
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "bench_iterations_vs_time: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_iterations_vs_time: %s\n", e.what());
    return 1;
  }
  return 0;
}
