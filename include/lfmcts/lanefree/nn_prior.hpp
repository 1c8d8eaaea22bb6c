#pragma once
/// @file nn_prior.hpp
/// The trained network as the prior P(s, a) of the lane-free search (paper sections 3.7-3.8,
/// appendices B and C), natively: features of tree states (features.hpp) go through the dense
/// network (nn/mlp.hpp) in one thread, no Python, no copies beyond the feature buffer.
///
/// Three forms, as the paper compares them, behind the core's one prior interface:
///   - PriorForm::memoized:    one single prediction per expanded node (core CallablePrior);
///   - PriorForm::batched:     one batch of 15 predictions per expansion, for the children,
///                             and one single prediction for the root (core BatchedChildPrior);
///   - PriorForm::precomputed: one batch for every state of the tree of depth < K at the start
///                             (K = 3: 241 states), single predictions past it
///                             (core PrecomputedPrior).
/// All three give the same probabilities for the same states.
///
/// NetworkGuide goes further (AlphaZero): with a network that has a value head, one prediction
/// per node gives both the node's priors and its value, and the value evaluates the leaf in
/// place of the rollout (LeafEvaluation::network) or is mixed with it (mixed: AlphaGo's
/// lambda, value_mix * v + (1 - value_mix) * rollout).
///
/// Thread safety: the network is shared read-only; a NetworkPrior (its workspace and feature
/// buffer) belongs to one thread, like the Planner it serves.

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include "../core/prior.hpp"
#include "../nn/mlp.hpp"
#include "actions.hpp"
#include "domain.hpp"
#include "features.hpp"

namespace lfmcts::lanefree {

/// How the network's predictions reach the search.
enum class PriorForm : std::uint8_t { memoized, batched, precomputed };

/// Name of a prior form as used in configs and flags.
inline const char* to_string(PriorForm form) noexcept {
  switch (form) {
    case PriorForm::memoized:
      return "memoized";
    case PriorForm::batched:
      return "batched";
    default:
      return "precomputed";
  }
}

/// Parses "memoized", "batched" or "precomputed"; std::invalid_argument otherwise.
inline PriorForm parse_prior_form(std::string_view name) {
  if (name == "memoized") return PriorForm::memoized;
  if (name == "batched") return PriorForm::batched;
  if (name == "precomputed") return PriorForm::precomputed;
  throw std::invalid_argument("prior form \"" + std::string(name) +
                              "\": allowed memoized, batched, precomputed");
}

/// The feature set a network takes: the one its model file names ("input_features", model
/// format version 3), the paper's when it names none. Throws std::invalid_argument for a name
/// the domain does not know.
inline FeatureSet feature_set_of(const nn::Mlp& net) {
  if (net.input_features().empty()) return FeatureSet::paper;
  try {
    return parse_feature_set(net.input_features());
  } catch (const std::invalid_argument&) {
    throw std::invalid_argument("lane-free network: its model's input_features is \"" +
                                net.input_features() + "\"; allowed paper, boundaries");
  }
}

/// The network's feature set (feature_set_of); throws std::invalid_argument unless the network
/// maps that set's features to the 15 actions.
inline FeatureSet check_network_shape(const nn::Mlp& net) {
  const FeatureSet set = feature_set_of(net);
  const std::size_t n = feature_count_of(set);
  if (net.input_size() != static_cast<Eigen::Index>(n) ||
      net.output_size() != static_cast<Eigen::Index>(action_count))
    throw std::invalid_argument("lane-free network: it maps " + std::to_string(net.input_size()) +
                                " inputs to " + std::to_string(net.output_size()) +
                                " outputs; the domain needs " + std::to_string(n) +
                                " features (the " + to_string(set) + " set) to 15 actions");
  return set;
}

/// Encodes tree states and runs the network on them. Holds the workspace and feature buffer.
class NetworkPredictor {
 public:
  /// `domain` is the searched domain (for example Planner::domain()): the features of a tree
  /// state depend on the root's neighbours, which the domain holds. Both must outlive this.
  NetworkPredictor(const nn::Mlp& net, const LaneFreeDomain& domain)
      : net_(&net), domain_(&domain), set_(check_network_shape(net)) {}

