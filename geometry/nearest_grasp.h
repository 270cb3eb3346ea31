// Exact nearest grasp under NGDF's metric: the mean of the 6 per-point L1 control-point
// distances, optionally with the hand's half-turn symmetry. A float32 SIMD pass finds the
// winner; queries whose best and second-best candidates lie within float rounding of each
// other are decided again in double precision, so the index equals a double brute force.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "geometry/control_points.h"

namespace ngdf {

class ThreadPool;
class CancellationToken;

struct NearestGrasp {
  int32_t index = -1;          // into the grasps given to the index
  bool flipped = false;        // the half-turned grasp was nearer (symmetric search only)
  ControlDistances distances;  // the 6 per-point L1 distances to it (double precision)
  double mean() const { return distances.mean(); }
};

class NearestGraspIndex {
 public:
  NearestGraspIndex(const std::vector<Eigen::Isometry3d>& grasps, bool symmetric);

  int64_t size() const { return num_grasps_; }
  bool symmetric() const { return symmetric_; }

  NearestGrasp Find(const Eigen::Isometry3d& query) const;
  // All queries, on the pool when given. results.size() must equal queries.size().
  // Throws Cancelled, with results partly written, when `cancel` is set part way.
  void FindAll(const std::vector<Eigen::Isometry3d>& queries, std::vector<NearestGrasp>& results,
               ThreadPool* pool = nullptr, const CancellationToken* cancel = nullptr) const;

  // How many queries needed the double-precision decision (for tests and benchmarks).
  int64_t exact_rechecks() const { return exact_rechecks_; }

 private:
  void FindBlock(const Eigen::Isometry3d* queries, int64_t count, NearestGrasp* results) const;
  NearestGrasp Exact(const Eigen::Isometry3d& query, const float* query_points, float threshold) const;
  NearestGrasp Finish(const Eigen::Isometry3d& query, int64_t candidate) const;

  std::vector<Eigen::Isometry3d> grasps_;
  int64_t num_grasps_ = 0;
  bool symmetric_ = true;
  int64_t candidates_ = 0;          // grasps, or twice that with the half-turned copies
  int64_t padded_ = 0;              // candidates rounded up to the SIMD width
  std::vector<float> coordinates_;  // 15 rows of padded_ floats: origin xyz, points 2..5 xyz
  mutable int64_t exact_rechecks_ = 0;
};

}  // namespace ngdf
