// Tests of lanefree/features.hpp: layout, nearest choice, virtual neighbours, depth, batches.
#include <array>
#include <catch2/catch.hpp>
#include <lfmcts/lanefree/features.hpp>
#include <memory>
#include <string>
#include <vector>

using namespace lfmcts::lanefree;
namespace fi = feature_index;

namespace {
Vehicle car(double px, double py, double vx, std::uint32_t id, double vd = 30.0) {
  return Vehicle{.px_m = px,
                 .py_m = py,
                 .vx_mps = vx,
                 .vy_mps = 0.0,
                 .length_m = 3.5,
                 .width_m = 1.6,
                 .desired_speed_mps = vd,
                 .id = id};
}
void check_virtual(const std::array<float, 62>& f, std::size_t slot, float dx, float ego_vx) {
  const std::size_t o = fi::slot(slot);
  CHECK(f[o + fi::dx] == dx);
  CHECK(f[o + fi::dy] == 0.0f);
  CHECK(f[o + fi::vx] == ego_vx);
  CHECK(f[o + fi::vy] == 0.0f);
  CHECK(f[o + fi::w] == 0.0f);
  CHECK(f[o + fi::l] == 0.0f);
  CHECK(f[o + fi::vd] == 0.0f);
}
}  // namespace

TEST_CASE("features: 62 values, ego block and empty road", "[lanefree][features]") {
  STATIC_REQUIRE(feature_count == 62);
  STATIC_REQUIRE(fi::slot(0) == 6);
  STATIC_REQUIRE(fi::slot(4) == 34);
  STATIC_REQUIRE(fi::slot(7) + neighbour_feature_count == 62);
  LaneFreeDomain d;
  const std::vector<Vehicle> none;
  Vehicle ego = car(100.0, 4.5, 27.0, 0, 31.0);
  ego.vy_mps = -0.25;
  ego.width_m = 1.75;
  ego.length_m = 4.0;
  const NodeState root = d.reset(Scene{ego, none, Road{}});
  std::array<float, 62> f{};
  encode_features(d, root, f);
  CHECK(f[fi::ego_py] == 4.5f);
  CHECK(f[fi::ego_vx] == 27.0f);
  CHECK(f[fi::ego_vy] == -0.25f);
  CHECK(f[fi::ego_w] == 1.75f);
  CHECK(f[fi::ego_l] == 4.0f);
  CHECK(f[fi::ego_vd] == 31.0f);
  for (std::size_t s = 0; s < 4; ++s) check_virtual(f, s, 50.0f, 27.0f);
  for (std::size_t s = 4; s < 8; ++s) check_virtual(f, s, -50.0f, 27.0f);
  std::array<float, 61> small{};
  CHECK_THROWS_AS(encode_features(d, root, small), std::length_error);
}

TEST_CASE("features: the 4 nearest on each side, nearest first", "[lanefree][features]") {
  // Front at dx 40, 10, 30, 0 (level: front), 20, 45; back at -5, -35, -15, -51 (out), -25.
  const std::vector<Vehicle> others{
      car(140.0, 2.0, 20.0, 1), car(110.0, 3.0, 21.0, 2), car(130.0, 4.0, 22.0, 3),
      car(100.0, 8.0, 23.0, 4), car(120.0, 6.0, 24.0, 5), car(145.0, 7.0, 25.0, 6),
      car(95.0, 1.0, 26.0, 7),  car(65.0, 2.5, 27.0, 8),  car(85.0, 3.5, 28.0, 9),
      car(49.0, 4.0, 29.0, 10), car(75.0, 9.0, 30.0, 11)};
  for (bool nudging : {true, false}) {
    LaneFreeDomain d(MdpParams{.nudging = nudging});
    const NodeState root = d.reset(Scene{car(100.0, 5.0, 25.0, 0), others, Road{}});
    std::array<float, 62> f{};
    encode_features(d, root, f);
    const float front_dx[4] = {0.0f, 10.0f, 20.0f, 30.0f};
    const float front_vx[4] = {23.0f, 21.0f, 24.0f, 22.0f};
    const float back_dx[4] = {-5.0f, -15.0f, -25.0f, -35.0f};
    const float back_dy[4] = {-4.0f, -1.5f, 4.0f, -2.5f};
    for (std::size_t s = 0; s < 4; ++s) {
      CHECK(f[fi::slot(s) + fi::dx] == front_dx[s]);
      CHECK(f[fi::slot(s) + fi::vx] == front_vx[s]);
      CHECK(f[fi::slot(s) + fi::w] == 1.6f);
      CHECK(f[fi::slot(s) + fi::l] == 3.5f);
      CHECK(f[fi::slot(s) + fi::vd] == 30.0f);
      CHECK(f[fi::slot(4 + s) + fi::dx] == back_dx[s]);
      CHECK(f[fi::slot(4 + s) + fi::dy] == back_dy[s]);
    }
  }
}

