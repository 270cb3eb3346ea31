// Level-set descent: drive a gripper pose to the learned field's zero level set (ngdf-facts
// section 6). Adam on the 7-vector [tip position, quaternion], loss = the mean of the 6 predicted
// distances; every forward pass sees the normalised quaternion (gradients flow through the
// normalisation, as in the original), and the parameter is re-projected onto the unit sphere
// after each step so that its scale cannot drift.
// Optional clearance from the observed cloud (off by default, as in the paper's Table I): every
// cloud point inside the open hand's palm or finger boxes, grown by a margin, adds
// weight * depth^2 to the loss in the last steps of the descent, so a pose that ends a few
// millimetres inside the seen surface is pushed out of it before the shake test calls it a
// collision.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "core/enum_names.h"
#include "core/thread_pool.h"
#include "geometry/gripper.h"
#include "planner/grasp_field.h"
#include "planner/solver_status.h"

namespace ngdf {

struct LevelSetOptions {
  int64_t steps = 3000;         // the original: 3000
  double learning_rate = 1e-3;  // the original: 1e-3
  double beta1 = 0.9, beta2 = 0.999, epsilon = 1e-8;
  int64_t path_points = 31;           // poses kept along the way (start and end included)
  double clearance_weight = 0.0;      // 1/m^2 per point; 0 = the field alone (the paper's protocol)
  double clearance_margin_m = 0.003;  // growth of the hand's boxes for the clearance term
  // The clearance term acts in the last clearance_steps steps only (0 = all): from far away it
  // would hold the hand outside the seen surface instead of letting it reach the grasp.
  int64_t clearance_steps = 500;
  // Termination besides the step limit: stop once the predicted mean distance is at most this
  // (m); 0 = never, every start runs all steps (the paper's protocol).
  double tolerance_m = 0.0;
  std::string Check() const;
};

// Why a descent stopped.
// What a descent did (Options in, Summary out).
struct LevelSetSummary {
  SolverStatus status = SolverStatus::kIterationLimit;
  int64_t iterations = 0;                                   // Adam steps taken
  Eigen::Isometry3d start = Eigen::Isometry3d::Identity();  // tip pose in the field's frame
  Eigen::Isometry3d final = Eigen::Isometry3d::Identity();
  double start_distance = 0;  // predicted mean distance (m)
  double final_distance = 0;
  std::vector<Eigen::Isometry3d> path;  // tip poses, evenly spaced in steps
  int64_t final_points_in_hand = -1;    // cloud points inside the open hand's boxes at the end (-1: no cloud)
  double field_seconds = 0;             // in the field's distance and gradient
  double clearance_seconds = 0;         // in the clearance term
  double total_seconds = 0;
  // One line: status, iterations, distances and timings.
  std::string BriefReport() const;
};

// The clearance term at the 7 parameters (as LevelSetLoss) for `points` in the field's frame; adds
// its gradient to `gradient`. The hand is open (max_opening).
double ClearanceLoss(const std::vector<Eigen::Vector3d>& points, const FrankaHand& hand, double weight, double margin_m,
                     const double* parameters, double* gradient);
// The same term at a wrist (hand base) pose in the field's frame, with its gradient with respect
// to a left perturbation frame_from_wrist' = exp([v; w]) frame_from_wrist, as [d/dv; d/dw] (the
// planner's goal term adds it to the field's).
double ClearanceAtWrist(const std::vector<Eigen::Vector3d>& points, const FrankaHand& hand, double weight,
                        double margin_m, const Eigen::Isometry3d& frame_from_wrist,
                        Eigen::Matrix<double, 6, 1>* twist_gradient);
// How many of `points` (the field's frame) lie inside the open hand at tip pose `frame_from_tip`.
int64_t PointsInOpenHand(const std::vector<Eigen::Vector3d>& points, const FrankaHand& hand,
                         const Eigen::Isometry3d& frame_from_tip);

// The descent's loss and its gradient with respect to the 7 parameters [x, y, z, qw, qx, qy, qz]
// (the quaternion need not be unit). The evaluator's latent must be set.
double LevelSetLoss(GraspFieldEvaluator& evaluator, const GraspField& field, const double* parameters,
                    double* gradient);

// Runs the descent from `frame_from_tip` (the field's frame; the evaluator's latent set). `cloud`
// (the observed points in the field's frame) is read by the clearance term and the final count.
// `cancel`, when set, is polled every step.
LevelSetSummary DescendToLevelSet(GraspFieldEvaluator& evaluator, const GraspField& field,
                                  const Eigen::Isometry3d& frame_from_tip, const LevelSetOptions& options,
                                  const std::vector<Eigen::Vector3d>* cloud = nullptr,
                                  const CancellationToken* cancel = nullptr);

}  // namespace ngdf
