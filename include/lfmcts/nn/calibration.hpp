#pragma once
/// @file calibration.hpp
/// Calibration of a classifier (paper appendix A; Guo, Pleiss, Sun and Weinberger 2017, "On
/// Calibration of Modern Neural Networks").
///
/// For n samples with predicted probabilities p_i (a column each), confidence c_i = max_k p_ik,
/// prediction yhat_i = argmax_k p_ik (lowest index on ties) and label y_i:
///   accuracy  = (1/n) sum_i 1(yhat_i = y_i)
///   bin m (1..M) holds the samples with (m-1)/M < c_i <= m/M; c_i = 0 goes in bin 1.
///     Computed as index = ceil(c_i * M) - 1 clamped to [0, M-1], in double.
///   acc(B_m)  = (1/|B_m|) sum_{i in B_m} 1(yhat_i = y_i);  conf(B_m) = (1/|B_m|) sum c_i
///   ECE = sum_m |B_m|/n * |acc(B_m) - conf(B_m)|;  MCE = max over non-empty bins of the gap
///   mean NLL = -(1/n) sum_i log(max(p_{i,y_i}, 1e-45))   (nats)
/// The confidence histogram is the bin counts |B_m| (and fractions |B_m|/n).

#include <lfmcts/nn/dataset.hpp>
#include <lfmcts/nn/model_io.hpp>

#include <Eigen/Core>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace lfmcts::nn {

/// One confidence bin of the reliability diagram.
struct CalibrationBin {
  double lower = 0;            ///< (m-1)/M, exclusive (inclusive for the first bin)
  double upper = 0;            ///< m/M, inclusive
  std::size_t count = 0;       ///< |B_m|
  double mean_confidence = 0;  ///< conf(B_m), 0 for an empty bin
  double accuracy = 0;         ///< acc(B_m), 0 for an empty bin
};

/// Calibration metrics of a set of predictions.
struct CalibrationReport {
  std::size_t samples = 0;                ///< n
  double accuracy = 0;                    ///< fraction of argmax == label
  double mean_confidence = 0;             ///< (1/n) sum c_i
  double expected_calibration_error = 0;  ///< ECE
  double max_calibration_error = 0;       ///< MCE
  double mean_nll = 0;                    ///< mean negative log-likelihood of the label, nats
  std::vector<CalibrationBin> bins;       ///< M bins, lowest confidence first
};

/// Calibration of `probabilities` (A x n, a column per sample) against `labels` (n) over
/// `bin_count` equal-width bins. Throws std::invalid_argument on mismatched sizes or a label
/// out of range.
inline CalibrationReport calibrate(const Eigen::Ref<const Eigen::MatrixXf>& probabilities,
                                   std::span<const int> labels, int bin_count = 10) {
  if (bin_count < 1)
    throw std::invalid_argument("calibrate: bin_count = " + std::to_string(bin_count) +
                                ": must be >= 1");
  if (static_cast<Eigen::Index>(labels.size()) != probabilities.cols())
    throw std::invalid_argument("calibrate: " + std::to_string(labels.size()) + " labels for " +
                                std::to_string(probabilities.cols()) + " predictions");
  const auto m_bins = static_cast<std::size_t>(bin_count);
  CalibrationReport report;
  report.samples = labels.size();
  report.bins.resize(m_bins);
  std::vector<double> conf_sum(m_bins, 0.0), correct_sum(m_bins, 0.0);
  double correct = 0, conf_total = 0, nll = 0;
  for (Eigen::Index j = 0; j < probabilities.cols(); ++j) {
    const int y = labels[static_cast<std::size_t>(j)];
    if (y < 0 || y >= probabilities.rows())
      throw std::invalid_argument("calibrate: label " + std::to_string(y) + " of sample " +
                                  std::to_string(j) + " is not in [0, " +
                                  std::to_string(probabilities.rows()) + ")");
    Eigen::Index predicted = 0;
    const double confidence = probabilities.col(j).maxCoeff(&predicted);
    const double hit = predicted == y ? 1.0 : 0.0;
    auto index = static_cast<long long>(std::ceil(confidence * double(bin_count))) - 1;
    index = std::clamp(index, 0LL, static_cast<long long>(bin_count) - 1);
    const auto b = static_cast<std::size_t>(index);
    ++report.bins[b].count;
    conf_sum[b] += confidence;
    correct_sum[b] += hit;
    correct += hit;
    conf_total += confidence;
    nll -= std::log(std::max(double(probabilities(y, j)), 1e-45));
  }
  const double n = double(report.samples);
  for (std::size_t b = 0; b < m_bins; ++b) {
    auto& bin = report.bins[b];
    bin.lower = double(b) / double(bin_count);
    bin.upper = double(b + 1) / double(bin_count);
    if (bin.count == 0) continue;
    bin.mean_confidence = conf_sum[b] / double(bin.count);
    bin.accuracy = correct_sum[b] / double(bin.count);
    const double gap = std::abs(bin.accuracy - bin.mean_confidence);
    report.expected_calibration_error += double(bin.count) / n * gap;
    report.max_calibration_error = std::max(report.max_calibration_error, gap);
  }
  if (report.samples > 0) {
    report.accuracy = correct / n;
    report.mean_confidence = conf_total / n;
    report.mean_nll = nll / n;
  }
  return report;
}

