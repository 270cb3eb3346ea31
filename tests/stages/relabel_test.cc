#include "stages/relabel/relabel.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/test_util.h"

#include "core/thread_pool.h"
#include "geometry/geometry.h"
#include "geometry/procedural_shapes.h"
#include "io/object_file.h"
#include "physics/voxel_shell.h"

namespace ngdf {
namespace {

RelabelOptions Defaults() { return RelabelOptions{}; }

// The hand base sits 0.097 m below the object's centre along the approach axis: the pads
// (z 0.058..0.112 in the hand) straddle the centre and the palm (top at z 0.066) stays clear.
Eigen::Isometry3d GraspAt(double y_offset) { return Translation(Eigen::Vector3d(0, y_offset, -0.097)); }

TEST(ShakeTest, SquareGraspOnASixCentimetreBoxHolds) {
  ShakeTester tester(testing::BoxMesh(0.06), DefaultFrankaHand(), Defaults().shake);
  const ShakeResult result = tester.Test(GraspAt(0.0));
  EXPECT_EQ(result.phase, ShakePhase::kSuccess) << ToString(result.phase);
  EXPECT_NEAR(result.opening_m, 0.06, 0.004);
  EXPECT_LT(result.slip_m, 0.01);
  EXPECT_LT(result.angular_slip_rad, 0.05);
}

TEST(ShakeTest, GraspPastTheEdgeClosesOnNothing) {
  ShakeTester tester(testing::BoxMesh(0.06), DefaultFrankaHand(), Defaults().shake);
  const ShakeResult result = tester.Test(GraspAt(0.065));  // pads 3 cm past the box's edge
  EXPECT_EQ(result.phase, ShakePhase::kClosing) << ToString(result.phase);
  EXPECT_LT(result.opening_m, 0.002);
}

TEST(ShakeTest, BoxWiderThanTheOpeningIsACollision) {
  ShakeTester tester(testing::BoxMesh(0.09), DefaultFrankaHand(), Defaults().shake);
  EXPECT_EQ(tester.Test(GraspAt(0.0)).phase, ShakePhase::kCollision);
}

TEST(ShakeTest, SphereGraspedThroughItsCentreHolds) {
  ShakeTester tester(testing::SphereMesh(0.025), DefaultFrankaHand(), Defaults().shake);
  const ShakeResult result = tester.Test(GraspAt(0.0));
  EXPECT_EQ(result.phase, ShakePhase::kSuccess) << ToString(result.phase);
  EXPECT_NEAR(result.opening_m, 0.05, 0.004);
}

TEST(ShakePath, MinimumJerkPathsReachTheFullShakeAndReturn) {
  const ShakeTestOptions options = Defaults().shake;
  const ShakePath path = PlanShakePath(options);
  ASSERT_EQ(path.phase_end[2], size_t(2 * (options.linear_steps + options.rotational_steps + options.linear2_steps)));
  const size_t linear_peak = size_t(options.linear_steps) - 1;
  EXPECT_DOUBLE_EQ(path.depth[linear_peak], options.linear_shake_m);
  EXPECT_DOUBLE_EQ(path.angle[path.phase_end[0] + size_t(options.rotational_steps) - 1], M_PI);
  for (size_t end : path.phase_end) EXPECT_EQ(path.depth[end - 1], 0.0);
  EXPECT_EQ(path.angle.back(), 0.0);
}

// The reference's arm closes gain * error per step (velocity gain * error / dt): a lag of
// dt / gain behind targets moving at 1 m/s and pi / 0.15 rad/s, so the hand never reaches the
// full shake and never moves faster than its target does.
TEST(ShakePath, ReferenceArmLagsBehindConstantSpeedTargets) {
  ShakeTestOptions options = Defaults().shake;
  options.hand_position_gain = 0.01;
  const ShakePath path = PlanShakePath(options);
  const double speed = options.linear_shake_m / options.linear_steps;  // per step
  const double lag = speed * (1 - options.hand_position_gain) *
                     (1 - std::pow(1 - options.hand_position_gain, options.linear_steps)) / options.hand_position_gain;
  const size_t linear_peak = size_t(options.linear_steps) - 1;
  EXPECT_NEAR(path.depth[linear_peak], options.linear_shake_m - lag, 1e-12);
  EXPECT_NEAR(lag, 0.1 * (1 - std::exp(-1.5)), 0.002);  // the continuous first-order lag of 0.1 s
  double peak_depth = 0, peak_angle = 0;
  for (size_t i = 0; i < path.phase_end[0]; ++i) peak_depth = std::max(peak_depth, path.depth[i]);
  for (size_t i = 1; i < path.depth.size(); ++i) {
    EXPECT_LE(std::abs(path.depth[i] - path.depth[i - 1]), speed + 1e-12);
    peak_angle = std::max(peak_angle, path.angle[i]);
  }
  EXPECT_LT(peak_depth, options.linear_shake_m);
  EXPECT_GT(peak_angle, 0.5 * M_PI);
  EXPECT_LT(peak_angle, M_PI);
  // The square box grasp still holds under the gentler motion.
  ShakeTester tester(testing::BoxMesh(0.06), DefaultFrankaHand(), options);
  EXPECT_EQ(tester.Test(GraspAt(0.0)).phase, ShakePhase::kSuccess);
  RelabelOptions bad;
  bad.shake.hand_position_gain = 1.5;
  EXPECT_NE(bad.Check().find("hand_position_gain"), std::string::npos);
}

TEST(VoxelShell, CoversTheSurfaceAndKeepsTheCavity) {
  // A cup: the shell must not fill its inside, so a point at the cavity's centre is outside all boxes.
  const TriangleMesh cup =
      RevolveProfile({{0, 0}, {0.04, 0}, {0.04, 0.09}, {0.035, 0.09}, {0.035, 0.005}, {0, 0.005}}, 32);
  const std::vector<ShellBox> boxes = VoxelShell(cup, 0.003);
  auto covered = [&](const Eigen::Vector3d& p) {
    for (const auto& b : boxes)
      if (((p - b.center).cwiseAbs() - b.half_extents).maxCoeff() <= 1e-12) return true;
    return false;
  };
  EXPECT_FALSE(covered(Eigen::Vector3d(0, 0, 0.05)));
  for (int64_t v = 0; v < cup.num_vertices(); ++v) EXPECT_TRUE(covered(cup.vertices.row(v).transpose()));
  EXPECT_TRUE(covered(Eigen::Vector3d(0.0375, 0, 0.05)));  // inside the wall
}

// A procedural cup approached from random sides at mid height.
ObjectRecord CupWithGrasps(int grasps) {
  ObjectRecord object;
  object.object_id = "cup";
  object.mesh = MakeProceduralObject("mug", 3, 24);
  OrientOutward(object.mesh);
  TransformMesh(object.mesh, Translation(-ComputeProperties(object.mesh).surface_centroid));
  Random random(1);
  for (int g = 0; g < grasps; ++g) {
    const double angle = random.Uniform(0, 2 * M_PI);
    const Eigen::Matrix3d rotation = RotationZ(angle) * RotationY(M_PI / 2);
    object.object_from_grasp.push_back(MakeIsometry(rotation, -0.1 * rotation.col(2)));
  }
  return object;
}

TEST(Relabel, LabelsDoNotDependOnThreadsOrCheckpoints) {
  const ObjectRecord object = CupWithGrasps(12);
  const ShakeTestOptions shake = Defaults().shake;
  ThreadPool one(1), two(2);
  const LabelsRecord a = RelabelObject(object, shake, one, {}, 100, nullptr, nullptr);
  int checkpoints = 0;
  const LabelsRecord b = RelabelObject(
      object, shake, two, {}, 5, [&](const LabelsRecord&) { ++checkpoints; }, nullptr);
  EXPECT_EQ(checkpoints, 2);
  EXPECT_EQ(a.success, b.success);
  EXPECT_EQ(a.phase, b.phase);
  EXPECT_EQ(a.slip_m, b.slip_m);
  // Resuming from a partial record that has the first half done gives the same labels.
  LabelsRecord partial = a;
  for (size_t g = 6; g < partial.done.size(); ++g) partial.done[g] = 0, partial.success[g] = 0, partial.phase[g] = 0;
  const LabelsRecord c = RelabelObject(object, shake, two, partial, 100, nullptr, nullptr);
  EXPECT_EQ(a.success, c.success);
  EXPECT_EQ(a.opening_m, c.opening_m);
}

// The arm mode through the stage's labelling: every grasp done, the same bytes on 1 and 2
// threads, the square grasp of the 6 cm box held and the one past its edge closing on nothing.
TEST(Relabel, ArmModeLabelsDoNotDependOnThreads) {
  ObjectRecord object;
  object.object_id = "box";
  object.mesh = testing::BoxMesh(0.06);
  for (double y : {0.0, 0.065, 0.01, -0.01}) object.object_from_grasp.push_back(GraspAt(y));
  RelabelOptions options;
  options.shake.hand = ShakeHand::kArm;
  options.shake.solver_iterations = 50;
  ASSERT_EQ(options.Check(), "");
  ThreadPool one(1), two(2);
  const LabelsRecord a = RelabelObject(object, options.shake, one, {}, 100, nullptr, nullptr);
  const LabelsRecord b = RelabelObject(object, options.shake, two, {}, 100, nullptr, nullptr);
  EXPECT_EQ(a.done, std::vector<int8_t>(4, 1));
  EXPECT_EQ(a.success, b.success);
  EXPECT_EQ(a.phase, b.phase);
  EXPECT_EQ(a.slip_m, b.slip_m);
  EXPECT_EQ(a.phase[0], int8_t(ShakePhase::kSuccess));
  EXPECT_EQ(a.phase[1], int8_t(ShakePhase::kClosing));
  RelabelOptions bad = options;
  bad.shake.arm_position_gain = 0;
  EXPECT_NE(bad.Check().find("arm_position_gain"), std::string::npos);
}

}  // namespace
}  // namespace ngdf
