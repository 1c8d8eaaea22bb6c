#pragma once
/// @file planner.hpp
/// One driving decision: observe a scene, search the lane-free MDP, return an action.
///
///   Planner planner(PlannerConfig{.mdp = {.nudging = true}, .search = {.iterations = 500}});
///   const Decision d = planner.decide(scene, rng);   // d.ax_mps2, d.ay_mps2
///   advance(vehicle, d.ax_mps2, d.ay_mps2, planner.config().mdp.time_step_s);
///
/// The policy is UCT (score Q + c sqrt(ln N(s) / N(s,a))), PUCT variant 4 (paper eq. 1,
/// Q + c_b sqrt(ln N(s) / N(s,a)) + c_pb P(s,a) / (N(s,a) + 1)) or AlphaZero's PUCT
/// (Q + c P(s,a) sqrt(N(s)) / (1 + N(s,a))); with decide(scene, rng) the
/// prior is uniform, and decide(scene, rng, prior) takes any core prior provider (prior.hpp),
/// such as the network prior. Defaults and why: docs/mdp.md.
///
/// Reuse: a Planner keeps its tree pool, result and neighbour buffer between decisions, so once
/// warm a decision allocates nothing. Thread safety: a Planner is not thread-safe; use one per
/// thread (a simulator running agents in parallel keeps one Planner per worker thread).
///
/// Tree reuse (tree_reuse.enabled, off by default): a Planner that decides for one vehicle step
/// after step may keep the chosen child's subtree as the next root. It does so only when the new
/// scene is the one the tree predicted: the ego where the chosen action took it, the same
/// observed neighbours (by id), each where constant velocity took it, all within the position
/// and speed tolerances. The kept states are then derived again from the new observation
/// (Search::advance(domain, action, observed)), their statistics are kept, and the search adds
/// its configured iterations to them. Otherwise the decision searches a new tree, as without
/// reuse. Such a Planner must see one vehicle only: with reuse on, a decision depends on the
/// previous one.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <variant>

#include "../core/config.hpp"
#include "../core/policy.hpp"
#include "../core/prior.hpp"
#include "../core/random.hpp"
#include "../core/search.hpp"
#include "actions.hpp"
#include "domain.hpp"
#include "kinematics.hpp"
#include "params.hpp"
#include "vehicle.hpp"

namespace lfmcts::lanefree {

/// Which selection policy the planner's tree uses.
enum class PolicyKind : std::uint8_t {
  uct,             ///< lfmcts::Uct{.c = uct_c}
  puct_variant_4,  ///< lfmcts::PuctVariant4{.c_b = puct_c_b, .c_pb = puct_c_pb}
  puct_alphazero,  ///< lfmcts::PuctAlphaZero{.c = alphazero_c}
};

/// When a Planner keeps its tree from one decision to the next (see the file comment).
struct TreeReuse {
  bool enabled = false;
  /// Largest |observed - predicted| of px and of py, for the ego and every neighbour, in m.
  double position_tolerance_m = 0.05;
  /// Largest |observed - predicted| of vx and of vy, for the ego and every neighbour, in m/s.
  double speed_tolerance_mps = 0.05;
};

/// Everything a Planner needs. Use designated initialisers.
struct PlannerConfig {
  MdpParams mdp{};        ///< the MDP (params.hpp)
  SearchConfig search{};  ///< iterations, time budget, Min Visits (expansion_threshold), ...
  PolicyKind policy = PolicyKind::uct;
  double uct_c = 1.0;         ///< UCT exploration constant (ours; docs/mdp.md)
  double puct_c_b = 1.0;      ///< PUCT variant 4 exploration constant C_b (ours)
  double puct_c_pb = 1.0;     ///< PUCT variant 4 prior weight C_pb (ours)
  double alphazero_c = 1.25;  ///< AlphaZero PUCT constant C (MuZero's c_1; untuned here)
  TreeReuse tree_reuse{};     ///< off by default: every decision searches a new tree
  /// A check of the chosen action against the tree: a node is a dead end when its state is
  /// terminal (a collision with a predicted neighbour, or off the road) or when it is expanded
  /// and every child is a dead end. When the search's choice is a dead end and another root
  /// action is not, the planner takes the most visited of those instead (ties: higher Q, then
  /// lower index) and says so (Decision::overruled). Off by default (issue 30's measurement).
  bool avoid_dead_ends = false;

