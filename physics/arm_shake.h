// The reference's shake test on a fixed-base Franka Panda (ngdf-facts section 2), as an option
// of ShakeTester (ShakeTestOptions::hand = kArm). Debian's Bullet has Featherstone btMultiBody
// but no URDF importer, so robot/panda.urdf's RobotModel is mapped onto a btMultiBody here: one
// multibody link per joint of the tree, the link inertials and joint damping of the URDF, the
// collision spheres and boxes as compounds. The arm is driven as pybullet drives the reference's:
//   - every joint (fingers included) under POSITION_CONTROL: a btMultiBodyJointMotor whose
//     velocity target is position_gain * error / dt + velocity_gain * (0 - velocity), its
//     impulse limited to force * dt (positionGain 0.01, velocityGain 1, force 250);
//   - the URDF joint damping as torques -damping * velocity each step (pybullet applies it so;
//     Bullet's m_jointDamping is unused), joint limits as btMultiBodyJointLimitConstraint, the two
//     finger joints geared equal (ratio -1, erp 0.1, 50 N);
//   - pybullet's world settings: gravity off, 50 solver iterations unless the options say
//     otherwise, erp2 0.08, friction erp 0.2, linear slop 1e-5, warm starting 0.1;
//   - finger contacts as the reference URDF's <contact>: stiffness 30000, damping 1000, friction
//     anchor; other links at pybullet's default lateral friction 0.5.
// Per grasp: the arm at the reference's start joints (hand pointing down), the object placed at
// the grasp, fingers to 0 for close_steps; the linear shake as IK targets 1 mm per step down the
// world's z and back up from where the hand is (orientation Rx(pi), one step per target), joint 7's
// target turned by rotational_shake_deg and back, the linear shake again at two steps per
// target. A grasp holds under the floating test's checks (ShakeTester::Test).
#pragma once

#include <Eigen/Geometry>
#include <vector>

#include "geometry/gripper.h"
#include "physics/shake.h"
#include "robot/robot_model.h"

namespace ngdf {

struct ObjectShape;  // physics/bullet_util.h

// The reference's start joints (init_joints, fingers 0.0399 open), for a model with 7 arm joints
// and 2 finger joints.
Eigen::VectorXd ShakeArmStart();

// Every link's pose in the base frame of the Featherstone model built from `model`, at q, by
// Bullet's forward kinematics: ties the URDF-to-btMultiBody mapping to RobotModel's kinematics.
std::vector<Eigen::Isometry3d> MultiBodyLinkPoses(const RobotModel& model, const Eigen::VectorXd& q);

// One joint of the arm alone (no object), started at ShakeArmStart() with its motor target moved
// by `offset`: the joint's position after each of `steps` steps.
std::vector<double> ArmMotorResponse(const RobotModel& model, const ShakeTestOptions& options, int q_index,
                                     double offset, int steps);

// One grasp (the hand-base pose in the object frame, ACRONYM convention) in a fresh world.
ShakeResult ArmShakeTest(const RobotModel& model, const ObjectShape& object, const FrankaHand& hand,
                         const ShakeTestOptions& options, const Eigen::Isometry3d& object_from_grasp);

}  // namespace ngdf
