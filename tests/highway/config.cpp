#include <catch2/catch.hpp>
#include <fstream>
#include <iterator>
#include <string>
#include <utility>
#include <vector>

#include "helpers.hpp"

using namespace hwtest;

TEST_CASE("config: an empty file gives the library defaults", "[highway][config]") {
  hw::HighwayConfig c = hw::parse_config_text("{}", "test.json");
  hw::resolve(c, hw::planner_registry());
  const lf::PlannerConfig defaults{};
  CHECK(c.planner.kind == "mcts-nudging");
  CHECK(c.planner.config.search.iterations == defaults.search.iterations);
  CHECK(c.planner.config.search.expansion_threshold == defaults.search.expansion_threshold);
  CHECK(c.planner.config.mdp.rollout_depth == defaults.mdp.rollout_depth);
  CHECK(c.planner.config.mdp.visibility_m == defaults.mdp.visibility_m);
  CHECK(c.planner.config.mdp.nudging);
  CHECK(c.simulation.time_step_s == defaults.mdp.time_step_s);
  CHECK(c.simulation.view_range_m == defaults.mdp.visibility_m);
  CHECK(c.simulation.road.length_m == lf::Road{}.length_m);
  CHECK(c.simulation.road.width_m == lf::Road{}.width_m);
  CHECK(c.simulation.demand.vehicle_length_m == lf::Vehicle{}.length_m);
  CHECK(c.simulation.vehicles.empty());
  CHECK(c.output.every == 1);
  CHECK(c.output.compress == hw::Compression::none);
}

TEST_CASE("config: every key is read, and to_json round-trips", "[highway][config]") {
  const std::string text = R"({
    "description": "all keys",
    "road": {"length_m": 400, "width_m": 12},
    "simulation": {"time_step_s": 0.5, "duration_s": 60, "seed": 9, "capacity": 300, "threads": 2,
                   "on_full": "fail"},
    "demand": {"flow_veh_per_h": 5400, "arrival": "poisson", "departure_speed_mps": 20,
               "desired_speed_range_mps": [26, 30], "longitudinal_gap_m": 3,
               "lateral_gap_m": 0.2, "vehicle_length_m": 4, "vehicle_width_m": 1.8,
               "insertion": "gap", "reaction_time_s": 0.8, "entry_speed": "highest_safe",
               "lateral_choice": "safest"},
    "planner": {"kind": "mcts", "model": "", "iterations": 77, "time_budget_s": 0.5,
                "expansion_threshold": 3, "max_nodes": 5000, "root_action": "max_q",
                "first_play_urgency": 0.5, "policy": "puct_variant_4", "uct_c": 2,
                "puct_c_b": 3, "puct_c_pb": 4, "rollout_depth": 4, "visibility_m": 60,
                "nudging": false},
    "reward": {"collision_constant_d": 11, "speed_epsilon_mps": 2, "field_weight_alpha": 3,
               "collision_weight_beta": 4, "speed_weight_c": 5, "field_range_dmax_m": 40,
               "field_standstill_gap_m": 1, "field_time_headway_s": 0.7,
               "field_closing_time_s": 0.9, "field_lateral_margin_m": 0.3},
    "metrics": {"safety": true, "collision_gap_m": 3, "ttc_threshold_s": 2,
                "entrance_zone_m": 80},
    "output": {"trajectories": false, "fcd": false, "dataset": true, "every": 5,
               "compress": "gzip"},
    "vehicles": [{"id": 40, "x_m": 10, "y_m": 3, "vx_mps": 25, "vy_mps": 0.1,
                  "desired_speed_mps": 29, "length_m": 4, "width_m": 1.7,
                  "controller": "constant"}]
  })";
  hw::HighwayConfig c = hw::parse_config_text(text, "test.json");
  hw::resolve(c, hw::planner_registry());
  CHECK(c.simulation.road.length_m == 400);
  CHECK(c.simulation.time_step_s == 0.5);
  CHECK(c.planner.config.mdp.time_step_s == 0.5);
  CHECK(c.simulation.seed == 9);
  CHECK(c.simulation.capacity == 300);
  CHECK(c.simulation.threads == 2);
  CHECK(c.simulation.on_full == hw::FullRoadAction::fail);
  CHECK(c.simulation.demand.arrival == hw::ArrivalProcess::poisson);
  CHECK(c.simulation.demand.desired_speed_min_mps == 26);
  CHECK(c.simulation.demand.desired_speed_max_mps == 30);
  CHECK(c.simulation.demand.insertion == hw::InsertionRule::gap);
  CHECK(c.simulation.demand.reaction_time_s == 0.8);
  CHECK(c.simulation.demand.entry_speed == hw::EntrySpeed::highest_safe);
  CHECK(c.simulation.demand.lateral_choice == hw::LateralChoice::safest);
  CHECK(c.simulation.metrics.entrance_zone_m == 80);
  CHECK(c.planner.kind == "mcts");
  CHECK_FALSE(c.planner.config.mdp.nudging);
  CHECK(c.planner.config.search.iterations == 77);
  CHECK(c.planner.config.search.root_action == lfmcts::RootActionRule::max_q);
  CHECK(c.planner.config.search.fpu == lfmcts::Fpu::fixed(0.5));
  CHECK(c.planner.config.policy == lf::PolicyKind::puct_variant_4);
  CHECK(c.planner.config.mdp.visibility_m == 60);
  CHECK(c.simulation.view_range_m == 60);
  CHECK(c.planner.config.mdp.field_lateral_margin_m == 0.3);
  CHECK(c.planner.config.mdp.speed_weight_c == 5);
  CHECK_FALSE(c.output.fcd);
  CHECK(c.output.dataset);
  CHECK(c.output.every == 5);
  CHECK(c.output.compress == hw::Compression::gzip);
  REQUIRE(c.simulation.vehicles.size() == 1);
  CHECK(c.simulation.vehicles[0].vehicle.id == 40);
  CHECK(c.simulation.vehicles[0].vehicle.width_m == 1.7);
  CHECK(c.simulation.vehicles[0].controller == hw::Controller::constant);

  const auto j = hw::to_json(c);
  hw::HighwayConfig back = hw::parse_config(j);
  hw::resolve(back, hw::planner_registry());
  CHECK(hw::to_json(back) == j);
}

