#pragma once
/// @file lanefree.hpp
/// Umbrella header of the lane-free driving domain: everything in lfmcts/lanefree/.
#include "actions.hpp"
#include "domain.hpp"
#include "features.hpp"
#include "field.hpp"
#include "geometry.hpp"
#include "kinematics.hpp"
#include "params.hpp"
#include "planner.hpp"
#include "reward.hpp"
#include "vehicle.hpp"
