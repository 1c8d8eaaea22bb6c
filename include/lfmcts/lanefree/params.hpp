#pragma once
/// @file params.hpp
/// Every parameter of the lane-free MDP in one aggregate, with units in the names.
///
/// Paper values (section 3, table 2, appendix C table 8): T = 0.25 s, visibility 50 m,
/// D = 10, eps = 1, rollout depth 6. Everything else (alpha, beta, c, d_max and the shape of the
/// potential field) the paper leaves open; our defaults and the reasons for them are in
/// docs/mdp.md. Use designated initialisers: `MdpParams{.nudging = false}`.

#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace lfmcts::lanefree {

/// Where the road field's look-ahead window (boundary_lookahead_s) is counted from (ours).
enum class LookaheadAnchor : std::uint8_t {
  /// From every state: [px, px + vx tau_b] (deep states look as far ahead as the root).
  state,
  /// From the decision: a state t = depth T into the search looks tau_b - t ahead, and none
  /// from t >= tau_b on, where the search itself meets the road it would have looked at.
  root,
};

/// What value a leaf's evaluation backs up (JSON reward.accumulation).
enum class RewardAccumulation : std::uint8_t {
  /// r(s) at the state where the rollout stops (the paper's section 3.4).
  final_state,
  /// The discounted return from the root: sum over the tree path and the rollout of
  /// discount^(k-1) r(s_k), s_k the state after k steps; a collision or road exit ends it with
  /// its penalty (r(s_k) with r_c = -D / k).
  discounted_path,
};

/// How a rollout picks the ego's actions (JSON planner.rollout_policy).
enum class RolloutPolicy : std::uint8_t {
  uniform,  ///< uniformly random among the 15 actions (the caller's engine)
  neutral,  ///< always the neutral action (keep speed, go straight): deterministic
};

/// Parameters of the MDP: time step, observation, rollout, reward and potential field.
struct MdpParams {
  // --- dynamics and observation -------------------------------------------------------------
  /// Time step T of the double integrator (paper: 0.25 s), in (0, max_time_step_s].
  double time_step_s = 0.25;
  /// The largest time step validate() allows; the simulator's bound too (SimulationLimits).
  static constexpr double max_time_step_s = 10.0;
  /// Longitudinal visibility d: neighbours with |dx| <= this at the root are observed (paper:
  /// 50 m). Also the range of the network features.
  double visibility_m = 50.0;
  /// true: isotropic state, vehicles in front and behind ("MCTS (nudging)"); false: front only
  /// (the paper's plain "MCTS"), see docs/mdp.md for what "front" means.
  bool nudging = true;
  /// Random steps of a rollout past the expanded leaf (paper: "Max Rollout Depth" 6).
  std::uint32_t rollout_depth = 6;
  /// The ego's actions in a rollout.
  RolloutPolicy rollout_policy = RolloutPolicy::uniform;

  // --- reward (paper equations 2-5) ---------------------------------------------------------
  /// D: collision penalty constant, r_c = -D / n_s (paper: 10).
  double collision_constant_d = 10.0;
  /// eps: r_v = eps / (|vx - vd| + eps) (paper: 1 m/s).
  double speed_epsilon_mps = 1.0;
  /// alpha: weight of the potential-field term r_f (ours).
  double field_weight_alpha = 1.0;
  /// beta: weight of the collision term r_c (ours).
  double collision_weight_beta = 1.0;
  /// c: weight of the desired-speed term r_v (ours).
  double speed_weight_c = 1.0;
  /// d_max: only neighbours with |dx| <= d_max contribute to r_f (ours).
  double field_range_dmax_m = 50.0;
  /// On a road with a profile, the road's field f_road looks this far ahead in time (s) for
  /// the narrowest cross-section (domain.hpp); 0 turns it off. No effect on a road of
  /// constant width (ours).
  double boundary_lookahead_s = 3.0;
  /// Where that window is counted from (LookaheadAnchor; root: the decision, so a state t into
  /// the search looks max(0, tau_b - t) ahead).
  LookaheadAnchor boundary_lookahead_from = LookaheadAnchor::root;
  /// What a leaf evaluation backs up (final_state: the paper's).
  RewardAccumulation accumulation = RewardAccumulation::final_state;
  /// The discount of discounted_path, in (0, 1] (ours).
  double discount = 0.95;

