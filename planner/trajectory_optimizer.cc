#include "planner/trajectory_optimizer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <sstream>

#include "core/error.h"
#include "core/progress.h"
#include "models/adam.h"

namespace ngdf {

namespace {

using Clock = std::chrono::steady_clock;
// OMG's potential of a (penalised) distance and its derivative.
double Potential(double d, double epsilon, double* derivative) {
  if (d <= 0) {
    *derivative = -1.0;
    return -d + 0.5 * epsilon;
  }
  if (d <= epsilon) {
    *derivative = (d - epsilon) / epsilon;
    return (d - epsilon) * (d - epsilon) / (2 * epsilon);
  }
  *derivative = 0;
  return 0;
}

}  // namespace

void TrajectoryOptions::Check() const {
  if (waypoints < 2) throw InputError("planner: waypoints must be at least 2");
  if (!(dt > 0)) throw InputError("planner: dt must be positive");
  if (iterations < 0) throw InputError("planner: iterations must be >= 0");
  if (!(step_size > 0) || !(step_decay > 0 && step_decay <= 1))
    throw InputError("planner: step_size must be positive and step_decay in (0, 1]");
  if (!(beta1 >= 0 && beta1 < 1) || !(beta2 >= 0 && beta2 < 1) || !(adam_epsilon > 0))
    throw InputError("planner: Adam needs beta1, beta2 in [0, 1) and a positive epsilon");
  if (!(smoothness_weight >= 0) || !(goal_weight >= 0) || !(obstacle_min_weight >= 0) || !(obstacle_base_weight >= 0))
    throw InputError("planner: weights must be >= 0");
  if (!(epsilon > 0) || !(penalize_inside > 0))
    throw InputError("planner: epsilon and penalize_inside must be positive");
  if (top_k < 1 || !(gradient_clip > 0)) throw InputError("planner: top_k must be >= 1 and gradient_clip positive");
  if (!(limit_padding >= 0) || limit_projection_steps < 0) throw InputError("planner: limit_padding must be >= 0");
  if (fixed_tail < 0 || fixed_tail >= waypoints) throw InputError("planner: fixed_tail must be in [0, waypoints)");
  if (finger_free_tail < 0 || finger_free_tail > waypoints)
    throw InputError("planner: finger_free_tail must be in [0, waypoints]");
  if (!(finger_epsilon >= 0)) throw InputError("planner: finger_epsilon must be >= 0");
}

double Obstacle::Distance(const Eigen::Vector3d& base_point, Eigen::Vector3d* gradient,
                          bool central_differences) const {
  const Eigen::Vector3d p = object_from_base * base_point;
  Eigen::Vector3d g;
  const double d = central_differences ? sdf->ValueAndCentralGradient(p, &g) : sdf->ValueAndGradient(p, &g);
  *gradient = object_from_base.linear().transpose() * g;
  return d;
}

std::vector<BodySphere> BodySpheres(const RobotModel& model, const std::vector<int>& finger_links) {
  auto is_finger = [&](int link) { return std::count(finger_links.begin(), finger_links.end(), link) > 0; };
  std::vector<BodySphere> spheres;
  for (const CollisionSphere& s : model.spheres()) spheres.push_back({s.link, s.center, s.radius, is_finger(s.link)});
  for (const CollisionBox& box : model.boxes()) {
    const double r = box.half_extents.minCoeff();
    Eigen::Vector3i n;
    for (int d = 0; d < 3; ++d) n[d] = std::max(1, int(std::ceil(box.half_extents[d] / r - 1e-9)));
    for (int k = 0; k < n.z(); ++k)
      for (int j = 0; j < n.y(); ++j)
        for (int i = 0; i < n.x(); ++i) {
          Eigen::Vector3d local;
          const Eigen::Vector3i ijk(i, j, k);
          for (int d = 0; d < 3; ++d)
            local[d] =
                n[d] == 1 ? 0.0 : -box.half_extents[d] + r + (2 * (box.half_extents[d] - r)) * ijk[d] / (n[d] - 1);
          spheres.push_back({box.link, box.link_from_box * local, r, is_finger(box.link)});
        }
  }
  return spheres;
}

Eigen::MatrixXd DifferenceMatrix(int waypoints, double dt) {
  Eigen::MatrixXd d = Eigen::MatrixXd::Zero(waypoints + 1, waypoints);
  for (int i = 0; i <= waypoints; ++i) {
    if (i < waypoints) d(i, i) = 1.0 / dt;
    if (i > 0) d(i, i - 1) = -1.0 / dt;
  }
  return d;
}

Eigen::MatrixXd SmoothnessInverse(int waypoints, double dt) {
  Eigen::MatrixXd inverse(waypoints, waypoints);
  for (int i = 1; i <= waypoints; ++i)
    for (int j = 1; j <= waypoints; ++j)
      inverse(i - 1, j - 1) = dt * dt * std::min(i, j) * (waypoints + 1 - std::max(i, j)) / double(waypoints + 1);
  return inverse;
}

Eigen::MatrixXd InterpolateTrajectory(const Eigen::VectorXd& start, const Eigen::VectorXd& end, int waypoints) {
  Eigen::MatrixXd xi(waypoints, start.size());
  for (int t = 0; t < waypoints; ++t) {
    const double s = double(t + 1) / (waypoints + 1);
    xi.row(t) = (start + (3 * s * s - 2 * s * s * s) * (end - start)).transpose();
  }
  return xi;
}

std::string TrajectorySummary::BriefReport() const {
  std::ostringstream out;
  out << "trajectory: " << EnumName(status) << " after " << iterations << " iterations, goal " << initial.goal << " -> "
      << final.goal << ", obstacle " << initial.obstacle << " -> " << final.obstacle << " (" << final.collisions
      << " colliding, nearest " << final.min_distance << " m), smoothness " << final.smoothness << ", " << total_seconds
      << " s (goal " << goal_seconds << " s, obstacle " << obstacle_seconds << " s)";
  return out.str();
}

TrajectoryOptimizer::TrajectoryOptimizer(const RobotModel& model, const TrajectoryOptions& options)
    : model_(model), options_(options), data_(model) {
  options_.Check();
  std::vector<int> fingers;
  for (const RobotJoint& j : model.joints())
    if (j.type == JointType::kPrismatic) fingers.push_back(j.child_link);
  spheres_ = BodySpheres(model, fingers);
  difference_ = DifferenceMatrix(options_.waypoints, options_.dt);
  ainv_ = SmoothnessInverse(options_.waypoints, options_.dt);
  lower_ = model.lower_limits();
  upper_ = model.upper_limits();
  for (int i = 0; i < model.dof(); ++i)
    if (model.joint_of_q(i).type == JointType::kRevolute) {
      lower_[i] += options_.limit_padding;
      upper_[i] -= options_.limit_padding;
    }
}

double TrajectoryOptimizer::ObstacleWeight(int step) const {
  return std::max(options_.obstacle_base_weight * std::pow(options_.obstacle_rate, step), options_.obstacle_min_weight);
}

double TrajectoryOptimizer::SmoothnessCost(const TrajectoryProblem& problem, const Eigen::MatrixXd& xi,
                                           Eigen::MatrixXd* gradient) const {
  const int t = options_.waypoints;
  Eigen::MatrixXd residual = difference_ * xi;
  residual.row(0) -= problem.start.transpose() / options_.dt;
  residual.row(t) += problem.end.transpose() / options_.dt;
  if (gradient) *gradient = difference_.transpose() * residual;
  return 0.5 * residual.squaredNorm();
}

void TrajectoryOptimizer::SphereCenters(const Eigen::VectorXd& q, std::vector<Eigen::Vector3d>* centers) {
  ForwardKinematics(model_, q, &data_);
  centers->resize(spheres_.size());
  for (size_t s = 0; s < spheres_.size(); ++s)
    (*centers)[s] = data_.base_from_link[size_t(spheres_[s].link)] * spheres_[s].center;
}

double TrajectoryOptimizer::ObstacleCost(const TrajectoryProblem& problem, const Eigen::MatrixXd& xi,
                                         Eigen::MatrixXd* gradient, CostBreakdown* breakdown) {
  const int waypoints = options_.waypoints;
  if (gradient) gradient->setZero(xi.rows(), xi.cols());
  if (breakdown) {
    breakdown->collisions = 0;
    breakdown->min_distance = 1.0;
  }
  if (problem.obstacle == nullptr) return 0;
  // Sphere centres along [start, xi, end] for the workspace velocity and acceleration.
  std::vector<std::vector<Eigen::Vector3d>> centers(size_t(waypoints) + 2);
  SphereCenters(problem.start, &centers[0]);
  for (int t = 0; t < waypoints; ++t) SphereCenters(xi.row(t).transpose(), &centers[size_t(t) + 1]);
  SphereCenters(problem.end, &centers[size_t(waypoints) + 1]);
  struct Term {
    double cost;
    int t, s;
    Eigen::Vector3d force;
  };
  std::vector<Term> terms;
  for (int t = 0; t < waypoints; ++t)
    for (size_t s = 0; s < spheres_.size(); ++s) {
      if (spheres_[s].finger && (!options_.include_fingers || t >= waypoints - options_.finger_free_tail)) continue;
      const Eigen::Vector3d& x = centers[size_t(t) + 1][s];
      Eigen::Vector3d grad;
      double d = problem.obstacle->Distance(x, &grad, options_.central_differences) - spheres_[s].radius;
      if (breakdown) {
        breakdown->min_distance = std::min(breakdown->min_distance, d);
        if (d < options_.clearance) ++breakdown->collisions;
      }
      if (d < 0) {
        d *= options_.penalize_inside;
        grad *= options_.penalize_inside;
      }
      double derivative;
      const double reach =
          spheres_[s].finger && options_.finger_epsilon > 0 ? options_.finger_epsilon : options_.epsilon;
      const double c = Potential(d, reach, &derivative);
      if (c > 0) terms.push_back({c, t, int(s), derivative * grad});
    }
  if (int(terms.size()) > options_.top_k) {
    std::nth_element(terms.begin(), terms.begin() + options_.top_k, terms.end(),
                     [](const Term& a, const Term& b) { return a.cost > b.cost; });
    terms.resize(size_t(options_.top_k));
  }
  double total = 0;
  for (const Term& term : terms) total += term.cost;
  if (gradient == nullptr) return total;
  const int free_rows = waypoints - options_.fixed_tail;
  for (int t = 0; t < free_rows; ++t) {
    bool any = false;
    for (const Term& term : terms) any = any || term.t == t;
    if (!any) continue;
    ForwardKinematics(model_, xi.row(t).transpose(), &data_);
    Eigen::VectorXd row = Eigen::VectorXd::Zero(model_.dof());
    for (const Term& term : terms) {
      if (term.t != t) continue;
      const Eigen::Vector3d& x = centers[size_t(t) + 1][size_t(term.s)];
      Eigen::Vector3d force = term.force;
      if (options_.arc_length) {
        const Eigen::Vector3d& before = centers[size_t(t)][size_t(term.s)];
        const Eigen::Vector3d& after = centers[size_t(t) + 2][size_t(term.s)];
        const Eigen::Vector3d velocity = (after - before) / (2 * options_.dt);
        const Eigen::Vector3d acceleration = (after - 2 * x + before) / (options_.dt * options_.dt);
        const double speed = velocity.norm();
        if (speed < 1e-9) continue;
        const Eigen::Vector3d unit = velocity / speed;
        const Eigen::Matrix3d across = Eigen::Matrix3d::Identity() - unit * unit.transpose();
        const Eigen::Vector3d curvature = across * acceleration / (speed * speed);
        force = speed * across * term.force - term.cost * curvature;
      }
      AddPointForce(model_, data_, spheres_[size_t(term.s)].link, x, force, row);
    }
    gradient->row(t) = row.transpose();
  }
  return total;
}

double TrajectoryOptimizer::GoalCostOf(const TrajectoryProblem& problem, const Eigen::VectorXd& q,
                                       Eigen::VectorXd* gradient) {
  if (gradient) gradient->setZero(model_.dof());
  if (problem.goal == nullptr) return 0;
  ForwardKinematics(model_, q, &data_);
  Twist twist;
  const double cost = problem.goal->Evaluate(data_.base_from_link[size_t(problem.hand_link)], &twist);
  if (gradient) *gradient = GoalGradientOf(problem, twist);
  return cost;
}

void TrajectoryOptimizer::ProjectToLimits(Eigen::MatrixXd* xi) const {
  auto violation = [&](const Eigen::MatrixXd& curve) {
    Eigen::MatrixXd v = Eigen::MatrixXd::Zero(curve.rows(), curve.cols());
    for (int t = 0; t < curve.rows(); ++t)
      for (int i = 0; i < curve.cols(); ++i) {
        if (curve(t, i) < lower_[i]) v(t, i) = lower_[i] - curve(t, i);
        if (curve(t, i) > upper_[i]) v(t, i) = upper_[i] - curve(t, i);
      }
    return v;
  };
  Eigen::MatrixXd v = violation(*xi);
  for (int step = 0; step < options_.limit_projection_steps && v.norm() > options_.limit_tolerance; ++step) {
    const Eigen::MatrixXd moved = ainv_ * v;
    Eigen::Index row, col;
    v.cwiseAbs().maxCoeff(&row, &col);
    const double denominator = std::abs(moved(row, col));
    const double scale = denominator > 0 ? std::abs(v(row, col)) / denominator : 0.0;
    *xi += scale * moved;
    v = violation(*xi);
  }
}

CostBreakdown TrajectoryOptimizer::Evaluate(const TrajectoryProblem& problem, const Eigen::MatrixXd& xi) {
  CostBreakdown b;
  b.smoothness = SmoothnessCost(problem, xi, nullptr);
  b.obstacle = ObstacleCost(problem, xi, nullptr, &b);
  b.goal = GoalCostOf(problem, xi.row(xi.rows() - 1).transpose(), nullptr);
  return b;
}

Eigen::MatrixXd TrajectoryOptimizer::PrepareStep(const TrajectoryProblem& problem, const Eigen::MatrixXd& xi, int step,
                                                 TrajectorySummary* summary) {
  Eigen::MatrixXd smooth, obstacle;
  SmoothnessCost(problem, xi, &smooth);
  const auto clock = Clock::now();
  ObstacleCost(problem, xi, &obstacle);
  summary->obstacle_seconds += SecondsSince(clock);
  obstacle = (ObstacleWeight(step + 1) * obstacle).cwiseMax(-options_.gradient_clip).cwiseMin(options_.gradient_clip);
  return options_.smoothness_weight * smooth + obstacle;
}

Eigen::VectorXd TrajectoryOptimizer::GoalGradientOf(const TrajectoryProblem& problem, const Twist& twist) {
  Eigen::VectorXd gradient = Eigen::VectorXd::Zero(model_.dof());
  const Eigen::Isometry3d& base_from_hand = data_.base_from_link[size_t(problem.hand_link)];
  // A left twist [v; w] moves the hand origin p at v + w x p and turns it at w.
  const Eigen::Vector3d p = base_from_hand.translation();
  const Eigen::Vector3d gv = twist.head<3>(), gw = twist.tail<3>();
  AddPointForce(model_, data_, problem.hand_link, p, gv, gradient);
  AddLinkTorque(model_, data_, problem.hand_link, gw + gv.cross(p), gradient);
  return gradient;
}

Eigen::MatrixXd TrajectoryOptimizer::FinishStep(const TrajectoryProblem& problem, const Eigen::MatrixXd& xi,
                                                Eigen::MatrixXd g, const Eigen::VectorXd& goal, int step) {
  const int waypoints = options_.waypoints;
  g.row(waypoints - 1) += options_.goal_weight * goal.transpose();
  const Eigen::MatrixXd preconditioned = ainv_ * g;
  const double rate = options_.step_size * std::pow(options_.step_decay, step);
  Eigen::MatrixXd update;
  if (options_.update == UpdateRule::kAdam) {
    // The step from zero: Adam's move, before the chain mask and the tail projection below.
    update = Eigen::MatrixXd::Zero(preconditioned.rows(), preconditioned.cols());
    const AdamOptions adam{rate, options_.beta1, options_.beta2, options_.adam_epsilon};
    AdamUpdate(adam, step + 1, 1.0, preconditioned.data(), adam_m_.data(), adam_v_.data(), update.data(),
               update.size());
  } else {
    update = -rate * preconditioned;
  }
  // Only the hand's chain moves; the fingers keep their start values.
  const std::vector<int>& chain = model_.chain(problem.hand_link);
  for (int i = 0; i < model_.dof(); ++i)
    if (std::find(chain.begin(), chain.end(), i) == chain.end()) update.col(i).setZero();
  if (options_.fixed_tail > 0) {
    // OMG's goal-set projection in the A metric: the tail rows land on their targets.
    const int k = options_.fixed_tail;
    const Eigen::MatrixXd m = ainv_.rightCols(k) * ainv_.bottomRightCorner(k, k).inverse();
    const Eigen::MatrixXd offset = xi.bottomRows(k) - problem.tail;
    update -= m * (update.bottomRows(k) + offset);
  }
  Eigen::MatrixXd next = xi + update;
  ProjectToLimits(&next);
  return next;
}

Eigen::MatrixXd TrajectoryOptimizer::Step(const TrajectoryProblem& problem, const Eigen::MatrixXd& xi, int step,
                                          TrajectorySummary* summary) {
  const Eigen::MatrixXd g = PrepareStep(problem, xi, step, summary);
  const auto clock = Clock::now();
  Eigen::VectorXd goal;
  last_goal_ = GoalCostOf(problem, xi.row(options_.waypoints - 1).transpose(), &goal);
  summary->goal_seconds += SecondsSince(clock);
  return FinishStep(problem, xi, g, goal, step);
}

TrajectorySummary TrajectoryOptimizer::Begin(const TrajectoryProblem& problem) {
  const int waypoints = options_.waypoints, dof = model_.dof();
  if (problem.start.size() != dof || problem.end.size() != dof)
    throw InputError("planner: start and end need " + std::to_string(dof) + " joint values");
  if (problem.hand_link < 0 || problem.hand_link >= model_.num_links()) throw InputError("planner: no hand link given");
  if (options_.fixed_tail > 0 && (problem.tail.rows() != options_.fixed_tail || problem.tail.cols() != dof))
    throw InputError("planner: fixed_tail needs a tail of that many waypoints");
  TrajectorySummary summary;
  summary.trajectory =
      problem.initial.size() ? problem.initial : InterpolateTrajectory(problem.start, problem.end, waypoints);
  if (summary.trajectory.rows() != waypoints || summary.trajectory.cols() != dof)
    throw InputError("planner: the initial trajectory must be waypoints x dof");
  adam_m_.setZero(waypoints, dof);
  adam_v_.setZero(waypoints, dof);
  summary.initial = Evaluate(problem, summary.trajectory);
  return summary;
}

void TrajectoryOptimizer::End(const TrajectoryProblem& problem, Clock::time_point clock, TrajectorySummary* summary) {
  summary->final = Evaluate(problem, summary->trajectory);
  const Eigen::VectorXd lo = model_.lower_limits().array() - 5e-3, hi = model_.upper_limits().array() + 5e-3;
  for (int t = 0; t < options_.waypoints; ++t)
    for (int i = 0; i < model_.dof(); ++i)
      if (summary->trajectory(t, i) < lo[i] || summary->trajectory(t, i) > hi[i]) summary->within_limits = false;
  summary->total_seconds = SecondsSince(clock);
}

namespace {

// Why a run stops before its next step (kIterationLimit: it does not).
SolverStatus Interrupted(const CancellationToken* cancel, Clock::time_point deadline) {
  if (cancel && cancel->IsCancelled()) return SolverStatus::kCancelled;
  if (deadline != Clock::time_point::max() && Clock::now() >= deadline) return SolverStatus::kTimeLimit;
  return SolverStatus::kIterationLimit;
}

}  // namespace

TrajectorySummary TrajectoryOptimizer::Optimize(const TrajectoryProblem& problem, const CancellationToken* cancel,
                                                Clock::time_point deadline) {
  const auto clock = Clock::now();
  TrajectorySummary summary = Begin(problem);
  for (int step = 0; step < options_.iterations; ++step) {
    if (const SolverStatus stop = Interrupted(cancel, deadline); stop != SolverStatus::kIterationLimit) {
      summary.status = stop;
      break;
    }
    summary.trajectory = Step(problem, summary.trajectory, step, &summary);
    summary.iterations = step + 1;
    // OMG's termination: the goal cost of the trajectory the step started from.
    if (problem.goal && last_goal_ < options_.goal_tolerance) {
      summary.status = SolverStatus::kConverged;
      break;
    }
  }
  End(problem, clock, &summary);
  return summary;
}

std::vector<TrajectorySummary> TrajectoryOptimizer::OptimizeTogether(
    const RobotModel& model, const TrajectoryOptions& options, const std::vector<TrajectoryProblem>& problems,
    BatchGoalCost& goal, const CancellationToken* cancel, Clock::time_point deadline) {
  const auto clock = Clock::now();
  const size_t k = problems.size();
  std::vector<std::unique_ptr<TrajectoryOptimizer>> optimizers;
  std::vector<TrajectorySummary> summaries;
  for (size_t i = 0; i < k; ++i) {
    if (problems[i].goal == nullptr) throw InputError("planner: OptimizeTogether needs each problem's goal");
    optimizers.push_back(std::make_unique<TrajectoryOptimizer>(model, options));
    summaries.push_back(optimizers.back()->Begin(problems[i]));
  }
  std::vector<size_t> active(k);
  for (size_t i = 0; i < k; ++i) active[i] = i;
  std::vector<Eigen::MatrixXd> gradients(k);
  std::vector<Eigen::Isometry3d> hands;
  std::vector<double> costs;
  std::vector<Twist> twists;
  for (int step = 0; step < options.iterations && !active.empty(); ++step) {
    if (const SolverStatus stop = Interrupted(cancel, deadline); stop != SolverStatus::kIterationLimit) {
      for (size_t i : active) summaries[i].status = stop;
      break;
    }
    hands.clear();
    for (size_t i : active) {
      TrajectoryOptimizer& o = *optimizers[i];
      gradients[i] = o.PrepareStep(problems[i], summaries[i].trajectory, step, &summaries[i]);
      ForwardKinematics(model, summaries[i].trajectory.row(options.waypoints - 1).transpose(), &o.data_);
      hands.push_back(o.data_.base_from_link[size_t(problems[i].hand_link)]);
    }
    const auto goal_clock = Clock::now();
    goal.Evaluate(hands, &costs, &twists);
    const double goal_seconds = SecondsSince(goal_clock) / double(active.size());
    std::vector<size_t> still;
    for (size_t j = 0; j < active.size(); ++j) {
      const size_t i = active[j];
      TrajectoryOptimizer& o = *optimizers[i];
      summaries[i].goal_seconds += goal_seconds;
      o.last_goal_ = costs[j];
      const Eigen::VectorXd joint_goal = o.GoalGradientOf(problems[i], twists[j]);
      summaries[i].trajectory = o.FinishStep(problems[i], summaries[i].trajectory, gradients[i], joint_goal, step);
      summaries[i].iterations = step + 1;
      if (o.last_goal_ < options.goal_tolerance) {
        summaries[i].status = SolverStatus::kConverged;
      } else {
        still.push_back(i);
      }
    }
    active = std::move(still);
  }
  for (size_t i = 0; i < k; ++i) optimizers[i]->End(problems[i], clock, &summaries[i]);
  return summaries;
}

}  // namespace ngdf