  /// One state's 15 probabilities into out.
  void predict(const NodeState& state, std::span<float> out) {
    ++single_calls_;
    features_.resize(feature_count_of(set_));
    encode_features(*domain_, state, features_, set_);
    net_->predict(features_, out, workspace_);
  }

  /// One state's 15 probabilities into out and its value (the network needs a value head).
  void predict_with_value(const NodeState& state, std::span<float> out, float& value) {
    ++single_calls_;
    features_.resize(feature_count_of(set_));
    encode_features(*domain_, state, features_, set_);
    net_->predict(features_, out, std::span<float>(&value, 1), workspace_);
  }

  /// Row i of out (15 values) gets the probabilities of states[i].
  void predict(std::span<const NodeState> states, std::span<float> out) {
    ++batch_calls_;
    batch_states_ += states.size();
    features_.resize(states.size() * feature_count_of(set_));
    encode_features(*domain_, states, features_, set_);
    net_->predict(features_, out, workspace_);
  }

  /// The network's feature set.
  FeatureSet feature_set() const noexcept { return set_; }

  std::uint64_t single_calls() const noexcept { return single_calls_; }
  std::uint64_t batch_calls() const noexcept { return batch_calls_; }
  std::uint64_t batch_states() const noexcept { return batch_states_; }

 private:
  const nn::Mlp* net_;
  const LaneFreeDomain* domain_;
  FeatureSet set_;
  nn::Workspace workspace_;
  std::vector<float> features_;
  std::uint64_t single_calls_ = 0, batch_calls_ = 0, batch_states_ = 0;
};

/// The network for many searches at once, each over its own vehicle's domain: one forward pass
/// for the expansions that many stepped searches wait for (core/interleaved.hpp). Row k of a
/// batch gets the probabilities NetworkPredictor would give request k's state alone, bit for bit
/// (the network's kernels are row-independent: docs/nn.md), so a batched search builds the tree
/// of its unbatched memoized one. One per thread.
class NetworkBatch {
 public:
  explicit NetworkBatch(const nn::Mlp& net) : net_(&net), set_(check_network_shape(net)) {}

  /// Row k of `out` (15 values) gets the probabilities of requests[k].state, whose search is
  /// over *domains[searches[k]] (the features of a tree state depend on its root's neighbours).
  /// The signature of an Interleaved prior evaluator once `domains` is bound.
  void predict(std::span<const LaneFreeDomain* const> domains,
               std::span<const ExpansionRequest<NodeState>> requests,
               std::span<const std::size_t> searches, std::span<float> out) {
    const std::size_t n = requests.size();
    const std::size_t f = feature_count_of(set_);
    features_.resize(n * f);
    for (std::size_t k = 0; k < n; ++k)
      encode_features(*domains[searches[k]], requests[k].state,
                      std::span<float>(features_).subspan(k * f, f), set_);
    net_->predict(features_, out, workspace_);
    ++calls_;
    rows_ += n;
  }

  std::uint64_t calls() const noexcept { return calls_; }
  std::uint64_t rows() const noexcept { return rows_; }

 private:
  const nn::Mlp* net_;
  FeatureSet set_;
  nn::Workspace workspace_;
  std::vector<float> features_;
  std::uint64_t calls_ = 0, rows_ = 0;
};

namespace detail {
/// Callables that forward to a NetworkPredictor held elsewhere (the core providers copy their
/// callables; the predictor's buffers must not be copied).
struct SinglePrediction {
  NetworkPredictor* predictor;
  void operator()(const NodeState& s, std::span<float> out) const { predictor->predict(s, out); }
};
struct BatchPrediction {
  NetworkPredictor* predictor;
  void operator()(std::span<const NodeState> s, std::span<float> out) const {
    predictor->predict(s, out);
  }
};
}  // namespace detail

/// The network as a core prior provider, in one of the three forms.
class NetworkPrior {
 public:
  /// `depth` is K of the precomputed form (ignored by the others).
  NetworkPrior(const nn::Mlp& net, const LaneFreeDomain& domain, PriorForm form,
               std::size_t depth = 3)
      : predictor_(net, domain), form_(form), provider_(make(form, depth)) {}

