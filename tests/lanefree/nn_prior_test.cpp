// Tests of lanefree/nn_prior.hpp: the network as the search's prior in its three forms, and the
// greedy network policy. The network is a small randomly initialised one (62 -> 32 -> 15):
// these tests are about the plumbing, not about a trained model.
#include <algorithm>
#include <array>
#include <catch2/catch.hpp>
#include <lfmcts/lanefree/nn_prior.hpp>
#include <lfmcts/lanefree/planner.hpp>
#include <lfmcts/nn/train.hpp>
#include <memory>
#include <vector>

using namespace lfmcts::lanefree;

namespace {
/// A random 62 -> 32 -> 15 network whose inputs are scaled to about unit size, so that its
/// outputs are spread probabilities rather than a saturated one-hot.
lfmcts::nn::Mlp small_network(std::uint64_t seed = 5) {
  lfmcts::nn::Rng rng(seed);
  const lfmcts::nn::Mlp raw = lfmcts::nn::make_initialised_mlp({62, 32, 15}, rng);
  Eigen::VectorXf mean = Eigen::VectorXf::Zero(62), scale = Eigen::VectorXf::Constant(62, 0.05f);
  for (std::size_t s = 0; s < 9; ++s)
    mean(static_cast<Eigen::Index>(s == 0 ? 1 : 7 * s + 1)) = 27.0f;  // speeds
  return lfmcts::nn::Mlp(raw.layers(), mean, scale);
}

Vehicle car(double px, double py, double vx, double vd, std::uint32_t id) {
  return Vehicle{.px_m = px, .py_m = py, .vx_mps = vx, .desired_speed_mps = vd, .id = id};
}

const std::vector<Vehicle>& neighbours() {
  static const std::vector<Vehicle> v{car(120.0, 5.0, 24.0, 26.0, 1), car(85.0, 3.0, 31.0, 33.0, 2),
                                      car(140.0, 8.0, 27.0, 28.0, 3)};
  return v;
}
const Scene scene{car(100.0, 5.0, 27.0, 30.0, 0), neighbours(), Road{}};

PlannerConfig nn_mcts_config(std::uint64_t iterations) {
  return PlannerConfig{.mdp = {.nudging = true},
                       .search = {.iterations = iterations},
                       .policy = PolicyKind::puct_variant_4};
}
}  // namespace

TEST_CASE("nn prior: single and batched predictions agree for tree states", "[lanefree][nn]") {
  const auto net = small_network();
  LaneFreeDomain domain(MdpParams{});
  const NodeState root = domain.reset(scene);
  std::vector<NodeState> states{root};
  for (lfmcts::Action a = 0; a < action_count; ++a) states.push_back(domain.step(root, a));
  states.push_back(domain.step(states[3], 11));
  NetworkPredictor predictor(net, domain);
  std::vector<float> batch(states.size() * action_count);
  predictor.predict(states, batch);
  for (std::size_t i = 0; i < states.size(); ++i) {
    std::array<float, action_count> single{};
    predictor.predict(states[i], single);
    float sum = 0.0f;
    for (std::size_t a = 0; a < action_count; ++a) {
      CHECK(single[a] == batch[i * action_count + a]);  // row independence: the same bits
      sum += single[a];
    }
    CHECK(sum == Approx(1.0f).epsilon(1e-5));
  }
  // States at different depths see the neighbours at different places: different inputs.
  std::array<float, action_count> a{}, b{};
  predictor.predict(states[1], a);
  predictor.predict(states.back(), b);
  CHECK(a != b);
}

