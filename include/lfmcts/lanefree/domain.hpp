#pragma once
/// @file domain.hpp
/// The lane-free driving MDP as an lfmcts Domain (paper section 3).
///
/// State. Only the ego's kinematics depend on the actions: the neighbours take the neutral
/// action (constant velocity, paper section 3.5), so neighbour j at depth k is predicted from
/// the root scene as
///   px_j(k) = px_j(0) + vx_j * (k*T),   py_j(k) = py_j(0) + vy_j * (k*T).
/// A tree node therefore stores the ego's (px, py, vx, vy), its depth k, whether it is terminal
/// and the discounted return of its tree path (48 bytes), and the domain object holds the
/// observed neighbours of the root scene.
///
/// Step: the double integrator of kinematics.hpp on both axes. Terminal (geometry.hpp): the ego
/// overlaps an observed neighbour at that depth, or leaves the road. The outcome is computed
/// once, in step(), and kept in the state, so is_terminal() is a load. On a road with a profile
/// (vehicle.hpp) "the road" at a state is its narrowest cross-section along the ego's length
/// there, so the tree and the rollout meet a narrowing, a taper or a widening where it is.
///
/// The road's field (ours; 0 on a road of constant width, so the paper's MDP is unchanged):
/// on a road with a profile, r_f also holds
///   f_road = -min(1, v / w),  v = max(0, lo - (py - w/2)) + max(0, (py + w/2) - hi),
/// [lo, hi] the narrowest cross-section over [px - l/2, px + l/2 + vx * boundary_lookahead_s]:
/// the ego is pushed, in proportion, to where the road will still be when it gets there (a
/// ramp vehicle merges before the acceleration area ends, a vehicle moves out of a closing
/// part before it closes) instead of only when the exit enters the search's horizon. With
/// boundary_lookahead_from = root (the default) the window of a state t = depth T into the
/// search is vx * max(0, boundary_lookahead_s - t): every state looks to the same time ahead
/// of the decision, none beyond it; with state, every state looks boundary_lookahead_s ahead.
///
/// Observation (at the root, by reset()): every neighbour with |dx| <= visibility_m is kept for
/// the features (both sides, whatever the nudging flag). The MDP state (collisions and r_f) uses
///   nudging = true:  all of them (isotropic);
///   nudging = false: those ahead of or alongside the ego, dx > -(l_i + l_j)/2, i.e. whose front
///                    is ahead of the ego's rear; r_f then counts only dx >= 0 at the evaluated
///                    state, so a vehicle behind neither repels nor is seen.
/// At most max_neighbours (64) are kept: the nearest by |dx| when more are in range.
///
/// A root that is already terminal (the simulator lets vehicles go on after a crash) is
/// reported as such, but its descendants are judged by new events only: a neighbour that
/// overlaps the ego at the root counts in r_f (where it is strongly negative) but not as a
/// collision, and the road bounds widen to include the root's position. Otherwise every child
/// of such a root would be terminal, and the search could not plan the way out.
///
/// Rollout (evaluate): up to rollout_depth steps of uniformly random actions (or, with
/// rollout_policy = neutral, the neutral action), stopping at a terminal state. With
/// accumulation = final_state the reward (reward.hpp) is computed at the state reached, with n_s
/// its depth; with discounted_path the value is the discounted sum of the rewards of every state
/// from the root's child to the rollout's end, sum_k discount^(k-1) r(s_k) (the tree path's part
/// is kept in each NodeState by step()). All siblings share their ancestors' part, so selection
/// among them compares exactly their returns from the parent on.
///
/// Thread safety: step/is_terminal/evaluate/reward are const and may run concurrently; reset()
/// may not run concurrently with anything.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <stdexcept>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "../core/domain.hpp"
#include "../core/random.hpp"
#include "actions.hpp"
#include "field.hpp"
#include "geometry.hpp"
#include "kinematics.hpp"
#include "params.hpp"
#include "reward.hpp"
#include "vehicle.hpp"

