#pragma once
/// @file features.hpp
/// The network's inputs for one tree state: the paper's 62 (appendix A.1), and a set of 68 that
/// also sees the road's boundaries (ours, for roads whose width varies).
///
/// Layout of the paper's set, FeatureSet::paper (floats, in this order):
///   [0, 6)    ego {py, vx, vy, w, l, vd}
///   [6, 34)   4 front slots, nearest first, each {dx, dy, vx, vy, w, l, vd}
///   [34, 62)  4 back slots, nearest first, same 7 values
/// FeatureSet::boundaries is those 62, then for each look-ahead d in {0, 25, 50} m (the last
/// is the default visibility) the distances from the ego's centre to the right and the left
/// boundary at x = px + d:
///   [62, 68)  {py - right(px), left(px) - py, py - right(px + 25), left(px + 25) - py,
///              py - right(px + 50), left(px + 50) - py}
/// (Road::at; on a road of constant width W they are py and W - py at every d). A model file
/// says which set it takes (model format version 3, "input_features": "boundaries"; versions
/// 1 and 2 take the paper's).
/// with dx = px_j - px_ego, dy = py_j - py_ego, and absolute speeds vx, vy of the neighbour.
/// A neighbour is "front" when dx >= 0 (so one exactly level with the ego is in front) and
/// "back" when dx < 0; only |dx| <= visibility_m counts; the nearest are those of smallest |dx|,
/// ties kept in scene order. Neighbours are the root's observed ones predicted at the state's
/// depth (constant velocity); the ego comes from the state. The encoding does not depend on
/// the nudging flag: the network always sees both sides, as the paper trains on nudging data.
///
/// Virtual neighbours fill empty slots (ours): dx = +visibility_m (front) or -visibility_m
/// (back), dy = 0, vx = the ego's vx, vy = 0, w = l = 0, vd = 0. No real vehicle has zero size,
/// so the network can tell them apart; a zero relative speed at the edge of visibility makes
/// them look harmless.

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>

#include "domain.hpp"

