// CHOMP with Adam for a whole reach-and-grasp (ngdf-facts 7.2, OMG-Planner's optimizer on the
// NGDF branch): T waypoints x dof joints between a held start and an end configuration,
//   smoothness   1/2 |D xi + e|^2 with the (T+1) x T difference matrix over dt (the end row kept),
//   obstacle     OMG's potential of the object's signed distance at the robot's collision spheres,
//                through CHOMP's arc-length functional gradient, the largest `top_k` potentials,
//   goal         a cost of the last waypoint's hand pose (the grasp field's mean distance),
// each step preconditioned by A^-1 (A = D^T D), then Adam or a plain step, then OMG's smooth
// joint-limit projection. Options in, Summary out; cancellable. The model and obstacle are
// constant; one TrajectoryOptimizer per thread.
#pragma once

#include <Eigen/Geometry>
#include <chrono>
#include <functional>
#include <string>
#include <vector>

#include "core/enum_names.h"
#include "core/thread_pool.h"
#include "geometry/sdf_grid.h"
#include "planner/solver_status.h"
#include "robot/robot_model.h"

namespace ngdf {

using Twist = Eigen::Matrix<double, 6, 1>;

// The goal term: a cost of the hand link's pose in the base frame and its gradient with respect
// to a left perturbation base_from_hand' = exp([v; w]) base_from_hand, as [d/dv; d/dw].
class GoalCost {
 public:
  virtual ~GoalCost() = default;
  virtual double Evaluate(const Eigen::Isometry3d& base_from_hand, Twist* gradient) = 0;
};

// The obstacle: a signed distance grid in the object frame and where the object is.
struct Obstacle {
  const SdfGrid* sdf = nullptr;
  Eigen::Isometry3d object_from_base = Eigen::Isometry3d::Identity();
  // Signed distance at a base-frame point and its gradient in the base frame (OMG's central
  // differences, or the trilinear interpolant's own gradient).
  double Distance(const Eigen::Vector3d& base_point, Eigen::Vector3d* gradient, bool central_differences) const;
};

// A collision sphere of the planner's robot body, on one link.
struct BodySphere {
  int link = -1;
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // link frame
  double radius = 0;
  bool finger = false;
};
// The URDF's spheres, and each box covered by spheres of the box's smallest half extent.
std::vector<BodySphere> BodySpheres(const RobotModel& model, const std::vector<int>& finger_links);

enum class UpdateRule {
  kAdam,   // the NGDF planner: Adam on A^-1 g, step 0.03 * 0.999^t
  kPlain,  // CHOMP's step, xi -= step A^-1 g (the No-Adam ablation and the baselines)
};
template <>
struct EnumTable<UpdateRule> {
  static constexpr std::pair<UpdateRule, const char*> kNames[] = {{UpdateRule::kAdam, "adam"},
                                                                  {UpdateRule::kPlain, "plain"}};
};

// A goal for several hand poses at once (the grasp field in one batched pass): costs and left
// twist gradients, one per pose, as GoalCost gives them.
class BatchGoalCost {
 public:
  virtual ~BatchGoalCost() = default;
  virtual void Evaluate(const std::vector<Eigen::Isometry3d>& base_from_hands, std::vector<double>* costs,
                        std::vector<Twist>* gradients) = 0;
};

struct TrajectoryOptions {
  int waypoints = 30;
  double dt = 0.1;
  int iterations = 500;
  UpdateRule update = UpdateRule::kAdam;
  double step_size = 0.03;
  double step_decay = 0.999;  // step_size * step_decay^t
  double beta1 = 0.9, beta2 = 0.999, adam_epsilon = 1e-8;
  double smoothness_weight = 0.01;
  double goal_weight = 1000.0;
  // Obstacle weight max(base * rate^step, min) (OMG's schedule; min dominates until step 462).
  double obstacle_base_weight = 0.001;
  double obstacle_rate = 1.01;
  double obstacle_min_weight = 0.1;
  double epsilon = 0.2;             // potential's reach, m
  double penalize_inside = 5.0;     // negative distances are multiplied by this
  int top_k = 1000;                 // largest potentials kept over the whole trajectory
  double gradient_clip = 10.0;      // on the weighted obstacle gradient, per entry
  bool arc_length = true;           // CHOMP's functional gradient; false: the plain gradient of sum c
  bool central_differences = true;  // OMG's SDF gradient; false: the trilinear gradient
  bool include_fingers = false;     // OMG: consider_finger False
  int finger_free_tail = 0;         // include_fingers: the last waypoints whose fingers still do not count
  double finger_epsilon = 0;        // include_fingers: the fingers' potential reach, m (0 = epsilon)
  double clearance = 0.01;          // a sphere nearer than this counts as a collision
  double limit_padding = 0.2;       // rad, on every revolute joint
  int limit_projection_steps = 10;
  double limit_tolerance = 1e-2;
  double goal_tolerance = 1e-7;  // OMG's goal_thresh: stop when the goal cost falls below
  int fixed_tail = 0;            // last waypoints held at `tail` by A-metric projection (baselines)
  void Check() const;            // throws InputError naming the bad field
};

struct TrajectoryProblem {
  Eigen::VectorXd start;               // dof, held
  Eigen::VectorXd end;                 // dof: the smoothness term's end (the initial IK, or the fixed goal)
  Eigen::MatrixXd initial;             // waypoints x dof; empty: the clamped cubic from start to end
  int hand_link = -1;                  // whose pose the goal sees
  GoalCost* goal = nullptr;            // may be null (a fixed goal)
  const Obstacle* obstacle = nullptr;  // may be null
  Eigen::MatrixXd tail;                // fixed_tail x dof targets of the last waypoints
};

struct CostBreakdown {
  double smoothness = 0, obstacle = 0, goal = 0;  // unweighted
  int collisions = 0;                             // sphere-waypoint pairs nearer than the clearance
  double min_distance = 1.0;                      // nearest sphere surface to the object over the trajectory
};

struct TrajectorySummary {
  SolverStatus status = SolverStatus::kIterationLimit;
  int iterations = 0;
  Eigen::MatrixXd trajectory;  // waypoints x dof
  CostBreakdown initial, final;
  bool within_limits = true;  // every waypoint within the (unpadded) limits +- 5e-3
  double total_seconds = 0, goal_seconds = 0, obstacle_seconds = 0;
  std::string BriefReport() const;
};

// The difference matrix D ((T+1) x T over dt) and A^-1 in closed form.
Eigen::MatrixXd DifferenceMatrix(int waypoints, double dt);
Eigen::MatrixXd SmoothnessInverse(int waypoints, double dt);
// Smoothstep from start to end at s = (t+1)/(T+1): the clamped cubic spline with zero end
// velocities that the original samples at linspace(0, 1, T+2)[1:-1].
Eigen::MatrixXd InterpolateTrajectory(const Eigen::VectorXd& start, const Eigen::VectorXd& end, int waypoints);

class TrajectoryOptimizer {
 public:
  TrajectoryOptimizer(const RobotModel& model, const TrajectoryOptions& options);