  /// Throws std::invalid_argument naming the first bad field, its value and the allowed range.
  void validate() const {
    mdp.validate();
    search.validate();
    check("uct_c", uct_c);
    check("puct_c_b", puct_c_b);
    check("puct_c_pb", puct_c_pb);
    check("alphazero_c", alphazero_c);
    check("tree_reuse.position_tolerance_m", tree_reuse.position_tolerance_m);
    check("tree_reuse.speed_tolerance_mps", tree_reuse.speed_tolerance_mps);
    if (policy != PolicyKind::uct && policy != PolicyKind::puct_variant_4 &&
        policy != PolicyKind::puct_alphazero)
      throw std::invalid_argument(
          "PlannerConfig.policy = " + std::to_string(static_cast<int>(policy)) +
          ": allowed uct, puct_variant_4 or puct_alphazero");
  }

 private:
  static void check(const char* field, double v) {
    if (!(std::isfinite(v) && v >= 0.0))
      throw std::invalid_argument(std::string("PlannerConfig.") + field + " = " +
                                  std::to_string(v) + ": allowed a finite number >= 0");
  }
};

/// The outcome of one decision.
struct Decision {
  Action action = neutral_action;  ///< index in actions.hpp order
  double ax_mps2 = 0.0;            ///< longitudinal acceleration of `action`
  double ay_mps2 = 0.0;            ///< lateral acceleration of `action`
  double q = 0.0;                  ///< mean reward of the chosen root child
  std::uint32_t visits = 0;        ///< visits of the chosen root child
  std::uint64_t iterations = 0;    ///< search iterations done
  std::size_t nodes = 0;           ///< tree nodes, root included
  std::size_t max_depth = 0;       ///< deepest tree node
  double elapsed_s = 0.0;          ///< wall time of the search
  /// With tree reuse: the search went on from the previous decision's subtree.
  bool reused = false;
  /// With avoid_dead_ends: the search's choice (search->action) was a dead end, and `action`
  /// is the most visited root action that is not.
  bool overruled = false;
  /// The full search statistics (per-child visits and Q, visit distribution); owned by the
  /// Planner and valid until its next decide().
  const SearchResult* search = nullptr;
};

/// A reusable single-decision planner (one per thread).
class Planner {
 public:
  using Domain = LaneFreeDomain;
  using UctSearch = Search<LaneFreeDomain, Uct, DefaultRng>;
  using PuctSearch = Search<LaneFreeDomain, PuctVariant4, DefaultRng>;
  using AlphaZeroSearch = Search<LaneFreeDomain, PuctAlphaZero, DefaultRng>;
  using AnySearch = std::variant<UctSearch, PuctSearch, AlphaZeroSearch>;

  /// Validates the configuration (std::invalid_argument naming the bad field).
  explicit Planner(PlannerConfig config = {})
      : config_((config.validate(), std::move(config))),
        domain_(config_.mdp),
        search_(make_search(config_)) {}

  const PlannerConfig& config() const noexcept { return config_; }
  /// The domain of the last decision (its observed neighbours), e.g. to encode features.
  const LaneFreeDomain& domain() const noexcept { return domain_; }

  /// Decides with a uniform prior.
  Decision decide(const Scene& scene, DefaultRng& rng) {
    return decide(scene, rng, UniformPrior{});
  }

  /// Decides with any prior provider of core/prior.hpp (meaningful with PUCT).
  template <class Prior>
  Decision decide(const Scene& scene, DefaultRng& rng, Prior&& prior) {
    return decide(scene, rng, std::forward<Prior>(prior), DomainEvaluation{});
  }

  /// Decides with a prior provider and a leaf evaluator (core/search.hpp LeafEvaluator), e.g.
  /// NetworkGuide as both.
  template <class Prior, class Evaluator>
  Decision decide(const Scene& scene, DefaultRng& rng, Prior&& prior, Evaluator&& evaluator) {
    const NodeState root = domain_.reset(scene);
    const bool reuse = config_.tree_reuse.enabled && predicted_valid_ && matches_prediction(root);
    const SearchResult& r = std::visit(
        [&](auto& search) -> const SearchResult& {
          if (!reuse)
            return search.run(domain_, root, rng, std::forward<Prior>(prior),
                              std::forward<Evaluator>(evaluator));
          search.advance(domain_, predicted_action_, root);
          return search.resume(domain_, rng, std::forward<Prior>(prior),
                               std::forward<Evaluator>(evaluator));
        },
        search_);
    return conclude(r, reuse);
  }