TEST_CASE("features: ties keep scene order, virtual slots fill the rest", "[lanefree][features]") {
  const std::vector<Vehicle> others{car(110.0, 2.0, 20.0, 1), car(110.0, 8.0, 21.0, 2),
                                    car(90.0, 2.0, 22.0, 3)};
  LaneFreeDomain d;
  const NodeState root = d.reset(Scene{car(100.0, 5.0, 25.0, 0), others, Road{}});
  std::array<float, 62> f{};
  encode_features(d, root, f);
  CHECK(f[fi::slot(0) + fi::vx] == 20.0f);
  CHECK(f[fi::slot(1) + fi::vx] == 21.0f);
  check_virtual(f, 2, 50.0f, 25.0f);
  check_virtual(f, 3, 50.0f, 25.0f);
  CHECK(f[fi::slot(4) + fi::dx] == -10.0f);
  for (std::size_t s = 5; s < 8; ++s) check_virtual(f, s, -50.0f, 25.0f);
}

TEST_CASE("features: neighbours predicted at the node's depth - batch equals singles",
          "[lanefree][features]") {
  // A neighbour 8 m behind at +8 m/s relative passes the ego after 4 steps (1 s).
  const std::vector<Vehicle> others{car(92.0, 2.0, 33.0, 1), car(140.0, 8.0, 25.0, 2)};
  LaneFreeDomain d;
  const NodeState root = d.reset(Scene{car(100.0, 5.0, 25.0, 0), others, Road{}});
  std::vector<NodeState> states{root};
  for (int k = 0; k < 6; ++k) states.push_back(d.step(states.back(), neutral_action));
  std::vector<float> batch(states.size() * 62);
  encode_features(d, states, batch);
  for (std::size_t k = 0; k < states.size(); ++k) {
    std::array<float, 62> one{};
    encode_features(d, states[k], one);
    for (std::size_t i = 0; i < 62; ++i) CHECK(batch[k * 62 + i] == one[i]);
    const double rel = -8.0 + 8.0 * (static_cast<double>(k) * 0.25);  // dx of the fast one
    if (rel >= 0.0) {
      CHECK(one[fi::slot(0) + fi::dx] == static_cast<float>(rel));  // now in front, nearest
      CHECK(one[fi::slot(1) + fi::dx] == 40.0f);
      check_virtual(one, 4, -50.0f, 25.0f);
    } else {
      CHECK(one[fi::slot(4) + fi::dx] == static_cast<float>(rel));
      CHECK(one[fi::slot(0) + fi::dx] == 40.0f);
    }
  }
  // The ego block comes from the node state.
  const NodeState fast = d.step(root, 13);  // accelerate-hard/straight
  std::array<float, 62> g{};
  encode_features(d, fast, g);
  CHECK(g[fi::ego_vx] == 26.25f);
  CHECK(g[fi::slot(0) + fi::dx] == static_cast<float>(140.0 + 25.0 * 0.25 - fast.px_m));
  std::vector<float> short_buffer(62 * states.size() - 1);
  CHECK_THROWS_AS(encode_features(d, states, short_buffer), std::length_error);
}

