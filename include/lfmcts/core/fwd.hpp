#pragma once
/// @file fwd.hpp
/// Forward declarations of the core's public types.
#include <cstdint>

namespace lfmcts {
using Action = std::uint16_t;
struct SearchConfig;
struct SelectionStats;
struct Uct;
struct PuctVariant4;
struct PuctAlphaZero;
struct UniformPrior;
struct SearchResult;
struct ChildStatistics;
class Xoshiro256;
template <class D, class P, class Rng>
class Search;
template <class D, class P, class Rng>
class RootParallelSearch;
template <class D, class P, class Rng>
class TreeParallelSearch;
}  // namespace lfmcts