  NetworkPrior(const NetworkPrior&) = delete;
  NetworkPrior& operator=(const NetworkPrior&) = delete;

  template <class D>
  void begin(const D& domain, const typename D::State& root) {
    std::visit([&](auto& p) { p.begin(domain, root); }, provider_);
  }
  template <class State>
  void priors(const ExpansionRequest<State>& request, std::span<float> out) {
    std::visit([&](auto& p) { p.priors(request, out); }, provider_);
  }

  PriorForm form() const noexcept { return form_; }
  const NetworkPredictor& predictor() const noexcept { return predictor_; }

 private:
  using Memoized = CallablePrior<detail::SinglePrediction>;
  using Batched = BatchedChildPrior<detail::BatchPrediction, detail::SinglePrediction>;
  using Precomputed = PrecomputedPrior<detail::BatchPrediction, detail::SinglePrediction>;

  std::variant<Memoized, Batched, Precomputed> make(PriorForm form, std::size_t depth) {
    const detail::SinglePrediction single{&predictor_};
    const detail::BatchPrediction batch{&predictor_};
    switch (form) {
      case PriorForm::memoized:
        return Memoized(single);
      case PriorForm::batched:
        return Batched(batch, single);
      default:
        return Precomputed(batch, single, depth);
    }
  }

  NetworkPredictor predictor_;
  PriorForm form_;
  std::variant<Memoized, Batched, Precomputed> provider_;
};

/// How a leaf of the search is evaluated.
enum class LeafEvaluation : std::uint8_t {
  rollout,  ///< the domain's random rollout (the paper's)
  network,  ///< the value head's prediction for the leaf state (no rollout)
  mixed     ///< value_mix * network + (1 - value_mix) * rollout
};

/// Name of a leaf evaluation as used in configs ("rollout", "network", "mixed").
inline const char* to_string(LeafEvaluation e) noexcept {
  switch (e) {
    case LeafEvaluation::rollout:
      return "rollout";
    case LeafEvaluation::network:
      return "network";
    default:
      return "mixed";
  }
}

/// The network as both the prior and the leaf evaluator of one search, with one prediction per
/// tree node: a node's 15 priors and its value come from the same forward pass, kept per node
/// id (a leaf evaluated before its expansion is not predicted again when it is expanded). Pass
/// it as both the prior and the evaluator of Planner::decide. Terminal leaves get the domain's
/// reward (their collision penalty), not the network's.
///
/// Thread safety: like NetworkPrior, one per thread.
class NetworkGuide {
 public:
  /// Throws std::invalid_argument when `evaluation` needs a value head the network lacks or
  /// `value_mix` is outside [0, 1].
  NetworkGuide(const nn::Mlp& net, const LaneFreeDomain& domain, LeafEvaluation evaluation,
               double value_mix = 0.5)
      : predictor_(net, domain), domain_(&domain), evaluation_(evaluation), mix_(value_mix) {
    if (evaluation != LeafEvaluation::rollout && !net.has_value_head())
      throw std::invalid_argument(std::string("leaf evaluation \"") + to_string(evaluation) +
                                  "\" needs a network with a value head; this model has none (a "
                                  "version 1 model never has one)");
    if (!(value_mix >= 0.0 && value_mix <= 1.0))
      throw std::invalid_argument("value_mix = " + std::to_string(value_mix) +
                                  ": allowed a number in [0, 1]");
  }
  NetworkGuide(const NetworkGuide&) = delete;
  NetworkGuide& operator=(const NetworkGuide&) = delete;

  // Prior provider (core/prior.hpp).
  template <class D>
  void begin(const D&, const NodeState&) {
    if (++stamp_ == 0) {  // after 2^32 searches: forget every entry for real
      for (Entry& e : entries_) e.stamp = 0;
      stamp_ = 1;
    }
  }
  void priors(const ExpansionRequest<NodeState>& request, std::span<float> out) {
    const Entry& e = lookup(request.node, request.state);
    std::copy(e.priors.begin(), e.priors.end(), out.begin());
  }

