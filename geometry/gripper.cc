#include "geometry/gripper.h"

#include <cmath>

#include "core/error.h"
#include "geometry/geometry.h"

namespace ngdf {

Box FrankaHand::Finger(int side, double opening) const {
  NGDF_CHECK(side == 1 || side == -1, "finger side must be +1 or -1");
  const double x = side * (0.5 * opening + pad_half_extents.x());
  return Box{Eigen::Vector3d(x, 0.0, pad_box_center_z), pad_half_extents};
}

Eigen::Isometry3d FrankaHand::HandFromTip() const {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation().z() = tip_offset;
  return pose;
}

std::array<Box, 3> FrankaHand::CollisionBoxes(double opening) const {
  return {palm, Finger(+1, opening), Finger(-1, opening)};
}

const FrankaHand& DefaultFrankaHand() {
  static const FrankaHand hand;
  return hand;
}

Eigen::Isometry3d HandFromGrasp() {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = RotationZ(M_PI / 2);
  return pose;
}

}  // namespace ngdf
