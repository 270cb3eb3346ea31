#include "planner/levelset.h"

#include <array>
#include <chrono>
#include <cmath>
#include <sstream>

#include "core/error.h"
#include "core/progress.h"
#include "geometry/geometry.h"
#include "models/adam.h"

namespace ngdf {

std::string LevelSetOptions::Check() const {
  std::ostringstream problem;
  if (steps < 0)
    problem << "steps must be >= 0, got " << steps;
  else if (!(learning_rate > 0))
    problem << "learning_rate must be > 0, got " << learning_rate;
  else if (path_points < 2)
    problem << "path_points must be >= 2, got " << path_points;
  else if (!(clearance_weight >= 0))
    problem << "clearance_weight must be >= 0, got " << clearance_weight;
  else if (!(clearance_margin_m >= 0))
    problem << "clearance_margin_m must be >= 0, got " << clearance_margin_m;
  else if (clearance_steps < 0)
    problem << "clearance_steps must be >= 0, got " << clearance_steps;
  else if (!(tolerance_m >= 0) || !std::isfinite(tolerance_m))
    problem << "tolerance_m must be >= 0, got " << tolerance_m;
  return problem.str();
}

namespace {

Eigen::Isometry3d PoseFromParameters(const double* p) {
  Eigen::Quaterniond q(p[3], p[4], p[5], p[6]);
  q.normalize();
  return MakeIsometry(q.toRotationMatrix(), Eigen::Vector3d(p[0], p[1], p[2]));
}

// d(encoded rotation)/d(unit quaternion w, x, y, z): rows = encoding entries.
Eigen::Matrix<double, 6, 4> EncodingJacobian(const Eigen::Vector4d& u, RotationEncoding encoding, int* rows) {
  Eigen::Matrix<double, 6, 4> J = Eigen::Matrix<double, 6, 4>::Zero();
  if (encoding == RotationEncoding::kQuaternion) {
    // The network sees the canonical sign (w >= 0), a reflection of the whole quaternion.
    const double sign = u[0] < 0 ? -1.0 : 1.0;
    J.topRows<4>() = sign * Eigen::Matrix4d::Identity();
    *rows = 4;
    return J;
  }
  const double w = u[0], x = u[1], y = u[2], z = u[3];
  // Column 0 of R: (1 - 2(y^2 + z^2), 2(xy + wz), 2(xz - wy)); column 1: (2(xy - wz), 1 - 2(x^2 + z^2), 2(yz + wx)).
  J.row(0) << 0, 0, -4 * y, -4 * z;
  J.row(1) << 2 * z, 2 * y, 2 * x, 2 * w;
  J.row(2) << -2 * y, 2 * z, -2 * w, 2 * x;
  J.row(3) << -2 * z, 2 * y, 2 * x, -2 * w;
  J.row(4) << 0, -4 * x, 0, -4 * z;
  J.row(5) << 2 * x, 2 * w, 2 * z, 2 * y;
  *rows = 6;
  return J;
}

// Depth of `q` (hand frame) inside `box` grown by `margin`: > 0 inside, with the axis and the sign
// of the nearest face.
double DepthInBox(const Eigen::Vector3d& q, const Box& box, double margin, int* axis, double* side) {
  double depth = 1e300;
  for (int k = 0; k < 3; ++k) {
    const double offset = q[k] - box.center[k];
    const double d = box.half_extents[k] + margin - std::abs(offset);
    if (d < depth) {
      depth = d;
      *axis = k;
      *side = offset < 0 ? -1.0 : 1.0;
    }
  }
  return depth;
}

}  // namespace

double ClearanceLoss(const std::vector<Eigen::Vector3d>& points, const FrankaHand& hand, double weight, double margin_m,
                     const double* p, double* gradient) {
  if (weight <= 0 || points.empty()) return 0.0;
  const Eigen::Vector4d q(p[3], p[4], p[5], p[6]);
  const double norm = q.norm();
  NGDF_CHECK(norm > 0, "level-set descent: the quaternion parameter vanished");
  const Eigen::Vector4d u = q / norm;
  const Eigen::Matrix3d rotation = Eigen::Quaterniond(u[0], u[1], u[2], u[3]).toRotationMatrix();
  const Eigen::Vector3d tip_position(p[0], p[1], p[2]);
  const Eigen::Isometry3d frame_from_wrist = MakeIsometry(rotation, tip_position) * hand.HandFromTip().inverse();
  Eigen::Matrix<double, 6, 1> twist;
  const double loss = ClearanceAtWrist(points, hand, weight, margin_m, frame_from_wrist, &twist);
  const Eigen::Vector3d gv = twist.head<3>(), gw = twist.tail<3>();
  // Moving the tip position is a left translation; a body turn w_b about the tip is the left twist
  // [t x R w_b; R w_b], so d/dw_b = R^T (gw + gv x t).
  for (int k = 0; k < 3; ++k) gradient[k] += gv[k];
  const Eigen::Vector3d turn_gradient = rotation.transpose() * (gw + gv.cross(tip_position));
  // u (x) (0, w / 2) is the quaternion step of a body turn w, so d/du = 2 [columns 1-3 of L(u)] d/dw,
  // already tangent to the sphere; then through u = q / |q|.
  const double w = u[0], x = u[1], y = u[2], z = u[3];
  Eigen::Matrix<double, 4, 3> left;
  left << -x, -y, -z, w, -z, y, z, w, -x, -y, x, w;
  const Eigen::Vector4d dq = 2.0 * left * turn_gradient / norm;
  for (int k = 0; k < 4; ++k) gradient[3 + k] += dq[k];
  return loss;
}

double ClearanceAtWrist(const std::vector<Eigen::Vector3d>& points, const FrankaHand& hand, double weight,
                        double margin_m, const Eigen::Isometry3d& frame_from_wrist,
                        Eigen::Matrix<double, 6, 1>* twist_gradient) {
  twist_gradient->setZero();
  if (weight <= 0 || points.empty()) return 0.0;
  const Eigen::Isometry3d wrist_from_frame = frame_from_wrist.inverse();
  const std::array<Box, 3> boxes = hand.CollisionBoxes(hand.max_opening);
  double loss = 0;
  for (const Eigen::Vector3d& point : points) {
    const Eigen::Vector3d in_hand = wrist_from_frame * point;
    for (const Box& box : boxes) {
      int axis = 0;
      double side = 1;
      const double depth = DepthInBox(in_hand, box, margin_m, &axis, &side);
      if (depth <= 0) continue;
      loss += weight * depth * depth;
      Eigen::Vector3d d_hand = Eigen::Vector3d::Zero();
      d_hand[axis] = -2 * weight * depth * side;
      // A left twist moves in_hand by -R^T (v + w x point).
      const Eigen::Vector3d g = frame_from_wrist.linear() * d_hand;
      twist_gradient->head<3>() -= g;
      twist_gradient->tail<3>() += g.cross(point);
    }
  }
  return loss;
}

int64_t PointsInOpenHand(const std::vector<Eigen::Vector3d>& points, const FrankaHand& hand,
                         const Eigen::Isometry3d& frame_from_tip) {
  const Eigen::Isometry3d hand_from_frame = hand.HandFromTip() * frame_from_tip.inverse();
  const std::array<Box, 3> boxes = hand.CollisionBoxes(hand.max_opening);
  int64_t inside = 0;
  for (const Eigen::Vector3d& point : points) {
    const Eigen::Vector3d in_hand = hand_from_frame * point;
    for (const Box& box : boxes) {
      int axis = 0;
      double side = 1;
      if (DepthInBox(in_hand, box, 0.0, &axis, &side) > 0) {
        ++inside;
        break;
      }
    }
  }
  return inside;
}

double LevelSetLoss(GraspFieldEvaluator& evaluator, const GraspField& field, const double* p, double* gradient) {
  const Eigen::Vector4d q(p[3], p[4], p[5], p[6]);
  const double norm = q.norm();
  NGDF_CHECK(norm > 0, "level-set descent: the quaternion parameter vanished");
  const Eigen::Vector4d u = q / norm;
  const RotationEncoding encoding = field.info().rotation_encoding;
  float features[9];
  for (int k = 0; k < 3; ++k) features[k] = static_cast<float>(p[k]);
  double encoded[6];
  if (encoding == RotationEncoding::kQuaternion) {
    const double sign = u[0] < 0 ? -1.0 : 1.0;  // the same sign rule as EncodingJacobian
    for (int k = 0; k < 4; ++k) encoded[k] = sign * u[k];
  } else {
    EncodeRotation(Eigen::Quaterniond(u[0], u[1], u[2], u[3]).toRotationMatrix(), encoding, encoded);
  }
  const int encoded_size = EncodingSize(encoding);
  for (int k = 0; k < encoded_size; ++k) features[3 + k] = static_cast<float>(encoded[k]);
  float feature_gradient[9];
  const double loss = evaluator.MeanDistanceWithPoseGradient(features, feature_gradient);
  for (int k = 0; k < 3; ++k) gradient[k] = feature_gradient[k];
  int rows = 0;
  const Eigen::Matrix<double, 6, 4> J = EncodingJacobian(u, encoding, &rows);
  Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
  for (int k = 0; k < rows; ++k) g[k] = feature_gradient[3 + k];
  const Eigen::Vector4d du = J.transpose() * g;
  // Through u = q / |q|: du/dq = (I - u u^T) / |q|.
  const Eigen::Vector4d dq = (du - u * u.dot(du)) / norm;
  for (int k = 0; k < 4; ++k) gradient[3 + k] = dq[k];
  return loss;
}

std::string LevelSetSummary::BriefReport() const {
  std::ostringstream out;
  out << "level-set descent: " << EnumName(status) << " after " << iterations << " steps, predicted distance "
      << start_distance << " -> " << final_distance << " m, " << total_seconds << " s (field " << field_seconds
      << " s, clearance " << clearance_seconds << " s)";
  return out.str();
}

namespace {

using Clock = std::chrono::steady_clock;
// One Adam step on the 7 parameters, then the quaternion back onto the unit sphere.
void AdamStep(const LevelSetOptions& options, int64_t step, const double* g, double* m, double* v, double* p) {
  const AdamOptions adam{options.learning_rate, options.beta1, options.beta2, options.epsilon};
  AdamUpdate(adam, step + 1, 1.0, g, m, v, p, 7);
  const double norm = std::sqrt(p[3] * p[3] + p[4] * p[4] + p[5] * p[5] + p[6] * p[6]);
  for (int k = 3; k < 7; ++k) p[k] /= norm;
}

}  // namespace

LevelSetSummary DescendToLevelSet(GraspFieldEvaluator& evaluator, const GraspField& field,
                                  const Eigen::Isometry3d& frame_from_tip, const LevelSetOptions& options,
                                  const std::vector<Eigen::Vector3d>* cloud, const CancellationToken* cancel) {
  const std::string problem = options.Check();
  NGDF_CHECK_INPUT(problem.empty(), "level-set options: " << problem);
  const Clock::time_point begin = Clock::now();
  const Eigen::Quaterniond start_rotation = QuaternionFromMatrix(frame_from_tip.linear());
  double p[7] = {frame_from_tip.translation().x(),
                 frame_from_tip.translation().y(),
                 frame_from_tip.translation().z(),
                 start_rotation.w(),
                 start_rotation.x(),
                 start_rotation.y(),
                 start_rotation.z()};
  double m[7] = {0}, v[7] = {0}, g[7];
  LevelSetSummary result;
  result.start = PoseFromParameters(p);
  const FrankaHand& hand = DefaultFrankaHand();
  const int64_t record_every = std::max<int64_t>(1, options.steps / (options.path_points - 1));
  for (int64_t step = 0; step < options.steps; ++step) {
    if (cancel && cancel->IsCancelled()) {
      result.status = SolverStatus::kCancelled;
      break;
    }
    Clock::time_point phase = Clock::now();
    const double loss = LevelSetLoss(evaluator, field, p, g);
    result.field_seconds += SecondsSince(phase);
    if (step == 0) result.start_distance = loss;
    if (options.tolerance_m > 0 && loss <= options.tolerance_m) {
      result.status = SolverStatus::kConverged;
      break;
    }
    const bool clearance = cloud && (options.clearance_steps == 0 || step >= options.steps - options.clearance_steps);
    phase = Clock::now();
    if (clearance) ClearanceLoss(*cloud, hand, options.clearance_weight, options.clearance_margin_m, p, g);
    result.clearance_seconds += SecondsSince(phase);
    if (step % record_every == 0) result.path.push_back(PoseFromParameters(p));
    AdamStep(options, step, g, m, v, p);
    ++result.iterations;
  }
  result.final_distance = LevelSetLoss(evaluator, field, p, g);
  if (result.iterations == 0) result.start_distance = result.final_distance;
  result.final = PoseFromParameters(p);
  result.path.push_back(result.final);
  if (cloud) result.final_points_in_hand = PointsInOpenHand(*cloud, hand, result.final);
  result.total_seconds = SecondsSince(begin);
  return result;
}

}  // namespace ngdf
