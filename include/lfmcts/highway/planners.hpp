#pragma once
/// @file planners.hpp
/// The planner registry: planner kinds by name, each a factory of AgentPlanner instances.
///
/// A kind is registered once at start-up with a name, a one-line description, whether it needs
/// a model file, a `prepare` hook that fixes what the kind implies in the settings (mcts turns
/// nudging off, mcts-nudging on) and a `make` factory that the simulator calls once per worker
/// thread. The binary resolves --planner / planner.kind here; an unknown name is an error that
/// lists the known ones. Built in, the paper's four algorithms: "mcts" (front-only MCTS),
/// "mcts-nudging" (isotropic), "nn-mcts" (isotropic, PUCT variant 4 with the network prior)
/// and "nn" (the network's most probable action, no search).
///
/// Adding a kind (e.g. in the binary before the config is resolved):
///
///   planner_registry().add({.name = "nn", .description = "...", .needs_model = true,
///                           .prepare = [](PlannerSettings& s) { s.config.mdp.nudging = true; },
///                           .make = [](const PlannerSettings& s) {
///                             return std::make_unique<MyPlanner>(s); }});
///
/// Thread safety: register at start-up, before any simulation runs; lookups are read-only.

#include <cstdint>
#include <exception>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <tuple>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

#include "../core/interleaved.hpp"
#include "../lanefree/nn_prior.hpp"
#include "../lanefree/planner.hpp"
#include "../nn/model_io.hpp"
#include "agent_planner.hpp"
#include "simulator.hpp"

namespace lfmcts::highway {

/// The first-play urgency as a configuration file spells it, in four flat keys (planner.fpu_mode,
/// first_play_urgency, fpu_reduction, fpu_floor; their rules are
/// SearchConfig::fpu_from_fields's), with whether each was given: a kind's default (nn-mcts:
/// relative, nn_mcts_fpu_reduction, nn_mcts_fpu_floor) fills only what was not.
struct FpuKeys {
  FpuMode mode = FpuMode::unvisited_first;
  std::optional<double> first_play_urgency = std::nullopt;
  double reduction = 0.0;
  std::optional<double> floor = std::nullopt;
  bool mode_given = false;       ///< planner.fpu_mode or planner.first_play_urgency
  bool reduction_given = false;  ///< planner.fpu_reduction
  bool floor_given = false;      ///< planner.fpu_floor (null included: "no floor")
};

/// What a planner factory receives: the kind, the full planner configuration and a model path.
struct PlannerSettings {
  std::string kind = "mcts-nudging";  ///< registry name
  lanefree::PlannerConfig config{};   ///< MDP, search and policy parameters
  std::string model_path{};           ///< network model file, for kinds that need one
  /// How nn-mcts feeds the network to the search (lanefree/nn_prior.hpp). Memoized is the
  /// default: natively, one prediction per expanded node costs less than predicting children
  /// or whole tree levels that the search never expands (docs/nn.md has the measurements).
  lanefree::PriorForm prior_form = lanefree::PriorForm::memoized;
  std::size_t prior_depth = 3;  ///< K of the precomputed form: 241 states for K = 3
  /// The arithmetic of the network's hidden layers (nn::BasicMlp::set_precision): float32, or
  /// bf16 on AVX-512 BF16 machines (about 1.7x faster per row in batches; docs/nn.md).
  nn::Precision network_precision = nn::Precision::float32;
  /// How nn-mcts evaluates a leaf: the rollout (the paper's), the network's value head, or a
  /// mix (needs a model with a value head and the memoized form).
  lanefree::LeafEvaluation leaf_evaluation = lanefree::LeafEvaluation::rollout;
  double value_mix = 0.5;  ///< the network's weight with leaf_evaluation = mixed
  /// The first-play urgency as the configuration's keys spell it; apply_fpu() turns it into
  /// config.search.fpu (resolve() does, after the kind's prepare).
  FpuKeys fpu{};
  /// True when the configuration sets planner.full_widening_visits: a kind's default then does
  /// not replace it.
  bool full_widening_given = false;

