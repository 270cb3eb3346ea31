// The level-set descent: its loss gradient (through the quaternion normalisation and both
// rotation encodings) against central differences, and convergence on a field whose zero level
// set is known.
#include <gtest/gtest.h>

#include <cmath>

#include "core/random.h"
#include "geometry/geometry.h"
#include "planner/levelset.h"

namespace ngdf {
namespace {

const ParameterTensor& Tensor(const MlpLayout& layout, const std::string& name) {
  for (const auto& tensor : layout.tensors())
    if (tensor.name == name) return tensor;
  throw std::runtime_error("no tensor " + name);
}

GraspField RandomField(RotationEncoding encoding, uint64_t seed) {
  MlpConfig config;
  config.input_dim = 3 + EncodingSize(encoding) + 4;
  config.hidden_width = 24;
  config.hidden_layers = 2;
  config.weight_norm_layers.clear();
  const MlpLayout layout(config);
  ParameterVector<float> params(layout.parameter_count());
  InitializeMlp(layout, seed, params.data());
  GraspFieldInfo info;
  info.latent = LatentSource::kZero;
  info.latent_dim = 4;
  info.rotation_encoding = encoding;
  return GraspField(config, params, info);
}

// d loss / d parameter k of the 7 descent parameters, by central differences of step h.
template <class Loss>
double CentralDifference(const Loss& loss, const double* p, int k, double h) {
  double plus[7], minus[7];
  std::copy(p, p + 7, plus);
  std::copy(p, p + 7, minus);
  plus[k] += h;
  minus[k] -= h;
  return (loss(plus) - loss(minus)) / (2 * h);
}

TEST(LevelSetTest, LossGradientMatchesCentralDifferencesForBothEncodings) {
  for (RotationEncoding encoding : {RotationEncoding::kQuaternion, RotationEncoding::kTwoColumn}) {
    const GraspField field = RandomField(encoding, 3);
    GraspFieldEvaluator evaluator(field);
    const float latent[4] = {0.3f, -0.2f, 0.5f, 0.1f};
    evaluator.SetLatent(latent);
    Random random(11);
    for (int trial = 0; trial < 5; ++trial) {
      // A non-unit quaternion (scale 1.7), with either sign of w, exercises the normalisation.
      const Eigen::Quaterniond q = QuaternionFromMatrix(UniformRotation(random));
      const double sign = trial % 2 ? -1.0 : 1.0;
      double p[7] = {random.Normal() * 0.2, random.Normal() * 0.2, random.Normal() * 0.2, sign * 1.7 * q.w(),
                     sign * 1.7 * q.x(),    sign * 1.7 * q.y(),    sign * 1.7 * q.z()};
      double gradient[7], unused[7];
      LevelSetLoss(evaluator, field, p, gradient);
      for (int k = 0; k < 7; ++k) {
        const double numeric =
            CentralDifference([&](const double* x) { return LevelSetLoss(evaluator, field, x, unused); }, p, k, 1e-3);
        EXPECT_NEAR(gradient[k], numeric, 2e-3 + 0.02 * std::abs(numeric))
            << "encoding " << int(encoding) << " trial " << trial << " parameter " << k;
      }
    }
  }
}

// softplus(|x - a| + |y - b| + |z - c| + |qx| + |qy| + |qz|) on every output: its minimum is the
// pose (a, b, c) with the identity rotation.
GraspField KnownField(const Eigen::Vector3d& target) {
  MlpConfig config;
  config.input_dim = 7;
  config.hidden_width = 12;
  config.hidden_layers = 1;
  config.weight_norm_layers.clear();
  const MlpLayout layout(config);
  ParameterVector<float> params(layout.parameter_count());
  std::fill(params.begin(), params.end(), 0.0f);
  const ParameterTensor& w0 = Tensor(layout, "lin0.weight");
  const ParameterTensor& b0 = Tensor(layout, "lin0.bias");
  const ParameterTensor& w1 = Tensor(layout, "lin1.weight");
  const int inputs[6] = {0, 1, 2, 4, 5, 6};  // x, y, z, qx, qy, qz
  for (int unit = 0; unit < 12; ++unit) {
    const int input = inputs[unit / 2];
    const float sign = unit % 2 ? -1.0f : 1.0f;
    params[size_t(w0.offset + unit * 7 + input)] = sign;
    params[size_t(b0.offset + unit)] = input < 3 ? -sign * float(target[input]) : 0.0f;
    for (int out = 0; out < 6; ++out) params[size_t(w1.offset + out * 12 + unit)] = 1.0f;
  }
  return GraspField(config, params, GraspFieldInfo{});
}

TEST(LevelSetTest, DescentReachesTheMinimumOfAKnownField) {
  const Eigen::Vector3d target(0.05, -0.02, 0.1);
  const GraspField field = KnownField(target);
  GraspFieldEvaluator evaluator(field);
  evaluator.SetLatent(nullptr);
  const Eigen::Isometry3d start = MakeIsometry(RotationX(0.6) * RotationZ(-0.9), Eigen::Vector3d(0.3, 0.2, -0.1));
  LevelSetOptions options;
  options.steps = 3000;
  const LevelSetSummary path = DescendToLevelSet(evaluator, field, start, options);
  EXPECT_LT((path.final.translation() - target).norm(), 5e-3);
  EXPECT_LT(Eigen::AngleAxisd(path.final.linear()).angle(), 0.05);
  EXPECT_NEAR(path.final_distance, std::log(2.0), 0.02);  // softplus(0)
  EXPECT_GT(path.start_distance, path.final_distance + 0.5);
  ASSERT_EQ(int64_t(path.path.size()), options.path_points);
  EXPECT_TRUE(path.path.front().isApprox(start, 1e-6));
  EXPECT_TRUE(path.path.back().isApprox(path.final));
  EXPECT_EQ(path.status, SolverStatus::kIterationLimit);
  EXPECT_EQ(path.iterations, 3000);
  EXPECT_GE(path.total_seconds, path.field_seconds);
  EXPECT_GT(path.field_seconds, 0.0);
  EXPECT_NE(path.BriefReport().find("iteration_limit after 3000 steps"), std::string::npos) << path.BriefReport();
}

TEST(LevelSetTest, DescentStopsAtTheToleranceOrWhenCancelled) {
  const Eigen::Vector3d target(0.05, -0.02, 0.1);
  const GraspField field = KnownField(target);
  GraspFieldEvaluator evaluator(field);
  evaluator.SetLatent(nullptr);
  const Eigen::Isometry3d start = MakeIsometry(RotationX(0.6) * RotationZ(-0.9), Eigen::Vector3d(0.3, 0.2, -0.1));
  LevelSetOptions options;
  options.steps = 3000;
  options.tolerance_m = std::log(2.0) + 0.05;  // 0.05 above the known field's minimum
  const LevelSetSummary converged = DescendToLevelSet(evaluator, field, start, options);
  EXPECT_EQ(converged.status, SolverStatus::kConverged);
  EXPECT_GT(converged.iterations, 0);
  EXPECT_LT(converged.iterations, 3000);
  EXPECT_LE(converged.final_distance, options.tolerance_m);
  CancellationToken cancel;
  cancel.RequestCancel();
  const LevelSetSummary cancelled = DescendToLevelSet(evaluator, field, start, options, nullptr, &cancel);
  EXPECT_EQ(cancelled.status, SolverStatus::kCancelled);
  EXPECT_EQ(cancelled.iterations, 0);
  EXPECT_TRUE(cancelled.final.isApprox(start, 1e-9));
  options.tolerance_m = -1;
  EXPECT_NE(options.Check().find("tolerance_m must be >= 0"), std::string::npos);
}

// Points scattered over the open hand, so that many lie inside a grown box, in the frame of a
// random tip pose.
std::vector<Eigen::Vector3d> PointsAroundTheHand(const Eigen::Isometry3d& frame_from_tip, Random& random) {
  const Eigen::Isometry3d frame_from_hand = frame_from_tip * DefaultFrankaHand().HandFromTip().inverse();
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d in_hand(random.Normal() * 0.06, random.Normal() * 0.02, 0.06 + random.Normal() * 0.04);
    points.push_back(frame_from_hand * in_hand);
  }
  return points;
}

TEST(LevelSetTest, ClearanceGradientMatchesCentralDifferences) {
  Random random(5);
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::Quaterniond q = QuaternionFromMatrix(UniformRotation(random));
    const Eigen::Vector3d t(random.Normal() * 0.2, random.Normal() * 0.2, random.Normal() * 0.2);
    const std::vector<Eigen::Vector3d> points = PointsAroundTheHand(MakeIsometry(q.toRotationMatrix(), t), random);
    const double sign = trial % 2 ? -1.0 : 1.0;
    const double p[7] = {
        t.x(), t.y(), t.z(), sign * 1.3 * q.w(), sign * 1.3 * q.x(), sign * 1.3 * q.y(), sign * 1.3 * q.z()};
    double gradient[7] = {0}, unused[7];
    const double loss = ClearanceLoss(points, DefaultFrankaHand(), 50.0, 0.003, p, gradient);
    ASSERT_GT(loss, 1e-4) << "the test needs points inside the hand";
    for (int k = 0; k < 7; ++k) {
      const double numeric = CentralDifference(
          [&](const double* x) { return ClearanceLoss(points, DefaultFrankaHand(), 50.0, 0.003, x, unused); }, p, k,
          1e-6);
      EXPECT_NEAR(gradient[k], numeric, 1e-4 + 1e-3 * std::abs(numeric)) << "trial " << trial << " parameter " << k;
    }
  }
}

