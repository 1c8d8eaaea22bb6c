#pragma once
/// @file result.hpp
/// What a search returns (SearchResult, ChildStatistics, StopReason), the root action rule,
/// and the per-node statistics (NodeStats) every search keeps.

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "config.hpp"
#include "domain.hpp"

namespace lfmcts {

/// Why a search stopped.
enum class StopReason : std::uint8_t { iterations, time_budget, node_cap };

/// Statistics of one child of the root.
struct ChildStatistics {
  Action action = 0;
  std::uint32_t visits = 0;  ///< N(root, a)
  double q = 0.0;      ///< mean reward, 0 when unvisited (two players: for the player to move)
  float prior = 0.0f;  ///< P(root, a) (renormalised over the legal actions, 0 if illegal)
  bool legal = true;   ///< false for an action the domain's legal_actions ruled out at the root
};

/// What a search returns. Owned by the Search object and overwritten by its next run or resume.
struct SearchResult {
  Action action = 0;                      ///< the chosen root action
  std::vector<ChildStatistics> children;  ///< one per action, in action order (illegal too)
  std::vector<float> visit_distribution;  ///< N(root, a) / sum_a N(root, a), in action order
  /// Mean reward backed up through the root, 0 if none; two players: for the player to move at
  /// the root (the view of the children's q).
  double root_value = 0.0;
  std::uint64_t iterations = 0;  ///< iterations completed
  std::size_t nodes = 0;         ///< nodes in the tree, root included
  std::size_t max_depth = 0;     ///< deepest node created (root = 0)
  double elapsed_s = 0.0;        ///< wall time of the search
  StopReason stop_reason = StopReason::iterations;
};

/// The root action rule (SearchConfig::root_action) applied to a root's statistics, one per
/// action in action order, whose visits sum to `total_visits`: with no visits, the legal action
/// of highest prior; otherwise the most visited (ties: higher Q, then lower index) or the
/// visited action of highest Q (ties: more visits, then lower index). Used by Search and by
/// RootParallelSearch on its merged statistics.
inline Action choose_root_action(std::span<const ChildStatistics> ch, std::uint64_t total_visits,
                                 RootActionRule rule) {
  // The first legal action (action 0 unless the domain rules it out at the root).
  std::size_t best = 0;
  while (!ch[best].legal) ++best;
  if (total_visits == 0) {  // no iteration ran: highest prior
    for (std::size_t a = best + 1; a < ch.size(); ++a)
      if (ch[a].legal && ch[a].prior > ch[best].prior) best = a;
    return static_cast<Action>(best);
  }
  if (rule == RootActionRule::most_visits) {
    for (std::size_t a = best + 1; a < ch.size(); ++a)
      if (ch[a].legal && (ch[a].visits > ch[best].visits ||
                          (ch[a].visits == ch[best].visits && ch[a].q > ch[best].q)))
        best = a;
  } else {
    bool found = false;
    for (std::size_t a = 0; a < ch.size(); ++a) {
      if (ch[a].visits == 0) continue;  // an illegal action has no visits
      if (!found || ch[a].q > ch[best].q ||
          (ch[a].q == ch[best].q && ch[a].visits > ch[best].visits)) {
        best = a;
        found = true;
      }
    }
  }
  return static_cast<Action>(best);
}

/// Per-node statistics; a node's state lives at the same index in the state array.
struct NodeStats {
  double value_sum = 0.0;         ///< sum of backed-up rewards
  std::uint32_t visits = 0;       ///< N(s)
  std::uint32_t first_child = 0;  ///< id of child 0 (meaningful when child_count > 0)
  std::uint32_t parent = 0;       ///< parent id (the root is its own parent)
  float prior = 0.0f;             ///< P(parent, action)
  Action action = 0;              ///< action from the parent
  std::uint16_t child_count = 0;  ///< 0 while a leaf
  std::uint16_t depth = 0;        ///< root = 0
  std::uint8_t terminal = 0;      ///< domain.is_terminal(state)
  /// Two-player domains: the player who moved into this node (player(parent state)); the
  /// node's value_sum is from that player's view. The root counts as moved into by the
  /// opponent of the player to move there. 0 in single-agent domains.
  std::uint8_t mover = 0;
};
static_assert(sizeof(NodeStats) == 32, "NodeStats is laid out to be 32 bytes");

}  // namespace lfmcts
