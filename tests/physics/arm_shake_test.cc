// The Featherstone Panda of the arm shake test: its links where RobotModel's forward kinematics
// puts them, its joint motors lagging as pybullet's position control does (a first-order lag of
// dt / gain), a block held between the pads through every shake, a grasp beside it closing on
// nothing, and a URDF without masses refused with its name.
#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "physics/arm_shake.h"
#include "robot/robot_model.h"
#include "tests/test_util.h"

namespace ngdf {
namespace {

ShakeTestOptions ArmOptions() {
  ShakeTestOptions options;
  options.hand = ShakeHand::kArm;
  options.solver_iterations = 50;
  return options;
}

TEST(ArmShake, MultiBodyLinksMatchForwardKinematics) {
  const RobotModel& panda = RobotModel::Panda();
  RobotData data(panda);
  Eigen::VectorXd q = ShakeArmStart();
  for (int trial = 0; trial < 3; ++trial) {
    ForwardKinematics(panda, q, &data);
    const std::vector<Eigen::Isometry3d> poses = MultiBodyLinkPoses(panda, q);
    ASSERT_EQ(int(poses.size()), panda.num_links());
    for (int l = 0; l < panda.num_links(); ++l) {
      EXPECT_LT((poses[size_t(l)].translation() - data.base_from_link[size_t(l)].translation()).norm(), 1e-5)
          << panda.link_name(l) << " trial " << trial;
      EXPECT_LT((poses[size_t(l)].linear() - data.base_from_link[size_t(l)].linear()).norm(), 1e-5)
          << panda.link_name(l) << " trial " << trial;
    }
    // Other configurations inside the limits, fingers at different openings.
    q << 0.4 * trial - 0.3, 0.3, -0.5 * trial, -1.5, 0.8, 1.0 + 0.3 * trial, -0.7, 0.01 * trial, 0.03;
  }
}

TEST(ArmShake, JointMotorsLagAsPybulletsPositionControl) {
  // Joint velocity = gain * error / dt: after n steps the error is (1 - gain)^n of the start.
  const ShakeTestOptions options = ArmOptions();
  const double offset = 0.05;
  const std::vector<double> q = ArmMotorResponse(RobotModel::Panda(), options, 3, offset, 200);
  const double start = ShakeArmStart()[3];
  for (int n : {50, 100, 200}) {
    const double expected = offset * (1.0 - std::pow(1.0 - options.arm_position_gain, n));
    EXPECT_NEAR(q[size_t(n - 1)] - start, expected, 0.05 * offset) << "after " << n << " steps";
  }
}

TEST(ArmShake, HoldsABlockBetweenThePadsThroughEveryShake) {
  ShakeTester tester(testing::BoxMesh(Eigen::Vector3d(0.025, 0.02, 0.03)), DefaultFrankaHand(), ArmOptions());
  const Eigen::Isometry3d grasp(Eigen::Translation3d(0, 0, -DefaultFrankaHand().pad_center_z));
  const ShakeResult r = tester.Test(grasp);
  EXPECT_EQ(r.phase, ShakePhase::kSuccess) << ToString(r.phase);
  EXPECT_GT(r.opening_m, 0.02);
  EXPECT_LT(r.slip_m, 0.03);
}

TEST(ArmShake, AGraspBesideTheBlockClosesOnNothing) {
  ShakeTester tester(testing::BoxMesh(Eigen::Vector3d(0.025, 0.02, 0.03)), DefaultFrankaHand(), ArmOptions());
  const Eigen::Isometry3d beside(Eigen::Translation3d(0, 0.12, -DefaultFrankaHand().pad_center_z));
  const ShakeResult r = tester.Test(beside);
  EXPECT_EQ(r.phase, ShakePhase::kClosing) << ToString(r.phase);
  // The motors' lag leaves the fingers 0.99^130 = 27% open after closing; what matters is that
  // they passed the block's 5 cm, which would have stopped them.
  EXPECT_LT(r.opening_m, 0.045);
}

TEST(ArmShake, ARobotWithoutMassesIsRefusedByName) {
  const std::string urdf = R"(<robot name="r"><link name="base"/><link name="l1"/>
    <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <limit lower="-1" upper="1"/></joint></robot>)";
  const RobotModel model = RobotModel::FromUrdf(urdf, "massless.urdf");
  try {
    MultiBodyLinkPoses(model, Eigen::VectorXd::Zero(1));
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("massless.urdf: link 'l1'"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ngdf
