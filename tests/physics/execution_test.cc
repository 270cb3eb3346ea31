// The execution check on hand-made scenes: a straight approach to a block between the pads must
// hold through the lift; a grasp beside the block closes on nothing; an arm sphere sweeping
// through the block on the way pushes it away; coupled fingers stay centred on the palm.
#include <gtest/gtest.h>

#include <cmath>

#include "physics/shake.h"
#include "tests/test_util.h"

namespace ngdf {
namespace {

// Ten waypoints along the hand's approach axis to `grasp`, from 0.15 m back; one arm sphere
// trailing the hand by `sphere_offset` (hand frame).
ExecutionPath Approach(const Eigen::Isometry3d& grasp, const Eigen::Vector3d& sphere_offset, double radius) {
  ExecutionPath path;
  for (int w = 0; w <= 10; ++w) {
    const Eigen::Isometry3d hand = grasp * Eigen::Translation3d(0, 0, -0.15 * (10 - w) / 10.0);
    path.object_from_hand.push_back(hand);
    Eigen::Vector4d sphere;
    sphere << hand * sphere_offset, radius;
    path.arm_spheres.push_back({sphere});
  }
  path.lift_direction = Eigen::Vector3d(1, 0, 0);  // across the approach
  return path;
}

ExecutionOptions Fast() {
  ExecutionOptions options;
  options.steps_per_waypoint = 40;
  return options;
}

TEST(ExecutionCheck, AStraightApproachHoldsTheBlockThroughTheLift) {
  ShakeTester tester(testing::BoxMesh(Eigen::Vector3d(0.025, 0.02, 0.04)), DefaultFrankaHand(), ShakeTestOptions{});
  const Eigen::Isometry3d grasp(Eigen::Translation3d(0, 0, -DefaultFrankaHand().pad_center_z));
  const ExecutionResult r = tester.Execute(Approach(grasp, Eigen::Vector3d(0, 0, -0.2), 0.04), Fast());
  EXPECT_EQ(r.outcome, ExecutionOutcome::kSuccess) << ToString(r.outcome);
  EXPECT_LT(r.pushed_m, 0.005);
  EXPECT_GT(r.opening_m, 0.04);
}

TEST(ExecutionCheck, AGraspBesideTheBlockClosesOnNothing) {
  ShakeTester tester(testing::BoxMesh(Eigen::Vector3d(0.025, 0.02, 0.04)), DefaultFrankaHand(), ShakeTestOptions{});
  const Eigen::Isometry3d beside(Eigen::Translation3d(0, 0.12, -DefaultFrankaHand().pad_center_z));
  const ExecutionResult r = tester.Execute(Approach(beside, Eigen::Vector3d(0, 0, -0.2), 0.04), Fast());
  EXPECT_EQ(r.outcome, ExecutionOutcome::kClosing) << ToString(r.outcome);
  EXPECT_LT(r.opening_m, 0.002);
}

TEST(ExecutionCheck, AnArmSphereThroughTheBlockPushesItAway) {
  ShakeTester tester(testing::BoxMesh(Eigen::Vector3d(0.025, 0.02, 0.04)), DefaultFrankaHand(), ShakeTestOptions{});
  const Eigen::Isometry3d grasp(Eigen::Translation3d(0, 0, -DefaultFrankaHand().pad_center_z));
  // A sphere riding 0.15 m ahead of the pads, across the block's path.
  const ExecutionResult r = tester.Execute(Approach(grasp, Eigen::Vector3d(0, 0, 0.25), 0.05), Fast());
  EXPECT_FALSE(r.success());
  EXPECT_EQ(r.outcome, ExecutionOutcome::kCollision) << ToString(r.outcome);
  EXPECT_GT(r.pushed_m, 0.02);
}

// The block 6 mm off the hand's centre along the closing axis: one pad touches first. With the
// fingers coupled (mirrored about the palm, as the Franka hand's one motor drives them) the pair
// stays centred on the palm through the hold, the lift along the closing axis and the final hold;
// two independent finger motors leave the pair free to slide along that axis with the block.
TEST(ExecutionCheck, CoupledFingersStayCentredOnThePalm) {
  ShakeTester tester(testing::BoxMesh(Eigen::Vector3d(0.025, 0.02, 0.04)), DefaultFrankaHand(), ShakeTestOptions{});
  const Eigen::Isometry3d grasp(Eigen::Translation3d(0.006, 0, -DefaultFrankaHand().pad_center_z));
  ExecutionOptions coupled = Fast();
  coupled.coupled_fingers = true;
  const ExecutionResult r = tester.Execute(Approach(grasp, Eigen::Vector3d(0, 0, -0.2), 0.04), coupled);
  EXPECT_EQ(r.outcome, ExecutionOutcome::kSuccess) << ToString(r.outcome);
  EXPECT_GT(r.opening_m, 0.05);
  EXPECT_LT(std::abs(r.finger_offset_m), 5e-4);
  EXPECT_LT(r.slip_m, 0.015);
  const ExecutionResult free = tester.Execute(Approach(grasp, Eigen::Vector3d(0, 0, -0.2), 0.04), Fast());
  // The same scene with independent fingers: the pair ends more than a millimetre off the centre
  // (5.3 mm with Bullet 3.24).
  EXPECT_GT(std::abs(free.finger_offset_m), 0.001);
}

}  // namespace
}  // namespace ngdf