TEST_CASE("nn prior: a NetworkBatch row is its state's prediction in its own domain",
          "[lanefree][nn]") {
  const auto net = small_network();
  // Two searches over different scenes: the same tree state reads different neighbours.
  static const std::vector<Vehicle> other{car(112.0, 6.0, 20.0, 22.0, 7)};
  const Scene second{car(100.0, 5.0, 27.0, 30.0, 0), other, Road{}};
  LaneFreeDomain first_domain(MdpParams{}), second_domain(MdpParams{});
  const NodeState a = first_domain.reset(scene);
  const NodeState b = second_domain.reset(second);
  const NodeState a_child = first_domain.step(a, 3);
  using Request = lfmcts::ExpansionRequest<NodeState>;
  auto request = [](const NodeState& s) { return Request{s, 0, {}, 0, {}, 0}; };
  // Row 3 is row 0's state read in the second domain.
  const std::vector<Request> requests{request(a), request(b), request(a_child), request(a)};
  const std::vector<const LaneFreeDomain*> domains{&first_domain, &second_domain};
  const std::vector<std::size_t> searches{0, 1, 0, 1};
  std::vector<float> out(4 * action_count);
  NetworkBatch batch(net);
  batch.predict(domains, requests, searches, out);
  CHECK(batch.calls() == 1);
  CHECK(batch.rows() == 4);
  NetworkPredictor first(net, first_domain), second_predictor(net, second_domain);
  for (std::size_t k = 0; k < 4; ++k) {
    std::array<float, action_count> alone{};
    (searches[k] == 0 ? first : second_predictor).predict(requests[k].state, alone);
    for (std::size_t i = 0; i < action_count; ++i)
      CHECK(out[k * action_count + i] == alone[i]);  // row independence: the same bits
  }
  CHECK(!std::equal(out.begin(), out.begin() + action_count, out.begin() + 3 * action_count));
  batch.predict(domains, std::span<const Request>(requests).first(1),
                std::span<const std::size_t>(searches).first(1),
                std::span<float>(out).first(action_count));
  CHECK(batch.calls() == 2);
  CHECK(batch.rows() == 5);
}

TEST_CASE("nn prior: the three forms give the same search", "[lanefree][nn]") {
  const auto net = small_network();
  std::vector<std::vector<lfmcts::NodeStats>> trees;
  std::vector<lfmcts::Action> actions;
  for (PriorForm form : {PriorForm::memoized, PriorForm::batched, PriorForm::precomputed}) {
    Planner planner(nn_mcts_config(300));
    NetworkPrior prior(net, planner.domain(), form);
    lfmcts::DefaultRng rng(17);
    const Decision d = planner.decide(scene, rng, prior);
    actions.push_back(d.action);
    trees.emplace_back(planner.nodes().begin(), planner.nodes().end());
    const auto& p = prior.predictor();
    std::size_t expanded = 0, deep = 0;
    for (const auto& n : trees.back()) {
      expanded += n.child_count > 0;
      deep += n.child_count > 0 && n.depth >= 3;
    }
    switch (form) {
      case PriorForm::memoized:
        CHECK(p.single_calls() == expanded);
        CHECK(p.batch_calls() == 0);
        break;
      case PriorForm::batched:
        CHECK(p.single_calls() == 1);
        CHECK(p.batch_calls() == expanded);
        CHECK(p.batch_states() == 15 * expanded);
        break;
      case PriorForm::precomputed:
        CHECK(p.batch_calls() == 1);
        CHECK(p.batch_states() == 241);
        CHECK(p.single_calls() == deep);
        break;
    }
  }
  for (std::size_t f = 1; f < trees.size(); ++f) {
    REQUIRE(trees[f].size() == trees[0].size());
    CHECK(actions[f] == actions[0]);
    for (std::size_t i = 0; i < trees[0].size(); ++i) {
      // The network's rows are batch-independent (docs/nn.md): batched and single forward
      // passes give the same bits, so the forms build the same tree exactly.
      REQUIRE(trees[f][i].prior == trees[0][i].prior);
      REQUIRE(trees[f][i].visits == trees[0][i].visits);
      REQUIRE(trees[f][i].value_sum == trees[0][i].value_sum);
    }
  }
}

