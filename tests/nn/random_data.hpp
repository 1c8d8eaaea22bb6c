#pragma once
// Random inputs shared by the network tests (tests/nn/): uniform in [-2, 2) from nn::Rng, with an
// exact zero every fifth value, as the features of absent neighbours are.
#include <lfmcts/nn/rng.hpp>

#include <Eigen/Core>

#include <cstdint>

namespace nn_test {

inline Eigen::MatrixXf random_inputs(Eigen::Index rows, Eigen::Index cols, std::uint64_t seed) {
  lfmcts::nn::Rng rng(seed);
  Eigen::MatrixXf x(rows, cols);
  for (Eigen::Index k = 0; k < x.size(); ++k) x.data()[k] = static_cast<float>(rng.uniform(-2, 2));
  for (Eigen::Index k = 0; k < x.size(); k += 5) x.data()[k] = 0.0f;
  return x;
}

}  // namespace nn_test
