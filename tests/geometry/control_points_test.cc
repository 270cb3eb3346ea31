#include "geometry/control_points.h"

#include <gtest/gtest.h>

#include "geometry/geometry.h"
#include "geometry/gripper.h"

namespace ngdf {
namespace {

TEST(ControlPoints, AreNgdfsPointsInTheAcronymFrame) {
  const ControlPoints& c = HandControlPoints();
  EXPECT_EQ(c.row(0), Eigen::RowVector3d::Zero());
  EXPECT_EQ(c.row(1), Eigen::RowVector3d::Zero());
  // NGDF's bullet-frame points (x_b, y_b, z) mapped through T_bullet = T_acronym Rz(-90).
  const Eigen::Matrix3d acronym_from_bullet = RotationZ(-M_PI / 2);
  const Eigen::Vector3d bullet_point(0.05268743261694908, -5.9955313190585e-05, 0.07527314126491547);
  EXPECT_LT((c.row(2).transpose() - acronym_from_bullet * bullet_point).norm(), 1e-15);
  EXPECT_DOUBLE_EQ(c(4, 2), kTipOffset);
  EXPECT_DOUBLE_EQ(c(5, 2), kTipOffset);
  EXPECT_DOUBLE_EQ(c(2, 0), -c(3, 0));
}

TEST(ControlPoints, MatchNgdfsMetricInTheBulletConvention) {
  // The distance we compute on ACRONYM poses equals NGDF's on the same poses right-multiplied by
  // R_c with its original bullet-frame points.
  Random random(1);
  const Eigen::Isometry3d rc = MakeIsometry(RotationZ(-M_PI / 2), Eigen::Vector3d::Zero());
  Eigen::Matrix<double, 6, 3> bullet_points;
  bullet_points << 0, 0, 0, 0, 0, 0, 0.05268743261694908, -5.9955313190585e-05, 0.07527314126491547,
      -0.05268743261694908, 5.9955313190585e-05, 0.07527314126491547, 0.05268743261694908, -5.9955313190585e-05,
      0.10527314245700836, -0.05268743261694908, 5.9955313190585e-05, 0.10527314245700836;
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Isometry3d a = MakeIsometry(UniformRotation(random), UniformInBall(random, 0.5));
    const Eigen::Isometry3d b = MakeIsometry(UniformRotation(random), UniformInBall(random, 0.5));
    const ControlDistances ours = ControlPointDistances(a, b);
    for (int k = 0; k < 6; ++k) {
      const Eigen::Vector3d pa = (a * rc) * bullet_points.row(k).transpose();
      const Eigen::Vector3d pb = (b * rc) * bullet_points.row(k).transpose();
      EXPECT_NEAR(ours(k), (pa - pb).cwiseAbs().sum(), 1e-12);
    }
  }
}

TEST(ControlPoints, DistanceIsZeroToItselfAndSymmetric) {
  Random random(2);
  const Eigen::Isometry3d a = MakeIsometry(UniformRotation(random), Eigen::Vector3d(0.1, 0.2, 0.3));
  const Eigen::Isometry3d b = MakeIsometry(UniformRotation(random), Eigen::Vector3d(-0.1, 0.0, 0.2));
  EXPECT_EQ(ControlPointDistances(a, a).sum(), 0.0);
  EXPECT_LT((ControlPointDistances(a, b) - ControlPointDistances(b, a)).norm(), 1e-15);
  // Points 0 and 1 are the wrist origin: the L1 distance of the positions.
  EXPECT_NEAR(ControlPointDistances(a, b)(0), (a.translation() - b.translation()).cwiseAbs().sum(), 1e-15);
}

TEST(ControlPoints, PureTranslationMovesEveryPointEqually) {
  const Eigen::Isometry3d a = Eigen::Isometry3d::Identity();
  const Eigen::Isometry3d b = Translation(Eigen::Vector3d(0.01, -0.02, 0.03));
  const ControlDistances d = ControlPointDistances(a, b);
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(d(k), 0.06, 1e-15);
}

TEST(ControlPoints, SymmetricVariantIdentifiesTheHalfTurn) {
  Random random(3);
  const Eigen::Isometry3d grasp = MakeIsometry(UniformRotation(random), Eigen::Vector3d(0.05, 0, 0.1));
  Eigen::Isometry3d turned = grasp;
  turned.linear() = grasp.linear() * RotationZ(M_PI);
  EXPECT_GT(ControlPointDistances(turned, grasp).mean(), 0.05);
  bool flipped = false;
  EXPECT_LT(SymmetricControlPointDistances(turned, grasp, &flipped).maxCoeff(), 1e-12);
  EXPECT_TRUE(flipped);
  // Never larger than the plain distance.
  for (int i = 0; i < 100; ++i) {
    const Eigen::Isometry3d q = MakeIsometry(UniformRotation(random), UniformInBall(random, 0.3));
    EXPECT_LE(SymmetricControlPointDistances(q, grasp).mean(), ControlPointDistances(q, grasp).mean() + 1e-15);
  }
}

TEST(FrankaHand, BoxesFollowTheReferenceNumbers) {
  const FrankaHand& hand = DefaultFrankaHand();
  EXPECT_DOUBLE_EQ(hand.max_opening, 0.08);
  EXPECT_DOUBLE_EQ(hand.tip_offset, 0.10527314245700836);
  // Palm top face at z = 0.066 (the finger base in ACRONYM's marker).
  EXPECT_NEAR(hand.palm.center.z() + hand.palm.half_extents.z(), 0.066, 1e-12);
  const Box left = hand.Finger(+1, hand.max_opening), right = hand.Finger(-1, hand.max_opening);
  // Inner pad faces at x = +-0.040 when open, fingers close along x.
  EXPECT_NEAR(left.center.x() - left.half_extents.x(), 0.040, 1e-12);
  EXPECT_NEAR(right.center.x() + right.half_extents.x(), -0.040, 1e-12);
  EXPECT_NEAR(left.center.z() + left.half_extents.z(), 0.112, 1e-12);
  EXPECT_DOUBLE_EQ(hand.HandFromTip().translation().z(), kTipOffset);
  EXPECT_EQ(hand.CollisionBoxes(0.0)[1].center.x(), hand.pad_half_extents.x());
}

}  // namespace
}  // namespace ngdf
