// Level-set descent: drive a gripper pose to the learned field's zero level set (ngdf-facts
// section 6). Adam on the 7-vector [tip position, quaternion], loss = the mean of the 6 predicted
// distances; every forward pass sees the normalised quaternion (gradients flow through the
// normalisation, as in the original), and the parameter is re-projected onto the unit sphere
// after each step so that its scale cannot drift.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "planner/grasp_field.h"

namespace ngdf {

struct LevelSetOptions {
  int64_t steps = 3000;          // the original: 3000
  double learning_rate = 1e-3;   // the original: 1e-3
  double beta1 = 0.9, beta2 = 0.999, epsilon = 1e-8;
  int64_t path_points = 31;      // poses kept along the way (start and end included)
  std::string Check() const;
};

struct LevelSetPath {
  Eigen::Isometry3d start = Eigen::Isometry3d::Identity();   // tip pose in the field's frame
  Eigen::Isometry3d final = Eigen::Isometry3d::Identity();
  double start_distance = 0;   // predicted mean distance (m)
  double final_distance = 0;
  std::vector<Eigen::Isometry3d> path;  // tip poses, evenly spaced in steps
};

// The descent's loss and its gradient with respect to the 7 parameters [x, y, z, qw, qx, qy, qz]
// (the quaternion need not be unit). The evaluator's latent must be set.
double LevelSetLoss(GraspFieldEvaluator& evaluator, const GraspField& field, const double* parameters,
                    double* gradient);

// Runs the descent from `frame_from_tip` (the field's frame; the evaluator's latent set).
LevelSetPath DescendToLevelSet(GraspFieldEvaluator& evaluator, const GraspField& field,
                               const Eigen::Isometry3d& frame_from_tip, const LevelSetOptions& options);

}  // namespace ngdf
