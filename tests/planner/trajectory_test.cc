// The trajectory optimiser: every cost's gradient against central differences, the closed-form
// A^-1, the joint-limit projection, and a plan that leaves a box the straight path runs through
// while it reaches the hand pose of an analytic goal.
#include <gtest/gtest.h>

#include <cmath>

#include "core/random.h"
#include "planner/trajectory_optimizer.h"
#include "tests/test_util.h"

namespace ngdf {
namespace {

// |p - target|^2 + (1 - z . z_target): a goal whose minimum is a known hand pose.
class PoseGoal : public GoalCost {
 public:
  explicit PoseGoal(const Eigen::Isometry3d& target) : target_(target) {}
  double Evaluate(const Eigen::Isometry3d& base_from_hand, Twist* gradient) override {
    const Eigen::Vector3d p = base_from_hand.translation(), z = base_from_hand.linear().col(2);
    const Eigen::Vector3d zt = target_.linear().col(2);
    const Eigen::Vector3d gv = 2 * (p - target_.translation());
    // d/dw of -(z . zt) with z' = z + w x z is -(z x zt); the position moves by w x p too.
    gradient->head<3>() = gv;
    gradient->tail<3>() = p.cross(gv) - z.cross(zt);
    return (p - target_.translation()).squaredNorm() + 1.0 - z.dot(zt);
  }

