#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "robot/inverse_kinematics.h"
#include "robot/robot_model.h"

namespace ngdf {
namespace {

Eigen::VectorXd Config(std::initializer_list<double> arm) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(9);
  int i = 0;
  for (double v : arm) q[i++] = v;
  q[7] = q[8] = 0.04;
  return q;
}

TEST(RobotModel, PandaHasTheChainOfTheFactSheet) {
  const RobotModel& panda = RobotModel::Panda();
  EXPECT_EQ(panda.dof(), 9);
  EXPECT_EQ(panda.num_links(), 11);
  EXPECT_EQ(panda.chain(panda.Link("panda_hand")).size(), 7u);
  EXPECT_EQ(panda.chain(panda.Link("panda_leftfinger")).size(), 8u);
  EXPECT_NEAR(panda.lower_limits()[3], -3.0718, 1e-12);
  EXPECT_NEAR(panda.upper_limits()[5], 3.7525, 1e-12);
  EXPECT_NEAR(panda.upper_limits()[7], 0.04, 1e-12);
  EXPECT_GT(panda.spheres().size(), 30u);
  EXPECT_EQ(panda.boxes().size(), 3u);
}

TEST(RobotModel, ReadyPosesPutTheHandWhereTheReferenceSays) {
  const RobotModel& panda = RobotModel::Panda();
  RobotData data(panda);
  const int hand = panda.Link("panda_hand");
  ForwardKinematics(panda, Config({0, -M_PI / 4, 0, -3 * M_PI / 4, 0, M_PI / 2, M_PI / 4}), &data);
  const Eigen::Vector3d ready = data.base_from_link[size_t(hand)].translation();
  EXPECT_NEAR(ready.x(), 0.3069, 5e-4);
  EXPECT_NEAR(ready.y(), 0.0, 1e-9);
  EXPECT_NEAR(ready.z(), 0.5903, 5e-4);
  ForwardKinematics(panda, Config({0, -1.285, 0, -2.356, 0, 1.571, 0.785}), &data);
  const Eigen::Isometry3d& q0 = data.base_from_link[size_t(hand)];
  EXPECT_NEAR(q0.translation().x(), 0.1461, 5e-4);
  EXPECT_NEAR(q0.translation().z(), 0.7060, 5e-4);
  // ngdf-facts 7.1: the start hand's z axis is (0.479, 0, -0.878).
  EXPECT_NEAR(q0.linear()(0, 2), 0.479, 2e-3);
  EXPECT_NEAR(q0.linear()(2, 2), -0.878, 2e-3);
}

TEST(RobotModel, JacobiansMatchFiniteDifferences) {
  const RobotModel& panda = RobotModel::Panda();
  RobotData data(panda), moved(panda);
  const Eigen::VectorXd q = Config({0.3, -0.7, 0.4, -2.0, 0.5, 1.8, -0.6});
  for (const char* name : {"panda_link4", "panda_hand", "panda_leftfinger"}) {
    const int link = panda.Link(name);
    ForwardKinematics(panda, q, &data);
    const Eigen::Vector3d local(0.02, -0.03, 0.05);
    const Eigen::Vector3d point = data.base_from_link[size_t(link)] * local;
    Eigen::Matrix<double, 6, Eigen::Dynamic> jacobian;
    PointJacobian(panda, data, link, point, &jacobian);
    const double h = 1e-6;
    for (int i = 0; i < panda.dof(); ++i) {
      Eigen::VectorXd qp = q, qm = q;
      qp[i] += h;
      qm[i] -= h;
      ForwardKinematics(panda, qp, &moved);
      const Eigen::Isometry3d plus = moved.base_from_link[size_t(link)];
      ForwardKinematics(panda, qm, &moved);
      const Eigen::Isometry3d minus = moved.base_from_link[size_t(link)];
      const Eigen::Vector3d velocity = (plus * local - minus * local) / (2 * h);
      const Eigen::AngleAxisd turn(plus.linear() * minus.linear().transpose());
      const Eigen::Vector3d omega = turn.angle() * turn.axis() / (2 * h);
      EXPECT_LT((jacobian.col(i).head<3>() - velocity).norm(), 1e-6) << name << " joint " << i;
      EXPECT_LT((jacobian.col(i).tail<3>() - omega).norm(), 1e-6) << name << " joint " << i;
      // J^T f through AddPointForce, without forming J.
      Eigen::VectorXd g = Eigen::VectorXd::Zero(panda.dof());
      const Eigen::Vector3d force(0.3, -1.2, 0.7);
      AddPointForce(panda, data, link, point, force, g);
      EXPECT_NEAR(g[i], jacobian.col(i).head<3>().dot(force), 1e-12);
    }
  }
}

TEST(InverseKinematics, ReachesReachablePosesWithinTheLimits) {
  const RobotModel& panda = RobotModel::Panda();
  RobotData data(panda);
  const int hand = panda.Link("panda_hand");
  const Eigen::VectorXd q0 = Config({0, -1.285, 0, -2.356, 0, 1.571, 0.785});
  IkOptions options;
  options.limit_padding = 0.2;
  int solved = 0;
  const Eigen::VectorXd targets[] = {Config({0.4, -0.5, 0.3, -2.2, 0.2, 1.9, 0.4}),
                                     Config({-0.6, 0.2, -0.2, -1.6, -0.4, 2.2, 1.2}),
                                     Config({0.1, -1.0, 0.5, -2.5, 0.6, 1.2, -0.3})};
  for (const Eigen::VectorXd& truth : targets) {
    ForwardKinematics(panda, truth, &data);
    const Eigen::Isometry3d target = data.base_from_link[size_t(hand)];
    const IkResult r = SolveIk(panda, hand, target, q0, options, &data);
    if (!r.success) continue;
    ++solved;
    ForwardKinematics(panda, r.q, &data);
    EXPECT_LT((data.base_from_link[size_t(hand)].translation() - target.translation()).norm(), 1e-4);
    for (int i = 0; i < 7; ++i) {
      EXPECT_GE(r.q[i], panda.lower_limits()[i] + 0.2 - 1e-12);
      EXPECT_LE(r.q[i], panda.upper_limits()[i] - 0.2 + 1e-12);
    }
  }
  EXPECT_EQ(solved, 3);
  // Out of reach: reported as a failure, not a wrong answer.
  const IkResult far = SolveIk(panda, hand, Eigen::Isometry3d(Eigen::Translation3d(2.0, 0, 0.5)), q0, options, &data);
  EXPECT_FALSE(far.success);
  EXPECT_GT(far.position_error, 0.5);
}

TEST(RobotModel, BadUrdfNamesTheProblem) {
  try {
    RobotModel::FromUrdf(
        "<robot><link name='a'/><joint name='j' type='revolute'><parent link='a'/>"
        "<child link='b'/></joint></robot>",
        "test.urdf");
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("test.urdf"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("'b'"), std::string::npos);
  }
  EXPECT_THROW(RobotModel::FromUrdf("<robot><link name='a'/><link name='b'/></robot>", "two roots"), InputError);
  EXPECT_THROW(RobotModel::FromUrdf("not xml <", "broken"), InputError);
}

TEST(RobotModel, ReadsInertialsAndJointDamping) {
  const RobotModel& panda = RobotModel::Panda();
  EXPECT_DOUBLE_EQ(panda.inertial(panda.Link("panda_hand")).mass, 0.68);
  EXPECT_DOUBLE_EQ(panda.inertial(panda.Link("panda_leftfinger")).mass, 0.01);
  EXPECT_DOUBLE_EQ(panda.inertial(panda.Link("panda_link5")).inertia(1, 1), 0.3);
  EXPECT_DOUBLE_EQ(panda.joint_of_q(0).damping, 0.5);
  EXPECT_DOUBLE_EQ(panda.joint_of_q(7).damping, 0.0);  // the fingers have no <dynamics>
  const RobotModel offset = RobotModel::FromUrdf(
      "<robot><link name='a'/><link name='b'><inertial><origin xyz='0 0 0.1'/><mass value='2'/>"
      "<inertia ixx='1' ixy='0.5' iyy='2' izz='3'/></inertial></link><joint name='j' type='fixed'>"
      "<parent link='a'/><child link='b'/></joint></robot>",
      "offset.urdf");
  const LinkInertial& b = offset.inertial(offset.Link("b"));
  EXPECT_DOUBLE_EQ(b.center_of_mass.z(), 0.1);
  EXPECT_DOUBLE_EQ(b.inertia(0, 1), 0.5);
  EXPECT_DOUBLE_EQ(b.inertia(1, 0), 0.5);
  try {
    RobotModel::FromUrdf("<robot><link name='a'><inertial><mass value='-1'/></inertial></link></robot>", "neg.urdf");
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("neg.urdf: link 'a' inertial"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ngdf
