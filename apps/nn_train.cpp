// nn_train: trains the policy network on self-play dataset files and saves a model file.
//
//   nn_train --data FILE [--data FILE...] --out MODEL.json [--epochs N] [--batch N] [--lr X]
//            [--seed N] [--hard-labels] [--no-value-head] [--value-weight X] [--hidden LIST]
//            [--val-split X] [--calibration OUT.json]
//
// Soft targets (the root visit distributions) are the default; a value head is trained on the
// root values when every dataset file has them (format version 2). Dataset files may be
// gzip-compressed (highway --gzip, --record FILE.gz), recognised by their first bytes; that
// needs zlib (LFMCTS_HAVE_ZLIB = 1), without which a .gz file is refused.
//
// Every input is checked before training starts; a bad flag or file prints one line naming it
// and what is allowed, exits with status 2 and writes nothing.
//
// SIGINT or SIGTERM during training: the current mini-batch is finished, then nn_train stops,
// writes neither the model nor the calibration report (a model of an interrupted run must not
// look complete), prints "nn_train: interrupted by signal N after epoch E; no model written"
// (E completed epochs) on stderr and exits with 128 + N (130 for SIGINT, 143 for SIGTERM). A
// second signal ends it at once. Once training is over both signals are held while the files are
// written, so those are complete. Exit status: 0 done, 1 an I/O failure after training, 2 bad
// input, 130 / 143 interrupted.
#include <signal.h>

#include <lfmcts/lanefree/features.hpp>
#include <lfmcts/nn/nn.hpp>

#ifndef LFMCTS_HAVE_ZLIB
#define LFMCTS_HAVE_ZLIB 0
#endif
#if LFMCTS_HAVE_ZLIB
#include <lfmcts/nn/dataset_gz.hpp>
#endif

#include <CLI/CLI.hpp>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

namespace {

constexpr int usage_error = 2;

std::atomic<int> stop_signal{0};  // set by SIGINT / SIGTERM: finish the batch, then stop
extern "C" void on_stop_signal(int sig) {
  stop_signal.store(sig);
  std::signal(sig, SIG_DFL);  // a second one ends the program at once
}

int fail(const std::string& message) {
  std::cerr << "nn_train: error: " << message << "\n";
  return usage_error;
}

// The directory `path` will be written in exists and is a directory.
bool parent_directory_ok(const std::filesystem::path& path) {
  const auto parent = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  return std::filesystem::is_directory(parent);
}

}  // namespace