  // Leaf evaluator (core/search.hpp).
  template <class Rng>
  double evaluate(const NodeState& state, std::uint32_t node, Rng& rng) {
    if (evaluation_ == LeafEvaluation::rollout || domain_->is_terminal(state))
      return domain_->evaluate(state, rng);
    const double v = lookup(node, state).value;
    if (evaluation_ == LeafEvaluation::network) return v;
    return mix_ * v + (1.0 - mix_) * domain_->evaluate(state, rng);
  }

  LeafEvaluation evaluation() const noexcept { return evaluation_; }
  double value_mix() const noexcept { return mix_; }
  const NetworkPredictor& predictor() const noexcept { return predictor_; }

 private:
  struct Entry {
    std::uint32_t stamp = 0;  // == stamp_ when filled in this search
    float value = 0.0f;
    std::array<float, action_count> priors{};
  };

  const Entry& lookup(std::uint32_t node, const NodeState& state) {
    if (node >= entries_.size())
      entries_.resize(std::max<std::size_t>(node + 1, 2 * entries_.size()));
    Entry& e = entries_[node];
    if (e.stamp != stamp_) {
      predictor_.predict_with_value(state, e.priors, e.value);
      e.stamp = stamp_;
    }
    return e;
  }

  NetworkPredictor predictor_;
  const LaneFreeDomain* domain_;
  LeafEvaluation evaluation_;
  double mix_;
  std::vector<Entry> entries_;
  std::uint32_t stamp_ = 0;
};

/// The paper's "NN" algorithm: the network's most probable action for the ego of a scene, no
/// search. Ties go to the lowest action index.
class GreedyNetworkPolicy {
 public:
  explicit GreedyNetworkPolicy(const nn::Mlp& net, MdpParams params = {})
      : net_(&net), set_(check_network_shape(net)), domain_(std::move(params)) {}

  /// The chosen action; `probabilities` (if not empty, 15 values) receives the distribution.
  Action decide(const Scene& scene, std::span<float> probabilities = {}) {
    const NodeState root = domain_.reset(scene);
    const std::span<float> features = std::span<float>(features_).first(feature_count_of(set_));
    encode_features(domain_, root, features, set_);
    net_->predict(features, probabilities_, workspace_);
    if (!probabilities.empty())
      std::copy(probabilities_.begin(), probabilities_.end(), probabilities.begin());
    return most_probable(probabilities_);
  }

  /// decide() for many scenes in one forward pass: actions[i] for scenes[i], the same action
  /// decide(scenes[i]) chooses (the network's rows are batch-independent).
  void decide(std::span<const Scene> scenes, std::span<Action> actions) {
    if (actions.size() != scenes.size())
      throw std::invalid_argument("GreedyNetworkPolicy::decide: " + std::to_string(scenes.size()) +
                                  " scenes but " + std::to_string(actions.size()) + " actions");
    const std::size_t f = feature_count_of(set_);
    batch_features_.resize(scenes.size() * f);
    batch_probabilities_.resize(scenes.size() * action_count);
    for (std::size_t i = 0; i < scenes.size(); ++i) {
      const NodeState root = domain_.reset(scenes[i]);
      encode_features(domain_, root, std::span<float>(batch_features_).subspan(i * f, f), set_);
    }
    net_->predict(batch_features_, batch_probabilities_, workspace_);
    for (std::size_t i = 0; i < scenes.size(); ++i)
      actions[i] = most_probable(
          std::span<const float>(batch_probabilities_).subspan(i * action_count, action_count));
  }

 private:
  const nn::Mlp* net_;
  FeatureSet set_;
  LaneFreeDomain domain_;  // observes the scene: same neighbour choice as the search
  nn::Workspace workspace_;
  static Action most_probable(std::span<const float> p) {
    Action best = 0;
    for (Action a = 1; a < action_count; ++a)
      if (p[a] > p[best]) best = a;
    return best;
  }

  std::array<float, max_feature_count> features_{};
  std::array<float, action_count> probabilities_{};
  std::vector<float> batch_features_, batch_probabilities_;
};

}  // namespace lfmcts::lanefree