TEST_CASE("features: scene helper equals the domain path", "[lanefree][features]") {
  const std::vector<Vehicle> others{car(110.0, 2.0, 20.0, 1), car(80.0, 8.0, 21.0, 2)};
  const Scene scene{car(100.0, 5.0, 25.0, 0), others, Road{}};
  std::array<float, 62> a{}, b{};
  encode_scene_features(scene, MdpParams{.nudging = false}, a);
  LaneFreeDomain d;
  encode_features(d, d.reset(scene), b);
  CHECK(a == b);
}

TEST_CASE("features: the boundary set adds the distances to both boundaries ahead",
          "[lanefree][features]") {
  STATIC_REQUIRE(feature_count_of(FeatureSet::paper) == 62);
  STATIC_REQUIRE(feature_count_of(FeatureSet::boundaries) == 68);
  STATIC_REQUIRE(fi::right_boundary(0) == 62);
  STATIC_REQUIRE(fi::left_boundary(2) == 67);
  // Constant from x = 0 to 100, then the left boundary closes from 10.2 to 6.8 m at x = 140.
  auto profile = std::make_shared<const RoadProfile>(
      std::vector<RoadPoint>{{0.0, 0.0, 10.2}, {100.0, 0.0, 10.2}, {140.0, 0.0, 6.8}});
  const Road narrowing{.length_m = 500.0, .width_m = 10.2, .profile = profile};
  const std::vector<Vehicle> others{car(130.0, 3.0, 20.0, 1)};
  LaneFreeDomain d;
  const NodeState root = d.reset(Scene{car(100.0, 5.0, 25.0, 0), others, narrowing});
  std::array<float, 68> f{};
  encode_features(d, root, f, FeatureSet::boundaries);
  std::array<float, 62> paper{};
  encode_features(d, root, paper);
  for (std::size_t i = 0; i < 62; ++i) CHECK(f[i] == paper[i]);
  // By hand, the ego's centre at y = 5: at x = 100 the road is [0, 10.2]; at 125, 25/40 of
  // the way, the left boundary is at 10.2 - 0.625 * 3.4 = 8.075; from 140 on it is 6.8.
  CHECK(f[fi::right_boundary(0)] == 5.0f);
  CHECK(f[fi::left_boundary(0)] == Approx(5.2f));
  CHECK(f[fi::right_boundary(1)] == 5.0f);
  CHECK(f[fi::left_boundary(1)] == Approx(3.075f));
  CHECK(f[fi::right_boundary(2)] == 5.0f);
  CHECK(f[fi::left_boundary(2)] == Approx(1.8f));
  std::array<float, 67> small{};
  CHECK_THROWS_AS(encode_features(d, root, small, FeatureSet::boundaries), std::length_error);

  // A state 4 steps down the tree at 25 m/s is 25 m on (x = 125): the look-ahead moves along.
  NodeState s = root;
  for (int k = 0; k < 4; ++k) s = d.step(s, 7);  // the neutral action keeps speed and line
  REQUIRE(s.px_m == Approx(125.0));
  encode_features(d, s, f, FeatureSet::boundaries);
  CHECK(f[fi::left_boundary(0)] == Approx(3.075f));
  CHECK(f[fi::left_boundary(1)] == Approx(1.8f));
  CHECK(f[fi::left_boundary(2)] == Approx(1.8f));

  // On the paper's road of constant width W the distances are py and W - py at every d.
  const NodeState flat = d.reset(Scene{car(100.0, 3.5, 25.0, 0), others, Road{}});
  encode_features(d, flat, f, FeatureSet::boundaries);
  for (std::size_t k = 0; k < boundary_lookahead_m.size(); ++k) {
    CHECK(f[fi::right_boundary(k)] == 3.5f);
    CHECK(f[fi::left_boundary(k)] == Approx(6.7f));
  }
  CHECK(parse_feature_set("boundaries") == FeatureSet::boundaries);
  CHECK(std::string(to_string(FeatureSet::paper)) == "paper");
  CHECK_THROWS_WITH(parse_feature_set("lanes"), Catch::Contains("allowed paper, boundaries"));
}
