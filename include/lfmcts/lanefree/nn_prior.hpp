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
/// Thread safety: the network is shared read-only; a NetworkPrior (its workspace and feature
/// buffer) belongs to one thread, like the Planner it serves.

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

/// Throws std::invalid_argument unless the network maps the 62 features to the 15 actions.
inline void check_network_shape(const nn::Mlp& net) {
  if (net.input_size() != static_cast<Eigen::Index>(feature_count) ||
      net.output_size() != static_cast<Eigen::Index>(action_count))
    throw std::invalid_argument("lane-free network: it maps " + std::to_string(net.input_size()) +
                                " inputs to " + std::to_string(net.output_size()) +
                                " outputs; the domain needs 62 features to 15 actions");
}

/// Encodes tree states and runs the network on them. Holds the workspace and feature buffer.
class NetworkPredictor {
 public:
  /// `domain` is the searched domain (for example Planner::domain()): the features of a tree
  /// state depend on the root's neighbours, which the domain holds. Both must outlive this.
  NetworkPredictor(const nn::Mlp& net, const LaneFreeDomain& domain)
      : net_(&net), domain_(&domain) {
    check_network_shape(net);
  }

  /// One state's 15 probabilities into out.
  void predict(const NodeState& state, std::span<float> out) {
    ++single_calls_;
    features_.resize(feature_count);
    encode_features(*domain_, state, features_);
    net_->predict(features_, out, workspace_);
  }

  /// Row i of out (15 values) gets the probabilities of states[i].
  void predict(std::span<const NodeState> states, std::span<float> out) {
    ++batch_calls_;
    batch_states_ += states.size();
    features_.resize(states.size() * feature_count);
    encode_features(*domain_, states, features_);
    net_->predict(features_, out, workspace_);
  }

  std::uint64_t single_calls() const noexcept { return single_calls_; }
  std::uint64_t batch_calls() const noexcept { return batch_calls_; }
  std::uint64_t batch_states() const noexcept { return batch_states_; }

 private:
  const nn::Mlp* net_;
  const LaneFreeDomain* domain_;
  nn::Workspace workspace_;
  std::vector<float> features_;
  std::uint64_t single_calls_ = 0, batch_calls_ = 0, batch_states_ = 0;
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

/// The paper's "NN" algorithm: the network's most probable action for the ego of a scene, no
/// search. Ties go to the lowest action index.
class GreedyNetworkPolicy {
 public:
  explicit GreedyNetworkPolicy(const nn::Mlp& net, MdpParams params = {})
      : net_(&net), domain_(std::move(params)) {
    check_network_shape(net);
  }

  /// The chosen action; `probabilities` (if not empty, 15 values) receives the distribution.
  Action decide(const Scene& scene, std::span<float> probabilities = {}) {
    const NodeState root = domain_.reset(scene);
    encode_features(domain_, root, features_);
    net_->predict(features_, probabilities_, workspace_);
    if (!probabilities.empty())
      std::copy(probabilities_.begin(), probabilities_.end(), probabilities.begin());
    Action best = 0;
    for (Action a = 1; a < action_count; ++a)
      if (probabilities_[a] > probabilities_[best]) best = a;
    return best;
  }

 private:
  const nn::Mlp* net_;
  LaneFreeDomain domain_;  // observes the scene: same neighbour choice as the search
  nn::Workspace workspace_;
  std::array<float, feature_count> features_{};
  std::array<float, action_count> probabilities_{};
};

}  // namespace lfmcts::lanefree
