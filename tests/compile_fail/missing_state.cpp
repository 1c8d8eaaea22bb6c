// EXPECT: must have a copyable member type `State`
#include <lfmcts/core/search.hpp>
struct NoState {
  static constexpr std::size_t action_count = 2;
};
lfmcts::Search<NoState> search;
