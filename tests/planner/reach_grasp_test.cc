// The planner's use of the field: the field goal's twist gradient chained through the network
// frame against finite differences of the joint angles; the initial IK target; the known-grasp
// goal set on grasps the arm can reach.
#include <gtest/gtest.h>

#include <cmath>

#include "field/model_file.h"
#include "geometry/geometry.h"
#include "planner/levelset.h"
#include "planner/reach_grasp.h"
#include "tests/test_util.h"

namespace ngdf {
namespace {

GraspField SmallField() {
  MlpConfig config;
  config.input_dim = 7 + 6;
  config.hidden_width = 32;
  config.hidden_layers = 2;
  config.weight_norm_layers.clear();
  const MlpLayout layout(config);
  ParameterVector<float> params(layout.parameter_count());
  InitializeMlp(layout, 4, params.data());
  Random random(2);
  for (int64_t i = 0; i < layout.parameter_count(); ++i) params.data()[i] += float(0.3 * (random.Uniform() - 0.5));
  GraspFieldInfo info;
  info.latent = LatentSource::kZero;
  info.latent_dim = 6;
  return GraspField(config, params, info);
}

Eigen::VectorXd Q0() {
  Eigen::VectorXd q(9);
  q << 0, -1.285, 0, -2.356, 0, 1.571, 0.785, 0.04, 0.04;
  return q;
}

TEST(FieldGoal, JointGradientMatchesFiniteDifferences) {
  const GraspField field = SmallField();
  GraspFieldEvaluator evaluator(field);
  const std::vector<float> latent{0.1f, -0.2f, 0.05f, 0.3f, -0.1f, 0.2f};
  evaluator.SetLatent(latent.data());
  const Eigen::Isometry3d network_from_base =
      MakeIsometry(RotationZ(0.7) * RotationX(-0.4), Eigen::Vector3d(-0.5, 0.1, -0.45));
  FieldGoal goal(evaluator, network_from_base);
  const RobotModel& panda = RobotModel::Panda();
  TrajectoryOptimizer optimizer(panda, TrajectoryOptions{});
  TrajectoryProblem problem;
  problem.hand_link = panda.Link("panda_hand");
  problem.goal = &goal;
  Eigen::VectorXd q = Q0();
  q.head<7>() += Eigen::VectorXd::LinSpaced(7, -0.2, 0.3);
  Eigen::VectorXd gradient;
  optimizer.GoalCostOf(problem, q, &gradient);
  EXPECT_GT(gradient.norm(), 1e-4);
  // The field runs in float32: steps of 1e-3 rad keep rounding below the slope.
  const double h = 1e-3;
  for (int i = 0; i < 7; ++i) {
    Eigen::VectorXd plus = q, minus = q;
    plus[i] += h;
    minus[i] -= h;
    const double numeric =
        (optimizer.GoalCostOf(problem, plus, nullptr) - optimizer.GoalCostOf(problem, minus, nullptr)) / (2 * h);
    EXPECT_NEAR(gradient[i], numeric, 2e-3 + 0.02 * std::abs(numeric)) << "joint " << i;
  }
}

TEST(FieldGoal, ABatchOfPosesGivesTheOnePoseValuesToFloatRounding) {
  GraspField field = SmallField();
  GraspFieldEvaluator one(field), batch(field);
  const std::vector<float> latent(6, 0.1f);
  one.SetLatent(latent.data());
  batch.SetLatent(latent.data());
  const Eigen::Isometry3d network_from_base = MakeIsometry(RotationZ(0.4), Eigen::Vector3d(-0.5, 0.1, -0.4));
  FieldGoal single(one, network_from_base), many(batch, network_from_base);
  std::vector<Eigen::Isometry3d> hands;
  for (int i = 0; i < 5; ++i)
    hands.push_back(MakeIsometry(RotationY(2.6 + 0.1 * i) * RotationZ(0.3 * i), Eigen::Vector3d(0.4, 0.05 * i, 0.6)));
  std::vector<double> costs;
  std::vector<Twist> gradients;
  many.Evaluate(hands, &costs, &gradients);
  ASSERT_EQ(costs.size(), hands.size());
  for (size_t i = 0; i < hands.size(); ++i) {
    Twist g;
    const double c = single.Evaluate(hands[i], &g);
    EXPECT_NEAR(costs[i], c, 1e-5 * (1 + std::abs(c))) << "pose " << i;
    EXPECT_LT((gradients[i] - g).norm(), 1e-4 * (1 + g.norm())) << "pose " << i;
  }
  // One member: its distance is the mean's.
  const std::vector<double> members = one.MemberDistances(network_from_base * hands[0] * HandFromGrasp());
  ASSERT_EQ(members.size(), 1u);
  Twist g0;
  EXPECT_NEAR(members[0], single.Evaluate(hands[0], &g0), 1e-6);
  // Fewer poses after more reuse the grown workspace.
  hands.resize(2);
  many.Evaluate(hands, &costs, &gradients);
  Twist g;
  EXPECT_NEAR(costs[1], single.Evaluate(hands[1], &g), 1e-5);
}

// Two members of 272-wide hidden layers, loaded as an ensemble: the sparse passes' 256-column
// sweeps, their 16-column rest and the 6 outputs' scalar columns all run.
TEST(FieldArithmetic, TheSparsePassesGiveTheDensePassToTheirRounding) {
  testing::ScratchDir dir("sparse_field");
  std::vector<std::filesystem::path> paths;
  for (uint64_t seed : {4u, 5u}) {
    ModelRecord record;
    record.info.latent = LatentSource::kZero;
    record.info.latent_dim = 6;
    record.decoder.input_dim = 7 + 6;
    record.decoder.hidden_width = 272;
    record.decoder.hidden_layers = 3;
    record.decoder.weight_norm_layers.clear();
    const MlpLayout layout(record.decoder);
    record.decoder_params = ParameterVector<float>(layout.parameter_count());
    InitializeMlp(layout, seed, record.decoder_params.data());
    Random random(seed + 2);
    for (int64_t i = 0; i < layout.parameter_count(); ++i)
      record.decoder_params.data()[i] += float(0.3 * (random.Uniform() - 0.5));
    paths.push_back(dir / ("member_" + std::to_string(seed) + ".h5"));
    WriteModelFile(paths.back(), record);
  }
  const GraspField field = GraspField::LoadEnsemble(paths);
  ASSERT_EQ(field.members(), 2);
  const std::vector<float> latent{0.1f, -0.2f, 0.05f, 0.3f, -0.1f, 0.2f};
  GraspFieldEvaluator dense(field), sparse(field), bf16(field);
  dense.SetLatent(latent.data());
  sparse.SetLatent(latent.data());
  bf16.SetLatent(latent.data());
  sparse.SetArithmetic(FieldArithmetic::kSparse);
  bf16.SetArithmetic(FieldArithmetic::kSparseBf16);
  EXPECT_EQ(sparse.arithmetic(), FieldArithmetic::kSparse);
  std::vector<Eigen::Isometry3d> wrists;
  for (int i = 0; i < 6; ++i)
    wrists.push_back(MakeIsometry(RotationY(0.5 * i) * RotationZ(0.3 * i), Eigen::Vector3d(0.02 * i, -0.03, 0.05)));
  for (const Eigen::Isometry3d& wrist : wrists) {
    Twist gd, gs, gb;
    const double d = dense.MeanDistanceWithWristGradient(wrist, &gd);
    const double s = sparse.MeanDistanceWithWristGradient(wrist, &gs);
    const double b = bf16.MeanDistanceWithWristGradient(wrist, &gb);
    ASSERT_GT(gd.norm(), 1e-3);
    EXPECT_NEAR(s, d, 1e-5 * (1 + std::abs(d)));
    EXPECT_LT((gs - gd).norm(), 1e-4 * gd.norm());
    // bfloat16 weights: 8 significant bits each. This random field's slope is a small difference of
    // large terms (measured: distances within 1.2e-4 of 0.85, slopes within 7% of theirs).
    EXPECT_NEAR(b, d, 0.01 * std::abs(d));
    EXPECT_LT((gb - gd).norm(), 0.1 * gd.norm());
    EXPECT_NE(b, s);
  }
  // The batched call in a sparse arithmetic is the one-pose call, pose by pose, exactly.
  std::vector<double> costs;
  std::vector<Twist> twists;
  sparse.MeanDistancesWithWristGradients(wrists, &costs, &twists);
  for (size_t i = 0; i < wrists.size(); ++i) {
    Twist g;
    EXPECT_EQ(costs[i], sparse.MeanDistanceWithWristGradient(wrists[i], &g));
    EXPECT_EQ(twists[i], g);
  }
}

TEST(InitialIk, TargetIsBehindTheCloudAlongTheStartApproach) {
  Eigen::Isometry3d start = MakeIsometry(RotationY(2.6), Eigen::Vector3d(0.15, 0, 0.7));
  const Eigen::Vector3d mean(0.5, 0, 0.5);
  const Eigen::Isometry3d target = InitialIkTarget(start, mean, 0.28);
  EXPECT_LT((target.linear() - start.linear()).norm(), 1e-12);
  EXPECT_LT((target.translation() + 0.28 * start.linear().col(2) - mean).norm(), 1e-12);
}

TEST(KnownGraspGoals, FindsStandoffsForReachableGraspsNearestFirst) {
  const RobotModel& panda = RobotModel::Panda();
  const int hand = panda.Link("panda_hand");
  RobotData data(panda);
  std::vector<Eigen::Isometry3d> hands;
  Eigen::VectorXd a = Q0(), b = Q0();
  a.head<7>() << 0.3, -0.2, 0.1, -2.0, 0.1, 1.9, 0.8;
  b.head<7>() << -0.6, 0.3, -0.3, -1.5, 0.4, 2.1, 0.2;
  for (const Eigen::VectorXd& q : {b, a}) {
    ForwardKinematics(panda, q, &data);
    hands.push_back(data.base_from_link[size_t(hand)]);
  }
  hands.push_back(Eigen::Isometry3d(Eigen::Translation3d(3, 0, 0)));  // out of reach
  GoalSetOptions options;
  options.ik.limit_padding = 0.2;
  Random random(1);
  const std::vector<GoalCandidate> goals = KnownGraspGoals(panda, hand, hands, Q0(), nullptr, {}, options, random);
  ASSERT_GE(goals.size(), 2u);
  for (const GoalCandidate& g : goals) {
    EXPECT_NE(g.grasp, 2);
    ASSERT_EQ(g.standoff_q.rows(), 5);
    for (int s = 0; s < 5; ++s) {
      ForwardKinematics(panda, g.standoff_q.row(s).transpose(), &data);
      const Eigen::Isometry3d expected =
          hands[size_t(g.grasp)] * Eigen::Translation3d(0, 0, -options.standoffs[size_t(s)]);
      // Up to the joint-7 flip, a half turn about the approach axis.
      EXPECT_LT((data.base_from_link[size_t(hand)].translation() - expected.translation()).norm(), 1e-3);
    }
  }
  for (size_t i = 1; i < goals.size(); ++i) EXPECT_LE(goals[i - 1].start_distance, goals[i].start_distance);
}

}  // namespace
}  // namespace ngdf

