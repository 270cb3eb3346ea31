// Reach-and-grasp planners behind one interface (OMPL's shape): a problem (the robot's start,
// the observed cloud, the scene's signed distance, the object's pose where it is known, known
// grasps where a planner uses them) and a termination condition in, a PlanSummary out. Every
// planner judges its own result by the same thresholds, so a plan whose arm enters the obstacle,
// that leaves the joint limits, or whose final field distance says it did not reach a grasp is
// returned with a failure status, never as a success.
//
//   FieldGraspPlanner  the grasp field as the goal (NGDF; its ablations no_adam, no_initial_ik by
//                      configuration; ngdf_known_axes is the same planner on a field in the
//                      object's axes, told the object's pose)
//   KnownGraspPlanner  known grasps, IK at five standoffs, the goal nearest the start, fixed (O1)
//
// The field and robot model are constant and shared; a planner holds per-thread evaluation data,
// so each thread plans with its own planner (as GraspFieldEvaluator).
#pragma once

#include <Eigen/Geometry>
#include <chrono>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/enum_names.h"
#include "core/thread_pool.h"
#include "io/clouds_file.h"
#include "planner/grasp_field.h"
#include "planner/trajectory_optimizer.h"
#include "robot/robot_model.h"

namespace ngdf {

// The planner's own settings (the plan stage's keys under stages.plan, ngdf plan --capture's
// --set stages.plan.KEY=VALUE and Python's ngdf.plan options use these names).
struct GraspPlannerOptions {
  int64_t iterations = 500;
  double step_size = 0.03;
  double step_decay = 0.999;
  double smoothness_weight = 0.01;
  double goal_weight = 1000.0;
  double obstacle_weight = 0.1;
  double ik_standoff_m = 0.28;
  double clearance_weight = 0.0;
  double clearance_margin_m = 0.003;
  bool standoff_approach = false;
  int64_t standoff_iterations = 100;
  bool finger_collisions = false;
  int64_t finger_free_waypoints = 0;
  double finger_epsilon_m = 0.0;
  int64_t restarts = 1;
  double restart_angle_deg = 45.0;
  bool batch_restarts = false;
  // The planner's own acceptance of its result.
  double max_field_distance_m = 0.05;
  double max_penetration_m = 0.01;
  int64_t check_substeps = 4;
  double time_budget_s = 0.0;
  FieldArithmetic field_arithmetic = FieldArithmetic::kDense;

