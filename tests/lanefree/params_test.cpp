// Tests of MdpParams::validate and PlannerConfig::validate: errors name the field.
#include <catch2/catch.hpp>
#include <cmath>
#include <lfmcts/lanefree/planner.hpp>
#include <limits>

using namespace lfmcts::lanefree;

TEST_CASE("params: defaults are valid", "[lanefree][params]") {
  CHECK_NOTHROW(MdpParams{}.validate());
  CHECK_NOTHROW(PlannerConfig{}.validate());
  CHECK_NOTHROW(MdpParams{.rollout_depth = 0}.validate());
}

TEST_CASE("params: validate names the field, value and range", "[lanefree][params]") {
  using Catch::Contains;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(MdpParams{.time_step_s = 0.0}.validate(),
                    Contains("MdpParams.time_step_s") && Contains("(0, 10] s"));
  CHECK_THROWS_WITH(MdpParams{.visibility_m = -1.0}.validate(),
                    Contains("visibility_m") && Contains("-1"));
  CHECK_THROWS_WITH(MdpParams{.rollout_depth = 20000}.validate(),
                    Contains("rollout_depth") && Contains("20000"));
  CHECK_THROWS_WITH(MdpParams{.collision_constant_d = 0.0}.validate(),
                    Contains("collision_constant_d"));
  CHECK_THROWS_WITH(MdpParams{.speed_epsilon_mps = nan}.validate(), Contains("speed_epsilon_mps"));
  CHECK_THROWS_WITH(MdpParams{.field_weight_alpha = -1.0}.validate(),
                    Contains("field_weight_alpha") && Contains(">= 0"));
  CHECK_THROWS_WITH(MdpParams{.collision_weight_beta = -1.0}.validate(),
                    Contains("collision_weight_beta"));
  CHECK_THROWS_WITH(MdpParams{.speed_weight_c = -1.0}.validate(), Contains("speed_weight_c"));
  CHECK_THROWS_WITH(MdpParams{.field_range_dmax_m = -1.0}.validate(),
                    Contains("field_range_dmax_m"));
  CHECK_THROWS_WITH(MdpParams{.field_standstill_gap_m = -1.0}.validate(),
                    Contains("field_standstill_gap_m"));
  CHECK_THROWS_WITH(MdpParams{.field_time_headway_s = nan}.validate(),
                    Contains("field_time_headway_s"));
  CHECK_THROWS_WITH(MdpParams{.field_closing_time_s = -1.0}.validate(),
                    Contains("field_closing_time_s"));
  CHECK_THROWS_WITH(MdpParams{.field_lateral_margin_m = -1.0}.validate(),
                    Contains("field_lateral_margin_m"));
  CHECK_THROWS_AS(MdpParams{.time_step_s = -1.0}.validate(), std::invalid_argument);
}

TEST_CASE("params: planner configuration is validated at construction", "[lanefree][params]") {
  using Catch::Contains;
  CHECK_THROWS_WITH(PlannerConfig{.uct_c = -1.0}.validate(), Contains("PlannerConfig.uct_c"));
  CHECK_THROWS_WITH(PlannerConfig{.puct_c_b = -1.0}.validate(), Contains("puct_c_b"));
  CHECK_THROWS_WITH(PlannerConfig{.puct_c_pb = -1.0}.validate(), Contains("puct_c_pb"));
  CHECK_THROWS_WITH(Planner(PlannerConfig{.mdp = {.time_step_s = 0.0}}),
                    Contains("MdpParams.time_step_s"));
  CHECK_THROWS_WITH(Planner(PlannerConfig{.search = {.iterations = 0}}),
                    Contains("SearchConfig.iterations"));
  CHECK_THROWS_WITH(LaneFreeDomain(MdpParams{.visibility_m = 0.0}), Contains("visibility_m"));
}
