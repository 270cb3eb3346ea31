// Inverse kinematics of one link's pose with joint limits: damped least squares (Levenberg-
// Marquardt steps dq = J^T (J J^T + lambda^2 I)^-1 e) with every iterate clamped into the limits,
// as KDL's ChainIkSolverPos_NR_JL (the original's initial IK) clamps its Newton steps. Damping
// keeps a step bounded where the arm nears a singularity or a limit holds a joint, where a plain
// Newton step can jump across the workspace; the clamp keeps every iterate feasible.
#pragma once

#include <Eigen/Geometry>

#include "robot/robot_model.h"

namespace ngdf {

struct IkOptions {
  int iterations = 100;              // KDL's default
  double position_tolerance = 1e-4;  // m
  double rotation_tolerance = 1e-3;  // rad
  double damping = 0.05;
  double max_step = 0.5;       // rad (or m), per iteration and joint
  double limit_padding = 0.0;  // limits tightened by this much (the original: 0.2 rad)
  bool position_only = false;  // ignore the target's rotation
  void Check() const;          // throws InputError naming the bad field
};

struct IkResult {
  bool success = false;
  Eigen::VectorXd q;
  double position_error = 0;  // m
  double rotation_error = 0;  // rad
  int iterations = 0;
};

// Moves the joints of `link`'s chain (the others keep their seed values) so that the link's
// frame reaches base_from_target.
IkResult SolveIk(const RobotModel& model, int link, const Eigen::Isometry3d& base_from_target,
                 const Eigen::VectorXd& seed, const IkOptions& options, RobotData* data);

}  // namespace ngdf