  // Stepped decisions, for a caller that batches the network calls of many vehicles'
  // searches (core/interleaved.hpp; highway's nn-mcts plans a step's vehicles so):
  //   planner.start(scene);  // then step the search (search()) to SearchStep::done
  //   const Decision d = planner.finish();
  // gives decide(scene, rng, prior)'s decision when the steps are answered with that prior's
  // priors and the same engine. Tree reuse works as in decide(). The prior provider's begin()
  // is not called.

  /// Starts a decision for `scene`: the search is started in steps (Search::start, or with
  /// tree reuse advance and start_resume) and waits in search().
  void start(const Scene& scene, LeafValues leaves = LeafValues::domain) {
    const NodeState root = domain_.reset(scene);
    stepped_reuse_ = config_.tree_reuse.enabled && predicted_valid_ && matches_prediction(root);
    std::visit(
        [&](auto& search) {
          if (!stepped_reuse_) {
            search.start(domain_, root, leaves);
            return;
          }
          search.advance(domain_, predicted_action_, root);
          search.start_resume(domain_, leaves);
        },
        search_);
  }

  /// The decision of the stepped search started by start(), once it is done (as decide()).
  /// Throws std::logic_error while the search still waits for an answer.
  Decision finish() {
    const SearchResult& r = std::visit(
        [](const auto& search) -> const SearchResult& {
          if (search.stepping())
            throw std::logic_error(
                "lanefree::Planner::finish: the search is not done (step it until "
                "SearchStep::done)");
          return search.result();
        },
        search_);
    return conclude(r, stepped_reuse_);
  }

  /// The search engine, one of the three policies' (for stepping it: Interleaved).
  AnySearch& search() noexcept { return search_; }
  const AnySearch& search() const noexcept { return search_; }

  /// How many decisions went on from the previous tree (tree reuse) and how many did not.
  struct ReuseCounts {
    std::uint64_t reused = 0;
    std::uint64_t fresh = 0;
  };
  ReuseCounts reuse_counts() const noexcept { return reuse_counts_; }

  /// Forgets the previous decision, so the next one searches a new tree (tree reuse).
  void forget() noexcept { predicted_valid_ = false; }

  /// The tree of the last decision (node 0 = root), for inspection.
  std::span<const NodeStats> nodes() const noexcept {
    return std::visit([](const auto& s) { return s.nodes(); }, search_);
  }
  std::span<const NodeState> states() const noexcept {
    return std::visit([](const auto& s) { return s.states(); }, search_);
  }

 private:
  /// The decision from a finished search: the choice (checked with avoid_dead_ends), and the
  /// tree reuse bookkeeping.
  Decision conclude(const SearchResult& r, bool reuse) {
    Decision d = to_decision(r);
    if (config_.avoid_dead_ends) {
      const Action safe = safest_choice(r);
      if (safe != r.action) {
        d.action = safe;
        d.ax_mps2 = action_table[safe].ax_mps2;
        d.ay_mps2 = action_table[safe].ay_mps2;
        d.q = r.children[safe].q;
        d.visits = r.children[safe].visits;
        d.overruled = true;
      }
    }
    if (config_.tree_reuse.enabled) remember_prediction(d.action);
    ++(reuse ? reuse_counts_.reused : reuse_counts_.fresh);
    d.reused = reuse;
    return d;
  }

  /// avoid_dead_ends: the search's choice unless it is a dead end (see PlannerConfig) and some
  /// root action is not; then the most visited of those (ties: higher Q, lower index).
  Action safest_choice(const SearchResult& r) {
    const std::span<const NodeStats> nodes = this->nodes();
    const std::span<const NodeState> states = this->states();
    // Children are added after their parent, so one pass from the last node up settles each
    // node after all of its children.
    dead_.assign(nodes.size(), 0);
    for (std::size_t i = nodes.size(); i-- > 0;) {
      if (states[i].outcome != Outcome::none) {
        dead_[i] = 1;
        continue;
      }
      const NodeStats& n = nodes[i];
      if (n.child_count == 0) continue;
      bool all = true;
      for (std::uint32_t k = 0; k < n.child_count && all; ++k) all = dead_[n.first_child + k] != 0;
      dead_[i] = all ? 1 : 0;
    }
    const NodeStats& root = nodes[0];
    if (root.child_count != r.children.size()) return r.action;  // not one child per action
    if (!dead_[root.first_child + r.action]) return r.action;
    Action best = r.action;
    bool found = false;
    for (std::size_t a = 0; a < r.children.size(); ++a) {
      if (dead_[root.first_child + a]) continue;
      const ChildStatistics& c = r.children[a];
      const ChildStatistics& b = r.children[best];
      if (!found || c.visits > b.visits || (c.visits == b.visits && c.q > b.q)) {
        best = static_cast<Action>(a);
        found = true;
      }
    }
    return best;
  }

