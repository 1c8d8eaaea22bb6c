#pragma once
/// @file environment.hpp
/// The simulator as a multi-agent environment, step by step (the Python module's
/// HighwayParallelEnv and HighwayEnv, docs/python.md).
///
/// Every vehicle on the road is an agent, named by its id. At each step the caller may give
/// some agents an action (an index of lanefree::action_table); the others are driven by their
/// own controller, as in a `highway` run: the configured planner, or a scripted vehicle's
/// schedule. A step with no actions is a step of run_highway(), bit for bit.
///
/// What an agent sees and earns:
///   - its observation is the network's input (lanefree::encode_scene_features: feature_count()
///     floats) for its Scene when it acts: itself and the vehicles within the view range;
///   - its reward for a step is the MDP's reward (reward.hpp, paper equation 5) at its state
///     right after the motion, among the real vehicles around it then: the field term over the
///     neighbours it observes, the speed term against its desired speed, and the collision
///     term -D (the one of a first step) when it overlaps an observed neighbour or was clamped
///     back onto the road in that step;
///   - it ends when it leaves the road: at x >= L, taken off after a collision
///     (simulation.on_collision = "remove"), or a scripted vehicle at its leave time (all
///     `terminated`); the run's end (its duration, or a full road with on_full = "stop")
///     truncates every agent still on the road.
///
/// Files: none, unless reset() is given RunOptions; then the run writes what run_highway()
/// writes with them (RunOutputs: summary.json, trips.csv, and per the configuration's output
/// section trajectories.csv, fcd.xml, dataset.csv), committed when the run ends; a run that
/// the next reset() or the destructor cuts short leaves only a summary.json saying
/// "complete": false.
///
/// Thread safety: one thread drives an Environment; its planners run on the simulator's pool.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "../lanefree/actions.hpp"
#include "../lanefree/domain.hpp"
#include "../lanefree/features.hpp"
#include "../lanefree/reward.hpp"
#include "config.hpp"
#include "planners.hpp"
#include "runner.hpp"
#include "simulator.hpp"

namespace lfmcts::highway {

/// How an agent's life ended in a step.
enum class AgentEnd : std::uint8_t {
  none,     ///< still on the road
  exited,   ///< reached x >= L
  removed,  ///< taken off after a collision (on_collision = remove)
  left,     ///< taken off the road (a scripted leave time, or cleared for a placed vehicle)
};

/// One agent's outcome of the last step.
struct AgentOutcome {
  std::uint32_t id = 0;
  double reward = 0.0;
  lanefree::RewardTerms terms{};
  std::int32_t action = -1;  ///< the action it took (the caller's or its planner's; -1: none)
  AgentEnd end = AgentEnd::none;
  bool terminated = false;  ///< end != none
  bool truncated = false;   ///< the run ended with it on the road
  /// Where its final observation is: a row of final_observations() when it ended in the step,
  /// else its row of observations().
  std::uint32_t row = 0;
};

/// The simulator of a resolved configuration (resolve()), driven a step at a time.
class Environment {
 public:
  /// Throws ConfigError for a configuration the simulator rejects, as the constructor of a
  /// Simulator does; the planners are made as run_highway() makes them. The observations are
  /// the inputs of output.features (output_feature_set: by default the planner's model's).
  Environment(HighwayConfig config, const PlannerRegistry& registry)
      : config_(std::move(config)),
        maker_(planner_maker(registry, config_.planner)),
        domain_(config_.planner.config.mdp),
        set_(output_feature_set(config_)),
        feature_count_(lanefree::feature_count_of(set_)) {
    config_.simulation.validate();
  }

  /// The inputs an observation holds, and how many (62 or 68).
  lanefree::FeatureSet feature_set() const noexcept { return set_; }
  std::size_t feature_count() const noexcept { return feature_count_; }

  Environment(const Environment&) = delete;
  Environment& operator=(const Environment&) = delete;
  ~Environment() { cut_short("the environment was closed before the run's end"); }

  /// The configuration; simulation.seed is the current run's once reset() was called.
  const HighwayConfig& config() const noexcept { return config_; }