  template <class V>
  void Visit(V& v) {
    v("iterations", iterations, "optimiser iterations per plan");
    v("step_size", step_size, "optimiser step at the first iteration");
    v("step_decay", step_decay, "the step is step_size * step_decay^iteration (the original: 0.999)");
    v("smoothness_weight", smoothness_weight, "weight of the smoothness term");
    v("goal_weight", goal_weight, "weight of the field's mean distance at the last waypoint");
    v("obstacle_weight", obstacle_weight, "least weight of the obstacle term (OMG's min_obstacle_weight)");
    v("ik_standoff_m", ik_standoff_m, "initial IK: the hand this far behind the cloud mean along its approach");
    v("clearance_weight", clearance_weight,
      "the level-set stage's clearance term in the goal (1/m^2 per cloud point inside the open hand's boxes at the "
      "last waypoint; 0 = the field alone, the original's planner)");
    v("clearance_margin_m", clearance_margin_m, "growth of the hand's boxes in the clearance term (m)");
    v("standoff_approach", standoff_approach,
      "field planners end with O1's approach: after the plan, IK at five standoffs behind its final grasp and "
      "standoff_iterations more steps with them held (the original's NGDF planner: false)");
    v("standoff_iterations", standoff_iterations, "optimiser steps of the standoff approach");
    v("finger_collisions", finger_collisions,
      "the fingers' spheres count in the obstacle cost (the original: false, consider_finger)");
    v("finger_free_waypoints", finger_free_waypoints,
      "with finger_collisions: the fingers of this many last waypoints stay out of the obstacle cost (the final "
      "approach, where they must reach around the object; 0 = every waypoint counts)");
    v("finger_epsilon_m", finger_epsilon_m,
      "with finger_collisions: the reach of the fingers' obstacle potential (m; 0 = the arm's, OMG's epsilon 0.2), so "
      "that they keep off the object without holding the hand away from it");
    v("restarts", restarts,
      "plans per trial for the field planners (ngdf, ngdf_known_axes, no_adam): the first from the original's "
      "initial IK target, each other from that target turned by restart_angle_deg about a seeded random axis "
      "through the cloud mean; the plan kept is the collision-free one whose final grasp has the lowest goal cost "
      "(the field's distance), before the standoff approach (1 = the original's single plan)");
    v("restart_angle_deg", restart_angle_deg, "the turn of the initial IK target for restarts after the first (deg)");
    v("batch_restarts", batch_restarts,
      "the restarts optimised together, their field goals in one batched pass per iteration (each member's weights "
      "read once for every restart), instead of one after another; the same plans to the field's float rounding");
    v("max_field_distance_m", max_field_distance_m,
      "a field plan whose final hand pose lies farther than this from a grasp by the field's own mean distance is "
      "returned as not_converged, never as a success (m)");
    v("max_penetration_m", max_penetration_m,
      "a plan whose arm or hand spheres (and fingers where finger_collisions counts them) enter the obstacle's "
      "signed distance deeper than this anywhere along the motion is returned as in_collision (m)");
    v("check_substeps", check_substeps,
      "the collision check's configurations per segment between waypoints (1 = the waypoints alone)");
    v("time_budget_s", time_budget_s,
      "wall-clock budget of one plan, restarts and standoff approach included (s; 0 = none); a plan cut short "
      "that fails the checks is returned as time_limit");
    v("field_arithmetic", field_arithmetic,
      "the field's products in the plan: dense (every unit, the results published before 2026-12-25), sparse (only "
      "the units a ReLU left open, float32: the same sums in another order, about half the weights read) or "
      "sparse_bf16 (the same with the weights rounded to bfloat16: half the bytes again, distances to about 1e-3 of "
      "their size)");
  }
  // "" when valid, else a message naming `prefix` + the bad key.
  std::string Check(const std::string& prefix) const;
};

enum class GraspPlanStatus : int8_t {
  kSuccess = 0,       // every check passed
  kNoIk = 1,          // no configuration reaches a goal (O1: no known grasp has IK at its standoffs)
  kNotConverged = 2,  // the final hand pose is farther from a grasp than max_field_distance_m
  kInCollision = 3,   // the motion enters the obstacle deeper than max_penetration_m
  kJointLimits = 4,   // a waypoint outside the joint limits
  kTimeLimit = 5,     // stopped by the time budget before passing the checks
  kCancelled = 6,
};
template <>
struct EnumTable<GraspPlanStatus> {
  static constexpr std::pair<GraspPlanStatus, const char*> kNames[] = {
      {GraspPlanStatus::kSuccess, "success"},
      {GraspPlanStatus::kNoIk, "no_ik"},
      {GraspPlanStatus::kNotConverged, "not_converged"},
      {GraspPlanStatus::kInCollision, "in_collision"},
      {GraspPlanStatus::kJointLimits, "joint_limits"},
      {GraspPlanStatus::kTimeLimit, "time_limit"},
      {GraspPlanStatus::kCancelled, "cancelled"}};
};

// What a field makes of the problem's cloud: its network frame in the robot's base frame, the
// latent its encoder gives the cloud, and the cloud's points in the network frame.
struct FieldView {
  Eigen::Isometry3d network_from_base = Eigen::Isometry3d::Identity();
  std::vector<float> latent;
  std::vector<Eigen::Vector3d> points;
};
// A field in the object's axes (frame object, or cloud_axes object) reads them from
// `base_from_object`, which must then be given; every other field fixes its frame from the cloud.
bool FieldNeedsObjectPose(const GraspField& field);
// The field a planner plans with (the mean of several files: an ensemble); `what` names the
// option or flag that gave the paths, in messages.
std::unique_ptr<GraspField> LoadPlanningField(const std::vector<std::filesystem::path>& paths, const std::string& what);
FieldView ObserveForPlanning(const GraspField& field, const CloudSample& cloud,
                             const std::optional<Eigen::Isometry3d>& base_from_object);

// An observation from points given in the robot's base frame: their mean, the points about it
// (float, as rendered clouds store them), and `base_from_object` as the cloud's object pose
// (where a mesh or SDF of the object lives; the identity when nothing else is known).
CloudSample ObservedCloud(const std::vector<Eigen::Vector3d>& base_points,
                          const Eigen::Isometry3d& base_from_object = Eigen::Isometry3d::Identity());

struct GraspPlanningProblem {
  Eigen::VectorXd start;                              // 9: 7 arm joints, 2 fingers
  const CloudSample* cloud = nullptr;                 // the observation; its world is the robot's base frame
  std::optional<Eigen::Isometry3d> base_from_object;  // where the object's pose is known (see FieldView)
  const FieldView* view = nullptr;                    // the field's view when the caller observed it already
  const Obstacle* obstacle = nullptr;                 // the scene's signed distance; null: no obstacle cost or check
  std::vector<Eigen::Isometry3d> known_grasps;        // base_from_hand (URDF hand), for KnownGraspPlanner
  // The random streams: restart k's turn from MixSeed(seed ^ tag, sequence * 1024 + k), O1's IK
  // seeds from MixSeed(seed, sequence), so one trial's plans never depend on another's.
  uint64_t seed = 0;
  int64_t sequence = 0;
};

// When to stop: cancellation, and a wall-clock deadline over the whole plan.
struct Termination {
  const CancellationToken* cancel = nullptr;
  std::chrono::steady_clock::time_point deadline = std::chrono::steady_clock::time_point::max();
  static Termination WithBudget(double seconds, const CancellationToken* cancel);  // seconds <= 0: none
};

struct PlanTimings {
  double observe_s = 0;   // embedding the cloud (0 when the problem brought its view)
  double ik_s = 0;        // initial IK or the known grasps' goal set
  double optimize_s = 0;  // the trajectory optimisation, every restart
  double approach_s = 0;  // the standoff approach
  double check_s = 0;     // the dense collision check and the final field distance
  double total_s = 0;
};

struct PlanSummary {
  GraspPlanStatus status = GraspPlanStatus::kNoIk;
  std::string planner;
  std::string message;                                               // why the status is not success
  Eigen::MatrixXd trajectory;                                        // waypoints x dof; empty when nothing was planned
  Eigen::Isometry3d base_from_hand = Eigen::Isometry3d::Identity();  // the final grasp (URDF hand)
  bool ik_ok = false;          // the initial IK (field planners) or a goal's IK (O1) solved
  double field_distance = -1;  // the planner's field at the final hand pose (m; -1 for O1)
  double min_clearance = 1;    // the densely checked spheres' nearest signed distance (m; < 0 inside)
  // Candidates for telling holds from failures, measured, not yet used by the status:
  double member_spread = -1;    // field planners with an ensemble: max - min of the members' distances (m)
  int64_t closing_points = -1;  // observed points between the open pads at the final grasp
  bool within_limits = true;
  int iterations = 0;                                           // optimiser steps, every restart and the approach
  int restarts = 0;                                             // plans optimised
  SolverStatus optimizer_stop = SolverStatus::kIterationLimit;  // why the kept plan's optimisation stopped
  CostBreakdown costs;                                          // the final trajectory's
  PlanTimings timings;
  bool ok() const { return status == GraspPlanStatus::kSuccess; }
  std::string BriefReport() const;
};

class GraspPlanner {
 public:
  virtual ~GraspPlanner() = default;
  virtual std::string name() const = 0;
  virtual PlanSummary Plan(const GraspPlanningProblem& problem, const Termination& termination) = 0;
};

// How many of the cloud's points (base frame) lie between the open hand's pads (the region the
// fingers close over) at hand pose `base_from_hand` (URDF hand).
int64_t PointsBetweenPads(const CloudSample& cloud, const Eigen::Isometry3d& base_from_hand);

// The robot every planner plans for: the Panda, its hand link and its collision spheres.
struct PlanningRobot {
  PlanningRobot();
  const RobotModel& model;
  int hand = -1;
  std::vector<BodySphere> spheres;
};
const PlanningRobot& Panda();

// The signed clearance of the spheres that count (every arm and hand sphere; the fingers with
// finger_collisions, outside the last finger_free_waypoints) along the motion from `start`
// through every waypoint, with `substeps` configurations per segment (linear in joint space).
double MotionClearance(const Obstacle& obstacle, const Eigen::VectorXd& start, const Eigen::MatrixXd& trajectory,
                       const GraspPlannerOptions& options, RobotData* data);

// The robot along a motion, the start first, in the base frame: the hand in the grasp convention
// (base_from_hand * HandFromGrasp, what the execution check and the shake test take) and the
// arm's spheres other than the hand's and the fingers' (centre, radius).
struct SweptRobot {
  std::vector<Eigen::Isometry3d> base_from_grasp;
  std::vector<std::vector<Eigen::Vector4d>> arm_spheres;
};
SweptRobot SweepMotion(const Eigen::VectorXd& start, const Eigen::MatrixXd& trajectory, RobotData* data);
// Every sphere (arm, hand and fingers) at the given rows of a trajectory, base frame (pictures).
std::vector<std::vector<Eigen::Vector4d>> RobotSpheresAt(const Eigen::MatrixXd& trajectory,
                                                         const std::vector<int>& rows, RobotData* data);

struct FieldPlannerConfig {
  std::string name = "ngdf";
  UpdateRule update = UpdateRule::kAdam;  // kPlain: the no_adam ablation
  bool initial_ik = true;                 // false: from the start held still (no_initial_ik)
};

class FieldGraspPlanner : public GraspPlanner {
 public:
  FieldGraspPlanner(const GraspField& field, const GraspPlannerOptions& options, FieldPlannerConfig config = {});
  std::string name() const override { return config_.name; }
  PlanSummary Plan(const GraspPlanningProblem& problem, const Termination& termination) override;

 private:
  const GraspField& field_;
  GraspPlannerOptions options_;
  FieldPlannerConfig config_;
  GraspFieldEvaluator evaluator_;
  RobotData data_;
};

class KnownGraspPlanner : public GraspPlanner {
 public:
  explicit KnownGraspPlanner(const GraspPlannerOptions& options);
  std::string name() const override { return "o1"; }
  PlanSummary Plan(const GraspPlanningProblem& problem, const Termination& termination) override;

 private:
  GraspPlannerOptions options_;
  RobotData data_;
};

// The planners by name: ngdf, ngdf_known_axes (give it a field in the object's axes), no_adam,
// no_initial_ik (all on `field`), o1 (field may be null). Throws InputError on another name.
std::unique_ptr<GraspPlanner> MakeGraspPlanner(const std::string& name, const GraspField* field,
                                               const GraspPlannerOptions& options);
std::vector<std::string> GraspPlannerNames();

}  // namespace ngdf
