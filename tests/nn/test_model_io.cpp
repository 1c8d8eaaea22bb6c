// Tests of nn/model_io.hpp: exact round trip, and every kind of bad model file rejected with a
// message that names the problem.
#include <lfmcts/nn/model_io.hpp>
#include <lfmcts/nn/rng.hpp>
#include <lfmcts/nn/train.hpp>

#include <catch2/catch.hpp>

#include <bit>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>

#include <unistd.h>

using namespace lfmcts::nn;
namespace fs = std::filesystem;

namespace {

fs::path scratch_dir() {
  // One folder per process: ctest runs each test case as a process of its own, in parallel.
  const fs::path dir =
      fs::temp_directory_path() / ("lfmcts_nn_test_model_io_" + std::to_string(getpid()));
  fs::create_directories(dir);
  return dir;
}

Mlp test_network(const std::vector<Eigen::Index>& sizes = {62, 20, 12, 15}) {
  Rng rng(42);
  Mlp net = make_initialised_mlp(sizes, rng);
  // Awkward floats: tiny, huge, negative zero, non-round values, denormals.
  auto& w = net.mutable_layers()[0].weights;
  if (w.cols() < 6) return net;
  w(0, 0) = 1e-38f;
  w(0, 1) = -3.4e38f;
  w(0, 2) = -0.0f;
  w(0, 3) = 0.1f;
  w(0, 4) = std::numeric_limits<float>::denorm_min();
  w(0, 5) = 1.0f / 3.0f;
  net.mutable_layers()[1].bias.setConstant(0.7f);
  Eigen::VectorXf mean(sizes[0]), scale(sizes[0]);
  for (Eigen::Index i = 0; i < sizes[0]; ++i) {
    mean(i) = static_cast<float>(rng.uniform(-10, 10));
    scale(i) = static_cast<float>(rng.uniform(0.01, 3));
  }
  return Mlp(net.layers(), mean, scale);
}

bool bitwise_equal(const Eigen::MatrixXf& a, const Eigen::MatrixXf& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) return false;
  for (Eigen::Index k = 0; k < a.size(); ++k)
    if (std::bit_cast<std::uint32_t>(a.data()[k]) != std::bit_cast<std::uint32_t>(b.data()[k]))
      return false;
  return true;
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

// Loading the model given as JSON must fail with a message containing `needle`.
void expect_rejected(const nlohmann::json& doc, const std::string& needle,
                     const ModelExpectations& expect = {}) {
  const fs::path path = scratch_dir() / "bad.json";
  write_text(path, doc.dump());
  INFO("expected a message containing: " << needle);
  CHECK_THROWS_AS(load(path, expect), ModelFormatError);
  CHECK_THROWS_WITH(load(path, expect), Catch::Contains(needle));
}

}  // namespace

TEST_CASE("model_io: save then load is bit-exact", "[nn][model_io]") {
  const Mlp net = test_network();
  const fs::path path = scratch_dir() / "model.json";
  save(net, path, {{"note", "test"}});
  const Mlp back = load(path, {.input_size = 62, .output_size = 15});
  REQUIRE(back.layer_sizes() == net.layer_sizes());
  CHECK(bitwise_equal(back.input_mean(), net.input_mean()));
  CHECK(bitwise_equal(back.input_scale(), net.input_scale()));
  for (std::size_t l = 0; l < net.layers().size(); ++l) {
    CHECK(bitwise_equal(back.layers()[l].weights, net.layers()[l].weights));
    CHECK(bitwise_equal(back.layers()[l].bias, net.layers()[l].bias));
    CHECK(back.layers()[l].activation == net.layers()[l].activation);
  }
  Rng rng(1);
  Eigen::MatrixXf x(62, 9);
  for (Eigen::Index k = 0; k < x.size(); ++k) x.data()[k] = static_cast<float>(rng.uniform(-5, 5));
  Workspace w1, w2;
  const Eigen::MatrixXf p1 = net.forward(x, w1);
  const Eigen::MatrixXf p2 = back.forward(x, w2);
  CHECK(bitwise_equal(p1, p2));
  // No temporary file is left next to the model.
  for (const auto& entry : fs::directory_iterator(scratch_dir()))
    CHECK(entry.path().filename().string().find(".tmp-") == std::string::npos);
  // Metadata is kept.
  std::ifstream in(path);
  CHECK(nlohmann::json::parse(in)["metadata"]["note"] == "test");
}

