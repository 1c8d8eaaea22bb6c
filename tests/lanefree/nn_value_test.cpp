// Tests of the network as leaf evaluator (lanefree/nn_prior.hpp NetworkGuide, core LeafEvaluator):
// networks built by hand so that the value of every state is known, and the trees they predict.
#include <catch2/catch.hpp>
#include <lfmcts/lanefree/nn_prior.hpp>
#include <lfmcts/lanefree/planner.hpp>
#include <lfmcts/nn/mlp.hpp>
#include <vector>

using namespace lfmcts::lanefree;
namespace nn = lfmcts::nn;

namespace {

Vehicle car(double px, double py, double vx, double vd, std::uint32_t id) {
  return Vehicle{.px_m = px, .py_m = py, .vx_mps = vx, .desired_speed_mps = vd, .id = id};
}

// One slow neighbour far ahead: no collision is reachable within the tree's depth.
const std::vector<Vehicle>& far_neighbours() {
  static const std::vector<Vehicle> v{car(160.0, 5.0, 25.0, 25.0, 1)};
  return v;
}
const Scene free_scene{car(100.0, 5.0, 27.0, 30.0, 0), far_neighbours(), Road{}};

// 62 -> 2 -> 15 with a value head. Policy weights zero (uniform priors); hidden unit 0 is the
// ego's vx (feature 1, identity normalisation, vx > 0 so the ReLU passes it), unit 1 is 0.
// value = w_vx * vx + bias.
nn::Mlp value_network(float w_vx, float bias) {
  std::vector<nn::Mlp::Layer> layers(2);
  layers[0].weights = Eigen::MatrixXf::Zero(2, 62);
  layers[0].weights(0, 1) = 1.0f;
  layers[0].bias = Eigen::VectorXf::Zero(2);
  layers[0].activation = nn::Activation::relu;
  layers[1].weights = Eigen::MatrixXf::Zero(15, 2);
  layers[1].bias = Eigen::VectorXf::Zero(15);
  layers[1].activation = nn::Activation::softmax;
  nn::Mlp::Layer head;
  head.weights = Eigen::MatrixXf::Zero(1, 2);
  head.weights(0, 0) = w_vx;
  head.bias = Eigen::VectorXf::Constant(1, bias);
  head.activation = nn::Activation::linear;
  return nn::Mlp(layers, Eigen::VectorXf::Zero(62), Eigen::VectorXf::Ones(62), head);
}

PlannerConfig puct_config(std::uint64_t iterations) {
  return PlannerConfig{.mdp = {.nudging = true},
                       .search = {.iterations = iterations},
                       .policy = PolicyKind::puct_variant_4};
}

}  // namespace

TEST_CASE(
    "nn value: network leaf evaluation with a constant value draws no random number and "
    "predicts each node once",
    "[lanefree][nn]") {
  const nn::Mlp net = value_network(0.0f, 0.375f);  // value 0.375 for every state
  Planner planner(puct_config(200));
  NetworkGuide guide(net, planner.domain(), LeafEvaluation::network);
  lfmcts::DefaultRng rng(11);
  const lfmcts::DefaultRng before = rng;
  const Decision d = planner.decide(free_scene, rng, guide, guide);
  CHECK(rng == before);  // no rollout ran
  REQUIRE(d.search != nullptr);
  // Every leaf was worth 0.375, so every visited node's mean is exactly that.
  CHECK(d.search->root_value == 0.375);
  std::size_t visited = 0;
  for (const auto& node : planner.nodes()) {
    if (node.visits == 0) continue;
    ++visited;
    CHECK(node.value_sum / node.visits == Approx(0.375).epsilon(1e-12));
  }
  // One forward pass per visited node (leaves when first evaluated, the root at its expansion):
  // a leaf's later expansion reuses its prediction.
  CHECK(guide.predictor().single_calls() == visited);
  CHECK(guide.predictor().batch_calls() == 0);
}

