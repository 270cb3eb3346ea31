// Farthest point sampling: K of N points, each the one farthest from those already chosen.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace ngdf {

using PointsF = Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>;

// Indices of K points of `points` (K <= N), starting from `start`. Squared distances in float;
// ties go to the lowest index, so the result equals numpy's argmax loop on the same input.
std::vector<int32_t> FarthestPointSample(const PointsF& points, int k, int32_t start = 0);

}  // namespace ngdf