TEST_CASE("config: each kind of bad input names the key, the value and what is allowed",
          "[highway][config]") {
  using Catch::Contains;
  CHECK_THAT(error_of("{\n  \"road\": {\"length_m\": 5,,}\n}"),
             Contains("test.json: malformed JSON") && Contains("line 2"));
  CHECK_THAT(error_of(R"({"planner": {"iteratons": 5}})"),
             Contains("unknown key planner.iteratons") && Contains("iterations"));
  CHECK_THAT(error_of(R"({"roads": {}})"),
             Contains("unknown key roads") && Contains("road, simulation"));
  CHECK_THAT(error_of(R"({"planner": {"iterations": "many"}})"),
             Contains("planner.iterations = \"many\"") && Contains("an integer"));
  CHECK_THAT(error_of(R"({"planner": {"iterations": -3}})"), Contains("planner.iterations = -3"));
  CHECK_THAT(error_of(R"({"road": {"length_m": true}})"),
             Contains("road.length_m = true: allowed a number"));
  CHECK_THAT(error_of(R"({"road": {"width_m": 0}})"),
             Contains("road.width_m = 0") && Contains("> 0"));
  CHECK_THAT(error_of(R"({"simulation": {"time_step_s": -0.25}})"),
             Contains("simulation.time_step_s = -0.25"));
  CHECK_THAT(error_of(R"({"simulation": {"duration_s": 0}})"),
             Contains("simulation.duration_s = 0"));
  CHECK_THAT(error_of(R"({"simulation": {"threads": 0}})"), Contains("simulation.threads = 0"));
  CHECK_THAT(error_of(R"({"demand": {"flow_veh_per_h": -1}})"),
             Contains("demand.flow_veh_per_h = -1"));
  CHECK_THAT(error_of(R"({"demand": {"desired_speed_range_mps": [35, 25]}})"),
             Contains("demand.desired_speed_range_mps = [35, 25]"));
  CHECK_THAT(error_of(R"({"demand": {"arrival": "random"}})"),
             Contains("demand.arrival = \"random\"") && Contains("poisson"));
  CHECK_THAT(error_of(R"({"planner": {"kind": "alphazero"}})"),
             Contains("planner.kind = \"alphazero\"") && Contains("mcts, mcts-nudging"));
  CHECK_THAT(error_of(R"({"planner": {"kind": "mcts", "nudging": true}})"),
             Contains("planner.nudging = true"));
  CHECK_THAT(error_of(R"({"planner": {"visibility_m": 0}})"), Contains("planner.visibility_m"));
  CHECK_THAT(error_of(R"({"planner": {"iterations": 0}})"), Contains("planner.iterations = 0"));
  CHECK_THAT(error_of(R"({"planner": {"iterations": 1000000001}})"),
             Contains("planner.iterations = 1000000001: allowed 0 .. 1000000000 (0: no limit, "
                      "with a time budget)"));
  CHECK_THAT(error_of(R"({"reward": {"speed_epsilon_mps": 0}})"),
             Contains("reward.speed_epsilon_mps"));
  CHECK_THAT(error_of(R"({"road": {"width_m": 1.0}})"),
             Contains("road.width_m = 1") && Contains("wider than a vehicle"));
  CHECK_THAT(error_of(R"({"vehicles": [{"id": 1, "x_m": 600, "y_m": 5, "vx_mps": 25}]})"),
             Contains("vehicles[0].x_m = 600"));
  CHECK_THAT(error_of(R"({"vehicles": [{"id": 1, "x_m": 60, "y_m": 0.5, "vx_mps": 25}]})"),
             Contains("vehicles[0].y_m = 0.5"));
  CHECK_THAT(error_of(R"({"vehicles": [{"id": 1, "x_m": 60, "y_m": 5, "vx_mps": 25},
                                       {"id": 2, "x_m": 62, "y_m": 5.5, "vx_mps": 25}]})"),
             Contains("vehicles[1]") && Contains("overlaps vehicles[0]"));
  CHECK_THAT(error_of(R"({"vehicles": [{"id": 1, "x_m": 60, "y_m": 5, "vx_mps": 25},
                                       {"id": 1, "x_m": 90, "y_m": 5, "vx_mps": 25}]})"),
             Contains("vehicles[1].id = 1"));
  CHECK_THAT(error_of(R"({"vehicles": [{"id": 1, "x_m": 60, "y_m": 5}]})"),
             Contains("vehicles[0].vx_mps"));
  CHECK_THAT(error_of(R"({"vehicles": [{"id": 1, "x_m": 60, "y_m": 5, "vx_mps": 25,
                                        "controller": "human"}]})"),
             Contains("vehicles[0].controller = \"human\""));
  CHECK_THAT(error_of(R"({"vehicles": [{"id": 1, "x_m": 60, "y_m": 5, "vx_mps": 25,
                                        "colour": "red"}]})"),
             Contains("unknown key vehicles[0].colour"));
  CHECK_THAT(error_of(R"({"simulation": {"capacity": 1},
                          "vehicles": [{"id": 1, "x_m": 60, "y_m": 5, "vx_mps": 25},
                                       {"id": 2, "x_m": 90, "y_m": 5, "vx_mps": 25}]})"),
             Contains("simulation.capacity = 1"));
  const char* every_allowed = "allowed an integer 1 .. 1000000";
  for (const char* bad : {"0", "-2", "2.5", "\"3\"", "1000001", "true"}) {
    INFO(bad);
    CHECK_THAT(error_of(std::string(R"({"output": {"every": )") + bad + "}}"),
               Contains(std::string("output.every = ") + bad + ": " + every_allowed));
  }
  CHECK(error_of(R"({"output": {"every": 1000000}})").empty());
  CHECK_THAT(error_of(R"({"output": {"compress": "zip"}})"),
             Contains(R"(output.compress = "zip": allowed one of "none", "gzip")"));
  CHECK_THAT(error_of(R"({"output": {"compress": true}})"),
             Contains(R"(output.compress = true: allowed one of "none", "gzip")"));
  CHECK_THAT(error_of(R"({"output": {"gzip": true}})"),
             Contains("unknown key output.gzip") && Contains("every, compress"));
  {  // resolve() checks a value set in code too
    hw::HighwayConfig c;
    c.output.every = 0;
    CHECK_THROWS_WITH(hw::resolve(c, hw::planner_registry()),
                      Contains(std::string("output.every = 0: ") + every_allowed));
  }
  {  // an enum value no name stands for, set in code, is refused with the names allowed
    hw::SimulationConfig s;
    s.on_full = static_cast<hw::FullRoadAction>(7);
    CHECK_THROWS_WITH(s.validate(),
                      Contains("simulation.on_full = 7") && Contains(R"("stop" or "fail")"));
    s.on_full = hw::FullRoadAction::fail;
    s.on_collision = static_cast<hw::CollisionAction>(5);
    CHECK_THROWS_WITH(s.validate(), Contains("simulation.on_collision = 5") &&
                                        Contains(R"("continue" or "remove")"));
    s.on_collision = hw::CollisionAction::remove;
    CHECK_NOTHROW(s.validate());
  }
  {  // the list of allowed names is built from the enum's name table
    enum class E { a, b, c };
    constexpr std::pair<const char*, E> one[] = {{"a", E::a}};
    constexpr std::pair<const char*, E> three[] = {{"a", E::a}, {"b", E::b}, {"c", E::c}};
    CHECK(hw::detail::quoted_names_or(one) == R"("a")");
    CHECK(hw::detail::quoted_names_or(three) == R"("a", "b" or "c")");
    CHECK(hw::detail::quoted_names(three, ", ") == R"("a", "b", "c")");
    STATIC_REQUIRE(hw::detail::enum_named(E::c, three));
    STATIC_REQUIRE_FALSE(hw::detail::enum_named(E::b, one));
  }
  CHECK(error_of("{}").empty());
  REQUIRE_THROWS_WITH(hw::load_config_file("/nonexistent/x.json"),
                      Contains("--config = /nonexistent/x.json"));
}