TEST_CASE("nn value: a value that grows with speed makes the search accelerate", "[lanefree][nn]") {
  // value = vx of the leaf state: the best root child is a hardest-acceleration action (5 m/s^2).
  const nn::Mlp net = value_network(1.0f, 0.0f);
  Planner planner(puct_config(300));
  NetworkGuide guide(net, planner.domain(), LeafEvaluation::network);
  lfmcts::DefaultRng rng(3);
  const Decision d = planner.decide(free_scene, rng, guide, guide);
  CHECK(d.ax_mps2 == 5.0);
  // The chosen child's Q is the mean vx of the leaves below it, all faster than the ego now.
  CHECK(d.q > 27.0);
  // The same network with a negative weight prefers braking.
  const nn::Mlp slow = value_network(-1.0f, 0.0f);
  NetworkGuide slow_guide(slow, planner.domain(), LeafEvaluation::network);
  const Decision b = planner.decide(free_scene, rng, slow_guide, slow_guide);
  CHECK(b.ax_mps2 == -5.0);
}

TEST_CASE("nn value: mixed evaluation at lambda 0 is the rollout search, at lambda 1 the network's",
          "[lanefree][nn]") {
  const nn::Mlp net = value_network(1.0f, -20.0f);
  Planner planner(puct_config(150));
  auto fingerprint = [&] {
    std::vector<double> f;
    for (const auto& node : planner.nodes()) {
      f.push_back(node.visits);
      f.push_back(node.value_sum);
    }
    return f;
  };
  // lambda = 0: 0 * v + 1 * rollout is the rollout, bit for bit, and the priors are the same
  // (uniform here), so the tree equals the plain memoized-prior search with the same engine.
  NetworkGuide mixed0(net, planner.domain(), LeafEvaluation::mixed, 0.0);
  lfmcts::DefaultRng rng_a(9);
  planner.decide(free_scene, rng_a, mixed0, mixed0);
  const auto tree_mixed0 = fingerprint();
  NetworkPrior prior(net, planner.domain(), PriorForm::memoized);
  lfmcts::DefaultRng rng_b(9);
  planner.decide(free_scene, rng_b, prior);
  CHECK(fingerprint() == tree_mixed0);
  CHECK(rng_a == rng_b);
  // lambda = 1: the rollout is drawn but weighs nothing: the network's tree, engine advanced.
  NetworkGuide mixed1(net, planner.domain(), LeafEvaluation::mixed, 1.0);
  lfmcts::DefaultRng rng_c(9);
  planner.decide(free_scene, rng_c, mixed1, mixed1);
  const auto tree_mixed1 = fingerprint();
  NetworkGuide network(net, planner.domain(), LeafEvaluation::network);
  lfmcts::DefaultRng rng_d(9);
  planner.decide(free_scene, rng_d, network, network);
  CHECK(fingerprint() == tree_mixed1);
  CHECK_FALSE(rng_c == rng_d);
  // lambda = 0.5: each leaf value is halfway, so the root's mean is the mean of the two parts.
  NetworkGuide half(net, planner.domain(), LeafEvaluation::mixed, 0.5);
  lfmcts::DefaultRng rng_e(9);
  const Decision h = planner.decide(free_scene, rng_e, half, half);
  CHECK(h.search->root_value < tree_mixed1[1] / tree_mixed1[0]);  // below the network's mean
}

TEST_CASE("nn value: leaf evaluation needs a value head and a mix between 0 and 1",
          "[lanefree][nn]") {
  using Catch::Contains;
  const nn::Mlp with_head = value_network(1.0f, 0.0f);
  const nn::Mlp no_head(with_head.layers(), with_head.input_mean(), with_head.input_scale());
  LaneFreeDomain domain(MdpParams{});
  CHECK_THROWS_WITH(NetworkGuide(no_head, domain, LeafEvaluation::network),
                    Contains("needs a network with a value head"));
  CHECK_NOTHROW(NetworkGuide(no_head, domain, LeafEvaluation::rollout));
  CHECK_THROWS_WITH(NetworkGuide(with_head, domain, LeafEvaluation::mixed, 1.5),
                    Contains("value_mix = 1.5"));
}
