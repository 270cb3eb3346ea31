#include "geometry/control_points.h"

namespace ngdf {

const ControlPoints& HandControlPoints() {
  // ngdf/config/panda.npy rows 0, 1, -2, -1 plus two origin points (ngdf-facts 1.4), in the
  // bullet frame (x_b, y_b, z) -> ACRONYM frame (y_b, -x_b, z).
  static const ControlPoints points = [] {
    const double xb = 0.05268743261694908, yb = -5.9955313190585e-05;
    const double z_low = 0.07527314126491547, z_high = 0.10527314245700836;
    ControlPoints p;
    p << 0, 0, 0, 0, 0, 0, yb, -xb, z_low, -yb, xb, z_low, yb, -xb, z_high, -yb, xb, z_high;
    return p;
  }();
  return points;
}

ControlPoints TransformControlPoints(const Eigen::Isometry3d& a_from_hand) {
  const ControlPoints& c = HandControlPoints();
  ControlPoints out;
  for (int k = 0; k < 6; ++k) out.row(k) = (a_from_hand * c.row(k).transpose()).transpose();
  return out;
}

ControlDistances ControlPointDistances(const Eigen::Isometry3d& a_from_query, const Eigen::Isometry3d& a_from_grasp) {
  const ControlPoints q = TransformControlPoints(a_from_query);
  const ControlPoints g = TransformControlPoints(a_from_grasp);
  return (q - g).cwiseAbs().rowwise().sum();
}

ControlDistances SymmetricControlPointDistances(const Eigen::Isometry3d& a_from_query,
                                                const Eigen::Isometry3d& a_from_grasp, bool* flipped) {
  const ControlDistances direct = ControlPointDistances(a_from_query, a_from_grasp);
  Eigen::Isometry3d turned = a_from_grasp;
  turned.linear() = a_from_grasp.linear() * Eigen::Vector3d(-1, -1, 1).asDiagonal();
  const ControlDistances other = ControlPointDistances(a_from_query, turned);
  const bool use_other = other.mean() < direct.mean();
  if (flipped) *flipped = use_other;
  return use_other ? other : direct;
}

}  // namespace ngdf
