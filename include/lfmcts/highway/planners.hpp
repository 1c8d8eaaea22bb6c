#pragma once
/// @file planners.hpp
/// The planner registry: planner kinds by name, each a factory of AgentPlanner instances.
///
/// A kind is registered once at start-up with a name, a one-line description, whether it needs
/// a model file, a `prepare` hook that fixes what the kind implies in the settings (mcts turns
/// nudging off, mcts-nudging on) and a `make` factory that the simulator calls once per worker
/// thread. The binary resolves --planner / planner.kind here; an unknown name is an error that
/// lists the known ones. Built in: "mcts" (front-only MCTS) and "mcts-nudging" (isotropic).
///
/// Adding a kind (e.g. in the binary before the config is resolved):
///
///   planner_registry().add({.name = "nn", .description = "...", .needs_model = true,
///                           .prepare = [](PlannerSettings& s) { s.config.mdp.nudging = true; },
///                           .make = [](const PlannerSettings& s) {
///                             return std::make_unique<MyPlanner>(s); }});
///
/// Thread safety: register at start-up, before any simulation runs; lookups are read-only.

#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "../lanefree/planner.hpp"
#include "agent_planner.hpp"
#include "simulator.hpp"

namespace lfmcts::highway {

/// What a planner factory receives: the kind, the full planner configuration and a model path.
struct PlannerSettings {
  std::string kind = "mcts-nudging";  ///< registry name
  lanefree::PlannerConfig config{};   ///< MDP, search and policy parameters
  std::string model_path{};           ///< network model file, for kinds that need one
};

/// One registered planner kind.
struct PlannerEntry {
  std::string name;
  std::string description;
  bool needs_model = false;  ///< the binary then requires --model / planner.model
  /// Sets what the kind implies (e.g. nudging) before the settings are validated; may be empty.
  std::function<void(PlannerSettings&)> prepare;
  /// Makes one planner (called once per worker thread, and once up front to validate).
  std::function<std::unique_ptr<AgentPlanner>(const PlannerSettings&)> make;
};

/// Planner kinds by name, in registration order.
class PlannerRegistry {
 public:
  /// Registers a kind; throws std::invalid_argument on an empty or duplicate name or no factory.
  void add(PlannerEntry entry) {
    if (entry.name.empty() || !entry.make)
      throw std::invalid_argument("PlannerRegistry::add: a kind needs a name and a factory");
    if (find(entry.name))
      throw std::invalid_argument("PlannerRegistry::add: planner kind \"" + entry.name +
                                  "\" is already registered");
    entries_.push_back(std::move(entry));
  }

  /// The kind named `name`, or nullptr.
  const PlannerEntry* find(std::string_view name) const noexcept {
    for (const PlannerEntry& e : entries_)
      if (e.name == name) return &e;
    return nullptr;
  }

  /// The kind named `name`; ConfigError "<key> = "<name>": allowed <names>" when unknown.
  const PlannerEntry& at(std::string_view name, const std::string& key = "planner.kind") const {
    if (const PlannerEntry* e = find(name)) return *e;
    throw ConfigError(key + " = \"" + std::string(name) + "\": allowed " + names() +
                      " (unknown planner)");
  }

  /// The registered names, comma-separated.
  std::string names() const {
    std::string out;
    for (const PlannerEntry& e : entries_) out += (out.empty() ? "" : ", ") + e.name;
    return out;
  }

  const std::vector<PlannerEntry>& entries() const noexcept { return entries_; }

 private:
  std::vector<PlannerEntry> entries_;
};

/// Drives a vehicle with the lane-free MCTS planner (lanefree::Planner, uniform prior).
class MctsAgentPlanner final : public AgentPlanner {
 public:
  explicit MctsAgentPlanner(const lanefree::PlannerConfig& config) : planner_(config) {}
  AgentDecision decide(const lanefree::Scene& scene, DefaultRng& rng) override {
    const lanefree::Decision d = planner_.decide(scene, rng);
    return {d.ax_mps2, d.ay_mps2, static_cast<std::int32_t>(d.action)};
  }

 private:
  lanefree::Planner planner_;
};

/// Registers "mcts" and "mcts-nudging".
inline void register_builtin_planners(PlannerRegistry& registry) {
  auto make_mcts = [](const PlannerSettings& s) -> std::unique_ptr<AgentPlanner> {
    return std::make_unique<MctsAgentPlanner>(s.config);
  };
  registry.add(
      {.name = "mcts",
       .description = "MCTS, front only: the ego observes the vehicles ahead (paper's MCTS)",
       .needs_model = false,
       .prepare = [](PlannerSettings& s) { s.config.mdp.nudging = false; },
       .make = make_mcts});
  registry.add(
      {.name = "mcts-nudging",
       .description = "MCTS, isotropic: vehicles ahead and behind (paper's MCTS (nudging))",
       .needs_model = false,
       .prepare = [](PlannerSettings& s) { s.config.mdp.nudging = true; },
       .make = make_mcts});
}

/// The process-wide registry, with the built-in kinds registered on first use.
inline PlannerRegistry& planner_registry() {
  static PlannerRegistry registry = [] {
    PlannerRegistry r;
    register_builtin_planners(r);
    return r;
  }();
  return registry;
}

/// A Simulator::PlannerMaker for the given (prepared, validated) settings.
inline Simulator::PlannerMaker planner_maker(const PlannerRegistry& registry,
                                             const PlannerSettings& settings) {
  const PlannerEntry& entry = registry.at(settings.kind);
  return [make = entry.make, settings] { return make(settings); };
}

}  // namespace lfmcts::highway
