#pragma once
/// @file highway.hpp
/// Umbrella header of the open-highway simulator: everything in lfmcts/highway/.
#include "agent_planner.hpp"
#include "config.hpp"
#include "environment.hpp"
#include "insertion.hpp"
#include "metrics.hpp"
#include "planners.hpp"
#include "recorder.hpp"
#include "ring_buffer.hpp"
#include "runner.hpp"
#include "safety.hpp"
#include "simulator.hpp"
#include "thread_pool.hpp"
#include "writers.hpp"