  /// Sets config.search.fpu from `fpu` (SearchConfig::fpu_from_fields: std::invalid_argument
  /// naming the field on a bad combination).
  void apply_fpu() {
    config.search.fpu = lfmcts::SearchConfig::fpu_from_fields(fpu.mode, fpu.first_play_urgency,
                                                              fpu.reduction, fpu.floor);
  }
};

/// nn-mcts's first-play urgency unless the configuration sets one: relative, the parent's Q
/// minus this reduction (docs/results.md, "Does the network guide?", has the study).
inline constexpr double nn_mcts_fpu_reduction = 0.1;

/// nn-mcts's floor under that first-play urgency and its full widening, unless the
/// configuration sets them: an unvisited child is valued at no less than 0 (a reward without a
/// collision), however far the parent's Q sinks, and once a node has 20 visits every action
/// not yet tried gets one. Without them the search follows a confident prior into a collision
/// (issue 30; docs/results.md, "Robust guidance", has the study).
inline constexpr double nn_mcts_fpu_floor = 0.0;
inline constexpr std::uint32_t nn_mcts_full_widening_visits = 20;

/// The network model shipped with the library (models/default.json).
inline std::string default_model_path() {
#ifdef LFMCTS_MODEL_DIR
  return std::string(LFMCTS_MODEL_DIR) + "/default.json";
#else
  return "models/default.json";
#endif
}

/// Loads a lane-free network model once per path, precision and process, shared read-only by
/// every worker's planner. Throws nn::ModelFormatError (a std::runtime_error) naming the
/// problem, std::invalid_argument for bf16 on a machine without AVX-512 BF16.
inline std::shared_ptr<const nn::Mlp> shared_model(
    const std::string& path, nn::Precision precision = nn::Precision::float32) {
  static std::mutex mutex;
  static std::map<std::pair<std::string, nn::Precision>, std::shared_ptr<const nn::Mlp>> cache;
  const std::lock_guard<std::mutex> lock(mutex);
  auto& slot = cache[{path, precision}];
  if (!slot) {
    nn::Mlp net =
        nn::load(path, {.output_size = static_cast<Eigen::Index>(lanefree::action_count)});
    try {  // the inputs of the set the model names (62 for versions 1 and 2)
      lanefree::check_network_shape(net);
    } catch (const std::invalid_argument& e) {
      throw nn::ModelFormatError("model file " + path + ": " + e.what());
    }
    if (precision != nn::Precision::float32) net.set_precision(precision);
    slot = std::make_shared<const nn::Mlp>(std::move(net));
  }
  return slot;
}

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

/// A lane-free planner's decision as the simulator takes it (every searching kind's one
/// conversion, so that each field reaches the run's metrics).
inline AgentDecision to_agent_decision(const lanefree::Decision& d) {
  return {d.ax_mps2, d.ay_mps2, static_cast<std::int32_t>(d.action),
          d.search,  d.reused,  d.overruled};
}

/// Drives a vehicle with the lane-free MCTS planner (lanefree::Planner, uniform prior). With
/// config.tree_reuse.enabled every vehicle has its own lanefree::Planner in its memory slot,
/// so that its tree can go on from one step to the next.
class MctsAgentPlanner final : public AgentPlanner {
 public:
  explicit MctsAgentPlanner(const lanefree::PlannerConfig& config) : planner_(config) {}
  AgentDecision decide(const lanefree::Scene& scene, DefaultRng& rng) override {
    return to_agent_decision(planner_.decide(scene, rng));
  }
  bool uses_memory() const noexcept override { return planner_.config().tree_reuse.enabled; }
  AgentDecision decide_with_memory(const lanefree::Scene& scene, DefaultRng& rng,
                                   std::unique_ptr<AgentMemory>& memory) override {
    if (!uses_memory()) return decide(scene, rng);
    if (!memory) memory = std::make_unique<VehicleTree>(planner_.config());
    return to_agent_decision(static_cast<VehicleTree&>(*memory).planner.decide(scene, rng));
  }

