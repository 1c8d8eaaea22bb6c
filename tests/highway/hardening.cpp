// Issue 11: inputs that used to crash, hang, read without bound or pass silently.
#include <unistd.h>
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <string>

#include "helpers.hpp"

using namespace hwtest;
using Catch::Contains;

namespace {
std::string nested(std::size_t depth) {
  return std::string(depth, '[') + std::string(depth, ']');
}
}  // namespace

TEST_CASE("hardening: a line of huge values never writes past the line buffer",
          "[highway][hardening]") {
  hw::detail::LineBuilder line;
  line.fixed(1e308, 4);
  line.text(",");
  line.fixed(-1.7976931348623157e308, 4);
  line.text(",");
  line.fixed(std::numeric_limits<double>::infinity(), 4);
  line.text(",");
  line.fixed(std::nan(""), 4);
  CHECK(line.view() == "1e+308,-1.7976931348623157e+308,inf,nan");
  line.clear();
  line.fixed(12.5, 4);
  CHECK(line.view() == "12.5000");
  // A line longer than the buffer is an error, not an overflow.
  line.clear();
  REQUIRE_THROWS_AS(
      [&] {
        for (int i = 0; i < 100; ++i) line.fixed(-1.7976931348623157e308, 4);
      }(),
      std::length_error);
  REQUIRE_THROWS_AS(line.text(std::string(600, 'x')), std::length_error);
}

TEST_CASE("hardening: speeds, sizes and ids beyond the sanity limits are refused",
          "[highway][hardening]") {
  CHECK_THAT(error_of(R"({"vehicles": [{"id": 1, "x_m": 60, "y_m": 5, "vx_mps": 1e308}]})"),
             Contains("vehicles[0].vx_mps = 1e+308: allowed at most 1000 m/s"));
  CHECK_THAT(error_of(R"({"vehicles": [{"id": 1, "x_m": 60, "y_m": 5, "vx_mps": 25,
                                        "vy_mps": -1e300}]})"),
             Contains("vehicles[0].vy_mps = -1e+300: allowed -1000 .. 1000 m/s"));
  CHECK_THAT(error_of(R"({"vehicles": [{"id": 1, "x_m": 60, "y_m": 5, "vx_mps": 25,
                                        "desired_speed_mps": 1e300}]})"),
             Contains("vehicles[0].desired_speed_mps = 1e+300: allowed at most 1000"));
  CHECK_THAT(error_of(R"({"vehicles": [{"id": 4294967295, "x_m": 60, "y_m": 5, "vx_mps": 25}]})"),
             Contains("vehicles[0].id = 4294967295: allowed 0 .. 2147483647"));
  CHECK_THAT(error_of(R"({"demand": {"departure_speed_mps": 1e9}})"),
             Contains("demand.departure_speed_mps = 1000000000: allowed at most 1000 m/s"));
  CHECK_THAT(error_of(R"({"road": {"length_m": 1e300}})"),
             Contains("road.length_m = 1e+300: allowed at most 1000000 m"));
}

TEST_CASE("hardening: runs that would never end or cannot start are refused up front",
          "[highway][hardening]") {
  CHECK_THAT(error_of(R"({"demand": {"flow_veh_per_h": 1e300, "arrival": "poisson"}})"),
             Contains("demand.flow_veh_per_h = 1e+300: allowed at most 100000 veh/h"));
  CHECK_THAT(error_of(R"({"demand": {"flow_veh_per_h": 1e308}})"),
             Contains("demand.flow_veh_per_h = 1e+308"));
  CHECK_THAT(error_of(R"({"simulation": {"time_step_s": 1e-9}})"),
             Contains("simulation.time_step_s = 1e-09: allowed 0.001 .. 10 s"));
  // The simulator's bound is the MDP's (MdpParams: (0, 10] s), so one range is named.
  CHECK_THAT(error_of(R"({"simulation": {"time_step_s": 11}})"),
             Contains("simulation.time_step_s = 11: allowed 0.001 .. 10 s"));
  CHECK_THAT(error_of(R"({"simulation": {"duration_s": 0.1}})"),
             Contains("simulation.duration_s = 0.1: allowed at least one time step"));
  CHECK_THAT(error_of(R"({"simulation": {"duration_s": 1e6}, "demand": {"flow_veh_per_h": 1e5}})"),
             Contains("at most 10000000 vehicles per run"));
  CHECK_THAT(error_of(R"({"simulation": {"duration_s": 1e9, "time_step_s": 0.25}})"),
             Contains("simulation.duration_s = 1000000000: allowed at most 1000000000 time steps"));
  for (int depth : {6, 7, 8})
    CHECK_THAT(error_of(R"({"planner": {"prior_depth": )" + std::to_string(depth) + "}}"),
               Contains("planner.prior_depth = " + std::to_string(depth) + ": allowed 0 .. 5"));
  CHECK(error_of(R"({"planner": {"prior_depth": 5}})").empty());
}

