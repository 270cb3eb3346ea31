// Reach-and-grasp planning on the trajectory optimiser (ngdf-facts 7.2, 7.5): the grasp field as
// the goal term in the field's network frame, the original's initial IK (the start hand's
// rotation, 0.28 m behind the cloud mean along its approach axis), and the known-grasp goal set
// of the O1 baseline (IK at five standoffs, the joint-7 flip, collision and diversity filters,
// the goal nearest the start in joint space).
#pragma once

#include <Eigen/Geometry>
#include <vector>

#include "core/random.h"
#include "geometry/gripper.h"
#include "planner/grasp_field.h"
#include "planner/trajectory_optimizer.h"
#include "robot/inverse_kinematics.h"

namespace ngdf {

// The field's mean distance at the hand's grasp pose in the field's network frame; for several
// hand poses at once (BatchGoalCost), one batched pass of the field.
class FieldGoal : public GoalCost, public BatchGoalCost {
 public:
  FieldGoal(GraspFieldEvaluator& evaluator, const Eigen::Isometry3d& network_from_base)
      : evaluator_(evaluator), network_from_base_(network_from_base) {}
  // Adds the level-set stage's clearance term (planner/levelset.h) at the hand's pose: weight
  // per m^2 of penetration of each observed point (network frame) into the open hand's boxes.
  void SetClearance(const std::vector<Eigen::Vector3d>* points, double weight, double margin_m) {
    points_ = points;
    clearance_weight_ = weight;
    clearance_margin_m_ = margin_m;
  }
  double Evaluate(const Eigen::Isometry3d& base_from_hand, Twist* gradient) override;
  void Evaluate(const std::vector<Eigen::Isometry3d>& base_from_hands, std::vector<double>* costs,
                std::vector<Twist>* gradients) override;

 private:
  // The clearance term's cost at a grasp pose in the network frame, its twist gradient added to
  // `network_gradient`; then that gradient as a base-frame left twist.
  double AddClearance(const Eigen::Isometry3d& network_from_grasp, Twist* network_gradient) const;
  Twist InBaseFrame(const Twist& network_gradient) const;

  GraspFieldEvaluator& evaluator_;
  Eigen::Isometry3d network_from_base_;
  const std::vector<Eigen::Vector3d>* points_ = nullptr;
  double clearance_weight_ = 0, clearance_margin_m_ = 0;
};

// The signed clearance of the robot's spheres to the obstacle at one configuration (the
// smallest sphere-surface distance), fingers counted or not.
double ConfigurationClearance(const RobotModel& model, const std::vector<BodySphere>& spheres, const Obstacle& obstacle,
                              const Eigen::VectorXd& q, bool include_fingers, RobotData* data);

// The original's initial IK target: the start hand's rotation, the position `standoff` behind
// the cloud mean along that rotation's z axis.
Eigen::Isometry3d InitialIkTarget(const Eigen::Isometry3d& base_from_start_hand, const Eigen::Vector3d& cloud_mean,
                                  double standoff);

struct GoalSetOptions {
  std::vector<double> standoffs{0.064, 0.048, 0.032, 0.016, 0.0};  // m back along the approach, last = the grasp
  int ik_seeds = 13;           // the start, then random configurations within the limits
  bool flip_joint7 = true;     // also joint 7 +- pi (the hand's half-turn symmetry)
  double min_clearance = 0.0;  // m; goals whose hand or arm spheres come nearer are dropped
  double diversity = 0.5;      // joint-space distance between kept goals
  int max_goals = 100;
  IkOptions ik;
};

struct GoalCandidate {
  int grasp = -1;              // index into the given grasps
  Eigen::MatrixXd standoff_q;  // standoffs x dof, farthest first; the last row is the grasp
  double start_distance = 0;   // joint-space distance from the start to the grasp configuration
};

// IK at every standoff behind a grasp (hand pose in the base frame), the grasp first, each seeded
// from the one nearer the grasp (the first from `grasp_q`): rows (standoffs x dof, farthest first).
// False when one has no solution.
bool SolveStandoffs(const RobotModel& model, int hand_link, const Eigen::Isometry3d& base_from_hand,
                    const Eigen::VectorXd& grasp_q, const GoalSetOptions& options, RobotData* data,
                    Eigen::MatrixXd* rows);

// Goals for known grasps (hand poses in the base frame, URDF hand convention), sorted nearest
// to the start first. `random` draws the IK seeds and the subset kept when over max_goals.
std::vector<GoalCandidate> KnownGraspGoals(const RobotModel& model, int hand_link,
                                           const std::vector<Eigen::Isometry3d>& base_from_hands,
                                           const Eigen::VectorXd& start, const Obstacle* obstacle,
                                           const std::vector<BodySphere>& spheres, const GoalSetOptions& options,
                                           Random& random);

}  // namespace ngdf