  /// A new run with this seed (simulation.seed): the state at t = 0, no step begun. With
  /// `outputs`, the run writes its files (see the file comment); an earlier run's files in
  /// that folder are removed first. Throws std::invalid_argument for outputs the configuration
  /// cannot make (RunOutputs::check).
  void reset(std::uint64_t seed, const std::optional<RunOptions>& outputs = std::nullopt) {
    if (outputs) RunOutputs::check(config_, *outputs);
    cut_short("the next episode began before this run's end");
    config_.simulation.seed = seed;
    sim_ = std::make_unique<Simulator>(config_.simulation, maker_);
    sim_->add_observer(&snapshot_);
    if (outputs) outputs_ = std::make_unique<RunOutputs>(config_, *outputs, *sim_);
    forget_step();
  }

  /// Ends the current run before its end (its files: see the file comment); reset() starts
  /// the next. Does nothing without a run.
  void close() {
    cut_short("the environment was closed before the run's end");
    sim_.reset();
    forget_step();
  }

  /// Steps with every vehicle driven by its own controller until the simulated time reaches
  /// `t_s` (or the run ends); only before begin().
  void warm_up(double t_s) {
    require_run("warm_up");
    if (begun_) throw std::logic_error("Environment::warm_up: only before begin()");
    while (!sim_->done() && sim_->time_s() + 1e-9 < t_s) sim_->step();
    finish_outputs();
  }

  /// Puts a vehicle on the road before begin() (Simulator::place); returns its id.
  std::uint32_t place(const lanefree::Vehicle& v, Controller controller, double clearance_m) {
    require_run("place");
    if (begun_) throw std::logic_error("Environment::place: only before begin()");
    return sim_->place(v, controller, clearance_m);
  }

  /// Begins the first step: agents() and observations() are those of the vehicles that act in
  /// it. Without effect when the run is over.
  void begin() {
    require_run("begin");
    if (begun_) return;
    begun_ = true;
    outcomes_.clear();
    final_observations_.clear();
    if (!sim_->done()) sim_->begin_step();
    list_agents();
    encode_observations();
  }

  /// Whether the run is over (no agents act any more).
  bool done() const { return sim_ == nullptr || sim_->done(); }

  /// The vehicles that act in the next step, in road order (front first).
  std::span<const std::uint32_t> agents() const noexcept { return agents_; }
  /// Their observations: agents().size() rows of feature_count() floats, row-major.
  std::span<const float> observations() const noexcept { return observations_; }
  /// Whether agents()[k] appeared in the last step (or, after begin(), is there at the start).
  bool is_new(std::size_t k) const noexcept { return agent_trips_[k] >= trips_before_; }

  /// One step: actions[k] (an index < 15, or -1 for none) for agents()[k]; actions may be
  /// shorter than agents() (the rest get none). Then the next step begins (unless the run is
  /// over), and outcomes() holds each acting agent's reward and end. Throws
  /// std::invalid_argument naming a bad action, std::logic_error before begin().
  void step(std::span<const std::int32_t> actions) {
    require_run("step");
    if (!begun_) throw std::logic_error("Environment::step: call begin() first");
    if (actions.size() > agents_.size())
      throw std::invalid_argument("Environment::step: " + std::to_string(actions.size()) +
                                  " actions for " + std::to_string(agents_.size()) + " agents");
    if (sim_->done()) throw std::logic_error("Environment::step: the run is over (done())");
    for (std::size_t k = 0; k < actions.size(); ++k) {
      const std::int32_t a = actions[k];
      if (a < 0) continue;
      if (a >= static_cast<std::int32_t>(lanefree::action_count))
        throw std::invalid_argument("Environment::step: action " + std::to_string(a) +
                                    " for vehicle " + std::to_string(agents_[k]) +
                                    ": allowed 0 .. 14 (lanefree::action_table), or none");
      const lanefree::Acceleration acc = lanefree::action_table[static_cast<std::size_t>(a)];
      sim_->set_action(k, acc.ax_mps2, acc.ay_mps2, a);
    }
    trips_before_ = sim_->trips().size();
    acted_ = agents_;
    acted_trips_ = agent_trips_;
    sim_->finish_step();
    if (!sim_->done()) sim_->begin_step();
    finish_outputs();
    list_agents();
    settle_outcomes();
    encode_observations();
  }

  /// Each agent that acted in the last step, in the order of agents() then.
  std::span<const AgentOutcome> outcomes() const noexcept { return outcomes_; }
  /// The final observations of the agents that ended in the last step (AgentOutcome::row).
  std::span<const float> final_observations() const noexcept { return final_observations_; }