namespace ngdf {
namespace {

TEST(ClearanceAtWrist, TwistGradientMatchesFiniteDifferences) {
  // Points scattered around the open hand's pads at a tilted wrist pose.
  const Eigen::Isometry3d frame_from_wrist =
      MakeIsometry(RotationX(0.4) * RotationZ(-0.3), Eigen::Vector3d(0.02, -0.01, 0.03));
  Random random(5);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 400; ++i)
    points.push_back(frame_from_wrist * Eigen::Vector3d(random.Uniform(-0.06, 0.06), random.Uniform(-0.02, 0.02),
                                                        random.Uniform(0.0, 0.12)));
  const FrankaHand& hand = DefaultFrankaHand();
  Eigen::Matrix<double, 6, 1> gradient, unused;
  const double loss = ClearanceAtWrist(points, hand, 100, 0.003, frame_from_wrist, &gradient);
  ASSERT_GT(loss, 0);
  const double h = 1e-7;
  for (int k = 0; k < 6; ++k) {
    Eigen::Matrix<double, 6, 1> step = Eigen::Matrix<double, 6, 1>::Zero();
    step[k] = h;
    auto moved = [&](double sign) {
      Eigen::Isometry3d left = Eigen::Isometry3d::Identity();
      left.linear() = Eigen::AngleAxisd(sign * h, k >= 3 ? Eigen::Vector3d::Unit(k - 3) : Eigen::Vector3d::UnitX())
                          .toRotationMatrix();
      if (k < 3) left.linear().setIdentity();
      if (k < 3) left.translation()[k] = sign * h;
      return ClearanceAtWrist(points, hand, 100, 0.003, left * frame_from_wrist, &unused);
    };
    EXPECT_NEAR(gradient[k], (moved(1) - moved(-1)) / (2 * h), 1e-4 * (1 + std::abs(gradient[k]))) << k;
  }
}

}  // namespace
}  // namespace ngdf
