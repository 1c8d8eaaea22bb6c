#pragma once
/// @file sumo.hpp
/// The SUMO bridge: every header of lfmcts/sumo/. Needs SUMO's C++ TraCI client
/// (libtracicpp, headers libsumo/libtraci.h; Debian's sumo package): CMake target lfmcts::sumo
/// in this project's build (LFMCTS_WITH_SUMO). docs/sumo.md describes it.
#include "bridge.hpp"
#include "collision_output.hpp"
#include "connection.hpp"
#include "options.hpp"
#include "process.hpp"
#include "run_files.hpp"
#include "scenario.hpp"
#include "summary.hpp"
