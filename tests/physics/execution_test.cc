// The execution check on hand-made scenes: a straight approach to a block between the pads must
// hold through the lift; a grasp beside the block closes on nothing; an arm sphere sweeping
// through the block on the way pushes it away.
#include <gtest/gtest.h>

#include "physics/shake_test.h"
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

}  // namespace
}  // namespace ngdf