  // Stops early when `cancel` is set or the steady clock passes `deadline`.
  TrajectorySummary Optimize(
      const TrajectoryProblem& problem, const CancellationToken* cancel = nullptr,
      std::chrono::steady_clock::time_point deadline = std::chrono::steady_clock::time_point::max());
  // Several problems (the restarts of one plan), each with its own optimiser state, stepped
  // together: every iteration evaluates the goal of each unfinished problem in one call of
  // `goal`. Each problem's own goal gives its initial and final costs. A problem's result agrees
  // with Optimize's to the goal's float rounding.
  static std::vector<TrajectorySummary> OptimizeTogether(
      const RobotModel& model, const TrajectoryOptions& options, const std::vector<TrajectoryProblem>& problems,
      BatchGoalCost& goal, const CancellationToken* cancel = nullptr,
      std::chrono::steady_clock::time_point deadline = std::chrono::steady_clock::time_point::max());

  // The terms and their gradients (waypoints x dof), unweighted, for a trajectory; exposed for
  // the gradient checks. The obstacle gradient is the functional one when options.arc_length.
  double SmoothnessCost(const TrajectoryProblem& problem, const Eigen::MatrixXd& xi, Eigen::MatrixXd* gradient) const;
  double ObstacleCost(const TrajectoryProblem& problem, const Eigen::MatrixXd& xi, Eigen::MatrixXd* gradient,
                      CostBreakdown* breakdown = nullptr);
  double GoalCostOf(const TrajectoryProblem& problem, const Eigen::VectorXd& q, Eigen::VectorXd* gradient);
  // OMG's joint-limit handling: while the violation's norm exceeds the tolerance (at most
  // limit_projection_steps times), move by A^-1 v scaled to cancel the largest violation.
  void ProjectToLimits(Eigen::MatrixXd* xi) const;
  double ObstacleWeight(int step) const;
  const std::vector<BodySphere>& spheres() const { return spheres_; }
  const Eigen::VectorXd& lower() const { return lower_; }
  const Eigen::VectorXd& upper() const { return upper_; }

 private:
  void SphereCenters(const Eigen::VectorXd& q, std::vector<Eigen::Vector3d>* centers);
  CostBreakdown Evaluate(const TrajectoryProblem& problem, const Eigen::MatrixXd& xi);
  Eigen::MatrixXd Step(const TrajectoryProblem& problem, const Eigen::MatrixXd& xi, int step,
                       TrajectorySummary* summary);
  // A step in parts: the weighted smoothness and obstacle gradient; the goal's joint gradient
  // from its twist gradient (data_ holding the last waypoint's kinematics); the update.
  Eigen::MatrixXd PrepareStep(const TrajectoryProblem& problem, const Eigen::MatrixXd& xi, int step,
                              TrajectorySummary* summary);
  Eigen::VectorXd GoalGradientOf(const TrajectoryProblem& problem, const Twist& twist);
  Eigen::MatrixXd FinishStep(const TrajectoryProblem& problem, const Eigen::MatrixXd& xi, Eigen::MatrixXd g,
                             const Eigen::VectorXd& goal, int step);
  TrajectorySummary Begin(const TrajectoryProblem& problem);
  void End(const TrajectoryProblem& problem, std::chrono::steady_clock::time_point clock, TrajectorySummary* summary);

  const RobotModel& model_;
  TrajectoryOptions options_;
  RobotData data_;
  std::vector<BodySphere> spheres_;
  Eigen::MatrixXd difference_, ainv_;
  Eigen::VectorXd lower_, upper_;
  Eigen::MatrixXd adam_m_, adam_v_;
  double last_goal_ = 0;
};

}  // namespace ngdf
