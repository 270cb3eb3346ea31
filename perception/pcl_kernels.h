// The PCL calls of perception/, behind plain types. Debian builds PCL for baseline x86-64 and
// ngdf builds with -march=native, so pcl_kernels.cc (the only file that includes PCL) is
// compiled for baseline x86-64 too, as PCL's own code is: then PCL's inline code and templates
// agree with the library's instantiations on Eigen's alignment. Nothing crosses this boundary
// but std::vector and scalars (Eigen's aligned allocations and fixed-size members differ between
// the two instruction sets). Clouds are flat xyz arrays, float, 3 per point. Internal to
// perception/.
#pragma once

#include <cstdint>
#include <vector>

namespace ngdf::pcl_kernels {

struct PlaneFit {
  double coefficients[4] = {0, 0, 0, 0};  // a x + b y + c z + d = 0 as PCL returns it
  int64_t inliers = 0;                    // of the fitted (voxel-grid) copy
  int64_t fitted_points = 0;
};
// SACSegmentation (RANSAC, optimised coefficients) on a VoxelGrid copy of leaf `voxel` (0 =
// every point); `axis` non-null: a plane perpendicular to it within `eps_rad`.
PlaneFit FitPlane(const std::vector<float>& xyz, double voxel, double distance, int iterations, const double* axis,
                  double eps_rad);

// StatisticalOutlierRemoval: the indices kept.
std::vector<int32_t> StatisticalInliers(const std::vector<float>& xyz, int neighbors, double stddev);

// EuclideanClusterExtraction (KdTree search, clusters of any size, largest first).
std::vector<std::vector<int32_t>> EuclideanClusters(const std::vector<float>& xyz, double tolerance);

// How many of `queries` have a point of `points` within `radius` (KdTree nearest neighbour).
int64_t CountWithin(const std::vector<float>& queries, const std::vector<float>& points, double radius);

// Distances from each query to its nearest point of `points`.
std::vector<float> NearestDistances(const std::vector<float>& queries, const std::vector<float>& points);

// Poisson surface of a cloud seen from the origin (or point i from viewpoints[3i..3i+2] when
// `viewpoints` is not empty): normals from `normal_neighbors` neighbours (oriented toward it), optionally smoothed by
// MovingLeastSquares (order 2, radius `mls_radius`; 0 = off), then pcl::Poisson at octree `depth`. Vertices xyz
// (double), faces as vertex index triples.
struct Surface {
  std::vector<double> vertices;
  std::vector<int32_t> faces;
  int64_t smoothed_points = 0;
};
Surface PoissonSurface(const std::vector<float>& xyz, const std::vector<float>& viewpoints, int normal_neighbors,
                       double mls_radius, int depth, int samples_per_node);

// IterativeClosestPoint of `source` onto `target` from `initial` (target_from_source, 4 x 4
// row-major); the result in the same layout.
struct Alignment {
  double target_from_source[16] = {};
  double fitness = 0;  // mean squared distance of the matched pairs (m^2)
  bool converged = false;
};
Alignment Icp(const std::vector<float>& source, const std::vector<float>& target, const double* initial,
              double max_correspondence, int iterations);

}  // namespace ngdf::pcl_kernels
