#pragma once
/// @file recorder.hpp
/// Self-play data for the network (paper appendix A.1): for every decision of a searching
/// planner, the 62 features of the ego's scene, the chosen action, the root visit distribution,
/// the root Q of every action and the root value, written as an nn dataset file of format
/// version 2 (nn/dataset.hpp) whose header holds the run's configuration.
///
/// Decisions arrive on the worker threads (one buffer per worker, no locks); at the end of each
/// step's planning the buffers are merged in vehicle-id order and appended, so the file is the
/// same whatever the thread count. The file appears under its name only when the run completes
/// (commit()); an interrupted run leaves no dataset behind.

#include <algorithm>
#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "../lanefree/features.hpp"
#include "../nn/dataset.hpp"
#include "../output_sink.hpp"
#include "agent_planner.hpp"
#include "simulator.hpp"

namespace lfmcts::highway {

/// Records (features, action, visit distribution, root Q, root value) for each searched
/// decision.
class DatasetRecorder final : public DecisionObserver, public StepObserver {
 public:
  /// `params` observes the scene for the features (its visibility); `workers` is the
  /// simulator's worker count; `config_json` (one line) goes into the file's header; `set` is
  /// the features recorded (the file's F: 62 or 68).
  DatasetRecorder(const std::filesystem::path& path, const lanefree::MdpParams& params,
                  std::size_t workers, std::string config_json = {},
                  lanefree::FeatureSet set = lanefree::FeatureSet::paper)
      : writer_(path, static_cast<Eigen::Index>(lanefree::feature_count_of(set)),
                static_cast<Eigen::Index>(lanefree::action_count),
                nn::DatasetFormat{2, std::move(config_json)}),
        buffers_(workers),
        set_(set) {
    make_domains(params, workers);
  }
  /// The same, written into `sink` (e.g. a GzipFile of gzip_stream.hpp).
  DatasetRecorder(std::unique_ptr<OutputSink> sink, const lanefree::MdpParams& params,
                  std::size_t workers, std::string config_json = {},
                  lanefree::FeatureSet set = lanefree::FeatureSet::paper)
      : writer_(std::move(sink), static_cast<Eigen::Index>(lanefree::feature_count_of(set)),
                static_cast<Eigen::Index>(lanefree::action_count),
                nn::DatasetFormat{2, std::move(config_json)}),
        buffers_(workers),
        set_(set) {
    make_domains(params, workers);
  }

  void on_decision(std::size_t worker, std::uint64_t, const lanefree::Scene& scene,
                   const AgentDecision& decision) override {
    if (!decision.search || decision.action < 0) return;  // only searched decisions
    Record r;
    r.id = scene.ego.id;
    r.action = decision.action;
    lanefree::LaneFreeDomain& domain = *domains_[worker];
    const lanefree::NodeState root = domain.reset(scene);
    lanefree::encode_features(domain, root, r.features, set_);
    const auto& visits = decision.search->visit_distribution;
    std::copy_n(visits.begin(), std::min(visits.size(), r.visits.size()), r.visits.begin());
    const auto& children = decision.search->children;
    for (std::size_t a = 0; a < std::min(children.size(), r.q.size()); ++a)
      r.q[a] = static_cast<float>(children[a].q);
    r.value = static_cast<float>(decision.search->root_value);
    buffers_[worker].push_back(r);
  }

  void on_step(const StepView&) override {
    merged_.clear();
    for (auto& b : buffers_) {
      merged_.insert(merged_.end(), b.begin(), b.end());
      b.clear();
    }
    std::sort(merged_.begin(), merged_.end(),
              [](const Record& a, const Record& b) { return a.id < b.id; });
    const std::size_t f = lanefree::feature_count_of(set_);
    for (const Record& r : merged_)
      writer_.append(std::span<const float>(r.features).first(f), r.action, r.visits, r.q, r.value);
    records_ += merged_.size();
  }

  /// Finishes the file under its name.
  void commit() { writer_.close(); }
  /// The features recorded.
  lanefree::FeatureSet feature_set() const noexcept { return set_; }
  std::uint64_t records() const noexcept { return records_; }

 private:
  void make_domains(const lanefree::MdpParams& params, std::size_t workers) {
    for (std::size_t w = 0; w < workers; ++w)
      domains_.push_back(std::make_unique<lanefree::LaneFreeDomain>(params));
  }
  struct Record {
    std::uint32_t id = 0;
    std::int32_t action = 0;
    std::array<float, lanefree::max_feature_count> features{};
    std::array<float, lanefree::action_count> visits{};
    std::array<float, lanefree::action_count> q{};
    float value = 0.0f;
  };
  nn::DatasetWriter writer_;
  std::vector<std::unique_ptr<lanefree::LaneFreeDomain>> domains_;  // one per worker
  std::vector<std::vector<Record>> buffers_;                        // one per worker
  std::vector<Record> merged_;
  lanefree::FeatureSet set_;
  std::uint64_t records_ = 0;
};

}  // namespace lfmcts::highway