TEST_CASE("planner registry: names, unknown names, new kinds", "[highway][planners]") {
  hw::PlannerRegistry r;
  hw::register_builtin_planners(r);
  CHECK(r.names() == "mcts, mcts-nudging, nn-mcts, nn");
  REQUIRE_THROWS_WITH(
      r.at("alphazero", "--planner"),
      Catch::Contains("--planner = \"alphazero\": allowed mcts, mcts-nudging, nn-mcts, nn"));
  r.add({.name = "keep",
         .description = "test only",
         .needs_model = true,
         .prepare = {},
         .make = [](const hw::PlannerSettings&) -> std::unique_ptr<hw::AgentPlanner> {
           return std::make_unique<KeepVelocity>();
         }});
  REQUIRE_THROWS(r.add({.name = "keep",
                        .description = "",
                        .needs_model = false,
                        .prepare = {},
                        .make = r.at("keep").make}));
  CHECK(r.names() == "mcts, mcts-nudging, nn-mcts, nn, keep");
  hw::HighwayConfig c;
  c.planner.kind = "keep";
  REQUIRE_THROWS_WITH(hw::resolve(c, r), Catch::Contains("planner.model"));
  c.planner.model_path = "model.json";
  hw::resolve(c, r);
  CHECK(hw::planner_maker(r, c.planner)() != nullptr);
}