namespace lfmcts::lanefree {

/// Why a state is terminal.
enum class Outcome : std::uint8_t {
  none = 0,       ///< not terminal
  collision = 1,  ///< overlaps an observed neighbour
  road_exit = 2,  ///< partly off the road
};

/// One tree node's state: the ego's kinematics, the depth and the outcome.
struct NodeState {
  double px_m = 0.0;        ///< ego centre, longitudinal
  double py_m = 0.0;        ///< ego centre, lateral
  double vx_mps = 0.0;      ///< ego speed, longitudinal (>= 0)
  double vy_mps = 0.0;      ///< ego speed, lateral (positive = leftward)
  std::uint32_t depth = 0;  ///< steps from the root (the root is 0)
  Outcome outcome = Outcome::none;
  /// With accumulation = discounted_path: sum over the tree path of discount^(k-1) r(s_k);
  /// 0 otherwise (and at the root).
  double path_return = 0.0;

  /// The ego's kinematics in this state.
  constexpr Kinematics kinematics() const noexcept { return {px_m, py_m, vx_mps, vy_mps}; }
  friend constexpr bool operator==(const NodeState&, const NodeState&) = default;
};
static_assert(sizeof(NodeState) == 48,
              "NodeState is 4 doubles + depth + outcome + path return, 48 bytes");

/// The lane-free MDP for one ego vehicle and the scene it observed at the root.
class LaneFreeDomain {
 public:
  using State = NodeState;
  /// |A| = 15 (actions.hpp gives the order).
  static constexpr std::size_t action_count = lanefree::action_count;
  /// Capacity of the neighbour buffer.
  static constexpr std::size_t max_neighbours = 64;

  /// Validates the parameters (std::invalid_argument naming the bad field).
  explicit LaneFreeDomain(const MdpParams& params = {}) : params_(params) { params_.validate(); }

  const MdpParams& params() const noexcept { return params_; }

  /// Observes a scene (copies its neighbours in range; no allocation) and returns the root
  /// state. Neighbours equal to the ego (same id and position) are skipped, so a simulator may
  /// pass its whole vehicle buffer.
  State reset(const Scene& scene) {
    ego_ = scene.ego;
    road_ = scene.road;
    observed_count_ = 0;
    for (const Vehicle& v : scene.neighbours) {
      if (v.id == ego_.id && v.px_m == ego_.px_m && v.py_m == ego_.py_m) continue;
      const double dist = std::abs(v.px_m - ego_.px_m);
      if (!(dist <= params_.visibility_m)) continue;
      if (observed_count_ < max_neighbours) {
        observed_[observed_count_++] = v;
        continue;
      }
      std::size_t far = 0;  // buffer full: replace the farthest if this one is nearer
      for (std::size_t i = 1; i < max_neighbours; ++i)
        if (std::abs(observed_[i].px_m - ego_.px_m) > std::abs(observed_[far].px_m - ego_.px_m))
          far = i;
      if (dist < std::abs(observed_[far].px_m - ego_.px_m)) observed_[far] = v;
    }
    // State neighbours: those not overlapping the ego at the root first (they count for
    // collisions and the field), then those already overlapping it (field only; see above).
    active_count_ = 0;
    bool root_collision = false;
    for (int pass = 0; pass < 2; ++pass) {
      for (std::size_t i = 0; i < observed_count_; ++i) {
        const Vehicle& v = observed_[i];
        const double half_length_sum = 0.5 * (ego_.length_m + v.length_m);
        if (!params_.nudging && !(v.px_m - ego_.px_m > -half_length_sum)) continue;
        const double half_width_sum = 0.5 * (ego_.width_m + v.width_m);
        const bool overlapping = rectangles_overlap(v.px_m - ego_.px_m, v.py_m - ego_.py_m,
                                                    half_length_sum, half_width_sum);
        if (overlapping != (pass == 1)) continue;
        root_collision |= overlapping;
        const std::size_t k = active_count_++;
        px0_[k] = v.px_m;
        py0_[k] = v.py_m;
        vx_[k] = v.vx_mps;
        vy_[k] = v.vy_mps;
        half_length_sum_[k] = half_length_sum;
        half_width_sum_[k] = half_width_sum;
        field_length0_[k] = half_length_sum + params_.field_standstill_gap_m;
        const double field_width = field_half_width_m(half_width_sum, params_);
        // A degenerate ellipse has no field (as in field.hpp): an infinite 1/W^2 empties it.
        inverse_field_width2_[k] = field_width > 0.0 ? 1.0 / (field_width * field_width)
                                                     : std::numeric_limits<double>::infinity();
      }
      if (pass == 0) collision_count_ = active_count_;
    }
    // Road bounds for the descendants: the road, widened to include the root if it is off it.
    const double half_width = 0.5 * ego_.width_m;
    profile_ = road_.profile.get();
    if (profile_ == nullptr) {
      road_low_m_ = std::min(0.0, ego_.py_m - half_width);
      road_high_m_ = std::max(road_.width_m, ego_.py_m + half_width);
    } else {
      const LateralBounds b = bounds_along(ego_, road_);
      allow_low_m_ = std::max(0.0, b.lo_m - (ego_.py_m - half_width));
      allow_high_m_ = std::max(0.0, ego_.py_m + half_width - b.hi_m);
    }
    State root{ego_.px_m, ego_.py_m, ego_.vx_mps, ego_.vy_mps, 0, Outcome::none};
    if (root_collision)
      root.outcome = Outcome::collision;
    else if (leaves_road(ego_, road_))
      root.outcome = Outcome::road_exit;
    return root;
  }