TEST_CASE("nn prior: the greedy policy takes the network's most probable action",
          "[lanefree][nn]") {
  const auto net = small_network(9);
  GreedyNetworkPolicy greedy(net);
  std::array<float, action_count> p{};
  const lfmcts::Action a = greedy.decide(scene, p);
  for (float x : p) CHECK(x <= p[a]);
  // The same as encoding the root and predicting by hand.
  std::array<float, feature_count> features{};
  encode_scene_features(scene, MdpParams{}, features);
  lfmcts::nn::Workspace ws;
  std::array<float, action_count> q{};
  net.predict(features, q, ws);
  for (std::size_t i = 0; i < action_count; ++i) CHECK(q[i] == Approx(p[i]).epsilon(1e-6));
}

TEST_CASE("nn prior: a network of the wrong shape is rejected", "[lanefree][nn]") {
  lfmcts::nn::Rng rng(1);
  const auto wrong_in = lfmcts::nn::make_initialised_mlp({61, 8, 15}, rng);
  const auto wrong_out = lfmcts::nn::make_initialised_mlp({62, 8, 14}, rng);
  LaneFreeDomain domain(MdpParams{});
  using Catch::Matchers::Contains;
  CHECK_THROWS_WITH(NetworkPredictor(wrong_in, domain), Contains("61 inputs"));
  CHECK_THROWS_WITH(GreedyNetworkPolicy(wrong_out), Contains("14 outputs"));
  CHECK(parse_prior_form("batched") == PriorForm::batched);
  CHECK_THROWS_WITH(parse_prior_form("eager"), Contains("allowed memoized, batched, precomputed"));
}

TEST_CASE("nn prior: a network of the boundary set sees the road ahead", "[lanefree][nn]") {
  using Catch::Matchers::Contains;
  lfmcts::nn::Rng rng(11);
  lfmcts::nn::Mlp net = lfmcts::nn::make_initialised_mlp({68, 16, 15}, rng);
  LaneFreeDomain domain(MdpParams{});
  // 68 inputs without the name are not the paper's 62, and the name needs the 68 inputs.
  CHECK_THROWS_WITH(NetworkPredictor(net, domain), Contains("needs 62 features (the paper set)"));
  net.set_input_features("boundaries");
  CHECK(feature_set_of(net) == FeatureSet::boundaries);
  lfmcts::nn::Mlp paper_sized = lfmcts::nn::make_initialised_mlp({62, 16, 15}, rng);
  paper_sized.set_input_features("boundaries");
  CHECK_THROWS_WITH(GreedyNetworkPolicy(paper_sized),
                    Contains("needs 68 features (the boundaries set)"));
  paper_sized.set_input_features("lanes");
  CHECK_THROWS_WITH(GreedyNetworkPolicy(paper_sized),
                    Contains("input_features is \"lanes\"; allowed paper, boundaries"));

  // Its prediction is the network's on the 68 features, and a narrowing ahead changes it.
  auto profile = std::make_shared<const RoadProfile>(
      std::vector<RoadPoint>{{0.0, 0.0, 10.2}, {110.0, 0.0, 10.2}, {140.0, 0.0, 6.8}});
  const Road narrowing{.length_m = 500.0, .width_m = 10.2, .profile = profile};
  const std::vector<Vehicle> none;
  const Vehicle ego{.px_m = 100.0, .py_m = 5.0, .vx_mps = 25.0, .desired_speed_mps = 30.0};
  NetworkPredictor predictor(net, domain);
  CHECK(predictor.feature_set() == FeatureSet::boundaries);
  std::array<float, 68> features{};
  std::array<float, action_count> p{}, q{}, flat{};
  const NodeState root = domain.reset(Scene{ego, none, narrowing});
  predictor.predict(root, p);
  encode_features(domain, root, features, FeatureSet::boundaries);
  lfmcts::nn::Workspace ws;
  net.predict(features, q, ws);
  for (std::size_t i = 0; i < action_count; ++i) CHECK(p[i] == q[i]);
  predictor.predict(domain.reset(Scene{ego, none, Road{}}), flat);
  CHECK_FALSE(std::equal(p.begin(), p.end(), flat.begin()));
  GreedyNetworkPolicy greedy(net);
  std::array<float, action_count> g{};
  greedy.decide(Scene{ego, none, narrowing}, g);
  for (std::size_t i = 0; i < action_count; ++i) CHECK(g[i] == p[i]);
}