TEST_CASE("config: leaf evaluation and value mix are read, and refused where they cannot apply",
          "[highway][config]") {
  const hw::HighwayConfig c = resolved(
      R"({"planner": {"kind": "nn-mcts", "leaf_evaluation": "mixed", "value_mix": 0.25}})");
  CHECK(c.planner.leaf_evaluation == lf::LeafEvaluation::mixed);
  CHECK(c.planner.value_mix == 0.25);
  CHECK(hw::to_json(c)["planner"]["leaf_evaluation"] == "mixed");
  CHECK(hw::to_json(c)["planner"]["value_mix"] == 0.25);
  CHECK(resolved("{}").planner.leaf_evaluation == lf::LeafEvaluation::rollout);
  using Catch::Contains;
  CHECK_THAT(error_of(R"({"planner": {"kind": "mcts-nudging", "leaf_evaluation": "network"}})"),
             Contains("planner.leaf_evaluation = \"network\": allowed \"rollout\" with "
                      "planner.kind = \"mcts-nudging\""));
  CHECK_THAT(error_of(R"({"planner": {"kind": "nn-mcts", "leaf_evaluation": "network",
                                      "prior_form": "batched"}})"),
             Contains("allowed \"rollout\" with planner.prior_form = \"batched\""));
  CHECK_THAT(error_of(R"({"planner": {"kind": "nn-mcts", "leaf_evaluation": "value"}})"),
             Contains("planner.leaf_evaluation"));
  CHECK_THAT(error_of(R"({"planner": {"kind": "nn-mcts", "value_mix": 1.5}})"),
             Contains("planner.value_mix = 1.5: allowed a number in [0, 1]"));
}

