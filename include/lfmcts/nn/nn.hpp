#pragma once
/// @file nn.hpp
/// Umbrella header of the network module: inference, model files, datasets, training and
/// calibration (paper appendix A). Namespace lfmcts::nn; needs Eigen 3.4 and nlohmann_json.

#include <lfmcts/nn/calibration.hpp>
#include <lfmcts/nn/dataset.hpp>
#include <lfmcts/nn/mlp.hpp>
#include <lfmcts/nn/model_io.hpp>
#include <lfmcts/nn/rng.hpp>
#include <lfmcts/nn/simd.hpp>
#include <lfmcts/nn/train.hpp>
