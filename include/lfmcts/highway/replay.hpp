#pragma once
/// @file replay.hpp
/// The replays moved to their own module: lfmcts/replay/replay.hpp (same names, namespace
/// lfmcts::highway). This header includes it, so existing includes keep compiling.
#include "../replay/replay.hpp"