TEST(LevelSetTest, ClearancePushesTheHandOffAWallItWouldEndIn) {
  // The known field's minimum puts the +x finger 2 mm into a wall of points at x = 0.048 in the
  // tip frame (the inner pad face sits at 0.04, the finger reaches 0.06).
  const Eigen::Vector3d target(0.05, -0.02, 0.1);
  const GraspField field = KnownField(target);
  GraspFieldEvaluator evaluator(field);
  evaluator.SetLatent(nullptr);
  std::vector<Eigen::Vector3d> wall;
  for (int i = -5; i <= 5; ++i)
    for (int j = -5; j <= 5; ++j) wall.push_back(target + Eigen::Vector3d(0.058, 0.003 * i, 0.003 * j));
  // Approaching from -x, the +x finger meets the wall with its outer face.
  const Eigen::Isometry3d start = MakeIsometry(RotationX(0.3), target + Eigen::Vector3d(-0.15, 0.05, 0.0));
  LevelSetOptions options;
  const LevelSetSummary field_alone = DescendToLevelSet(evaluator, field, start, options, &wall);
  EXPECT_GT(field_alone.final_points_in_hand, 0) << "without clearance the descent ends in the wall";
  EXPECT_LT((field_alone.final.translation() - target).norm(), 5e-3);
  options.clearance_weight = 100.0;
  const LevelSetSummary clear = DescendToLevelSet(evaluator, field, start, options, &wall);
  EXPECT_EQ(clear.final_points_in_hand, 0);
  // It gives way by about the penetration plus the margin (5 mm), not more.
  EXPECT_LT((clear.final.translation() - target).norm(), 0.008)
      << (clear.final.translation() - target).transpose() << " angle "
      << Eigen::AngleAxisd(clear.final.linear()).angle();
  EXPECT_LT(clear.final_distance, field_alone.final_distance + 0.1);
  EXPECT_EQ(DescendToLevelSet(evaluator, field, start, LevelSetOptions{}, nullptr).final_points_in_hand, -1);
}