TEST_CASE("model_io: a network that names its inputs is version 3, with or without a value head",
          "[nn][model_io]") {
  Mlp net = test_network({6, 5, 3});
  REQUIRE(to_json(net)["version"] == 1);
  REQUIRE_FALSE(to_json(net).contains("input_features"));
  net.set_input_features("boundaries");
  const nlohmann::json doc = to_json(net);
  CHECK(doc["version"] == 3);
  CHECK(doc["input_features"] == "boundaries");
  CHECK_FALSE(doc.contains("value_head"));
  const Mlp back = from_json(doc);
  CHECK(back.input_features() == "boundaries");
  CHECK_FALSE(back.has_value_head());
  CHECK(bitwise_equal(back.layers()[0].weights, net.layers()[0].weights));

  Mlp::Layer head;
  head.weights = Eigen::MatrixXf::Constant(1, 5, 0.25f);
  head.bias = Eigen::VectorXf::Constant(1, -0.5f);
  head.activation = Activation::linear;
  Mlp valued(net.layers(), net.input_mean(), net.input_scale(), head);
  REQUIRE(valued.has_value_head());
  REQUIRE(to_json(valued)["version"] == 2);
  valued.set_input_features("boundaries");
  const Mlp valued_back = from_json(to_json(valued));
  CHECK(to_json(valued)["version"] == 3);
  CHECK(valued_back.has_value_head());
  CHECK(valued_back.input_features() == "boundaries");
  CHECK(bitwise_equal(valued_back.value_head().weights, valued.value_head().weights));
  // Versions 1 and 2 do not name their inputs: a stray field there is not read.
  nlohmann::json v2 = to_json(test_network({6, 5, 3}));
  v2["input_features"] = "boundaries";
  CHECK(from_json(v2).input_features().empty());
}

TEST_CASE("model_io: bad model files are rejected with a message naming the problem",
          "[nn][model_io]") {
  const nlohmann::json good = to_json(test_network({4, 3, 2}));
  REQUIRE_NOTHROW(from_json(good));

  SECTION("unreadable, malformed or truncated") {
    CHECK_THROWS_WITH(load(scratch_dir() / "does-not-exist.json"), Catch::Contains("cannot open"));
    const fs::path path = scratch_dir() / "truncated.json";
    const std::string text = good.dump();
    write_text(path, text.substr(0, text.size() / 2));
    CHECK_THROWS_WITH(load(path), Catch::Contains("malformed or truncated JSON"));
    write_text(path, "");
    CHECK_THROWS_WITH(load(path), Catch::Contains("malformed or truncated JSON"));
    expect_rejected(nlohmann::json::array({1, 2}), "top level must be an object");
  }
  SECTION("format and version") {
    auto doc = good;
    doc["format"] = "keras";
    expect_rejected(doc, "\"format\": expected \"lfmcts-mlp\", got \"keras\"");
    doc = good;
    doc["version"] = 4;
    expect_rejected(doc, "\"version\": expected 1, 2 or 3");
    doc = good;
    doc["version"] = 3;  // version 3 names its inputs
    expect_rejected(doc, "missing field \"input_features\"");
    for (const nlohmann::json& bad :
         {nlohmann::json(""), nlohmann::json(7), nlohmann::json(std::string(65, 'x'))}) {
      doc["input_features"] = bad;
      expect_rejected(doc, "\"input_features\": expected a name of 1 to 64 characters");
    }
    doc = good;
    doc["version"] = 2;  // version 2 is version 1 with a value head
    expect_rejected(doc, "missing field \"value_head\"");
    doc = good;
    doc.erase("version");
    expect_rejected(doc, "missing field \"version\"");
  }
  SECTION("missing fields") {
    for (const char* key :
         {"format", "layer_sizes", "activations", "input_normalization", "layers"}) {
      auto doc = good;
      doc.erase(key);
      expect_rejected(doc, std::string("missing field \"") + key + "\"");
    }
    auto doc = good;
    doc["input_normalization"].erase("scale");
    expect_rejected(doc, "missing field \"input_normalization.scale\"");
    doc = good;
    doc["layers"][1].erase("bias");
    expect_rejected(doc, "missing field \"layers[1].bias\"");
  }
  SECTION("wrong shapes and sizes that do not chain") {
    auto doc = good;
    doc["layers"][0]["weights"].erase(0);
    expect_rejected(doc,
                    "\"layers[0].weights\" (rows = layer_sizes[1]): expected 3 entries, got 2");
    doc = good;
    doc["layers"][1]["weights"][0].push_back(0.5);  // 4 columns where layer 0 gives 3
    expect_rejected(
        doc, "\"layers[1].weights[0]\" (columns = layer_sizes[1]): expected 3 entries, got 4");
    doc = good;
    doc["layers"][1]["bias"].push_back(0.0);
    expect_rejected(doc, "\"layers[1].bias\": expected 2 entries, got 3");
    doc = good;
    doc["layer_sizes"] = {4, 5, 2};  // the weights say 3 hidden units
    expect_rejected(doc,
                    "\"layers[0].weights\" (rows = layer_sizes[1]): expected 5 entries, got 3");
    doc = good;
    doc["layers"].erase(1);
    expect_rejected(doc, "\"layers\": expected 2 entries, got 1");
    doc = good;
    doc["layer_sizes"] = {4};
    expect_rejected(doc, "\"layer_sizes\": expected an array of at least 2 sizes");
    doc = good;
    doc["layer_sizes"][1] = 0;
    expect_rejected(doc, "\"layer_sizes[1]\": expected an integer in [1, 1048576], got 0");
    doc = good;
    doc["input_normalization"]["mean"].erase(0);
    expect_rejected(doc, "\"input_normalization.mean\": expected 4 entries, got 3");
    doc = good;
    doc["activations"][0] = "tanh";
    expect_rejected(doc, "\"activations[0]\": expected \"relu\"");
  }
  SECTION("expected input and output sizes") {
    expect_rejected(good, "input size (\"layer_sizes[0]\") is 4, expected 62 features",
                    {.input_size = 62});
    expect_rejected(good, "output size (\"layer_sizes[2]\") is 2, expected 15 actions",
                    {.output_size = 15});
  }
  SECTION("non-finite and non-numeric values") {
    auto doc = good;
    doc["layers"][0]["weights"][1][2] = std::numeric_limits<double>::quiet_NaN();  // dumps as null
    expect_rejected(doc, "\"layers[0].weights[1]\"[2]: expected a number, got null");
    doc = good;
    doc["layers"][1]["bias"][0] = "x";
    expect_rejected(doc, "\"layers[1].bias\"[0]: expected a number, got string");
    doc = good;
    doc["input_normalization"]["scale"][3] = 1e39;
    expect_rejected(doc, "\"input_normalization.scale\"[3]: 1e+39 is out of the float32 range");
    const fs::path path = scratch_dir() / "inf.json";
    std::string text = good.dump();
    const auto at = text.find("\"bias\":[") + 8;
    text.replace(at, text.find_first_of(",]", at) - at, "1e999");
    write_text(path, text);
    CHECK_THROWS_WITH(load(path),
                      Catch::Contains("malformed or truncated JSON") && Catch::Contains("1e999"));
  }
}

