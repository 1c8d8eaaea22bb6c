// nn_train end to end: SIGINT / SIGTERM during training stop it after the current mini-batch,
// with 128 + N, and leave no model, no calibration report and no temporary file.
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <chrono>
#include <thread>

#include "e2e_support.hpp"

TEST_CASE("nn_train e2e: SIGINT and SIGTERM stop training without writing a model",
          "[e2e][nn][hardening]") {
  // A self-play dataset of a short run; nn_train is then given far more epochs than it can finish.
  const fs::path data = scratch("nn_train_signal_data") / "data.csv";
  const Result rec =
      run("--flow 9400 --duration 10 --iterations 20 --quiet --seed 3 --record " + data.string(),
          "nn_train_signal_record");
  INFO(rec.err);
  REQUIRE(rec.status == 0);
  for (const int sig : {SIGINT, SIGTERM}) {
    INFO("signal " << sig);
    const fs::path out = scratch("nn_train_signal_" + std::to_string(sig));
    const fs::path io = scratch("nn_train_signal_io_" + std::to_string(sig));
    const pid_t pid =
        spawn(nn_train_binary,
              {"--data", data.string(), "--out", (out / "model.json").string(), "--calibration",
               (out / "calibration.json").string(), "--epochs", "1000000", "--seed", "2"},
              io / "out", io / "err");
    REQUIRE(pid > 0);
    // Interrupt once training is under way: after its first epoch line (bounded wait).
    for (int i = 0; i < 600 && slurp(io / "out").find("epoch ") == std::string::npos; ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    CHECK(slurp(io / "out").find("epoch ") != std::string::npos);
    kill(pid, sig);
    const int status = exit_status_of(pid);
    const std::string err = slurp(io / "err");
    INFO(err);
    CHECK(status == 128 + sig);
    CHECK(err.find("nn_train: interrupted by signal " + std::to_string(sig) + " after epoch ") !=
          std::string::npos);
    CHECK(std::count(err.begin(), err.end(), '\n') == 1);
    // E is the last epoch printed: the interrupted one has no line.
    const std::string out_text = slurp(io / "out");
    const auto last = out_text.rfind("\nepoch ");
    REQUIRE(last != std::string::npos);
    const int printed = std::stoi(out_text.substr(last + 7));
    CHECK(printed >= 1);
    CHECK(err.find("after epoch " + std::to_string(printed) + ";") != std::string::npos);
    CHECK(out_text.find("wrote") == std::string::npos);
    CHECK_FALSE(fs::exists(out / "model.json"));
    CHECK_FALSE(fs::exists(out / "calibration.json"));
    CHECK_FALSE(has_temporaries(out));
    CHECK(fs::is_empty(out));
  }
}