  static Decision to_decision(const SearchResult& r) {
    Decision d;
    d.action = r.action;
    const Acceleration acc = action_table[r.action];
    d.ax_mps2 = acc.ax_mps2;
    d.ay_mps2 = acc.ay_mps2;
    d.q = r.children[r.action].q;
    d.visits = r.children[r.action].visits;
    d.iterations = r.iterations;
    d.nodes = r.nodes;
    d.max_depth = r.max_depth;
    d.elapsed_s = r.elapsed_s;
    d.search = &r;
    return d;
  }

  static AnySearch make_search(const PlannerConfig& c) {
    if (c.policy == PolicyKind::uct)
      return AnySearch(std::in_place_type<UctSearch>, c.search, Uct{.c = c.uct_c});
    if (c.policy == PolicyKind::puct_alphazero)
      return AnySearch(std::in_place_type<AlphaZeroSearch>, c.search,
                       PuctAlphaZero{.c = c.alphazero_c});
    return AnySearch(std::in_place_type<PuctSearch>, c.search,
                     PuctVariant4{.c_b = c.puct_c_b, .c_pb = c.puct_c_pb});
  }

  /// Tree reuse: keeps what the last tree predicts for the next observation, `action` taken.
  void remember_prediction(Action action) {
    predicted_action_ = action;
    const Acceleration acc = action_table[action];
    const Vehicle& ego = domain_.ego();
    predicted_ego_ =
        integrate(kinematics_of(ego), acc.ax_mps2, acc.ay_mps2, config_.mdp.time_step_s);
    predicted_ego_id_ = ego.id;
    predicted_count_ = domain_.observed_count();
    for (std::size_t i = 0; i < predicted_count_; ++i) predicted_[i] = domain_.predicted(i, 1);
    predicted_valid_ = true;
  }

  /// Tree reuse: whether the scene just observed (domain_, `root`) is the predicted one.
  bool matches_prediction(const NodeState& root) const noexcept {
    const double dp = config_.tree_reuse.position_tolerance_m;
    const double dv = config_.tree_reuse.speed_tolerance_mps;
    auto near = [&](const Kinematics& a, const Kinematics& b) {
      return std::abs(a.px_m - b.px_m) <= dp && std::abs(a.py_m - b.py_m) <= dp &&
             std::abs(a.vx_mps - b.vx_mps) <= dv && std::abs(a.vy_mps - b.vy_mps) <= dv;
    };
    if (domain_.ego().id != predicted_ego_id_ || !near(root.kinematics(), predicted_ego_) ||
        domain_.observed_count() != predicted_count_)
      return false;
    const auto predicted = std::span<const Vehicle>(predicted_.data(), predicted_count_);
    for (std::size_t i = 0; i < predicted_count_; ++i) {
      const Vehicle& v = domain_.observed(i);
      const auto p = std::find_if(predicted.begin(), predicted.end(),
                                  [&](const Vehicle& q) { return q.id == v.id; });
      if (p == predicted.end() || !near(kinematics_of(v), kinematics_of(*p))) return false;
    }
    return true;
  }

  PlannerConfig config_;
  LaneFreeDomain domain_;
  AnySearch search_;
  // Tree reuse: the previous decision's action and what its tree predicted.
  bool predicted_valid_ = false;
  Action predicted_action_ = neutral_action;
  Kinematics predicted_ego_{};
  std::uint32_t predicted_ego_id_ = 0;
  std::size_t predicted_count_ = 0;
  std::array<Vehicle, LaneFreeDomain::max_neighbours> predicted_{};
  ReuseCounts reuse_counts_{};
  bool stepped_reuse_ = false;      // start(): the stepped search goes on from the old tree
  std::vector<std::uint8_t> dead_;  // safest_choice's dead-end flags, per node
};

}  // namespace lfmcts::lanefree