TEST_CASE("config: the network's precision is read, and refused where it cannot apply",
          "[highway][config]") {
  using Catch::Contains;
  CHECK(resolved(R"({"planner": {"kind": "nn-mcts"}})").planner.network_precision ==
        lfmcts::nn::Precision::float32);
  const char* bf16 = R"({"planner": {"kind": "nn-mcts", "network_precision": "bf16"}})";
  if (lfmcts::nn::precision_supported(lfmcts::nn::Precision::bf16)) {
    const hw::HighwayConfig c = resolved(bf16);
    CHECK(c.planner.network_precision == lfmcts::nn::Precision::bf16);
    CHECK(hw::to_json(c)["planner"]["network_precision"] == "bf16");
    // The planners share one bf16 copy of the model, apart from the float32 one.
    const auto bf16_net = hw::shared_model(hw::default_model_path(), lfmcts::nn::Precision::bf16);
    const auto float_net = hw::shared_model(hw::default_model_path());
    CHECK(bf16_net->precision() == lfmcts::nn::Precision::bf16);
    CHECK(float_net->precision() == lfmcts::nn::Precision::float32);
    CHECK(bf16_net == hw::shared_model(hw::default_model_path(), lfmcts::nn::Precision::bf16));
  } else {
    CHECK_THAT(error_of(bf16), Contains("planner.network_precision = \"bf16\": allowed "
                                        "\"float32\" on this machine, which has no AVX-512 BF16"));
  }
  CHECK_THAT(error_of(R"({"planner": {"kind": "mcts-nudging", "network_precision": "bf16"}})"),
             Contains("planner.network_precision = \"bf16\": allowed \"float32\" with "
                      "planner.kind = \"mcts-nudging\" (only nn-mcts and nn run a network)"));
  CHECK_THAT(error_of(R"({"planner": {"kind": "nn", "network_precision": "fp16"}})"),
             Contains("planner.network_precision") && Contains("bf16"));
}

