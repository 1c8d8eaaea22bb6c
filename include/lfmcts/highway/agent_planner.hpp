#pragma once
/// @file agent_planner.hpp
/// The plug point between the highway simulator and whatever drives a vehicle.
///
/// Every step, for every planner-controlled vehicle, the simulator builds the vehicle's local
/// Scene (ego, the vehicles within the view range on both sides, the road), seeds a DefaultRng
/// from derive_seed(run seed, vehicle id, step) and calls decide(). An AgentPlanner is used by
/// one thread at a time (the simulator keeps one per worker thread) and its decision must depend
/// only on the scene and the engine, never on earlier calls, so that a run gives the same result
/// on any number of threads.
///
/// A planner that keeps something per vehicle between that vehicle's decisions (a search tree,
/// for tree reuse) says so with uses_memory(). The simulator then calls decide_with_memory()
/// with the vehicle's own AgentMemory slot: empty at the vehicle's first decision, emptied when
/// it leaves the road. What a vehicle's slot holds depends only on that vehicle's scenes and
/// engines, so the run still gives the same result on any number of threads.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>

#include "../core/random.hpp"
#include "../core/search.hpp"
#include "../lanefree/vehicle.hpp"

namespace lfmcts::highway {

/// What a planner decided for one vehicle and one step.
struct AgentDecision {
  double ax_mps2 = 0.0;      ///< longitudinal acceleration for the next step
  double ay_mps2 = 0.0;      ///< lateral acceleration (positive = leftward)
  std::int32_t action = -1;  ///< index into lanefree::action_table, or -1 when not discrete
  /// The search behind the decision (root visits, Q), for recorders; null for planners that do
  /// not search. Owned by the planner, valid until its next decide().
  const SearchResult* search = nullptr;
  bool reused = false;  ///< the search went on from the vehicle's previous tree (tree reuse)
  /// The search's choice was a dead end and the planner took another action
  /// (planner.avoid_dead_ends, lanefree::PlannerConfig).
  bool overruled = false;
};

/// Sees every decision as it is made (e.g. a self-play recorder). Called on the worker thread
/// that made the decision, with that worker's index, so an observer keeps one buffer per worker.
class DecisionObserver {
 public:
  virtual ~DecisionObserver() = default;
  virtual void on_decision(std::size_t worker, std::uint64_t step, const lanefree::Scene& scene,
                           const AgentDecision& decision) = 0;
};

/// What a planner keeps for one vehicle between its decisions (see the file comment).
class AgentMemory {
 public:
  virtual ~AgentMemory() = default;
};

/// Drives one vehicle for one step from its local view. Not thread-safe: one per thread.
class AgentPlanner {
 public:
  virtual ~AgentPlanner() = default;
  /// Decides the accelerations of scene.ego for the next step.
  virtual AgentDecision decide(const lanefree::Scene& scene, DefaultRng& rng) = 0;
  /// Whether the planner wants a memory slot per vehicle (then decide_with_memory is called).
  virtual bool uses_memory() const noexcept { return false; }
  /// Decides for scene.ego with that vehicle's memory slot, which the planner may fill or
  /// change. The default ignores the slot.
  virtual AgentDecision decide_with_memory(const lanefree::Scene& scene, DefaultRng& rng,
                                           [[maybe_unused]] std::unique_ptr<AgentMemory>& memory) {
    return decide(scene, rng);
  }
  /// Whether decide_group() shares work between the vehicles of a group (the network's forward
  /// passes: nn-mcts and nn). The simulator then plans a step's vehicles in groups of up to
  /// planner.vehicle_batch, one decide_group() call per group (never for planners that use
  /// memory).
  virtual bool plans_in_groups() const noexcept { return false; }
  /// Decides for every scene of a group: out[i] for scenes[i], with rngs[i]. out[i] must be
  /// what decide(scenes[i], rngs[i]) returns, whatever else is in the group, so that a run does
  /// not depend on the grouping or the thread count; its `search` stays valid until the next
  /// decide_group(). The default decides one by one (and, since one planner keeps one search
  /// result, leaves `search` null).
  virtual void decide_group(std::span<const lanefree::Scene> scenes, std::span<DefaultRng> rngs,
                            std::span<AgentDecision> out) {
    for (std::size_t i = 0; i < scenes.size(); ++i) {
      out[i] = decide(scenes[i], rngs[i]);
      out[i].search = nullptr;
    }
  }
};

}  // namespace lfmcts::highway
