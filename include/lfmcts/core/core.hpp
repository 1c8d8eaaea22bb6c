#pragma once
/// @file core.hpp
/// Umbrella header of the generic search: everything in lfmcts/core/.
#include "config.hpp"
#include "domain.hpp"
#include "interleaved.hpp"
#include "policy.hpp"
#include "prior.hpp"
#include "random.hpp"
#include "search.hpp"
