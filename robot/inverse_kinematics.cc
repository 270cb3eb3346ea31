#include "robot/inverse_kinematics.h"

#include <algorithm>

#include "core/error.h"

namespace ngdf {

void IkOptions::Check() const {
  if (iterations < 1) throw InputError("ik: iterations must be at least 1");
  if (!(position_tolerance > 0) || !(rotation_tolerance > 0)) throw InputError("ik: tolerances must be positive");
  if (!(damping >= 0) || !(max_step > 0)) throw InputError("ik: damping must be >= 0 and max_step > 0");
  if (!(limit_padding >= 0)) throw InputError("ik: limit_padding must be >= 0");
}

namespace {

// The 6-vector from the current pose to the target: position difference, rotation vector.
Eigen::Matrix<double, 6, 1> PoseError(const Eigen::Isometry3d& current, const Eigen::Isometry3d& target) {
  Eigen::Matrix<double, 6, 1> e;
  e.head<3>() = target.translation() - current.translation();
  const Eigen::AngleAxisd turn(target.linear() * current.linear().transpose());
  e.tail<3>() = turn.angle() * turn.axis();
  return e;
}

}  // namespace

IkResult SolveIk(const RobotModel& model, int link, const Eigen::Isometry3d& base_from_target,
                 const Eigen::VectorXd& seed, const IkOptions& options, RobotData* data) {
  options.Check();
  Eigen::VectorXd lower = model.lower_limits().array() + options.limit_padding;
  Eigen::VectorXd upper = model.upper_limits().array() - options.limit_padding;
  for (int i = 0; i < model.dof(); ++i)
    if (lower[i] > upper[i]) lower[i] = upper[i] = 0.5 * (model.lower_limits()[i] + model.upper_limits()[i]);
  IkResult result;
  result.q = seed.cwiseMax(lower).cwiseMin(upper);
  Eigen::Matrix<double, 6, Eigen::Dynamic> jacobian;
  const int rows = options.position_only ? 3 : 6;
  for (result.iterations = 0;; ++result.iterations) {
    ForwardKinematics(model, result.q, data);
    const Eigen::Isometry3d& current = data->base_from_link[size_t(link)];
    const Eigen::Matrix<double, 6, 1> e = PoseError(current, base_from_target);
    result.position_error = e.head<3>().norm();
    result.rotation_error = e.tail<3>().norm();
    result.success = result.position_error <= options.position_tolerance &&
                     (options.position_only || result.rotation_error <= options.rotation_tolerance);
    if (result.success || result.iterations >= options.iterations) break;
    PointJacobian(model, *data, link, current.translation(), &jacobian);
    const Eigen::MatrixXd j = jacobian.topRows(rows);
    Eigen::MatrixXd jjt = j * j.transpose();
    jjt.diagonal().array() += options.damping * options.damping;
    Eigen::VectorXd step = j.transpose() * jjt.ldlt().solve(e.head(rows));
    const double largest = step.cwiseAbs().maxCoeff();
    if (largest > options.max_step) step *= options.max_step / largest;
    result.q = (result.q + step).cwiseMax(lower).cwiseMin(upper);
  }
  return result;
}

}  // namespace ngdf