  /// agents()[k]'s Scene now (itself and its neighbours in view, in `view`).
  lanefree::Scene scene(std::size_t k, std::vector<lanefree::Vehicle>& view) const {
    return detail::scene_at(sim_->agents(), k, config_.simulation.view_range_m,
                            config_.simulation.road, view);
  }

  const Simulator& simulator() const {
    if (!sim_) throw std::logic_error("Environment: call reset() first");
    return *sim_;
  }

 private:
  /// Copies the state after the motion (StepObserver::on_moved): rewards and final
  /// observations are computed on it.
  struct Snapshot final : StepObserver {
    std::vector<AgentState> moved;
    void on_step(const StepView&) override {}
    void on_moved(const StepView& view) override {
      moved.clear();
      for (std::size_t i = 0; i < view.agents->size(); ++i) moved.push_back((*view.agents)[i]);
    }
  };

  /// No agents, outcomes or observations, no step begun: a run's start or end.
  void forget_step() {
    agents_.clear();
    agent_trips_.clear();
    observations_.clear();
    outcomes_.clear();
    final_observations_.clear();
    begun_ = false;
  }

  /// The run's files, once it is over.
  void finish_outputs() {
    if (!outputs_ || !sim_->done()) return;
    RunResult result;
    outputs_->finish(*sim_, result);
    outputs_.reset();
  }

  /// The run's files when it did not reach its end: only summary.json, incomplete.
  void cut_short(const char* why) noexcept {
    if (!outputs_) return;
    try {
      outputs_->abandon(*sim_, detail::cat(why, " (after ", std::to_string(sim_->steps_done()),
                                           " of ", std::to_string(sim_->total_steps()), " steps)"));
    } catch (...) {  // a summary that cannot be written: nothing that looks complete is left
    }
    outputs_.reset();
  }

  void require_run(const char* what) const {
    if (!sim_) throw std::logic_error(std::string("Environment::") + what + ": call reset() first");
  }

  /// The agents now (ids and trips); their observations still to be encoded.
  void list_agents() {
    const RingBuffer<AgentState>& on_road = sim_->agents();
    const std::size_t n = sim_->done() ? 0 : on_road.size();
    agents_.resize(n);
    agent_trips_.resize(n);
    observations_.resize(n * feature_count_);
    encoded_.assign(n, 0);
    for (std::size_t k = 0; k < n; ++k) {
      agents_[k] = on_road[k].vehicle.id;
      agent_trips_[k] = on_road[k].trip;
    }
  }

  /// The observations settle_outcomes() did not encode.
  void encode_observations() {
    const RingBuffer<AgentState>& on_road = sim_->agents();
    for (std::size_t k = 0; k < agents_.size(); ++k) {
      if (encoded_[k]) continue;
      const lanefree::Scene s = detail::scene_at(on_road, k, config_.simulation.view_range_m,
                                                 config_.simulation.road, view_);
      encode(s, observation_row(k));
    }
  }

  std::span<float> observation_row(std::size_t k) {
    return std::span<float>(observations_).subspan(k * feature_count_, feature_count_);
  }

  /// Whether two scenes hold the same vehicles in the same order (then the domain observes
  /// the same thing in both).
  static bool same_scene(const lanefree::Scene& a, const lanefree::Scene& b) noexcept {
    return a.ego == b.ego && std::equal(a.neighbours.begin(), a.neighbours.end(),
                                        b.neighbours.begin(), b.neighbours.end());
  }

  void encode(const lanefree::Scene& s, std::span<float> out) {
    const lanefree::NodeState root = domain_.reset(s);
    lanefree::encode_features(domain_, root, out, set_);
  }