namespace lfmcts::lanefree {

/// The input sets a lane-free network can take (see the file comment).
enum class FeatureSet : std::uint8_t {
  paper,       ///< the paper's 62
  boundaries,  ///< the 62, then 6 distances to the boundaries
};

/// Number of inputs of the paper's set (and the first 62 of every set).
inline constexpr std::size_t feature_count = 62;
/// Look-ahead distances of the boundary inputs (m ahead of the ego's centre).
inline constexpr std::array<double, 3> boundary_lookahead_m{0.0, 25.0, 50.0};
/// Inputs the boundary set adds: right and left distance at each look-ahead.
inline constexpr std::size_t boundary_feature_count = 2 * boundary_lookahead_m.size();
/// The most inputs of any set (buffers sized for every set).
inline constexpr std::size_t max_feature_count = feature_count + boundary_feature_count;

/// Number of inputs of `set`.
constexpr std::size_t feature_count_of(FeatureSet set) noexcept {
  return set == FeatureSet::boundaries ? max_feature_count : feature_count;
}

/// Name of a set as configurations and model files ("input_features") spell it.
inline const char* to_string(FeatureSet set) noexcept {
  return set == FeatureSet::boundaries ? "boundaries" : "paper";
}

/// Parses "paper" or "boundaries"; std::invalid_argument naming the allowed values otherwise.
inline FeatureSet parse_feature_set(std::string_view name) {
  if (name == "paper") return FeatureSet::paper;
  if (name == "boundaries") return FeatureSet::boundaries;
  throw std::invalid_argument("feature set \"" + std::string(name) +
                              "\": allowed paper, boundaries");
}
/// Values of the ego block.
inline constexpr std::size_t ego_feature_count = 6;
/// Values per neighbour slot.
inline constexpr std::size_t neighbour_feature_count = 7;
/// Neighbour slots on each side.
inline constexpr std::size_t slots_per_side = 4;

/// Offsets inside the values.
namespace feature_index {
inline constexpr std::size_t ego_py = 0, ego_vx = 1, ego_vy = 2, ego_w = 3, ego_l = 4, ego_vd = 5;
/// First value of neighbour slot s (0..3 front, 4..7 back).
constexpr std::size_t slot(std::size_t s) noexcept {
  return ego_feature_count + neighbour_feature_count * s;
}
inline constexpr std::size_t dx = 0, dy = 1, vx = 2, vy = 3, w = 4, l = 5, vd = 6;  ///< in a slot
/// The boundary set's distance to the right (left) boundary at look-ahead k.
constexpr std::size_t right_boundary(std::size_t k) noexcept {
  return feature_count + 2 * k;
}
constexpr std::size_t left_boundary(std::size_t k) noexcept {
  return feature_count + 2 * k + 1;
}
}  // namespace feature_index

static_assert(ego_feature_count + 2 * slots_per_side * neighbour_feature_count == feature_count);

/// Writes the features of `state` in `set` into out[0, n), n = feature_count_of(set). Throws
/// std::length_error unless out.size() >= n.
inline void encode_features(const LaneFreeDomain& domain, const NodeState& state,
                            std::span<float> out, FeatureSet set = FeatureSet::paper) {
  if (out.size() < feature_count_of(set))
    throw std::length_error("lfmcts::lanefree::encode_features: buffer of " +
                            std::to_string(out.size()) + " floats, need " +
                            std::to_string(feature_count_of(set)));
  const Vehicle& ego = domain.ego();
  const double visibility = domain.params().visibility_m;
  float* f = out.data();
  f[feature_index::ego_py] = static_cast<float>(state.py_m);
  f[feature_index::ego_vx] = static_cast<float>(state.vx_mps);
  f[feature_index::ego_vy] = static_cast<float>(state.vy_mps);
  f[feature_index::ego_w] = static_cast<float>(ego.width_m);
  f[feature_index::ego_l] = static_cast<float>(ego.length_m);
  f[feature_index::ego_vd] = static_cast<float>(ego.desired_speed_mps);

  // The 4 nearest on each side by insertion into short sorted lists (stable: ties keep order).
  struct Pick {
    double distance_m;
    std::size_t index;
  };
  std::array<Pick, slots_per_side> front{}, back{};
  std::size_t front_n = 0, back_n = 0;
  const double t = static_cast<double>(state.depth) * domain.params().time_step_s;
  auto insert = [](std::array<Pick, slots_per_side>& list, std::size_t& n, Pick p) {
    if (n == slots_per_side && !(p.distance_m < list[n - 1].distance_m)) return;
    std::size_t i = n < slots_per_side ? n++ : n - 1;
    while (i > 0 && p.distance_m < list[i - 1].distance_m) {
      list[i] = list[i - 1];
      --i;
    }
    list[i] = p;
  };
  for (std::size_t i = 0; i < domain.observed_count(); ++i) {
    const Vehicle& v = domain.observed(i);
    const double dx = v.px_m + v.vx_mps * t - state.px_m;
    if (!(std::abs(dx) <= visibility)) continue;
    if (dx >= 0.0)
      insert(front, front_n, {dx, i});
    else
      insert(back, back_n, {-dx, i});
  }

  auto write = [&](std::size_t slot, const Pick* pick, double sign) {
    float* s = f + feature_index::slot(slot);
    if (pick == nullptr) {
      s[feature_index::dx] = static_cast<float>(sign * visibility);
      s[feature_index::dy] = 0.0f;
      s[feature_index::vx] = static_cast<float>(state.vx_mps);
      s[feature_index::vy] = 0.0f;
      s[feature_index::w] = 0.0f;
      s[feature_index::l] = 0.0f;
      s[feature_index::vd] = 0.0f;
      return;
    }
    const Vehicle& v = domain.observed(pick->index);
    s[feature_index::dx] = static_cast<float>(v.px_m + v.vx_mps * t - state.px_m);
    s[feature_index::dy] = static_cast<float>(v.py_m + v.vy_mps * t - state.py_m);
    s[feature_index::vx] = static_cast<float>(v.vx_mps);
    s[feature_index::vy] = static_cast<float>(v.vy_mps);
    s[feature_index::w] = static_cast<float>(v.width_m);
    s[feature_index::l] = static_cast<float>(v.length_m);
    s[feature_index::vd] = static_cast<float>(v.desired_speed_mps);
  };
  for (std::size_t s = 0; s < slots_per_side; ++s) {
    write(s, s < front_n ? &front[s] : nullptr, 1.0);
    write(slots_per_side + s, s < back_n ? &back[s] : nullptr, -1.0);
  }
  if (set != FeatureSet::boundaries) return;
  const Road& road = domain.road();
  for (std::size_t k = 0; k < boundary_lookahead_m.size(); ++k) {
    const LateralBounds b = road.at(state.px_m + boundary_lookahead_m[k]);
    f[feature_index::right_boundary(k)] = static_cast<float>(state.py_m - b.lo_m);
    f[feature_index::left_boundary(k)] = static_cast<float>(b.hi_m - state.py_m);
  }
}

/// Writes the features of every state, row i at out[n i, n i + n), n = feature_count_of(set).
/// Throws std::length_error unless out.size() >= n * states.size(). No allocation.
inline void encode_features(const LaneFreeDomain& domain, std::span<const NodeState> states,
                            std::span<float> out, FeatureSet set = FeatureSet::paper) {
  const std::size_t n = feature_count_of(set);
  if (out.size() < n * states.size())
    throw std::length_error("lfmcts::lanefree::encode_features: buffer of " +
                            std::to_string(out.size()) + " floats, need " + std::to_string(n) +
                            " * " + std::to_string(states.size()));
  for (std::size_t i = 0; i < states.size(); ++i)
    encode_features(domain, states[i], out.subspan(i * n, n), set);
}

/// The features of a scene's ego at the root (observes the scene with `params`; no allocation,
/// but the domain object lives on the stack, about 10 KB).
inline void encode_scene_features(const Scene& scene, const MdpParams& params, std::span<float> out,
                                  FeatureSet set = FeatureSet::paper) {
  LaneFreeDomain domain(params);
  const NodeState root = domain.reset(scene);
  encode_features(domain, root, out, set);
}

}  // namespace lfmcts::lanefree
