// Golden trees of the planner: fingerprints of a whole decision's tree from fixed seeds, computed
// with the core as it was before the opt-in features of issue 14. The lane-free domain uses none
// of them, so its searches must stay bit-identical; a changed fingerprint means they did not.
#include <bit>
#include <catch2/catch.hpp>
#include <cstdint>
#include <lfmcts/lanefree/planner.hpp>
#include <span>
#include <vector>

using namespace lfmcts::lanefree;

namespace {
Vehicle car(double px, double py, double vx, double vd, std::uint32_t id) {
  return Vehicle{.px_m = px, .py_m = py, .vx_mps = vx, .desired_speed_mps = vd, .id = id};
}

std::uint64_t fingerprint(const Planner& planner, const Decision& d) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  auto add = [&h](std::uint64_t v) {
    for (int i = 0; i < 8; ++i) {
      h ^= (v >> (8 * i)) & 0xFF;
      h *= 0x100000001b3ULL;
    }
  };
  for (const auto& n : planner.nodes()) {
    add(std::bit_cast<std::uint64_t>(n.value_sum));
    add(n.visits);
    add(n.first_child);
    add(n.parent);
    add(std::bit_cast<std::uint32_t>(n.prior));
    add(n.action);
    add(n.child_count);
    add(n.depth);
    add(n.terminal);
  }
  add(d.action);
  add(std::bit_cast<std::uint64_t>(d.q));
  add(d.iterations);
  add(d.nodes);
  return h;
}

std::uint64_t decide(PlannerConfig config, bool with_prior, std::uint64_t seed) {
  Planner planner(config);
  const std::vector<Vehicle> others{car(130.0, 5.0, 20.0, 20.0, 1), car(90.0, 3.0, 27.0, 30.0, 2),
                                    car(115.0, 7.5, 24.0, 26.0, 3)};
  const Scene scene{car(100.0, 5.0, 25.0, 30.0, 0), others, Road{}};
  lfmcts::DefaultRng rng(seed);
  if (!with_prior) return fingerprint(planner, planner.decide(scene, rng));
  lfmcts::CallablePrior prior([](const NodeState& s, std::span<float> out) {
    // A fixed, state-dependent fake network.
    float sum = 0.0f;
    for (std::size_t a = 0; a < out.size(); ++a) {
      out[a] = 1.0f + static_cast<float>((a * 7 + static_cast<std::size_t>(s.depth)) % 5);
      sum += out[a];
    }
    for (float& p : out) p /= sum;
  });
  return fingerprint(planner, planner.decide(scene, rng, prior));
}

void check_golden(const char* name, std::uint64_t actual, std::uint64_t expected) {
  INFO(name << ": fingerprint 0x" << std::hex << actual << ", expected 0x" << expected);
  CHECK(actual == expected);
}
}  // namespace

TEST_CASE("golden trees: planner decisions are bit-identical to the pre-issue-14 core",
          "[lanefree][planner][golden]") {
  check_golden("planner_uct_nudging",
               decide(PlannerConfig{.search = {.iterations = 400}}, false, 1),
               0x7fce52db8b568f52ULL);
  check_golden(
      "planner_uct_front",
      decide(PlannerConfig{.mdp = {.nudging = false}, .search = {.iterations = 300}}, false, 2),
      0x6e223160e67ebb81ULL);
  check_golden("planner_puct_prior",
               decide(PlannerConfig{.search = {.iterations = 400, .fpu = lfmcts::Fpu::fixed(0.0)},
                                    .policy = PolicyKind::puct_variant_4},
                      true, 3),
               0xa4cd4cc8c059f069ULL);
}
