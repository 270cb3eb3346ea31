// Clouds as the flat xyz arrays that perception/pcl_kernels.h takes. Not for pcl_kernels.cc
// itself: it is compiled for another instruction set, and inline Eigen code must not be shared
// across that boundary.
#pragma once

#include <cstdint>
#include <vector>

#include "geometry/farthest_point_sampling.h"
#include "geometry/mesh.h"

namespace ngdf {

// The rows `rows` of `points` (every row when null), 3 floats each.
inline std::vector<float> FlatXyz(const PointsF& points, const std::vector<int32_t>* rows = nullptr) {
  const size_t n = rows ? rows->size() : size_t(points.rows());
  std::vector<float> xyz(3 * n);
  for (size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) xyz[3 * i + size_t(k)] = points(rows ? Eigen::Index((*rows)[i]) : Eigen::Index(i), k);
  return xyz;
}

inline std::vector<float> FlatXyz(const Vertices& vertices) {
  std::vector<float> xyz(size_t(vertices.size()));
  for (Eigen::Index i = 0; i < vertices.rows(); ++i)
    for (int k = 0; k < 3; ++k) xyz[size_t(3 * i + k)] = float(vertices(i, k));
  return xyz;
}

}  // namespace ngdf