  // --- potential field f_ij (ours, see field.hpp) -------------------------------------------
  /// s0: standstill gap added to the longitudinal half-axis.
  double field_standstill_gap_m = 2.0;
  /// h: time headway; the half-axis grows by h times the following vehicle's speed.
  double field_time_headway_s = 0.5;
  /// tc: closing time; the half-axis grows by tc times the closing speed.
  double field_closing_time_s = 1.0;
  /// m: lateral margin added to the lateral half-axis (w_i + w_j) / 2.
  double field_lateral_margin_m = 0.5;

  /// Throws std::invalid_argument naming the first bad field, its value and the allowed range.
  void validate() const {
    static_assert(max_time_step_s == 10.0, "the message below names the bound");
    positive("time_step_s", time_step_s, max_time_step_s, "(0, 10] s");
    positive("visibility_m", visibility_m, 1.0e4, "(0, 10000] m");
    if (rollout_depth > 10000)
      fail("rollout_depth", std::to_string(rollout_depth), "0 .. 10000 steps");
    positive("collision_constant_d", collision_constant_d, 1.0e9, "(0, 1e9]");
    positive("speed_epsilon_mps", speed_epsilon_mps, 1.0e9, "(0, 1e9] m/s");
    non_negative("field_weight_alpha", field_weight_alpha, "a finite number >= 0");
    non_negative("collision_weight_beta", collision_weight_beta, "a finite number >= 0");
    non_negative("speed_weight_c", speed_weight_c, "a finite number >= 0");
    non_negative("field_range_dmax_m", field_range_dmax_m, "a finite number >= 0 m");
    positive("discount", discount, 1.0, "(0, 1]");
    if (!(std::isfinite(boundary_lookahead_s) && boundary_lookahead_s >= 0.0 &&
          boundary_lookahead_s <= 60.0))
      fail("boundary_lookahead_s", std::to_string(boundary_lookahead_s), "0 .. 60 s");
    if (boundary_lookahead_from != LookaheadAnchor::state &&
        boundary_lookahead_from != LookaheadAnchor::root)
      fail("boundary_lookahead_from", std::to_string(static_cast<int>(boundary_lookahead_from)),
           "state or root");
    if (accumulation != RewardAccumulation::final_state &&
        accumulation != RewardAccumulation::discounted_path)
      fail("accumulation", std::to_string(static_cast<int>(accumulation)),
           "final_state or discounted_path");
    if (rollout_policy != RolloutPolicy::uniform && rollout_policy != RolloutPolicy::neutral)
      fail("rollout_policy", std::to_string(static_cast<int>(rollout_policy)),
           "uniform or neutral");
    non_negative("field_standstill_gap_m", field_standstill_gap_m, "a finite number >= 0 m");
    non_negative("field_time_headway_s", field_time_headway_s, "a finite number >= 0 s");
    non_negative("field_closing_time_s", field_closing_time_s, "a finite number >= 0 s");
    non_negative("field_lateral_margin_m", field_lateral_margin_m, "a finite number >= 0 m");
  }

 private:
  [[noreturn]] static void fail(const char* field, const std::string& value, const char* allowed) {
    throw std::invalid_argument(std::string("MdpParams.") + field + " = " + value + ": allowed " +
                                allowed);
  }
  static void positive(const char* field, double v, double max, const char* allowed) {
    if (!(std::isfinite(v) && v > 0.0 && v <= max)) fail(field, std::to_string(v), allowed);
  }
  static void non_negative(const char* field, double v, const char* allowed) {
    if (!(std::isfinite(v) && v >= 0.0)) fail(field, std::to_string(v), allowed);
  }
};

}  // namespace lfmcts::lanefree
