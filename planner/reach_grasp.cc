#include "planner/reach_grasp.h"

#include <algorithm>
#include <cmath>

#include "geometry/geometry.h"
#include "planner/levelset.h"

namespace ngdf {

double FieldGoal::AddClearance(const Eigen::Isometry3d& network_from_grasp, Twist* network_gradient) const {
  if (!points_ || clearance_weight_ <= 0) return 0;
  Twist clearance;
  const double cost = ClearanceAtWrist(*points_, DefaultFrankaHand(), clearance_weight_, clearance_margin_m_,
                                       network_from_grasp, &clearance);
  *network_gradient += clearance;
  return cost;
}

Twist FieldGoal::InBaseFrame(const Twist& network_gradient) const {
  // A left twist in the base frame is Ad(network_from_base) of it in the network frame.
  const Eigen::Matrix3d r = network_from_base_.linear();
  const Eigen::Vector3d t = network_from_base_.translation();
  const Eigen::Vector3d gv = network_gradient.head<3>(), gw = network_gradient.tail<3>();
  Twist gradient;
  gradient.head<3>() = r.transpose() * gv;
  gradient.tail<3>() = r.transpose() * (gw + gv.cross(t));
  return gradient;
}

double FieldGoal::Evaluate(const Eigen::Isometry3d& base_from_hand, Twist* gradient) {
  const Eigen::Isometry3d network_from_grasp = network_from_base_ * base_from_hand * HandFromGrasp();
  Twist network_gradient;
  double cost = evaluator_.MeanDistanceWithWristGradient(network_from_grasp, &network_gradient);
  cost += AddClearance(network_from_grasp, &network_gradient);
  *gradient = InBaseFrame(network_gradient);
  return cost;
}

void FieldGoal::Evaluate(const std::vector<Eigen::Isometry3d>& base_from_hands, std::vector<double>* costs,
                         std::vector<Twist>* gradients) {
  std::vector<Eigen::Isometry3d> network_from_grasps;
  for (const Eigen::Isometry3d& hand : base_from_hands)
    network_from_grasps.push_back(network_from_base_ * hand * HandFromGrasp());
  std::vector<Twist> network_gradients;
  evaluator_.MeanDistancesWithWristGradients(network_from_grasps, costs, &network_gradients);
  gradients->resize(base_from_hands.size());
  for (size_t i = 0; i < base_from_hands.size(); ++i) {
    (*costs)[i] += AddClearance(network_from_grasps[i], &network_gradients[i]);
    (*gradients)[i] = InBaseFrame(network_gradients[i]);
  }
}

double ConfigurationClearance(const RobotModel& model, const std::vector<BodySphere>& spheres, const Obstacle& obstacle,
                              const Eigen::VectorXd& q, bool include_fingers, RobotData* data) {
  ForwardKinematics(model, q, data);
  double clearance = 1.0;
  Eigen::Vector3d unused;
  for (const BodySphere& s : spheres) {
    if (s.finger && !include_fingers) continue;
    const Eigen::Vector3d c = data->base_from_link[size_t(s.link)] * s.center;
    clearance = std::min(clearance, obstacle.Distance(c, &unused, false) - s.radius);
  }
  return clearance;
}

Eigen::Isometry3d InitialIkTarget(const Eigen::Isometry3d& base_from_start_hand, const Eigen::Vector3d& cloud_mean,
                                  double standoff) {
  Eigen::Isometry3d target = base_from_start_hand;
  target.translation() = cloud_mean - standoff * base_from_start_hand.linear().col(2);
  return target;
}

namespace {

Eigen::VectorXd RandomConfiguration(const RobotModel& model, const Eigen::VectorXd& start, double padding,
                                    Random& random) {
  Eigen::VectorXd q = start;
  for (int i = 0; i < model.dof(); ++i)
    if (model.joint_of_q(i).type == JointType::kRevolute)
      q[i] = random.Uniform(model.lower_limits()[i] + padding, model.upper_limits()[i] - padding);
  return q;
}

}  // namespace

bool SolveStandoffs(const RobotModel& model, int hand_link, const Eigen::Isometry3d& base_from_hand,
                    const Eigen::VectorXd& grasp_q, const GoalSetOptions& options, RobotData* data,
                    Eigen::MatrixXd* rows) {
  const int n = int(options.standoffs.size());
  rows->resize(n, model.dof());
  Eigen::VectorXd seed = grasp_q;
  for (int s = n - 1; s >= 0; --s) {
    const Eigen::Isometry3d target = base_from_hand * Eigen::Translation3d(0, 0, -options.standoffs[size_t(s)]);
    const IkResult r = SolveIk(model, hand_link, target, seed, options.ik, data);
    if (!r.success) return false;
    rows->row(s) = r.q.transpose();
    seed = r.q;
  }
  return true;
}

std::vector<GoalCandidate> KnownGraspGoals(const RobotModel& model, int hand_link,
                                           const std::vector<Eigen::Isometry3d>& base_from_hands,
                                           const Eigen::VectorXd& start, const Obstacle* obstacle,
                                           const std::vector<BodySphere>& spheres, const GoalSetOptions& options,
                                           Random& random) {
  RobotData data(model);
  std::vector<GoalCandidate> found;
  const int joint7 = model.chain(hand_link).back();
  const double lo7 = model.lower_limits()[joint7] + options.ik.limit_padding;
  const double hi7 = model.upper_limits()[joint7] - options.ik.limit_padding;
  for (size_t g = 0; g < base_from_hands.size(); ++g) {
    IkResult grasp;
    for (int s = 0; s < options.ik_seeds && !grasp.success; ++s) {
      const Eigen::VectorXd seed = s == 0 ? start : RandomConfiguration(model, start, options.ik.limit_padding, random);
      grasp = SolveIk(model, hand_link, base_from_hands[g], seed, options.ik, &data);
    }
    if (!grasp.success) continue;
    std::vector<std::pair<Eigen::VectorXd, Eigen::Isometry3d>> variants{{grasp.q, base_from_hands[g]}};
    if (options.flip_joint7)
      for (double turn : {M_PI, -M_PI}) {
        Eigen::VectorXd q = grasp.q;
        q[joint7] += turn;
        if (q[joint7] >= lo7 && q[joint7] <= hi7)
          variants.push_back({q, base_from_hands[g] * Eigen::AngleAxisd(turn, Eigen::Vector3d::UnitZ())});
      }
    for (const auto& [q, pose] : variants) {
      GoalCandidate candidate;
      candidate.grasp = int(g);
      if (!SolveStandoffs(model, hand_link, pose, q, options, &data, &candidate.standoff_q)) continue;
      if (obstacle) {
        bool clear = true;
        for (int s = 0; s < candidate.standoff_q.rows() && clear; ++s)
          clear = ConfigurationClearance(model, spheres, *obstacle, candidate.standoff_q.row(s).transpose(), false,
                                         &data) >= options.min_clearance;
        if (!clear) continue;
      }
      candidate.start_distance = (candidate.standoff_q.bottomRows(1).transpose() - start).norm();
      found.push_back(std::move(candidate));
    }
  }
  std::sort(found.begin(), found.end(),
            [](const GoalCandidate& a, const GoalCandidate& b) { return a.start_distance < b.start_distance; });
  std::vector<GoalCandidate> kept;
  for (GoalCandidate& c : found) {
    bool diverse = true;
    for (const GoalCandidate& k : kept)
      diverse = diverse && (k.standoff_q.bottomRows(1) - c.standoff_q.bottomRows(1)).norm() >= options.diversity;
    if (diverse) kept.push_back(std::move(c));
  }
  if (int(kept.size()) > options.max_goals) {
    std::vector<size_t> order(kept.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = i;
    for (size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[random.UniformInt(i)]);
    order.resize(size_t(options.max_goals));
    std::sort(order.begin(), order.end());
    std::vector<GoalCandidate> subset;
    for (size_t i : order) subset.push_back(std::move(kept[i]));
    kept = std::move(subset);
  }
  return kept;
}

}  // namespace ngdf