  /// Rewards on the moved state; ends from the trip records; rows of the observations.
  void settle_outcomes() {
    const std::vector<AgentState>& moved = snapshot_.moved;
    const std::span<const Trip> trips = sim_->trips();
    const lanefree::MdpParams& p = domain_.params();
    // Where each trip is: in the moved state, and among the agents now (sorted by trip).
    index_rows(moved_row_, moved.size(), [&](std::size_t i) { return moved[i].trip; });
    index_rows(now_row_, agents_.size(), [&](std::size_t k) { return agent_trips_[k]; });
    const bool over = sim_->done();
    outcomes_.resize(acted_.size());
    final_observations_.clear();
    for (std::size_t k = 0; k < acted_.size(); ++k) {
      const std::uint32_t trip = acted_trips_[k];
      AgentOutcome& o = outcomes_[k];
      o = AgentOutcome{};
      o.id = acted_[k];
      const std::size_t i = row_of(moved_row_, trip);
      const std::size_t now = row_of(now_row_, trip);
      lanefree::NodeState state{};
      bool observed = false;  // domain_ holds i's moved scene
      if (i != npos) {        // not taken off before it moved (it always moves once it acted)
        const AgentState& a = moved[i];
        const lanefree::Scene s = detail::scene_at(moved, i, config_.simulation.view_range_m,
                                                   config_.simulation.road, view_);
        state = domain_.reset(s);
        observed = true;
        o.terms = lanefree::combine_reward(
            domain_.field_sum(state),
            lanefree::collision_term(state.outcome != lanefree::Outcome::none || a.clamped, 1, p),
            lanefree::speed_term(state.vx_mps, a.vehicle.desired_speed_mps, p), p);
        o.reward = o.terms.total;
        o.action = a.action;
        // Its observation for the next step, from the same reset when nothing entered or left
        // its view in between (most agents, most steps): the domain would observe the same.
        if (now != npos &&
            same_scene(s, detail::scene_at(sim_->agents(), now, config_.simulation.view_range_m,
                                           config_.simulation.road, view_now_))) {
          lanefree::encode_features(domain_, state, observation_row(now), set_);
          encoded_[now] = 1;
        }
      }
      const Trip& t = trips[trip];
      if (now != npos) {  // acts in the next step too
        o.row = static_cast<std::uint32_t>(now);
        continue;
      }
      o.end = t.removed()                  ? AgentEnd::removed
              : !std::isnan(t.left_time_s) ? AgentEnd::left
              : t.exited()                 ? AgentEnd::exited
                                           : AgentEnd::none;  // on the road as the run ended
      o.terminated = o.end != AgentEnd::none;
      o.truncated = !o.terminated && over;
      o.row = static_cast<std::uint32_t>(final_observations_.size() / feature_count_);
      final_observations_.resize(final_observations_.size() + feature_count_, 0.0f);
      if (observed)  // its final observation: the state after the motion
        lanefree::encode_features(domain_, state,
                                  std::span<float>(final_observations_)
                                      .subspan(final_observations_.size() - feature_count_),
                                  set_);
    }
  }

  static constexpr std::size_t npos = static_cast<std::size_t>(-1);
  using TripRow = std::pair<std::uint32_t, std::size_t>;

  /// (trip, row) of rows 0 .. n, sorted by trip: a lookup costs log n, whatever the run's
  /// length (trip indices grow over the run).
  template <class TripOf>
  static void index_rows(std::vector<TripRow>& index, std::size_t n, TripOf trip_of) {
    index.clear();
    for (std::size_t r = 0; r < n; ++r) index.emplace_back(trip_of(r), r);
    std::sort(index.begin(), index.end());
  }
  static std::size_t row_of(const std::vector<TripRow>& index, std::uint32_t trip) {
    const auto it = std::lower_bound(index.begin(), index.end(), TripRow{trip, 0});
    return it != index.end() && it->first == trip ? it->second : npos;
  }

  HighwayConfig config_;
  Simulator::PlannerMaker maker_;
  lanefree::LaneFreeDomain domain_;
  lanefree::FeatureSet set_;
  std::size_t feature_count_;
  std::unique_ptr<Simulator> sim_;
  Snapshot snapshot_;
  std::unique_ptr<RunOutputs> outputs_;  // the current run's files, until it ends
  bool begun_ = false;
  std::vector<std::uint32_t> agents_, agent_trips_;
  std::vector<std::uint32_t> acted_, acted_trips_;
  std::size_t trips_before_ = 0;
  std::vector<float> observations_, final_observations_;
  std::vector<AgentOutcome> outcomes_;
  std::vector<TripRow> moved_row_, now_row_;
  std::vector<lanefree::Vehicle> view_, view_now_;
  std::vector<std::uint8_t> encoded_;  // observations_ row k encoded by settle_outcomes()
};

}  // namespace lfmcts::highway
