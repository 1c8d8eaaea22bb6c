#pragma once
/// @file lfmcts.hpp
/// Umbrella header: every public header of the library.
#include "core/core.hpp"
#include "core/root_parallel.hpp"
#include "core/tree_parallel.hpp"
#include "highway/highway.hpp"
#include "lanefree/lanefree.hpp"
#include "lanefree/nn_prior.hpp"
#include "nn/nn.hpp"
#include "replay/replay.hpp"
#include "version.hpp"