int main(int argc, char** argv) {
  namespace nn = lfmcts::nn;
  CLI::App app{"Trains the lfmcts policy network (62 features -> 15 actions) on dataset files."};
  std::vector<std::string> data_files;
  std::string out_file, calibration_file;
  nn::TrainConfig config;
  bool soft_targets = false, hard_labels = false, no_value_head = false, quiet = false;
  std::vector<int> hidden;
  app.add_option(
         "--data", data_files,
         "dataset file (lfmcts-dataset v1 or v2, plain or gzip-compressed); repeat for several")
      ->required();
  app.add_option("--out", out_file,
                 "model file to write (JSON, lfmcts-mlp v2 with a value head, else v1)")
      ->required();
  app.add_option("--hidden", hidden,
                 "hidden layer widths, comma separated (default 512,256,128); dropout 0.3 after "
                 "each but the last")
      ->delimiter(',')
      ->check(CLI::Range(1, 1 << 20));
  app.add_option("--epochs", config.epochs, "passes over the training split")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  app.add_option("--batch", config.batch_size, "mini-batch size")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  app.add_option("--lr", config.learning_rate, "initial learning rate, in (0, 10]")
      ->check(CLI::Range(1e-12, 10.0))
      ->capture_default_str();
  app.add_option("--lr-decay", config.learning_rate_decay,
                 "per-epoch learning-rate factor, in (0, 1]")
      ->check(CLI::Range(1e-12, 1.0))
      ->capture_default_str();
  app.add_option("--seed", config.seed, "seed of split, initialisation, shuffles and dropout")
      ->capture_default_str();
  auto* soft_flag = app.add_flag("--soft-targets", soft_targets,
                                 "train on the root visit distributions (the default)");
  app.add_flag("--hard-labels", hard_labels,
               "train on the chosen actions (one-hot, the paper's choice) instead")
      ->excludes(soft_flag);
  app.add_flag("--no-value-head", no_value_head,
               "no value head, even when the data have root values");
  app.add_option("--value-weight", config.value_weight,
                 "weight of the value loss against the cross-entropy, in [0, 1e6]")
      ->check(CLI::Range(0.0, 1e6))
      ->capture_default_str();
  app.add_option("--val-split", config.validation_split, "validation fraction, in [0, 1)")
      ->check(CLI::Range(0.0, 0.999999))
      ->capture_default_str();
  app.add_option("--calibration", calibration_file,
                 "write the calibration report of the validation split (JSON)");
  app.add_flag("--quiet", quiet, "no progress lines");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    return fail(e.what());
  }
  config.targets = hard_labels ? nn::TargetKind::hard_labels : nn::TargetKind::soft_targets;
  config.value_head = !no_value_head;
  if (!hidden.empty()) {
    config.hidden_sizes = hidden;
    config.dropout.assign(hidden.size(), 0.3);
    config.dropout.back() = 0.0;
  }
  try {
    config.validate();
  } catch (const std::invalid_argument& e) {
    return fail(e.what());
  }
  if (std::filesystem::is_directory(out_file))
    return fail("--out " + out_file + ": is a directory; allowed a model file name");
  if (!calibration_file.empty() && std::filesystem::is_directory(calibration_file))
    return fail("--calibration " + calibration_file +
                ": is a directory; allowed a report file name");
  for (const auto& file : data_files)
    if (!lfmcts::input::is_utf8(file))
      return fail(
          "--data: a path that is not UTF-8; allowed UTF-8 paths (they are written to "
          "the model's metadata)");
  if (!parent_directory_ok(out_file))
    return fail("--out " + out_file + ": the directory does not exist");
  if (!calibration_file.empty() && !parent_directory_ok(calibration_file))
    return fail("--calibration " + calibration_file + ": the directory does not exist");
  if (!calibration_file.empty() && config.validation_split == 0.0)
    return fail("--calibration needs a validation split: --val-split must be > 0");

  nn::Dataset data;
  namespace lf = lfmcts::lanefree;
  for (const auto& file : data_files) {
    try {
      // The first file's feature set, 62 or 68 features, is every file's.
      const nn::DatasetExpectations expect{
          .feature_count =
              data.size() > 0 ? std::optional<Eigen::Index>(data.feature_count()) : std::nullopt,
          .action_count = 15};
#if LFMCTS_HAVE_ZLIB
      nn::Dataset part = nn::read_dataset_any(file, expect);
#else
      if (nn::is_gzip_file(file))
        return fail("--data " + file +
                    ": is gzip-compressed, and this nn_train was built without zlib "
                    "(LFMCTS_WITH_ZLIB=OFF); allowed an uncompressed dataset file (gunzip it)");
      nn::Dataset part = nn::read_dataset(file, expect);
#endif
      if (part.feature_count() != static_cast<Eigen::Index>(lf::feature_count) &&
          part.feature_count() != static_cast<Eigen::Index>(lf::max_feature_count))
        return fail("--data " + file + ": has features=" + std::to_string(part.feature_count()) +
                    "; allowed 62 (the paper's inputs) or 68 (with the boundaries, "
                    "highway --set output.features=boundaries)");
      data.append(part);
    } catch (const std::exception& e) {
      return fail(std::string("--data ") + e.what() +
                  (data.size() > 0 ? " (every file needs the first file's features)" : ""));
    }
  }
  if (data.size() < 2)
    return fail("--data: the files hold " + std::to_string(data.size()) +
                " records, at least 2 are needed");
  const lf::FeatureSet feature_set =
      data.feature_count() == static_cast<Eigen::Index>(lf::max_feature_count)
          ? lf::FeatureSet::boundaries
          : lf::FeatureSet::paper;

  std::string shape = std::to_string(data.feature_count());
  for (int h : config.hidden_sizes) shape += " -> " + std::to_string(h);
  shape += " -> 15";
  const bool with_value = config.value_head && data.has_values();
  if (!quiet)
    std::printf("nn_train: %lld records from %zu file(s), %s, %s targets, %s\n",
                static_cast<long long>(data.size()), data_files.size(), shape.c_str(),
                hard_labels ? "hard" : "soft",
                with_value ? "value head" : "no value head (the data have no root values)");
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
  config.stop_signal = &stop_signal;
  nn::TrainResult result;
  try {
    result = nn::train(data, config, [&](const nn::EpochStats& s) {
      if (quiet) return;
      std::printf("epoch %3d  lr %.3g  train loss %.4f acc %.4f  val loss %.4f acc %.4f kl %.4f",
                  s.epoch, s.learning_rate, s.train_loss, s.train_accuracy, s.validation_loss,
                  s.validation_accuracy, s.validation_kl);
      if (with_value)
        std::printf("  value mse train %.4f val %.4f", s.train_value_mse, s.validation_value_mse);
      std::printf("  %.2f s\n", s.seconds);
      std::fflush(stdout);
    });
  } catch (const std::invalid_argument& e) {
    return fail(e.what());
  }
  // From here on the two signals are held, so the files are written whole (a signal held until
  // the end is dropped at exit); one that came after the last batch is still an interrupt.
  sigset_t held;
  sigemptyset(&held);
  sigaddset(&held, SIGINT);
  sigaddset(&held, SIGTERM);
  sigprocmask(SIG_BLOCK, &held, nullptr);
  if (const int sig = result.stopped_by != 0 ? result.stopped_by : stop_signal.load(); sig != 0) {
    std::fprintf(stderr, "nn_train: interrupted by signal %d after epoch %zu; no model written\n",
                 sig, result.history.size());
    return 128 + sig;
  }
  // The search configuration that made the labels (dataset v2 header), when it is valid JSON.
  nlohmann::json search_config;
  if (!data.config_json.empty()) {
    search_config = nlohmann::json::parse(data.config_json, nullptr, false);
    if (search_config.is_discarded()) search_config = data.config_json;
  }

  const nlohmann::json metadata = {
      {"trained_by", "nn_train"},
      {"records", data.size()},
      {"data_files", data_files},
      {"epochs", config.epochs},
      {"batch_size", config.batch_size},
      {"learning_rate", config.learning_rate},
      {"learning_rate_decay", config.learning_rate_decay},
      {"seed", config.seed},
      {"targets", hard_labels ? "hard" : "soft"},
      {"hidden_sizes", config.hidden_sizes},
      {"value_head", with_value},
      {"value_weight", config.value_weight},
      {"validation_split", config.validation_split},
      {"final_validation_accuracy", result.history.back().validation_accuracy},
      {"final_validation_kl", result.history.back().validation_kl},
      {"final_validation_value_mse",
       with_value ? nlohmann::json(result.history.back().validation_value_mse) : nlohmann::json()},
      {"data_config", search_config}};
  // A model of the boundary set says so (model format version 3); the paper's stays version 2.
  if (feature_set != lf::FeatureSet::paper)
    result.model.set_input_features(lf::to_string(feature_set));
  try {
    nn::save(result.model, out_file, metadata);
    if (!calibration_file.empty()) {
      const auto report = nn::calibrate(result.model, data, result.validation_indices);
      nn::write_calibration_report(calibration_file, report);
      if (!quiet)
        std::printf("calibration (validation, %zu samples): accuracy %.4f  ECE %.4f  NLL %.4f\n",
                    report.samples, report.accuracy, report.expected_calibration_error,
                    report.mean_nll);
    }
  } catch (const std::exception& e) {
    std::cerr << "nn_train: error: " << e.what() << "\n";
    return 1;  // I/O failure after training, not a usage error
  }
  if (!quiet) std::printf("nn_train: wrote %s\n", out_file.c_str());
  return 0;
}