namespace {

// The network of a model file computed by hand in double from its JSON, sample by sample: the
// reference for "version 1 files still load and give the same priors".
std::vector<double> reference_forward(const nlohmann::json& doc, const std::vector<double>& x) {
  std::vector<double> a(x.size());
  const auto& mean = doc["input_normalization"]["mean"];
  const auto& scale = doc["input_normalization"]["scale"];
  for (std::size_t i = 0; i < x.size(); ++i)
    a[i] = (x[i] - mean[i].get<double>()) * scale[i].get<double>();
  const auto& layers = doc["layers"];
  for (std::size_t l = 0; l < layers.size(); ++l) {
    const auto& w = layers[l]["weights"];
    std::vector<double> z(w.size());
    for (std::size_t o = 0; o < w.size(); ++o) {
      double sum = layers[l]["bias"][o].get<double>();
      for (std::size_t i = 0; i < a.size(); ++i) sum += w[o][i].get<double>() * a[i];
      z[o] = l + 1 < layers.size() ? std::max(0.0, sum) : sum;
    }
    a = std::move(z);
  }
  const double max = *std::max_element(a.begin(), a.end());
  double total = 0;
  for (double& v : a) total += (v = std::exp(v - max));
  for (double& v : a) v /= total;
  return a;
}

}  // namespace

TEST_CASE(
    "model_io: a version 1 model (the first shipped one) loads and gives the priors "
    "computed by hand",
    "[nn][model_io]") {
  const fs::path path = fs::path(LFMCTS_MODEL_DIR) / "v1-hard-labels.json";
  std::ifstream in(path);
  REQUIRE(in);
  const nlohmann::json doc = nlohmann::json::parse(in);
  REQUIRE(doc["version"] == 1);
  const Mlp net = load(path, {.input_size = 62, .output_size = 15});
  CHECK_FALSE(net.has_value_head());
  Rng rng(7);
  Workspace ws;
  std::vector<float> features(62), priors(15);
  for (int sample = 0; sample < 5; ++sample) {
    std::vector<double> x(62);
    for (int i = 0; i < 62; ++i) {
      features[std::size_t(i)] = static_cast<float>(rng.uniform(-1, 1) * 30);
      x[std::size_t(i)] = features[std::size_t(i)];
    }
    net.predict(features, priors, ws);
    const std::vector<double> expected = reference_forward(doc, x);
    for (int a = 0; a < 15; ++a)
      CHECK(priors[std::size_t(a)] == Approx(expected[std::size_t(a)]).margin(1e-5));
  }
  // Written back without a value head, it stays a version 1 file.
  CHECK(to_json(net)["version"] == 1);
  CHECK_FALSE(to_json(net).contains("value_head"));
}