TEST_CASE("config: first-play urgency modes and AlphaZero's PUCT reach the search",
          "[highway][config]") {
  // Defaults: unvisited children first, except nn-mcts, which takes relative first-play
  // urgency and turns the default uct into variant 4.
  CHECK(resolved("{}").planner.config.search.fpu == lfmcts::Fpu::unvisited_first());
  const hw::HighwayConfig d = resolved(R"({"planner": {"kind": "nn-mcts"}})");
  CHECK(d.planner.config.search.fpu.mode() == lfmcts::FpuMode::relative);
  CHECK(d.planner.config.search.fpu.reduction() == hw::nn_mcts_fpu_reduction);
  CHECK(d.planner.config.policy == lf::PolicyKind::puct_variant_4);
  // ... with a floor of 0 under it and full widening at 20 visits (issue 30), unless given.
  CHECK(d.planner.config.search.fpu ==
        lfmcts::Fpu::relative(hw::nn_mcts_fpu_reduction, hw::nn_mcts_fpu_floor));
  CHECK(hw::nn_mcts_fpu_floor == 0.0);
  CHECK(d.planner.config.search.full_widening_visits == 20u);
  CHECK_FALSE(resolved("{}").planner.config.search.fpu.floor().has_value());
  CHECK(resolved("{}").planner.config.search.full_widening_visits == 0u);
  const hw::HighwayConfig before =
      resolved(R"({"planner": {"kind": "nn-mcts", "fpu_floor": null, "full_widening_visits": 0}})");
  CHECK(before.planner.config.search.fpu == lfmcts::Fpu::relative(hw::nn_mcts_fpu_reduction));
  CHECK(before.planner.config.search.full_widening_visits == 0u);
  CHECK(*resolved(R"({"planner": {"kind": "nn-mcts", "fpu_floor": -0.5}})")
             .planner.config.search.fpu.floor() == -0.5);
  // No floor under a first-play urgency that is not relative (it would be refused).
  CHECK_FALSE(resolved(R"({"planner": {"kind": "nn-mcts", "fpu_mode": "unvisited_first"}})")
                  .planner.config.search.fpu.floor()
                  .has_value());
  // A configuration that sets first-play urgency or its reduction keeps what it sets.
  CHECK(resolved(R"({"planner": {"kind": "nn-mcts", "fpu_mode": "unvisited_first"}})")
            .planner.config.search.fpu == lfmcts::Fpu::unvisited_first());
  CHECK(resolved(R"({"planner": {"kind": "nn-mcts", "first_play_urgency": 0.5}})")
            .planner.config.search.fpu == lfmcts::Fpu::fixed(0.5));
  const hw::HighwayConfig r = resolved(R"({"planner": {"kind": "nn-mcts", "fpu_reduction": 0.3}})");
  CHECK(r.planner.config.search.fpu == lfmcts::Fpu::relative(0.3, hw::nn_mcts_fpu_floor));
  // The effective configuration of the default reads back to itself.
  hw::HighwayConfig again = hw::parse_config(hw::to_json(d));
  hw::resolve(again, hw::planner_registry());
  CHECK(hw::to_json(again) == hw::to_json(d));

  const hw::HighwayConfig c = resolved(R"({"planner": {"kind": "nn-mcts",
      "fpu_mode": "relative", "fpu_reduction": 0.25, "policy": "puct_alphazero",
      "alphazero_c": 2.5}})");
  CHECK(c.planner.config.search.fpu == lfmcts::Fpu::relative(0.25, hw::nn_mcts_fpu_floor));
  CHECK(c.planner.config.policy == lf::PolicyKind::puct_alphazero);  // kept by nn-mcts
  CHECK(c.planner.config.alphazero_c == 2.5);
  const auto j = hw::to_json(c);
  CHECK(j["planner"]["fpu_mode"] == "relative");
  CHECK(j["planner"]["policy"] == "puct_alphazero");
  hw::HighwayConfig back = hw::parse_config(j);
  hw::resolve(back, hw::planner_registry());
  CHECK(hw::to_json(back) == j);

  const hw::HighwayConfig f =
      resolved(R"({"planner": {"fpu_mode": "fixed", "first_play_urgency": 0}})");
  CHECK(f.planner.config.search.fpu == lfmcts::Fpu::fixed(0.0));

  using Catch::Contains;
  CHECK_THAT(error_of(R"({"planner": {"fpu_mode": "lc0"}})"),
             Contains("planner.fpu_mode") && Contains("unvisited_first") && Contains("relative"));
  CHECK_THAT(error_of(R"({"planner": {"fpu_mode": "fixed"}})"),
             Contains("planner.first_play_urgency"));
  CHECK_THAT(error_of(R"({"planner": {"fpu_mode": "relative", "first_play_urgency": 0.5}})"),
             Contains("planner.first_play_urgency"));
  CHECK_THAT(error_of(R"({"planner": {"fpu_reduction": -1}})"), Contains("planner.fpu_reduction"));
  // The relative value's floor and full widening (issue 30's candidates) reach the search.
  const hw::HighwayConfig fl = resolved(
      R"({"planner": {"kind": "nn-mcts", "fpu_floor": -0.5, "full_widening_visits": 30}})");
  CHECK(fl.planner.config.search.fpu == lfmcts::Fpu::relative(hw::nn_mcts_fpu_reduction, -0.5));
  CHECK(fl.planner.config.search.full_widening_visits == 30);
  CHECK(hw::to_json(fl)["planner"]["fpu_floor"] == -0.5);
  CHECK(hw::to_json(d)["planner"]["fpu_floor"] == 0.0);  // nn-mcts's default (issue 30)
  CHECK(hw::to_json(d)["planner"]["full_widening_visits"] == 20);
  CHECK(hw::to_json(before)["planner"]["fpu_floor"].is_null());
  hw::HighwayConfig fl_back = hw::parse_config(hw::to_json(fl));
  hw::resolve(fl_back, hw::planner_registry());
  CHECK(hw::to_json(fl_back) == hw::to_json(fl));
  CHECK_THAT(error_of(R"({"planner": {"fpu_floor": 0}})"),
             Contains("planner.fpu_floor = 0") && Contains("unless fpu_mode = relative"));
  CHECK_THAT(error_of(R"({"planner": {"kind": "nn-mcts", "fpu_floor": "low"}})"),
             Contains("planner.fpu_floor = \"low\""));
  CHECK_THAT(error_of(R"({"planner": {"full_widening_visits": -3}})"),
             Contains("planner.full_widening_visits = -3"));
  CHECK_THAT(error_of(R"({"planner": {"policy": "alphazero"}})"),
             Contains("planner.policy") && Contains("puct_alphazero"));
  CHECK_THAT(error_of(R"({"planner": {"alphazero_c": -1}})"), Contains("planner.alphazero_c"));
}