  /// The successor of `s` under action `a` (a < 15): the ego integrates, the depth grows by one.
  State step(const State& s, Action a) const noexcept {
    const Acceleration acc = action_table[a];
    const Kinematics k = integrate(s.kinematics(), acc.ax_mps2, acc.ay_mps2, params_.time_step_s);
    const std::uint32_t depth = s.depth + 1;
    State next{k.px_m, k.py_m, k.vx_mps, k.vy_mps, depth, classify(k, depth)};
    if (params_.accumulation == RewardAccumulation::discounted_path)
      next.path_return =
          s.path_return + std::pow(params_.discount, static_cast<double>(s.depth)) * reward(next);
    return next;
  }

  /// Collision or road exit.
  bool is_terminal(const State& s) const noexcept { return s.outcome != Outcome::none; }

  /// A random rollout of up to rollout_depth steps from `leaf`; the reward where it stops.
  /// Same result as stepping with step(); faster, because the collision test of each step only
  /// looks at the neighbours that can reach the ego within the rollout (see rollout_candidates).
  template <class Rng>
  double evaluate(const State& leaf, Rng& rng) const {
    const bool discounted = params_.accumulation == RewardAccumulation::discounted_path;
    if (leaf.outcome != Outcome::none || params_.rollout_depth == 0)
      return discounted ? leaf.path_return : reward(leaf);
    std::array<std::uint8_t, max_neighbours> candidates;
    const std::size_t count = rollout_candidates(leaf, params_.rollout_depth, candidates);
    const bool neutral = params_.rollout_policy == RolloutPolicy::neutral;
    State s = leaf;
    double value = leaf.path_return;
    double weight = discounted ? std::pow(params_.discount, static_cast<double>(leaf.depth)) : 0.0;
    for (std::uint32_t i = 0; i < params_.rollout_depth && s.outcome == Outcome::none; ++i) {
      const Action a =
          neutral ? neutral_action : static_cast<Action>(uniform_index(rng, action_count));
      const Acceleration acc = action_table[a];
      const Kinematics k = integrate(s.kinematics(), acc.ax_mps2, acc.ay_mps2, params_.time_step_s);
      s = State{k.px_m,   k.py_m,      k.vx_mps,
                k.vy_mps, s.depth + 1, classify(k, s.depth + 1, candidates.data(), count)};
      if (discounted) {
        value += weight * reward(s);
        weight *= params_.discount;
      }
    }
    return discounted ? value : reward(s);
  }

