#include "geometry/geometry.h"

#include <gtest/gtest.h>

namespace ngdf {
namespace {

TEST(Quaternion, RoundTripsRandomRotations) {
  Random random(1);
  for (int i = 0; i < 1000; ++i) {
    const Eigen::Matrix3d r = UniformRotation(random);
    const Eigen::Quaterniond q = QuaternionFromMatrix(r);
    EXPECT_GE(q.w(), 0.0);
    EXPECT_NEAR(q.norm(), 1.0, 1e-12);
    EXPECT_LT((MatrixFromQuaternion(q) - r).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(Quaternion, AccurateNearHalfTurns) {
  // w = 0 exactly and just off it: the trace formula loses all precision here.
  for (const Eigen::Vector3d& axis : {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 1, 0), Eigen::Vector3d(0, 0, 1),
                                      Eigen::Vector3d(1, 2, -3).normalized()}) {
    for (double angle : {M_PI, M_PI - 1e-9, M_PI - 1e-5}) {
      const Eigen::Matrix3d r = Eigen::AngleAxisd(angle, axis).toRotationMatrix();
      const Eigen::Quaterniond q = QuaternionFromMatrix(r);
      EXPECT_LT((MatrixFromQuaternion(q) - r).cwiseAbs().maxCoeff(), 1e-12) << "angle " << angle;
      EXPECT_NEAR(std::abs(q.vec().normalized().dot(axis)), 1.0, 1e-9);
    }
  }
}

TEST(Quaternion, MatchesEigenAwayFromTheBoundary) {
  Random random(2);
  for (int i = 0; i < 100; ++i) {
    const Eigen::Matrix3d r = UniformRotation(random);
    Eigen::Quaterniond expected(r);
    if (expected.w() < 0) expected.coeffs() *= -1;
    EXPECT_LT((QuaternionFromMatrix(r).coeffs() - expected.coeffs()).norm(), 1e-12);
  }
}

TEST(RotationEncoding, DecodeInvertsEncode) {
  Random random(3);
  for (auto encoding : {RotationEncoding::kQuaternion, RotationEncoding::kTwoColumn}) {
    for (int i = 0; i < 200; ++i) {
      const Eigen::Matrix3d r = UniformRotation(random);
      double code[6];
      EncodeRotation(r, encoding, code);
      EXPECT_LT((DecodeRotation(code, encoding) - r).cwiseAbs().maxCoeff(), 1e-12);
    }
    EXPECT_EQ(ParseRotationEncoding(ToString(encoding)), encoding);
  }
  EXPECT_EQ(EncodingSize(RotationEncoding::kQuaternion), 4);
  EXPECT_EQ(EncodingSize(RotationEncoding::kTwoColumn), 6);
}

TEST(RotationEncoding, TwoColumnDecodesAnyInputToARotation) {
  const double code[6] = {2.0, 0.1, 0.0, 0.3, 3.0, 0.2};
  const Eigen::Matrix3d r = DecodeRotation(code, RotationEncoding::kTwoColumn);
  EXPECT_TRUE(IsRigidTransform(MakeIsometry(r, Eigen::Vector3d::Zero()).matrix(), 1e-12));
  EXPECT_LT((r.col(0) - Eigen::Vector3d(2.0, 0.1, 0.0).normalized()).norm(), 1e-12);
}

TEST(RotationEncoding, TwoColumnIsContinuousWhereTheQuaternionFlips) {
  // Crossing a half turn about x: the canonical quaternion jumps, the two columns do not.
  const Eigen::Matrix3d before = RotationX(M_PI - 1e-6), after = RotationX(M_PI + 1e-6);
  double qa[4], qb[4], ca[6], cb[6];
  EncodeRotation(before, RotationEncoding::kQuaternion, qa);
  EncodeRotation(after, RotationEncoding::kQuaternion, qb);
  EncodeRotation(before, RotationEncoding::kTwoColumn, ca);
  EncodeRotation(after, RotationEncoding::kTwoColumn, cb);
  double quaternion_jump = 0, column_jump = 0;
  for (int i = 0; i < 4; ++i) quaternion_jump = std::max(quaternion_jump, std::abs(qa[i] - qb[i]));
  for (int i = 0; i < 6; ++i) column_jump = std::max(column_jump, std::abs(ca[i] - cb[i]));
  EXPECT_GT(quaternion_jump, 1.9);
  EXPECT_LT(column_jump, 1e-5);
}

TEST(UniformRotation, HasUniformStatistics) {
  // For uniform rotations E[R] = 0 and the angle has density (1 - cos t) / pi, mean pi/2 + 2/pi.
  Random random(4);
  Eigen::Matrix3d mean = Eigen::Matrix3d::Zero();
  double angle_sum = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const Eigen::Matrix3d r = UniformRotation(random);
    mean += r / n;
    angle_sum += Eigen::AngleAxisd(r).angle();
  }
  EXPECT_LT(mean.cwiseAbs().maxCoeff(), 0.02);
  EXPECT_NEAR(angle_sum / n, M_PI / 2 + 2 / M_PI, 0.02);
}

TEST(UniformRotation, SameSeedSameSequence) {
  Random a(7), b(7);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(UniformRotation(a), UniformRotation(b));
}

TEST(UniformInBall, StaysInsideAndFillsTheVolume) {
  Random random(5);
  int inside_half_radius = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d p = UniformInBall(random, 0.5);
    ASSERT_LE(p.norm(), 0.5);
    inside_half_radius += p.norm() < 0.25;
  }
  EXPECT_NEAR(inside_half_radius / double(n), 0.125, 0.01);  // (1/2)^3
}

TEST(RigidTransform, DetectsEachProblem) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  EXPECT_EQ(RigidTransformProblem(m), "");
  m(1, 2) = std::nan("");
  EXPECT_EQ(RigidTransformProblem(m), "not finite");
  m = Eigen::Matrix4d::Identity();
  m(0, 0) = 1.1;
  EXPECT_NE(RigidTransformProblem(m).find("not orthonormal"), std::string::npos);
  m = Eigen::Matrix4d::Identity();
  m(2, 2) = -1;
  EXPECT_NE(RigidTransformProblem(m).find("reflection"), std::string::npos);
  m = Eigen::Matrix4d::Identity();
  m(3, 0) = 0.5;
  EXPECT_NE(RigidTransformProblem(m).find("last row"), std::string::npos);
}

TEST(RigidTransform, RowMajorRoundTrip) {
  Random random(6);
  const Eigen::Isometry3d pose = MakeIsometry(UniformRotation(random), Eigen::Vector3d(1, 2, 3));
  double buffer[16];
  IsometryToRowMajor(pose, buffer);
  EXPECT_EQ(buffer[3], 1.0);  // row-major: translation x is the 4th element
  EXPECT_EQ(IsometryFromRowMajor(buffer).matrix(), pose.matrix());
}

TEST(ProjectToRotation, ReturnsTheNearestRotation) {
  Random random(8);
  const Eigen::Matrix3d r = UniformRotation(random);
  const Eigen::Matrix3d noisy = r + 1e-3 * Eigen::Matrix3d::Ones();
  const Eigen::Matrix3d projected = ProjectToRotation(noisy);
  EXPECT_NEAR(projected.determinant(), 1.0, 1e-12);
  EXPECT_LT((projected.transpose() * projected - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  EXPECT_LT((projected - r).norm(), 5e-3);
}

}  // namespace
}  // namespace ngdf