TEST_CASE("config: tree reuse keys, and their errors", "[highway][config][reuse]") {
  const hw::HighwayConfig c = resolved(
      R"({"planner": {"kind": "mcts", "tree_reuse": true, "tree_reuse_position_m": 0.1,
                      "tree_reuse_speed_mps": 0.2}})");
  CHECK(c.planner.config.tree_reuse.enabled);
  CHECK(c.planner.config.tree_reuse.position_tolerance_m == 0.1);
  CHECK(c.planner.config.tree_reuse.speed_tolerance_mps == 0.2);
  CHECK_FALSE(resolved("{}").planner.config.tree_reuse.enabled);  // off by default
  using Catch::Contains;
  CHECK_THAT(error_of(R"({"planner": {"kind": "nn-mcts", "tree_reuse": true}})"),
             Contains("planner.tree_reuse") && Contains("mcts-nudging"));
  CHECK_THAT(error_of(R"({"planner": {"tree_reuse": 1}})"),
             Contains("planner.tree_reuse") && Contains("true or false"));
  CHECK_THAT(error_of(R"({"planner": {"tree_reuse_position_m": -0.5}})"),
             Contains("planner.tree_reuse_position_m") && Contains("[0, 100]"));
  CHECK_THAT(error_of(R"({"planner": {"tree_reuse_speed_mps": 1000}})"),
             Contains("planner.tree_reuse_speed_mps"));
}

TEST_CASE("config: the key tables are the keys to_json writes, and every one is documented",
          "[highway][config]") {
  // One declaration per key (config.hpp's tables): what the parser allows, what to_json writes
  // and what docs/highway.md must list are the same set, in the same order. One scripted
  // vehicle with a schedule and a profile, so that every vehicles[] key is written too.
  // A road profile and an entrance too, so that road.profile and every entrances[] key is
  // written; road.width_m is written only without a profile, as the plain configuration shows.
  const std::vector<std::string> keys = hw::config_keys();
  const auto j = hw::to_json(resolved(R"({"vehicles": [{"id": 1, "x_m": 10, "y_m": 3,
      "vx_mps": 20, "controller": "scripted", "appear_s": 1, "leave_s": 5,
      "profile": {"points": [{"at": 0, "vx_mps": 20}]}}],
      "road": {"profile": [{"x_m": 0, "right_m": 0, "left_m": 10.2},
                           {"x_m": 500, "right_m": 0, "left_m": 10.2}]},
      "entrances": [{"name": "ramp", "x_m": 100, "demand": {"flow_veh_per_h": 600}}]})"));
  std::vector<std::string> written;
  for (const auto& [section, value] : j.items())
    if (value.is_object())
      for (const auto& [k, v] : value.items()) written.push_back(section + "." + k);
  REQUIRE(written.size() > 1);
  CHECK(written[1] == "road.profile");
  CHECK(hw::to_json(resolved("{}"))["road"].contains("width_m"));
  written.insert(written.begin() + 1, "road.width_m");
  REQUIRE(j["vehicles"].size() == 1);
  for (const auto& [k, v] : j["vehicles"][0].items()) written.push_back("vehicles[]." + k);
  REQUIRE(j["entrances"].size() == 1);
  for (const auto& [k, v] : j["entrances"][0].items()) written.push_back("entrances[]." + k);
  CHECK(written == keys);
  std::ifstream docs(std::string(LFMCTS_SOURCE_DIR) + "/docs/highway.md");
  REQUIRE(docs);
  const std::string text((std::istreambuf_iterator<char>(docs)), std::istreambuf_iterator<char>());
  for (const std::string& k : keys) {
    INFO(k);
    CHECK(text.find("`" + k + "`") != std::string::npos);
  }
  // An unknown key is refused with the table's keys as the allowed ones.
  CHECK_THAT(error_of(R"({"metrics": {"gap": 1}})"),
             Catch::Contains("unknown key metrics.gap") &&
                 Catch::Contains("safety, collision_gap_m, ttc_threshold_s, entrance_zone_m"));
}