  /// r(s) (paper equation 5).
  double reward(const State& s) const noexcept { return reward_terms(s).total; }

  /// r(s) and its terms.
  RewardTerms reward_terms(const State& s) const noexcept {
    return combine_reward(field_sum(s),
                          collision_term(s.outcome != Outcome::none, s.depth, params_),
                          speed_term(s.vx_mps, ego_.desired_speed_mps, params_), params_);
  }

  /// r_f(s): sum of f_ij over the neighbours of the MDP state with |dx| <= d_max (behind ones
  /// only with nudging), plus the road's field f_road on a road with a profile.
  double field_sum(const State& s) const noexcept {
    const double vehicles = vehicle_field_sum(s);
    return profile_ == nullptr ? vehicles : vehicles + road_field(s);
  }

  /// f_road(s) (file comment): 0 on a road of constant width, in [-1, 0] otherwise.
  double road_field(const State& s) const noexcept {
    if (profile_ == nullptr || !(params_.boundary_lookahead_s > 0.0)) return 0.0;
    const double half_l = 0.5 * ego_.length_m, half_w = 0.5 * ego_.width_m;
    double ahead_s = params_.boundary_lookahead_s;
    if (params_.boundary_lookahead_from == LookaheadAnchor::root)
      ahead_s = std::max(0.0, ahead_s - static_cast<double>(s.depth) * params_.time_step_s);
    const LateralBounds b = profile_->over(s.px_m - half_l, s.px_m + half_l + s.vx_mps * ahead_s);
    const double v =
        std::max(0.0, b.lo_m - (s.py_m - half_w)) + std::max(0.0, s.py_m + half_w - b.hi_m);
    return -std::min(1.0, v / ego_.width_m);
  }

  /// The neighbours' part of r_f(s).
  double vehicle_field_sum(const State& s) const noexcept {
    // The ellipse of field.hpp with its constant parts precomputed at reset():
    // f = -max(0, 1 - dx^2 / L^2 - dy^2 / W^2), L = L0 + h v_follower + tc max(0, closing).
    const double t = static_cast<double>(s.depth) * params_.time_step_s;
    const double h = params_.field_time_headway_s, tc = params_.field_closing_time_s;
    const double d_max = params_.field_range_dmax_m;
    double sum = 0.0;
    for (std::size_t j = 0; j < active_count_; ++j) {
      const double dx = px0_[j] + vx_[j] * t - s.px_m;
      if (!(std::abs(dx) <= d_max) || (!params_.nudging && dx < 0.0)) continue;
      const double dy = py0_[j] + vy_[j] * t - s.py_m;
      const double lateral = 1.0 - dy * dy * inverse_field_width2_[j];
      if (!(lateral > 0.0)) continue;  // outside the ellipse's lateral extent: f = 0
      const bool ahead = dx >= 0.0;
      const double follower = ahead ? s.vx_mps : vx_[j];
      const double leader = ahead ? vx_[j] : s.vx_mps;
      const double half_length =
          field_length0_[j] + h * follower + tc * std::max(0.0, follower - leader);
      const double inside = lateral - dx * dx / (half_length * half_length);
      if (inside > 0.0) sum -= inside;
    }
    return sum;
  }

