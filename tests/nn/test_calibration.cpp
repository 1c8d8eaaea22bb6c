// Tests of nn/calibration.hpp on cases binned by hand.
#include <lfmcts/nn/calibration.hpp>
#include <lfmcts/nn/train.hpp>

#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>

#include <unistd.h>

using namespace lfmcts::nn;

TEST_CASE("calibration: a hand-binned case", "[nn][calibration]") {
  // Confidences are exact binary fractions so the bin edges are unambiguous.
  Eigen::MatrixXf p(4, 6);
  p.col(0) << 0.25f, 0.25f, 0.25f, 0.25f;   // label 0, tie -> predicted 0, hit, conf 0.25 -> bin 3
  p.col(1) << 0.5f, 0.25f, 0.125f, 0.125f;  // label 1, predicted 0, miss, conf 0.5 -> bin 5
  p.col(2) << 0.125f, 0.75f, 0.125f, 0.0f;  // label 1, hit, conf 0.75 -> bin 8
  p.col(3) << 0.0f, 0.0f, 1.0f, 0.0f;       // label 2, hit, conf 1 -> bin 10
  p.col(4) << 0.375f, 0.5f, 0.125f, 0.0f;   // label 1, hit, conf 0.5 -> bin 5 (upper edge)
  p.col(5) << 0.0f, 0.0f, 0.0f, 0.0f;       // label 3, predicted 0, miss, conf 0 -> bin 1
  const std::vector<int> labels{0, 1, 1, 2, 1, 3};
  const CalibrationReport r = calibrate(p, labels, 10);

  REQUIRE(r.bins.size() == 10);
  CHECK(r.samples == 6);
  CHECK(r.accuracy == Approx(4.0 / 6));
  CHECK(r.mean_confidence == Approx(3.0 / 6));
  const std::size_t counts[10] = {1, 0, 1, 0, 2, 0, 0, 1, 0, 1};
  for (int b = 0; b < 10; ++b) {
    INFO("bin " << b);
    CHECK(r.bins[std::size_t(b)].count == counts[b]);
    CHECK(r.bins[std::size_t(b)].lower == Approx(b / 10.0));
    CHECK(r.bins[std::size_t(b)].upper == Approx((b + 1) / 10.0));
  }
  CHECK(r.bins[0].mean_confidence == 0.0);
  CHECK(r.bins[0].accuracy == 0.0);
  CHECK(r.bins[2].mean_confidence == 0.25);
  CHECK(r.bins[2].accuracy == 1.0);
  CHECK(r.bins[4].mean_confidence == 0.5);
  CHECK(r.bins[4].accuracy == 0.5);
  CHECK(r.bins[7].accuracy == 1.0);
  CHECK(r.bins[9].mean_confidence == 1.0);
  // ECE = (1*|0-0| + 1*|1-0.25| + 2*|0.5-0.5| + 1*|1-0.75| + 1*|1-1|) / 6 = 1/6.
  CHECK(r.expected_calibration_error == Approx(1.0 / 6));
  CHECK(r.max_calibration_error == Approx(0.75));
  const double nll = -(std::log(0.25) + std::log(0.25) + std::log(0.75) + std::log(1.0) +
                       std::log(0.5) + std::log(1e-45)) /
                     6;
  CHECK(r.mean_nll == Approx(nll));

  const nlohmann::json j = to_json(r);
  CHECK(j["format"] == "lfmcts-calibration");
  CHECK(j["reliability_diagram"].size() == 10);
  CHECK(j["reliability_diagram"][4]["count"] == 2);
  CHECK(j["confidence_histogram"]["counts"][4] == 2);
  CHECK(j["confidence_histogram"]["bin_edges"].size() == 11);
  CHECK(j["expected_calibration_error"].get<double>() == Approx(1.0 / 6));

  const auto path = std::filesystem::temp_directory_path() /
                    ("lfmcts_nn_calibration_" + std::to_string(getpid()) + ".json");
  write_calibration_report(path, r);
  std::ifstream in(path);
  CHECK(nlohmann::json::parse(in)["samples"] == 6);
}

TEST_CASE("calibration: perfectly calibrated and empty inputs", "[nn][calibration]") {
  // Two classes, confidence 0.75 each, 3 of 4 correct: ECE 0.
  Eigen::MatrixXf p(2, 4);
  p << 0.75f, 0.75f, 0.75f, 0.25f, 0.25f, 0.25f, 0.25f, 0.75f;
  const std::vector<int> labels{0, 0, 1, 1};
  const auto r = calibrate(p, labels);
  CHECK(r.accuracy == 0.75);
  CHECK(r.expected_calibration_error == Approx(0.0).margin(1e-12));
  CHECK(r.bins[7].count == 4);

  const auto empty = calibrate(Eigen::MatrixXf(3, 0), std::vector<int>{});
  CHECK(empty.samples == 0);
  CHECK(empty.expected_calibration_error == 0.0);

  CHECK_THROWS_WITH(calibrate(p, std::vector<int>{0, 1}), Catch::Contains("2 labels for 4"));
  CHECK_THROWS_WITH(calibrate(p, std::vector<int>{0, 1, 2, 0}), Catch::Contains("label 2"));
  CHECK_THROWS_WITH(calibrate(p, labels, 0), Catch::Contains("bin_count = 0"));
}

TEST_CASE("calibration: of a network on dataset columns", "[nn][calibration]") {
  Rng rng(3);
  const Mlp net = make_initialised_mlp({4, 8, 3}, rng);
  Eigen::MatrixXf f = Eigen::MatrixXf::Random(4, 2000);
  std::vector<int> labels(2000, 1);
  const Dataset data = Dataset::from_labels(f, labels, 3);
  const auto all = calibrate(net, data);
  CHECK(all.samples == 2000);
  const std::vector<Eigen::Index> some{0, 5, 1999};
  const auto part = calibrate(net, data, some);
  CHECK(part.samples == 3);
}
