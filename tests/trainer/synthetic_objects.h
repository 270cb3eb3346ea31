// Synthetic queries and training objects for the trainer's tests (trainer_test.cc,
// training_set_test.cc).
#pragma once

#include <Eigen/Geometry>

#include "core/random.h"
#include "geometry/control_points.h"
#include "geometry/geometry.h"
#include "geometry/gripper.h"
#include "io/queries_file.h"
#include "trainer/training_set.h"

namespace ngdf {
namespace trainer_testing {

inline Eigen::Isometry3d RandomPose(Random& random, double radius) {
  return MakeIsometry(UniformRotation(random), UniformInBall(random, radius));
}

// Queries around two positives, labelled like the queries stage does (nearest under the mean
// per-point distance), stored in float as the file stores them.
inline QueriesRecord SyntheticQueries(int rows, uint64_t seed) {
  Random random(seed);
  QueriesRecord q;
  q.object_id = "synthetic";
  q.positives = {RandomPose(random, 0.05), RandomPose(random, 0.05)};
  q.positive_source_index = {0, 1};
  for (int r = 0; r < rows; ++r) {
    const Eigen::Isometry3d pose = RandomPose(random, 0.3);
    const Eigen::Quaterniond quaternion = QuaternionFromMatrix(pose.linear());
    for (int k = 0; k < 3; ++k) q.positions.push_back(static_cast<float>(pose.translation()[k]));
    for (double v : {quaternion.w(), quaternion.x(), quaternion.y(), quaternion.z()})
      q.quaternions.push_back(static_cast<float>(v));
    const Eigen::Isometry3d stored = q.Pose(r);
    int best = 0;
    ControlDistances best_distances;
    double best_mean = INFINITY;
    for (int g = 0; g < 2; ++g) {
      const ControlDistances d = ControlPointDistances(stored, q.positives[size_t(g)]);
      if (d.mean() < best_mean) best_mean = d.mean(), best = g, best_distances = d;
    }
    q.nearest.push_back(best);
    q.flipped.push_back(0);
    for (int k = 0; k < 6; ++k) q.distances.push_back(static_cast<float>(best_distances[k]));
    q.is_positive.push_back(0);
    q.validation.push_back(r % 10 == 0);
  }
  return q;
}

inline TrainingObject SyntheticObject(int rows, uint64_t seed, bool with_cloud) {
  TrainingObject object;
  object.queries = SyntheticQueries(rows, seed);
  if (with_cloud) {
    Random random(seed + 1);
    for (int c = 0; c < 3; ++c) {
      CloudSample sample;
      sample.world_from_object = MakeIsometry(UniformRotation(random), Eigen::Vector3d(0, 0, 0.8));
      sample.cloud_mean = Eigen::Vector3d(0.01 * c, -0.02, 0.81);
      object.clouds.push_back(sample);
    }
  }
  return object;
}

}  // namespace trainer_testing
}  // namespace ngdf
