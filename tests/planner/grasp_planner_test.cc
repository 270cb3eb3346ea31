// The conformance harness every reach-and-grasp planner (planner/grasp_planner.h) passes, run
// unchanged over every name MakeGraspPlanner knows (ngdf also with each sparse field arithmetic,
// stages.plan.field_arithmetic): it reaches a reachable grasp with every
// waypoint inside the joint limits and the motion clear of the scene's SDF (checked here on a
// finer grid than the planner's own check); it returns a failure status, never success, for a
// grasp out of reach and for a grasp inside an obstacle; the same problem gives the same bytes
// from fresh planners and from two threads at once; it stops at a time budget; it reports its
// timings.
//
// The field is exact and known: one ReLU layer of +-(feature - target) summed, the weighted L1
// distance of the hand's pose features (tip position, two rotation columns) from one grasp's, so
// its zero is that grasp and nothing learned decides whether a planner reaches it.
#include <gtest/gtest.h>

#include <cstring>
#include <thread>

#include "geometry/geometry.h"
#include "geometry/gripper.h"
#include "geometry/sdf_grid.h"
#include "planner/grasp_planner.h"
#include "tests/test_util.h"

namespace ngdf {
namespace {

constexpr double kRotationWeight = 0.05;  // per rotation feature, against 1 per metre of position

Eigen::VectorXd Q0() {
  Eigen::VectorXd q(9);
  q << 0, -1.285, 0, -2.356, 0, 1.571, 0.785, 0.04, 0.04;
  return q;
}

// The field whose mean distance is the weighted L1 distance of the wrist pose's features (in the
// object frame) from those of `object_from_hand * HandFromGrasp()`.
GraspField ExactField(const Eigen::Isometry3d& object_from_hand) {
  GraspFieldInfo info;
  info.frame = PoseFrame::kObject;
  info.latent = LatentSource::kNone;
  info.latent_dim = 0;
  info.rotation_encoding = RotationEncoding::kTwoColumn;
  info.tip_offset_m = 0;
  const int features = int(info.pose_features());
  MlpConfig config;
  config.input_dim = features;
  config.hidden_width = 2 * features;
  config.hidden_layers = 1;
  config.weight_norm_layers.clear();
  config.output_activation = OutputActivation::kNone;
  const MlpLayout layout(config);
  ParameterVector<float> params(layout.parameter_count());
  for (int64_t i = 0; i < layout.parameter_count(); ++i) params.data()[i] = 0;
  const Eigen::Isometry3d target = object_from_hand * HandFromGrasp();
  std::vector<double> c(static_cast<size_t>(features));
  for (int k = 0; k < 3; ++k) c[size_t(k)] = target.translation()[k];
  EncodeRotation(target.linear(), info.rotation_encoding, &c[3]);
  const LinearSlot& hidden = layout.layers()[0];
  const LinearSlot& out = layout.layers()[1];
  for (int f = 0; f < features; ++f)
    for (int sign = 0; sign < 2; ++sign) {
      const int unit = 2 * f + sign;
      const double s = sign == 0 ? 1.0 : -1.0;
      params.data()[hidden.weight + unit * features + f] = float(s);
      params.data()[hidden.bias + unit] = float(-s * c[size_t(f)]);
      for (int o = 0; o < 6; ++o)
        params.data()[out.weight + o * 2 * features + unit] = float(f < 3 ? 1.0 : kRotationWeight);
    }
  return GraspField(config, params, info);
}

// A scene: a box at `base_from_object`, its surface points as the observed cloud, its SDF.
struct Scene {
  Scene(const Eigen::Isometry3d& base_from_object, const Eigen::Vector3d& half_extents)
      : mesh(testing::BoxMesh(half_extents)), sdf(BuildSdf(mesh)) {
    cloud.world_from_object = base_from_object;
    cloud.cloud_mean = base_from_object.translation();
    const int n = 200;
    cloud.points.resize(n, 3);
    Random random(7);
    for (int i = 0; i < n; ++i) {
      Eigen::Vector3d p(random.Uniform(-1, 1), random.Uniform(-1, 1), random.Uniform(-1, 1));
      const int axis = i % 3;
      p[axis] = p[axis] > 0 ? 1 : -1;  // on a face
      const Eigen::Vector3d world = base_from_object * Eigen::Vector3d(p.cwiseProduct(half_extents));
      cloud.points.row(i) = (world - cloud.cloud_mean).cast<float>().transpose();
    }
    obstacle.sdf = &sdf;
    obstacle.object_from_base = base_from_object.inverse();
  }
  GraspPlanningProblem Problem(const Eigen::Isometry3d& base_from_hand) const {
    GraspPlanningProblem problem;
    problem.start = Q0();
    problem.cloud = &cloud;
    problem.base_from_object = cloud.world_from_object;
    problem.obstacle = &obstacle;
    problem.known_grasps = {base_from_hand};
    problem.seed = 11;
    return problem;
  }
  TriangleMesh mesh;
  SdfGrid sdf;
  CloudSample cloud;
  Obstacle obstacle;
};

// A grasp the arm reaches: the hand at a configuration near the start, a 2 cm cube between its
// fingertips.
Eigen::Isometry3d ReachableHand() {
  Eigen::VectorXd q = Q0();
  q.head<7>() << 0.3, -0.2, 0.1, -2.0, 0.1, 1.9, 0.8;
  RobotData data(Panda().model);
  ForwardKinematics(Panda().model, q, &data);
  return data.base_from_link[size_t(Panda().hand)];
}

Eigen::Isometry3d BetweenFingers(const Eigen::Isometry3d& base_from_hand) {
  Eigen::Isometry3d pose = base_from_hand;
  pose.translation() = base_from_hand * Eigen::Vector3d(0, 0, 0.105);
  return pose;
}

GraspPlannerOptions HarnessOptions() {
  GraspPlannerOptions options;
  options.iterations = 300;
  return options;
}

// A planner by name, and the field arithmetic it runs with (the field planners also run with
// each sparse one).
struct HarnessCase {
  std::string planner;
  FieldArithmetic arithmetic = FieldArithmetic::kDense;
};

std::vector<HarnessCase> HarnessCases() {
  std::vector<HarnessCase> cases;
  for (const std::string& name : GraspPlannerNames()) {
    cases.push_back({name});
    if (name == "ngdf")
      for (const FieldArithmetic arithmetic : {FieldArithmetic::kSparse, FieldArithmetic::kSparseBf16})
        cases.push_back({name, arithmetic});
  }
  return cases;
}

class GraspPlannerHarness : public ::testing::TestWithParam<HarnessCase> {
 protected:
  const std::string& Name() const { return GetParam().planner; }
  GraspPlannerOptions Options() const {
    GraspPlannerOptions options = HarnessOptions();
    options.field_arithmetic = GetParam().arithmetic;
    return options;
  }
  std::unique_ptr<GraspPlanner> Make(const GraspField& field) const { return Make(field, Options()); }
  std::unique_ptr<GraspPlanner> Make(const GraspField& field, const GraspPlannerOptions& options) const {
    return MakeGraspPlanner(Name(), &field, options);
  }
};

TEST_P(GraspPlannerHarness, ReachesAReachableGraspWithinLimitsAndClearOfTheScene) {
  const Eigen::Isometry3d hand = ReachableHand();
  const Scene scene(BetweenFingers(hand), Eigen::Vector3d(0.01, 0.01, 0.01));
  const GraspField field = ExactField(scene.obstacle.object_from_base * hand);
  const PlanSummary plan = Make(field)->Plan(scene.Problem(hand), Termination{});
  ASSERT_TRUE(plan.ok()) << plan.BriefReport();
  EXPECT_EQ(plan.planner, Name());
  ASSERT_EQ(plan.trajectory.rows(), 30);
  ASSERT_EQ(plan.trajectory.cols(), 9);
  EXPECT_LT((plan.base_from_hand.translation() - hand.translation()).norm(), 0.03) << plan.BriefReport();
  // The cube's observed points lie between the pads of the final grasp.
  EXPECT_GT(plan.closing_points, 0) << plan.BriefReport();
  // Every waypoint within the Panda's limits.
  const RobotModel& panda = Panda().model;
  for (int t = 0; t < plan.trajectory.rows(); ++t)
    for (int i = 0; i < panda.dof(); ++i) {
      EXPECT_GE(plan.trajectory(t, i), panda.lower_limits()[i] - 5e-3) << "waypoint " << t << " joint " << i;
      EXPECT_LE(plan.trajectory(t, i), panda.upper_limits()[i] + 5e-3) << "waypoint " << t << " joint " << i;
    }
  // The motion clear of the scene, checked here on a grid five times finer than the planner's.
  GraspPlannerOptions fine = Options();
  fine.check_substeps = 20;
  RobotData data(panda);
  const double clearance = MotionClearance(scene.obstacle, Q0(), plan.trajectory, fine, &data);
  EXPECT_GE(clearance, -fine.max_penetration_m) << plan.BriefReport();
  EXPECT_LE(plan.min_clearance, 1.0);
}

TEST_P(GraspPlannerHarness, AGraspOutOfReachIsAFailureNeverASuccess) {
  Eigen::Isometry3d hand = ReachableHand();
  hand.translation() = Eigen::Vector3d(1.6, 0.3, 0.5);  // twice the Panda's reach
  const Scene scene(BetweenFingers(hand), Eigen::Vector3d(0.01, 0.01, 0.01));
  const GraspField field = ExactField(scene.obstacle.object_from_base * hand);
  const PlanSummary plan = Make(field)->Plan(scene.Problem(hand), Termination{});
  EXPECT_FALSE(plan.ok()) << plan.BriefReport();
  EXPECT_TRUE(plan.status == GraspPlanStatus::kNoIk || plan.status == GraspPlanStatus::kNotConverged)
      << plan.BriefReport();
  EXPECT_FALSE(plan.message.empty());
  if (plan.trajectory.size() > 0) {
    EXPECT_EQ(plan.closing_points, 0);  // the hand ends short of the far cube
  }
}

TEST_P(GraspPlannerHarness, AGraspInsideAnObstacleIsAFailureNeverASuccess) {
  const Eigen::Isometry3d hand = ReachableHand();
  // A 30 cm box around the whole hand at the grasp: no hand pose there is free.
  const Scene scene(BetweenFingers(hand), Eigen::Vector3d(0.15, 0.15, 0.15));
  const GraspField field = ExactField(scene.obstacle.object_from_base * hand);
  const PlanSummary plan = Make(field)->Plan(scene.Problem(hand), Termination{});
  EXPECT_FALSE(plan.ok()) << plan.BriefReport();
  EXPECT_TRUE(plan.status == GraspPlanStatus::kNoIk || plan.status == GraspPlanStatus::kInCollision ||
              plan.status == GraspPlanStatus::kNotConverged)
      << plan.BriefReport();
}

TEST_P(GraspPlannerHarness, TheSameProblemGivesTheSameBytesFromFreshPlannersAndTwoThreads) {
  const Eigen::Isometry3d hand = ReachableHand();
  const Scene scene(BetweenFingers(hand), Eigen::Vector3d(0.01, 0.01, 0.01));
  const GraspField field = ExactField(scene.obstacle.object_from_base * hand);
  GraspPlannerOptions options = Options();
  options.restarts = 2;
  const GraspPlanningProblem problem = scene.Problem(hand);
  const PlanSummary first = Make(field, options)->Plan(problem, Termination{});
  ASSERT_GT(first.trajectory.size(), 0) << first.BriefReport();
  PlanSummary a, b;
  std::thread ta([&] { a = Make(field, options)->Plan(problem, Termination{}); });
  std::thread tb([&] { b = Make(field, options)->Plan(problem, Termination{}); });
  ta.join();
  tb.join();
  for (const PlanSummary* other : {&a, &b}) {
    EXPECT_EQ(other->status, first.status);
    ASSERT_EQ(other->trajectory.size(), first.trajectory.size());
    EXPECT_EQ(std::memcmp(other->trajectory.data(), first.trajectory.data(), sizeof(double) * first.trajectory.size()),
              0);
    EXPECT_EQ(other->field_distance, first.field_distance);
  }
  // One planner planning twice gives what a fresh one gives.
  const auto planner = Make(field, options);
  planner->Plan(problem, Termination{});
  const PlanSummary again = planner->Plan(problem, Termination{});
  ASSERT_EQ(again.trajectory.size(), first.trajectory.size());
  EXPECT_EQ(std::memcmp(again.trajectory.data(), first.trajectory.data(), sizeof(double) * first.trajectory.size()), 0);
}

TEST_P(GraspPlannerHarness, StopsAtTheTimeBudgetAndReportsItsTimings) {
  const Eigen::Isometry3d hand = ReachableHand();
  const Scene scene(BetweenFingers(hand), Eigen::Vector3d(0.01, 0.01, 0.01));
  const GraspField field = ExactField(scene.obstacle.object_from_base * hand);
  GraspPlannerOptions options = Options();
  options.standoff_approach = true;
  const auto planner = Make(field, options);
  const PlanSummary full = planner->Plan(scene.Problem(hand), Termination{});
  EXPECT_GT(full.timings.total_s, 0);
  EXPECT_GT(full.timings.optimize_s, 0);
  EXPECT_GE(full.timings.total_s, full.timings.optimize_s + full.timings.approach_s);
  EXPECT_GE(full.iterations, 1);
  EXPECT_GE(full.restarts, 1);
  EXPECT_FALSE(full.BriefReport().empty());
  // A deadline already past: the optimiser takes no step, and the plan is judged as it stands.
  const PlanSummary cut = planner->Plan(scene.Problem(hand), Termination::WithBudget(1e-9, nullptr));
  EXPECT_LT(cut.iterations, full.iterations) << cut.BriefReport();
  if (cut.trajectory.size() > 0) {
    EXPECT_EQ(cut.optimizer_stop, SolverStatus::kTimeLimit) << cut.BriefReport();
  }
  if (Name() != "o1") {
    EXPECT_EQ(cut.status, GraspPlanStatus::kTimeLimit) << cut.BriefReport();
  }
  // Cancellation stops it likewise, with its own status.
  CancellationToken cancel;
  cancel.RequestCancel();
  const PlanSummary cancelled = planner->Plan(scene.Problem(hand), Termination{&cancel});
  if (cancelled.trajectory.size() > 0) {
    EXPECT_EQ(cancelled.status, GraspPlanStatus::kCancelled);
  }
}

INSTANTIATE_TEST_SUITE_P(EveryPlanner, GraspPlannerHarness, ::testing::ValuesIn(HarnessCases()),
                         [](const ::testing::TestParamInfo<HarnessCase>& info) {
                           const HarnessCase& c = info.param;
                           return c.arithmetic == FieldArithmetic::kDense ? c.planner
                                                                          : c.planner + "_" + EnumName(c.arithmetic);
                         });

TEST(GraspPlanner, BatchedRestartsGiveTheSequentialPlansToFloatRounding) {
  const Eigen::Isometry3d hand = ReachableHand();
  const Scene scene(BetweenFingers(hand), Eigen::Vector3d(0.01, 0.01, 0.01));
  const GraspField field = ExactField(scene.obstacle.object_from_base * hand);
  GraspPlannerOptions options = HarnessOptions();
  options.restarts = 3;
  const PlanSummary sequential = MakeGraspPlanner("ngdf", &field, options)->Plan(scene.Problem(hand), Termination{});
  options.batch_restarts = true;
  const PlanSummary batched = MakeGraspPlanner("ngdf", &field, options)->Plan(scene.Problem(hand), Termination{});
  EXPECT_EQ(batched.restarts, sequential.restarts);
  EXPECT_EQ(batched.iterations, sequential.iterations);
  EXPECT_EQ(batched.status, sequential.status) << batched.BriefReport() << "\n" << sequential.BriefReport();
  ASSERT_EQ(batched.trajectory.size(), sequential.trajectory.size());
  EXPECT_LT((batched.trajectory - sequential.trajectory).cwiseAbs().maxCoeff(), 1e-3);
  EXPECT_NEAR(batched.field_distance, sequential.field_distance, 1e-4);
}

TEST(GraspPlanner, BadOptionsAndProblemsNameWhatIsWrong) {
  GraspPlannerOptions options;
  options.max_field_distance_m = 0;
  EXPECT_NE(options.Check("stages.plan.").find("stages.plan.max_field_distance_m"), std::string::npos);
  options = GraspPlannerOptions();
  options.check_substeps = 0;
  EXPECT_NE(options.Check("").find("check_substeps"), std::string::npos);
  EXPECT_THROW(MakeGraspPlanner("o2", nullptr, GraspPlannerOptions()), InputError);
  EXPECT_THROW(MakeGraspPlanner("ngdf", nullptr, GraspPlannerOptions()), InputError);
  const Eigen::Isometry3d hand = ReachableHand();
  const Scene scene(BetweenFingers(hand), Eigen::Vector3d(0.01, 0.01, 0.01));
  const GraspField field = ExactField(scene.obstacle.object_from_base * hand);
  GraspPlanningProblem problem = scene.Problem(hand);
  problem.start.resize(7);
  EXPECT_THROW(MakeGraspPlanner("ngdf", &field, options)->Plan(problem, Termination{}), InputError);
  problem = scene.Problem(hand);
  problem.base_from_object.reset();  // an object-frame field needs the pose
  EXPECT_THROW(MakeGraspPlanner("ngdf", &field, options)->Plan(problem, Termination{}), InputError);
}

}  // namespace
}  // namespace ngdf