TEST(LevelSetTest, OptionsNameTheirProblem) {
  LevelSetOptions options;
  options.learning_rate = 0;
  EXPECT_NE(options.Check().find("learning_rate"), std::string::npos);
  options = LevelSetOptions{};
  options.path_points = 1;
  EXPECT_NE(options.Check().find("path_points"), std::string::npos);
  options = LevelSetOptions{};
  options.clearance_weight = -1;
  EXPECT_NE(options.Check().find("clearance_weight"), std::string::npos);
}

}  // namespace
}  // namespace ngdf

namespace ngdf {
namespace {

// exp([v; w]) as an isometry (rotation by the angle-axis w).
Eigen::Isometry3d TwistExp(const Eigen::Matrix<double, 6, 1>& twist) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  const double angle = twist.tail<3>().norm();
  if (angle > 0) out.linear() = Eigen::AngleAxisd(angle, twist.tail<3>() / angle).toRotationMatrix();
  out.translation() = twist.head<3>();
  return out;
}

TEST(GraspFieldTest, WristGradientMatchesCentralDifferencesForBothEncodings) {
  for (RotationEncoding encoding : {RotationEncoding::kQuaternion, RotationEncoding::kTwoColumn}) {
    const GraspField field = RandomField(encoding, 5);
    GraspFieldEvaluator evaluator(field);
    const float latent[4] = {0.1f, 0.4f, -0.3f, 0.2f};
    evaluator.SetLatent(latent);
    Random random(17);
    for (int trial = 0; trial < 4; ++trial) {
      const Eigen::Isometry3d wrist = MakeIsometry(
          UniformRotation(random), Eigen::Vector3d(random.Normal(), random.Normal(), random.Normal()) * 0.2);
      Eigen::Matrix<double, 6, 1> gradient;
      const double distance = evaluator.MeanDistanceWithWristGradient(wrist, &gradient);
      float features[9], unused[9];
      field.EncodeWristPose(wrist, features);
      EXPECT_NEAR(distance, evaluator.MeanDistanceWithPoseGradient(features, unused), 1e-6);
      const double h = 2e-3;
      for (int k = 0; k < 6; ++k) {
        Eigen::Matrix<double, 6, 1> step = Eigen::Matrix<double, 6, 1>::Zero();
        step[k] = h;
        const double plus = evaluator.MeanDistanceWithWristGradient(TwistExp(step) * wrist, nullptr);
        const double minus = evaluator.MeanDistanceWithWristGradient(TwistExp(-step) * wrist, nullptr);
        EXPECT_NEAR(gradient[k], (plus - minus) / (2 * h), 2e-3 + 2e-2 * std::abs(gradient[k]))
            << ToString(encoding) << " trial " << trial << " component " << k;
      }
    }
  }
}

}  // namespace
}  // namespace ngdf