  /// Whether the ego with kinematics `k` at depth `depth` collides or is off the road.
  Outcome classify(const Kinematics& k, std::uint32_t depth) const noexcept {
    const double t = static_cast<double>(depth) * params_.time_step_s;
    bool hit = false;
    std::size_t j = 0;
#if defined(__SSE2__)
    {  // Two neighbours at a time: |dx| < l and |dy| < w, as rectangles_overlap tests them.
      const __m128d vt = _mm_set1_pd(t), vpx = _mm_set1_pd(k.px_m), vpy = _mm_set1_pd(k.py_m);
      const __m128d sign = _mm_set1_pd(-0.0);
      __m128d any = _mm_setzero_pd();
      for (; j + 2 <= collision_count_; j += 2) {
        const __m128d dx = _mm_sub_pd(
            _mm_add_pd(_mm_loadu_pd(px0_.data() + j), _mm_mul_pd(_mm_loadu_pd(vx_.data() + j), vt)),
            vpx);
        const __m128d dy = _mm_sub_pd(
            _mm_add_pd(_mm_loadu_pd(py0_.data() + j), _mm_mul_pd(_mm_loadu_pd(vy_.data() + j), vt)),
            vpy);
        const __m128d hl = _mm_loadu_pd(half_length_sum_.data() + j);
        const __m128d hw = _mm_loadu_pd(half_width_sum_.data() + j);
        const __m128d in_x =
            _mm_and_pd(_mm_cmplt_pd(dx, hl), _mm_cmplt_pd(_mm_xor_pd(dx, sign), hl));
        const __m128d in_y =
            _mm_and_pd(_mm_cmplt_pd(dy, hw), _mm_cmplt_pd(_mm_xor_pd(dy, sign), hw));
        any = _mm_or_pd(any, _mm_and_pd(in_x, in_y));
      }
      hit = _mm_movemask_pd(any) != 0;
    }
#endif
    for (; j < collision_count_; ++j) hit |= overlaps(j, k, t);
    if (hit) return Outcome::collision;
    if (off_road(k)) return Outcome::road_exit;
    return Outcome::none;
  }