TEST_CASE("model_io: the shipped model is version 2 with a value head, of the paper's shape",
          "[nn][model_io]") {
  const fs::path path = fs::path(LFMCTS_MODEL_DIR) / "default.json";
  std::ifstream in(path);
  REQUIRE(in);
  const nlohmann::json doc = nlohmann::json::parse(in);
  CHECK(doc["version"] == 2);
  const Mlp net = load(path, {.input_size = 62, .output_size = 15});
  CHECK(net.has_value_head());
  REQUIRE(net.layers().size() == 4);
  CHECK(net.layers()[0].outputs() == 512);
  CHECK(net.layers()[1].outputs() == 256);
  CHECK(net.layers()[2].outputs() == 128);
  // Its priors agree with the hand forward pass too.
  Rng rng(11);
  Workspace ws;
  std::vector<float> features(62), priors(15);
  std::vector<double> x(62);
  for (int i = 0; i < 62; ++i) {
    features[std::size_t(i)] = static_cast<float>(rng.uniform(-1, 1) * 30);
    x[std::size_t(i)] = features[std::size_t(i)];
  }
  net.predict(features, priors, ws);
  const std::vector<double> expected = reference_forward(doc, x);
  for (int a = 0; a < 15; ++a)
    CHECK(priors[std::size_t(a)] == Approx(expected[std::size_t(a)]).margin(1e-5));
}

TEST_CASE("model_io: a value head round-trips bit-exactly as version 2", "[nn][model_io]") {
  const Mlp base = test_network({6, 5, 4, 3});
  Mlp::Layer head;
  head.weights.resize(1, 4);
  head.weights << 0.25f, -1.5f, 1e-38f, 1.0f / 3.0f;
  head.bias.resize(1);
  head.bias << -0.75f;
  head.activation = Activation::linear;
  const Mlp net(base.layers(), base.input_mean(), base.input_scale(), head);
  const fs::path path = scratch_dir() / "value.json";
  save(net, path);
  const nlohmann::json doc = to_json(net);
  CHECK(doc["version"] == 2);
  const Mlp back = load(path);
  REQUIRE(back.has_value_head());
  CHECK(bitwise_equal(back.value_head().weights, head.weights));
  CHECK(bitwise_equal(back.value_head().bias, head.bias));
  // The value output is w_v A_{L-1} + b_v, checked against the last hidden layer by hand.
  Eigen::MatrixXf x(6, 2);
  x << 1, -2, 0.5, 3, -1, 0, 2, 2, 0, 1, -3, 0.25;
  Workspace ws;
  back.forward(x, ws);
  const Eigen::MatrixXf v = back.last_values(ws);
  Eigen::MatrixXf a =
      ((x.array().colwise() - back.input_mean().array()).colwise() * back.input_scale().array())
          .matrix();
  for (std::size_t l = 0; l + 1 < back.layers().size(); ++l)
    a = ((back.layers()[l].weights * a).colwise() + back.layers()[l].bias).cwiseMax(0.0f);
  for (Eigen::Index j = 0; j < 2; ++j)
    CHECK(v(0, j) == Approx((head.weights * a.col(j))(0) + head.bias(0)).margin(1e-5));
  std::vector<float> features(x.data(), x.data() + x.size()), p(6), values(2);
  back.predict(features, p, values, ws);
  CHECK(values[0] == v(0, 0));
  CHECK(values[1] == v(0, 1));
  // predict() without a value buffer skips the value head: its probabilities are the same, and
  // the workspace then has no values to give.
  std::vector<float> p_only(6);
  back.predict(features, p_only, ws);
  CHECK(p_only == p);
  CHECK_THROWS_WITH(back.last_values(ws), Catch::Contains("computed no values"));

  SECTION("bad value heads are named") {
    auto bad = doc;
    bad["value_head"]["weights"][0].erase(0);
    expect_rejected(bad,
                    "\"value_head.weights[0]\" (columns = layer_sizes[2]): expected 4 entries");
    bad = doc;
    bad["value_head"]["weights"].push_back(bad["value_head"]["weights"][0]);
    expect_rejected(bad, "\"value_head.weights\": expected 1 entries, got 2");
    bad = doc;
    bad["value_head"].erase("bias");
    expect_rejected(bad, "missing field \"value_head.bias\"");
    bad = doc;
    bad["value_head"]["bias"][0] = nullptr;
    expect_rejected(bad, "\"value_head.bias\"[0]: expected a number, got null");
  }
  SECTION("a network without a value head refuses the value calls") {
    Workspace w2;
    base.forward(x, w2);
    CHECK_THROWS_AS(base.last_values(w2), std::logic_error);
    CHECK_THROWS_AS(base.predict(features, p, values, w2), std::invalid_argument);
  }
}
