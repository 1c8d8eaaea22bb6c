// Issue 11: model and dataset files that used to crash, read without bound or pass silently.
#include <unistd.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <lfmcts/nn/nn.hpp>
#include <string>

namespace nn = lfmcts::nn;
using Catch::Contains;

namespace {
std::filesystem::path scratch_file(const std::string& name, const std::string& text) {
  const auto p = std::filesystem::temp_directory_path() /
                 ("lfmcts_nn_hard_" + std::to_string(getpid()) + "_" + name);
  std::ofstream(p, std::ios::binary) << text;
  return p;
}
const char* tiny_model =
    R"({"format":"lfmcts-mlp","version":1,"layer_sizes":[2,2],"activations":["softmax"],)"
    R"("input_normalization":{"mean":[0,0],"scale":[1,1]},)"
    R"("layers":[{"weights":[[1,0],[0,1]],"bias":[0,0]}]})";
}  // namespace

TEST_CASE("hardening: model files nested deeply, with duplicate keys or huge are refused",
          "[nn][hardening]") {
  REQUIRE_NOTHROW(nn::load_text(tiny_model, "tiny.json"));
  const auto deep = scratch_file("deep.json", std::string(100000, '[') + std::string(100000, ']'));
  REQUIRE_THROWS_WITH(nn::load(deep), Contains("nesting deeper than 64"));
  std::filesystem::remove(deep);
  REQUIRE_THROWS_WITH(nn::load_text(R"({"format":"lfmcts-mlp","format":"x"})", "dup.json"),
                      Contains("dup.json: duplicate key \"format\""));
  REQUIRE_THROWS_WITH(nn::load_text(R"({"version": 1e999})", "big.json"),
                      Contains("number 1e999 is out of range"));
  // A long value is cut in the message.
  const std::string long_value = std::string(40, '[') + "1" + std::string(40, ']');
  REQUIRE_THROWS_WITH(nn::load_text("{\"format\": " + long_value + "}", "long.json"),
                      Contains("...") && !Contains(long_value));
  REQUIRE_THROWS_WITH(nn::load("/tmp"), Contains("is a directory"));
}

TEST_CASE("hardening: dataset files must be regular files - a BOM is skipped", "[nn][hardening]") {
  REQUIRE_THROWS_WITH(nn::read_dataset("/dev/zero"),
                      Contains("/dev/zero: is not a regular file") &&
                          Contains("allowed a regular file of at most 4 GiB"));
  REQUIRE_THROWS_WITH(nn::read_dataset("/tmp"), Contains("is a directory"));
  const auto bom = scratch_file(
      "bom.csv",
      "\xEF\xBB\xBF# lfmcts-dataset v1 features=1 actions=2\nf0,action,p0,p1\n0.5,1,0,1\n");
  const nn::Dataset d = nn::read_dataset(bom);
  CHECK(d.size() == 1);
  std::filesystem::remove(bom);
}