 private:
  struct VehicleTree final : AgentMemory {
    explicit VehicleTree(const lanefree::PlannerConfig& config) : planner(config) {}
    lanefree::Planner planner;
  };
  lanefree::Planner planner_;
};

namespace detail {
/// The Interleaved driver of a lane-free search type.
template <class S>
struct DriverOf;
template <class D, class P, class R>
struct DriverOf<Search<D, P, R>> {
  using type = Interleaved<D, P, R>;
};
}  // namespace detail

/// NN-MCTS: the lane-free planner (PUCT variant 4) with the network as its prior, and with
/// leaf_evaluation network or mixed its value head as the leaf evaluator (NetworkGuide).
///
/// With the memoized prior and rollouts (the defaults), a group of vehicles (decide_group) is
/// searched together: one lanefree::Planner per vehicle, stepped by one core Interleaved
/// driver, whose waiting expansions go through the network in one forward pass per round
/// (lanefree::NetworkBatch). Each vehicle's tree is the one decide() builds for it, bit for bit.
class NnMctsAgentPlanner final : public AgentPlanner {
 public:
  NnMctsAgentPlanner(const PlannerSettings& s, std::shared_ptr<const nn::Mlp> model)
      : model_(std::move(model)), config_(s.config), planner_(s.config), batch_(*model_) {
    if (s.leaf_evaluation == lanefree::LeafEvaluation::rollout)
      prior_.emplace(*model_, planner_.domain(), s.prior_form, s.prior_depth);
    else
      guide_.emplace(*model_, planner_.domain(), s.leaf_evaluation, s.value_mix);
  }
  AgentDecision decide(const lanefree::Scene& scene, DefaultRng& rng) override {
    const lanefree::Decision d = prior_ ? planner_.decide(scene, rng, *prior_)
                                        : planner_.decide(scene, rng, *guide_, *guide_);
    return to_agent_decision(d);
  }

  /// The memoized prior with rollouts: the batched form gives the same trees. (The batched and
  /// precomputed prior forms and the value head plan vehicle by vehicle.)
  bool plans_in_groups() const noexcept override {
    return prior_ && prior_->form() == lanefree::PriorForm::memoized;
  }
  void decide_group(std::span<const lanefree::Scene> scenes, std::span<DefaultRng> rngs,
                    std::span<AgentDecision> out) override {
    if (!plans_in_groups()) {
      AgentPlanner::decide_group(scenes, rngs, out);
      return;
    }
    while (members_.size() < scenes.size())
      members_.push_back(std::make_unique<lanefree::Planner>(config_));
    domains_.clear();
    for (std::size_t i = 0; i < scenes.size(); ++i) {
      members_[i]->start(scenes[i]);
      domains_.push_back(&members_[i]->domain());
    }
    std::visit([&](auto& first) { run_group<std::remove_cvref_t<decltype(first)>>(rngs); },
               members_.front()->search());
    for (std::size_t i = 0; i < scenes.size(); ++i)
      out[i] = to_agent_decision(members_[i]->finish());
  }

 private:
  template <class S>
  void run_group(std::span<DefaultRng> rngs) {
    auto& driver = std::get<typename detail::DriverOf<S>::type>(drivers_);
    driver.clear();
    for (std::size_t i = 0; i < rngs.size(); ++i)
      driver.add(std::get<S>(members_[i]->search()), members_[i]->domain(), rngs[i]);
    driver.run([this](std::span<const ExpansionRequest<lanefree::NodeState>> requests,
                      std::span<const std::size_t> searches, std::span<float> priors) {
      batch_.predict(domains_, requests, searches, priors);
    });
  }

  std::shared_ptr<const nn::Mlp> model_;
  lanefree::PlannerConfig config_;
  lanefree::Planner planner_;
  std::optional<lanefree::NetworkPrior> prior_;
  std::optional<lanefree::NetworkGuide> guide_;
  // Group planning: one planner per vehicle of the largest group so far, the drivers (one per
  // policy type) and the batched network.
  std::vector<std::unique_ptr<lanefree::Planner>> members_;
  std::vector<const lanefree::LaneFreeDomain*> domains_;
  std::tuple<Interleaved<lanefree::LaneFreeDomain, Uct>,
             Interleaved<lanefree::LaneFreeDomain, PuctVariant4>,
             Interleaved<lanefree::LaneFreeDomain, PuctAlphaZero>>
      drivers_;
  lanefree::NetworkBatch batch_;
};

/// NN: the network's most probable action for the scene, no search (ignores the engine).
class NnAgentPlanner final : public AgentPlanner {
 public:
  NnAgentPlanner(const PlannerSettings& s, std::shared_ptr<const nn::Mlp> model)
      : model_(std::move(model)), policy_(*model_, s.config.mdp) {}
  AgentDecision decide(const lanefree::Scene& scene, DefaultRng&) override {
    return decision(policy_.decide(scene));
  }
  /// A group's scenes in one forward pass (the same actions as one by one).
  bool plans_in_groups() const noexcept override { return true; }
  void decide_group(std::span<const lanefree::Scene> scenes, std::span<DefaultRng>,
                    std::span<AgentDecision> out) override {
    actions_.resize(scenes.size());
    policy_.decide(scenes, actions_);
    for (std::size_t i = 0; i < scenes.size(); ++i) out[i] = decision(actions_[i]);
  }