TEST_CASE("hardening: deep nesting is refused before parsing, at any depth",
          "[highway][hardening]") {
  CHECK(error_of(R"({"description": [[[[[[[[[[]]]]]]]]]]})").find("nesting") == std::string::npos);
  for (std::size_t depth : {65u, 1000u, 200000u}) {
    INFO(depth);
    CHECK_THAT(error_of(nested(depth)),
               Contains("test.json: nesting deeper than 64 levels") && Contains("allowed at most"));
    CHECK_THAT(error_of(R"({"vehicles": )" + nested(depth) + "}"),
               Contains("nesting deeper than 64") && Contains("vehicles"));
  }
  // Unbalanced, too: the scan stops at the limit.
  CHECK_THAT(error_of(std::string(300000, '[')), Contains("nesting deeper than 64"));
  nlohmann::ordered_json doc = nlohmann::ordered_json::object();
  REQUIRE_THROWS_WITH(hw::apply_override(doc, "planner.uct_c=" + nested(100000)),
                      Contains("--set planner.uct_c: nesting deeper than 64"));
}

TEST_CASE("hardening: duplicate keys are refused, naming the key", "[highway][hardening]") {
  CHECK_THAT(error_of(R"({"simulation": {"duration_s": 2}, "simulation": {"duration_s": 3600}})"),
             Contains("test.json: duplicate key \"simulation\""));
  CHECK_THAT(error_of(R"({"planner": {"uct_c": 1, "uct_c": 2}})"),
             Contains("duplicate key \"planner.uct_c\""));
  CHECK_THAT(error_of(R"({"vehicles": [{"id": 1, "x_m": 60, "y_m": 5, "vx_mps": 25},
                                       {"id": 2, "id": 3, "x_m": 90, "y_m": 5, "vx_mps": 25}]})"),
             Contains("duplicate key \"vehicles[1].id\""));
  // The same key in two different objects is fine.
  CHECK(error_of(R"({"road": {"length_m": 500}, "simulation": {"duration_s": 2},
                     "demand": {"flow_veh_per_h": 10}})")
            .empty());
}

TEST_CASE("hardening: numbers out of range and invalid UTF-8 name the file and the place",
          "[highway][hardening]") {
  CHECK_THAT(error_of("{\"simulation\": {\n \"duration_s\": 1e999}}"),
             Contains("test.json: line 2, column") &&
                 Contains("number 1e999 is out of range (allowed: a finite double"));
  CHECK_THAT(error_of("{\"description\": \"\xff\xfe\"}"),
             Contains("test.json: malformed JSON") && Contains("line 1"));
  hw::HighwayConfig c = hw::parse_config_text("{}", "t.json");
  c.planner.model_path = "model-\xff.json";
  REQUIRE_THROWS_WITH(hw::resolve(c, hw::planner_registry()),
                      Contains("planner.model = (a path that is not UTF-8)"));
}

TEST_CASE("hardening: config files are read with a size limit - directories are refused",
          "[highway][hardening]") {
  REQUIRE_THROWS_WITH(
      hw::load_config_file("/dev/zero"),
      Contains("--config = /dev/zero") && Contains("larger than the limit of 16 MiB"));
  REQUIRE_THROWS_WITH(hw::load_config_file("/tmp"),
                      Contains("--config = /tmp") && Contains("is a directory"));
  const std::filesystem::path big =
      std::filesystem::temp_directory_path() / ("lfmcts_big_" + std::to_string(getpid()) + ".json");
  {
    std::ofstream out(big);
    out << "{\"description\": \"" << std::string((16u << 20) + 10, 'a') << "\"}";
  }
  REQUIRE_THROWS_WITH(hw::load_config_file(big.string()),
                      Contains("larger than the limit of 16 MiB"));
  std::filesystem::remove(big);
}