  /// The neighbours that can overlap the ego at some step of a rollout of `steps` steps from
  /// `s`, whatever the actions: for each axis, the relative position over the horizon
  /// tau = steps*T lies within the straight-line relative motion widened by a_max tau^2 / 2
  /// (a_max = 5 m/s^2 longitudinally, 1 m/s^2 laterally; braking to a stop only shortens the
  /// ego's path, which stays inside that bound). A neighbour whose interval on either axis stays
  /// clear of the overlap zone (with a 1e-6 m margin against rounding) cannot collide, so
  /// skipping it changes no result. Writes their indices to `out`; returns their count.
  std::size_t rollout_candidates(const State& s, std::uint32_t steps,
                                 std::array<std::uint8_t, max_neighbours>& out) const noexcept {
    const double t0 = static_cast<double>(s.depth) * params_.time_step_s;
    const double tau = static_cast<double>(steps) * params_.time_step_s;
    constexpr double margin_m = 1e-6;
    const double reach_x = 0.5 * max_abs_ax_mps2 * tau * tau + margin_m;
    const double reach_y = 0.5 * max_abs_ay_mps2 * tau * tau + margin_m;
    std::size_t n = 0;
    std::size_t j = 0;
#if defined(__SSE2__)
    {  // Two neighbours at a time, with the scalar loop's operations (the same tests, exactly:
       // _mm_min_pd(b, a) is b < a ? b : a, which is std::min(a, b), NaN included; so for max).
      const __m128d vt0 = _mm_set1_pd(t0), vtau = _mm_set1_pd(tau);
      const __m128d vpx = _mm_set1_pd(s.px_m), vpy = _mm_set1_pd(s.py_m);
      const __m128d vvx = _mm_set1_pd(s.vx_mps), vvy = _mm_set1_pd(s.vy_mps);
      const __m128d rx = _mm_set1_pd(reach_x), ry = _mm_set1_pd(reach_y);
      const __m128d sign = _mm_set1_pd(-0.0);
      for (; j + 2 <= collision_count_; j += 2) {
        const __m128d nvx = _mm_loadu_pd(vx_.data() + j), nvy = _mm_loadu_pd(vy_.data() + j);
        const __m128d dx0 =
            _mm_sub_pd(_mm_add_pd(_mm_loadu_pd(px0_.data() + j), _mm_mul_pd(nvx, vt0)), vpx);
        const __m128d dx1 = _mm_add_pd(dx0, _mm_mul_pd(_mm_sub_pd(nvx, vvx), vtau));
        const __m128d dy0 =
            _mm_sub_pd(_mm_add_pd(_mm_loadu_pd(py0_.data() + j), _mm_mul_pd(nvy, vt0)), vpy);
        const __m128d dy1 = _mm_add_pd(dy0, _mm_mul_pd(_mm_sub_pd(nvy, vvy), vtau));
        const __m128d hl = _mm_loadu_pd(half_length_sum_.data() + j);
        const __m128d hw = _mm_loadu_pd(half_width_sum_.data() + j);
        const __m128d clear_x =
            _mm_or_pd(_mm_cmpge_pd(_mm_sub_pd(_mm_min_pd(dx1, dx0), rx), hl),
                      _mm_cmple_pd(_mm_add_pd(_mm_max_pd(dx1, dx0), rx), _mm_xor_pd(hl, sign)));
        const __m128d clear_y =
            _mm_or_pd(_mm_cmpge_pd(_mm_sub_pd(_mm_min_pd(dy1, dy0), ry), hw),
                      _mm_cmple_pd(_mm_add_pd(_mm_max_pd(dy1, dy0), ry), _mm_xor_pd(hw, sign)));
        const int clear = _mm_movemask_pd(_mm_or_pd(clear_x, clear_y));
        out[n] = static_cast<std::uint8_t>(j);
        n += (clear & 1) ? 0 : 1;
        out[n] = static_cast<std::uint8_t>(j + 1);
        n += (clear & 2) ? 0 : 1;
      }
    }
#endif
    for (; j < collision_count_; ++j) {
      const double dx0 = px0_[j] + vx_[j] * t0 - s.px_m;
      const double dx1 = dx0 + (vx_[j] - s.vx_mps) * tau;
      const double dy0 = py0_[j] + vy_[j] * t0 - s.py_m;
      const double dy1 = dy0 + (vy_[j] - s.vy_mps) * tau;
      const double hl = half_length_sum_[j], hw = half_width_sum_[j];
      const bool clear_x =
          std::min(dx0, dx1) - reach_x >= hl || std::max(dx0, dx1) + reach_x <= -hl;
      const bool clear_y =
          std::min(dy0, dy1) - reach_y >= hw || std::max(dy0, dy1) + reach_y <= -hw;
      out[n] = static_cast<std::uint8_t>(j);
      n += (clear_x || clear_y) ? 0 : 1;
    }
    return n;
  }

  // --- what was observed ----------------------------------------------------------------------
  /// The ego as observed at the root (its size and desired speed hold at every depth).
  const Vehicle& ego() const noexcept {
    return ego_;
  }
  const Road& road() const noexcept {
    return road_;
  }
  /// Neighbours within visibility at the root (both sides), in scene order.
  std::size_t observed_count() const noexcept {
    return observed_count_;
  }
  /// Observed neighbour i at the root.
  const Vehicle& observed(std::size_t i) const noexcept {
    return observed_[i];
  }
  /// Neighbours in the MDP state (collisions, r_f): all observed with nudging, else front ones.
  std::size_t state_neighbour_count() const noexcept {
    return active_count_;
  }

  /// Observed neighbour i predicted at depth k (constant velocity, formula in the file comment).
  Vehicle predicted(std::size_t i, std::uint32_t depth) const noexcept {
    Vehicle v = observed_[i];
    const double t = static_cast<double>(depth) * params_.time_step_s;
    v.px_m = v.px_m + v.vx_mps * t;
    v.py_m = v.py_m + v.vy_mps * t;
    return v;
  }