 private:
  static AgentDecision decision(Action a) {
    const lanefree::Acceleration acc = lanefree::acceleration(a);
    return {acc.ax_mps2, acc.ay_mps2, static_cast<std::int32_t>(a), nullptr};
  }

  std::shared_ptr<const nn::Mlp> model_;
  lanefree::GreedyNetworkPolicy policy_;
  std::vector<Action> actions_;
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
  auto default_model = [](PlannerSettings& s) {
    if (s.model_path.empty()) s.model_path = default_model_path();
  };
  registry.add({.name = "nn-mcts",
                .description =
                    "NN-guided MCTS: isotropic state, PUCT variant 4 (or AlphaZero's PUCT with "
                    "planner.policy = puct_alphazero) with the network prior (paper's NN-MCTS; "
                    "--model, default the shipped model)",
                .needs_model = true,
                .prepare =
                    [default_model](PlannerSettings& s) {
                      s.config.mdp.nudging = true;
                      // A prior needs a PUCT score: uct (the default) becomes variant 4.
                      if (s.config.policy == lanefree::PolicyKind::uct)
                        s.config.policy = lanefree::PolicyKind::puct_variant_4;
                      // The prior decides what is tried first (the unvisited-first default
                      // spends the first 15 visits on one try of each action).
                      if (!s.fpu.mode_given) s.fpu.mode = FpuMode::relative;
                      if (!s.fpu.reduction_given) s.fpu.reduction = nn_mcts_fpu_reduction;
                      // A floor belongs to relative first-play urgency only.
                      if (!s.fpu.floor_given && s.fpu.mode == FpuMode::relative)
                        s.fpu.floor = nn_mcts_fpu_floor;
                      if (!s.full_widening_given)
                        s.config.search.full_widening_visits = nn_mcts_full_widening_visits;
                      default_model(s);
                    },
                .make = [](const PlannerSettings& s) -> std::unique_ptr<AgentPlanner> {
                  return std::make_unique<NnMctsAgentPlanner>(
                      s, shared_model(s.model_path, s.network_precision));
                }});
  registry.add({.name = "nn",
                .description =
                    "the network alone: its most probable action, no search (paper's NN; "
                    "--model, default the shipped model)",
                .needs_model = true,
                .prepare =
                    [default_model](PlannerSettings& s) {
                      s.config.mdp.nudging = true;
                      default_model(s);
                    },
                .make = [](const PlannerSettings& s) -> std::unique_ptr<AgentPlanner> {
                  return std::make_unique<NnAgentPlanner>(
                      s, shared_model(s.model_path, s.network_precision));
                }});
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

/// Makes one planner for the given (prepared, validated) settings, as a check that they work:
/// a model file that cannot be loaded is a ConfigError naming planner.model.
inline std::unique_ptr<AgentPlanner> make_checked_planner(const PlannerRegistry& registry,
                                                          const PlannerSettings& settings) {
  const PlannerEntry& entry = registry.at(settings.kind);
  try {
    return entry.make(settings);
  } catch (const std::exception& e) {
    if (!entry.needs_model) throw;
    throw ConfigError(
        "planner.model (--model) = " + settings.model_path + ": " + e.what() +
        "; allowed: an lfmcts-mlp model file of 62 inputs (68 with \"input_features\": "
        "\"boundaries\") and 15 outputs");
  }
}

}  // namespace lfmcts::highway
