#pragma once
/// @file lfmcts.hpp
/// Umbrella header: every public header of the library.
#include "core/core.hpp"
#include "lanefree/lanefree.hpp"
#include "version.hpp"