/// The report as JSON: summary numbers, "reliability_diagram" (a row per bin) and
/// "confidence_histogram" (counts and fractions per bin); the layout scripts/plot_calibration.py
/// reads.
inline nlohmann::json to_json(const CalibrationReport& report) {
  nlohmann::json bins = nlohmann::json::array();
  nlohmann::json counts = nlohmann::json::array(), fractions = nlohmann::json::array(),
                 edges = nlohmann::json::array();
  for (const auto& bin : report.bins) {
    bins.push_back({{"lower", bin.lower},
                    {"upper", bin.upper},
                    {"count", bin.count},
                    {"mean_confidence", bin.mean_confidence},
                    {"accuracy", bin.accuracy}});
    counts.push_back(bin.count);
    fractions.push_back(report.samples ? double(bin.count) / double(report.samples) : 0.0);
    if (edges.empty()) edges.push_back(bin.lower);
    edges.push_back(bin.upper);
  }
  return {{"format", "lfmcts-calibration"},
          {"version", 1},
          {"samples", report.samples},
          {"bin_count", report.bins.size()},
          {"accuracy", report.accuracy},
          {"mean_confidence", report.mean_confidence},
          {"expected_calibration_error", report.expected_calibration_error},
          {"max_calibration_error", report.max_calibration_error},
          {"mean_nll", report.mean_nll},
          {"reliability_diagram", std::move(bins)},
          {"confidence_histogram",
           {{"bin_edges", std::move(edges)},
            {"counts", std::move(counts)},
            {"fractions", std::move(fractions)}}}};
}

/// Writes the report as JSON (temporary file + rename).
inline void write_calibration_report(const std::filesystem::path& path,
                                     const CalibrationReport& report) {
  write_file_atomically(path, to_json(report).dump(2) + "\n");
}

/// Calibration of `net` on the columns `columns` of `data` (all columns when empty), batched.
inline CalibrationReport calibrate(const Mlp& net, const Dataset& data,
                                   std::span<const Eigen::Index> columns = {}, int bin_count = 10) {
  std::vector<Eigen::Index> all;
  if (columns.empty()) {
    all.resize(static_cast<std::size_t>(data.size()));
    for (std::size_t j = 0; j < all.size(); ++j) all[j] = static_cast<Eigen::Index>(j);
    columns = all;
  }
  Eigen::MatrixXf probabilities(net.output_size(), static_cast<Eigen::Index>(columns.size()));
  std::vector<int> labels(columns.size());
  Workspace workspace;
  Eigen::MatrixXf x;
  constexpr std::size_t chunk = 1024;
  for (std::size_t begin = 0; begin < columns.size(); begin += chunk) {
    const std::size_t end = std::min(columns.size(), begin + chunk);
    x.resize(data.feature_count(), static_cast<Eigen::Index>(end - begin));
    for (std::size_t j = begin; j < end; ++j) {
      x.col(static_cast<Eigen::Index>(j - begin)) = data.features.col(columns[j]);
      labels[j] = data.actions[static_cast<std::size_t>(columns[j])];
    }
    probabilities.middleCols(static_cast<Eigen::Index>(begin), x.cols()) =
        net.forward(x, workspace);
  }
  return calibrate(probabilities, labels, bin_count);
}

}  // namespace lfmcts::nn