  /// The ego in state `s` (size and desired speed from the root).
  Vehicle ego_at(const State& s) const noexcept {
    Vehicle v = ego_;
    v.px_m = s.px_m;
    v.py_m = s.py_m;
    v.vx_mps = s.vx_mps;
    v.vy_mps = s.vy_mps;
    return v;
  }

 private:
  static constexpr double max_abs_ax_mps2 = 5.0;
  static constexpr double max_abs_ay_mps2 = 1.0;

  /// The descendants' road test (the bounds widen only when the root is off the road).
  bool off_road(const Kinematics& k) const noexcept {
    const double half = 0.5 * ego_.width_m;
    if (profile_ == nullptr) return (k.py_m - half < road_low_m_) | (k.py_m + half > road_high_m_);
    const double half_l = 0.5 * ego_.length_m;
    const LateralBounds b = profile_->over(k.px_m - half_l, k.px_m + half_l);
    return (k.py_m - half < b.lo_m - allow_low_m_) | (k.py_m + half > b.hi_m + allow_high_m_);
  }

  /// Overlap with state neighbour j, the ego at `k`, time t = depth*T.
  bool overlaps(std::size_t j, const Kinematics& k, double t) const noexcept {
    return rectangles_overlap(px0_[j] + vx_[j] * t - k.px_m, py0_[j] + vy_[j] * t - k.py_m,
                              half_length_sum_[j], half_width_sum_[j]);
  }

  /// classify() over a subset of the state neighbours.
  Outcome classify(const Kinematics& k, std::uint32_t depth, const std::uint8_t* subset,
                   std::size_t count) const noexcept {
    const double t = static_cast<double>(depth) * params_.time_step_s;
    bool hit = false;
    for (std::size_t i = 0; i < count; ++i) hit |= overlaps(subset[i], k, t);
    if (hit) return Outcome::collision;
    if (off_road(k)) return Outcome::road_exit;
    return Outcome::none;
  }

  MdpParams params_;
  Vehicle ego_{};
  Road road_{};
  std::size_t observed_count_ = 0;
  std::size_t active_count_ = 0;     // state neighbours (field)
  std::size_t collision_count_ = 0;  // the first ones, not overlapping at the root (collisions)
  double road_low_m_ = 0.0;
  double road_high_m_ = 10.2;
  const RoadProfile* profile_ = nullptr;  // road_'s profile (road_ keeps it alive), or null
  double allow_low_m_ = 0.0;              // with a profile: how far the root is off the road
  double allow_high_m_ = 0.0;
  std::array<Vehicle, max_neighbours> observed_{};
  // The MDP-state neighbours, structure of arrays for the collision and field loops.
  std::array<double, max_neighbours> px0_{};
  std::array<double, max_neighbours> py0_{};
  std::array<double, max_neighbours> vx_{};
  std::array<double, max_neighbours> vy_{};
  std::array<double, max_neighbours> half_length_sum_{};
  std::array<double, max_neighbours> half_width_sum_{};
  std::array<double, max_neighbours> field_length0_{};         // (l_i+l_j)/2 + s0
  std::array<double, max_neighbours> inverse_field_width2_{};  // 1 / ((w_i+w_j)/2 + m)^2
};

static_assert(lfmcts::check_domain<LaneFreeDomain, lfmcts::DefaultRng>());
static_assert(
    [] {
      for (const Acceleration& a : action_table)
        if (a.ax_mps2 > 5.0 || a.ax_mps2 < -5.0 || a.ay_mps2 > 1.0 || a.ay_mps2 < -1.0)
          return false;
      return true;
    }(),
    "rollout_candidates assumes |ax| <= 5 and |ay| <= 1 m/s^2");

}  // namespace lfmcts::lanefree