 private:
  Eigen::Isometry3d target_;
};

Eigen::VectorXd Q0() {
  Eigen::VectorXd q(9);
  q << 0, -1.285, 0, -2.356, 0, 1.571, 0.785, 0.04, 0.04;
  return q;
}

Eigen::VectorXd Goal() {
  Eigen::VectorXd q(9);
  q << 0.5, -0.3, 0.2, -2.0, 0.1, 1.9, 0.9, 0.04, 0.04;
  return q;
}

struct Fixture {
  const RobotModel& panda = RobotModel::Panda();
  SdfGrid sdf;
  Obstacle obstacle;
  TrajectoryProblem problem;
  Eigen::Isometry3d goal_pose;
  std::unique_ptr<PoseGoal> goal;
  // A box centred on the hand's position half way along the smoothstep from q0 to the goal.
  Fixture() {
    RobotData data(panda);
    const int hand = panda.Link("panda_hand");
    ForwardKinematics(panda, Goal(), &data);
    goal_pose = data.base_from_link[size_t(hand)];
    const Eigen::MatrixXd straight = InterpolateTrajectory(Q0(), Goal(), 30);
    ForwardKinematics(panda, straight.row(15).transpose(), &data);
    const Eigen::Vector3d middle = data.base_from_link[size_t(hand)].translation();
    sdf = BuildSdf(testing::BoxMesh(Eigen::Vector3d(0.03, 0.03, 0.03)));
    obstacle.sdf = &sdf;
    obstacle.object_from_base = Eigen::Translation3d(-middle);
    goal = std::make_unique<PoseGoal>(goal_pose);
    problem.start = Q0();
    problem.end = Goal();
    problem.hand_link = hand;
    problem.goal = goal.get();
    problem.obstacle = &obstacle;
  }
};

Eigen::MatrixXd Perturbed(const Eigen::MatrixXd& xi, uint64_t seed, double scale) {
  Random random(seed);
  Eigen::MatrixXd out = xi;
  for (int t = 0; t < xi.rows(); ++t)
    for (int i = 0; i < 7; ++i) out(t, i) += scale * (random.Uniform() - 0.5);
  return out;
}

// Central differences of cost(xi) over the arm entries of a few waypoints.
template <class Cost>
void ExpectGradient(const Cost& cost, const Eigen::MatrixXd& xi, const Eigen::MatrixXd& gradient, double tolerance) {
  const double h = 1e-6;
  for (int t : {0, 7, 15, 29})
    for (int i = 0; i < 7; ++i) {
      Eigen::MatrixXd plus = xi, minus = xi;
      plus(t, i) += h;
      minus(t, i) -= h;
      const double numeric = (cost(plus) - cost(minus)) / (2 * h);
      EXPECT_NEAR(gradient(t, i), numeric, tolerance * (1 + std::abs(numeric))) << "waypoint " << t << " joint " << i;
    }
}

TEST(TrajectoryOptimizer, SmoothnessInverseIsTheInverseOfDtD) {
  const Eigen::MatrixXd d = DifferenceMatrix(30, 0.1);
  EXPECT_NEAR((d.transpose() * d * SmoothnessInverse(30, 0.1) - Eigen::MatrixXd::Identity(30, 30)).norm(), 0, 1e-9);
  EXPECT_NEAR((d.transpose() * d)(29, 29), 200.0, 1e-9);  // the end row is kept: every diagonal entry 2 / dt^2
}

TEST(TrajectoryOptimizer, CostGradientsMatchFiniteDifferences) {
  Fixture f;
  TrajectoryOptions options;
  options.arc_length = false;           // the plain gradient of sum c: a true gradient
  options.central_differences = false;  // of the trilinear interpolant, exactly
  options.top_k = 100000;
  TrajectoryOptimizer optimizer(f.panda, options);
  const Eigen::MatrixXd xi = Perturbed(InterpolateTrajectory(Q0(), Goal(), 30), 5, 0.05);
  Eigen::MatrixXd gradient;
  optimizer.SmoothnessCost(f.problem, xi, &gradient);
  ExpectGradient([&](const Eigen::MatrixXd& x) { return optimizer.SmoothnessCost(f.problem, x, nullptr); }, xi,
                 gradient, 1e-5);
  CostBreakdown breakdown;
  const double obstacle = optimizer.ObstacleCost(f.problem, xi, &gradient, &breakdown);
  EXPECT_GT(obstacle, 0);
  EXPECT_GT(breakdown.collisions, 0);
  EXPECT_GT(gradient.norm(), 0);
  ExpectGradient([&](const Eigen::MatrixXd& x) { return optimizer.ObstacleCost(f.problem, x, nullptr); }, xi, gradient,
                 1e-4);
  Eigen::VectorXd goal;
  const Eigen::VectorXd q = xi.row(29).transpose();
  optimizer.GoalCostOf(f.problem, q, &goal);
  for (int i = 0; i < 7; ++i) {
    Eigen::VectorXd plus = q, minus = q;
    plus[i] += 1e-6;
    minus[i] -= 1e-6;
    const double numeric =
        (optimizer.GoalCostOf(f.problem, plus, nullptr) - optimizer.GoalCostOf(f.problem, minus, nullptr)) / 2e-6;
    EXPECT_NEAR(goal[i], numeric, 1e-6 * (1 + std::abs(numeric))) << "joint " << i;
  }
}

// Fingers in the obstacle cost (the original leaves them out): with finger_free_tail = k the
// fingers of the last k waypoints still do not count, a shorter finger_epsilon weighs them less
// away from the box, and the gradient stays the cost's.
TEST(TrajectoryOptimizer, FingerFreeTailLeavesTheLastWaypointsFingersOut) {
  Fixture f;
  RobotData data(f.panda);
  ForwardKinematics(f.panda, Goal(), &data);
  const Eigen::Vector3d finger = data.base_from_link[size_t(f.panda.Link("panda_leftfinger"))].translation();
  f.obstacle.object_from_base = Eigen::Translation3d(-finger);  // the box on the goal's left finger
  const Eigen::MatrixXd xi = Perturbed(InterpolateTrajectory(Q0(), Goal(), 30), 6, 0.02);
  auto options = [](bool fingers, int tail, double finger_epsilon = 0) {
    TrajectoryOptions o;
    o.arc_length = false;  // the plain gradient of the trilinear interpolant: a true gradient
    o.central_differences = false;
    o.top_k = 100000;
    o.include_fingers = fingers;
    o.finger_free_tail = tail;
    o.finger_epsilon = finger_epsilon;
    return o;
  };
  auto cost = [&](bool fingers, int tail, double finger_epsilon = 0) {
    return TrajectoryOptimizer(f.panda, options(fingers, tail, finger_epsilon)).ObstacleCost(f.problem, xi, nullptr);
  };
  const double without = cost(false, 0), every = cost(true, 0);
  EXPECT_GT(every, without);
  EXPECT_LT(cost(true, 1), every);  // the last waypoint's fingers touch the box
  EXPECT_GE(cost(true, 1), cost(true, 5));
  EXPECT_DOUBLE_EQ(cost(true, 30), without);
  EXPECT_LT(cost(true, 0, 0.02), every);
  EXPECT_GT(cost(true, 0, 0.02), without);
  TrajectoryOptimizer optimizer(f.panda, options(true, 5, 0.05));
  Eigen::MatrixXd gradient;
  optimizer.ObstacleCost(f.problem, xi, &gradient);
  ExpectGradient([&](const Eigen::MatrixXd& x) { return optimizer.ObstacleCost(f.problem, x, nullptr); }, xi, gradient,
                 1e-4);
  EXPECT_THROW(options(true, 31).Check(), InputError);
  EXPECT_THROW(options(true, 0, -0.1).Check(), InputError);
}

TEST(TrajectoryOptimizer, ArcLengthGradientActsAcrossTheMotion) {
  Fixture f;
  TrajectoryOptions options;
  options.top_k = 100000;
  TrajectoryOptimizer optimizer(f.panda, options);
  const Eigen::MatrixXd xi = InterpolateTrajectory(Q0(), Goal(), 30);
  Eigen::MatrixXd functional;
  options.arc_length = false;
  TrajectoryOptimizer plain(f.panda, options);
  Eigen::MatrixXd gradient;
  plain.ObstacleCost(f.problem, xi, &gradient);
  optimizer.ObstacleCost(f.problem, xi, &functional);
  // Both push the arm out of the box; CHOMP's drops the component along the motion and weights by speed.
  EXPECT_GT(functional.norm(), 0);
  EXPECT_GT((functional.array() * gradient.array()).sum(), 0);
}

TEST(TrajectoryOptimizer, JointLimitProjectionBringsTheTrajectoryInside) {
  Fixture f;
  TrajectoryOptimizer optimizer(f.panda, TrajectoryOptions{});
  Eigen::MatrixXd xi = InterpolateTrajectory(Q0(), Goal(), 30);
  xi(12, 3) = -0.01;  // joint 4 above its upper limit -0.0698 (padded: -0.2698)
  xi(13, 3) = 0.05;
  xi(20, 5) = -0.4;  // joint 6 below -0.0175 (padded: 0.1825)
  optimizer.ProjectToLimits(&xi);
  for (int t = 0; t < 30; ++t)
    for (int i = 0; i < 9; ++i) {
      EXPECT_GE(xi(t, i), optimizer.lower()[i] - 1e-2) << t << " " << i;
      EXPECT_LE(xi(t, i), optimizer.upper()[i] + 1e-2) << t << " " << i;
    }
  // The move is smooth (A^-1 shaped): neighbours of the fixed waypoint moved too.
  EXPECT_LT(xi(11, 3), InterpolateTrajectory(Q0(), Goal(), 30)(11, 3) - 1e-3);
}

TEST(TrajectoryOptimizer, PlansAroundABoxToTheGoal) {
  Fixture f;
  TrajectoryOptions options;
  options.iterations = 300;
  TrajectoryOptimizer optimizer(f.panda, options);
  f.problem.end = Q0();  // no initial IK: the goal term alone must find the pose
  f.problem.initial = InterpolateTrajectory(Q0(), Goal(), 30);
  const TrajectorySummary summary = optimizer.Optimize(f.problem);
  EXPECT_LT(summary.initial.min_distance, 0) << summary.BriefReport();
  EXPECT_GT(summary.final.min_distance, 0.0) << summary.BriefReport();
  EXPECT_EQ(summary.final.collisions, 0) << summary.BriefReport();
  EXPECT_TRUE(summary.within_limits);
  RobotData data(f.panda);
  ForwardKinematics(f.panda, summary.trajectory.row(29).transpose(), &data);
  const Eigen::Isometry3d& hand = data.base_from_link[size_t(f.problem.hand_link)];
  EXPECT_LT((hand.translation() - f.goal_pose.translation()).norm(), 0.02) << summary.BriefReport();
  EXPECT_GT(hand.linear().col(2).dot(f.goal_pose.linear().col(2)), std::cos(0.1));
}

TEST(TrajectoryOptimizer, FixedTailLandsOnItsTargets) {
  Fixture f;
  TrajectoryOptions options;
  options.update = UpdateRule::kPlain;
  options.fixed_tail = 3;
  options.iterations = 50;
  TrajectoryOptimizer optimizer(f.panda, options);
  f.problem.goal = nullptr;
  f.problem.start = Q0();
  f.problem.end = Goal();
  f.problem.tail = InterpolateTrajectory(Q0(), Goal(), 30).bottomRows(3);
  f.problem.tail.row(2) = Goal().transpose();
  const TrajectorySummary summary = optimizer.Optimize(f.problem);
  EXPECT_LT((summary.trajectory.bottomRows(3) - f.problem.tail).norm(), 1e-6);
}

TEST(TrajectoryOptimizer, CancellationStopsIt) {
  Fixture f;
  TrajectoryOptimizer optimizer(f.panda, TrajectoryOptions{});
  CancellationToken cancel;
  cancel.RequestCancel();
  const TrajectorySummary summary = optimizer.Optimize(f.problem, &cancel);
  EXPECT_EQ(summary.status, SolverStatus::kCancelled);
  EXPECT_EQ(summary.iterations, 0);
}

}  // namespace
}  // namespace ngdf
