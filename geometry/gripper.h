// The Franka hand in the ACRONYM convention, shared by physics, contact tests, the control-point
// metric and drawings. Hand frame: origin at the hand base, z = approach, x = the axis along
// which the fingers close. Numbers from shared/reference/robot-facts.md (2) and ngdf-facts 1.3-1.4.
#pragma once

#include <Eigen/Geometry>
#include <array>

namespace ngdf {

// Hand base -> tool centre point (tip): a pure translation along z (NGDF wrist_to_tip).
inline constexpr double kTipOffset = 0.10527314245700836;

struct Box {
  Eigen::Vector3d center;        // in the hand frame
  Eigen::Vector3d half_extents;  // axis-aligned with the hand frame
};

struct FrankaHand {
  double max_opening = 0.08;       // m between the pads, fingers fully open
  double tip_offset = kTipOffset;  // m along z, hand base -> TCP
  double finger_joint_z = 0.0584;  // m, where the prismatic finger joints sit
  double pad_center_z = 0.1034;    // m, contact_graspnet pad centre
  double finger_tip_z = 0.112204;  // m
  double hand_mass_kg = 0.68;
  double finger_mass_kg = 0.01;
  double finger_effort_n = 20.0;     // per finger, URDF effort limit
  double finger_velocity_mps = 0.2;  // URDF velocity limit
  double finger_friction = 1.0;      // lateral friction of the pads

  // Palm: 0.204 x 0.063 x 0.092 centred at (0, 0, 0.020).
  Box palm{Eigen::Vector3d(0.0, 0.0, 0.020), Eigen::Vector3d(0.102, 0.0315, 0.046)};
  // Pad box of one finger: 0.020 (x) x 0.021 (y) x 0.054 (z), centred at z = 0.085.
  Eigen::Vector3d pad_half_extents{0.010, 0.0105, 0.027};
  double pad_box_center_z = 0.085;

  // side = +1 or -1; opening = distance between the inner pad faces (0 .. max_opening).
  Box Finger(int side, double opening) const;
  Eigen::Isometry3d HandFromTip() const;
  // Palm, finger +x, finger -x at the given opening.
  std::array<Box, 3> CollisionBoxes(double opening) const;
};

const FrankaHand& DefaultFrankaHand();

// The ACRONYM grasp frame (fingers close along x) in the URDF hand frame of robot/panda.urdf
// (fingers close along y): Rz(+90 deg).
Eigen::Isometry3d HandFromGrasp();

}  // namespace ngdf
