// Stage "plan" (and `ngdf plan RECIPE`): the paper's Table II. For each object and each of N
// seeded orientations (uniform on SO(3)) with the object at object_position in the robot's base
// frame, render its 4-view cloud there, build the SDF of its mesh at that true pose, and plan a
// Franka Panda reach-and-grasp from the start configuration with each variant:
//   ngdf             the field sees only the cloud (its frame and latent come from the cloud)
//   ngdf_known_axes  a field trained in the object's axes, told the object's axes (an oracle of
//                    pose; needs oracle_models)
//   o1               known positives of the filter stage, IK at five standoffs, the goal nearest
//                    the start, fixed (the original's O1 baseline)
//   no_adam          ngdf with CHOMP's plain step (Table S1)
//   no_initial_ik    ngdf from a trajectory that starts and ends at the start (Table S1)
// then run the execution check in Bullet. Writes plan/plan.h5 (every trial), table.md and
// table.csv (reproducible to the byte), timing.md and timing.csv (planning times, which are not),
// and reach_<object>_<trial>_<variant>.png for the first `pictures` trials.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/clouds_file.h"
#include "core/enum_names.h"
#include "core/mesh.h"
#include "physics/shake_test.h"
#include "pipeline/stage.h"
#include "planner/sdf_grid.h"

namespace ngdf {

enum class PlanVariant { kNgdf, kNgdfKnownAxes, kO1, kNoAdam, kNoInitialIk };
template <>
struct EnumTable<PlanVariant> {
  static constexpr std::pair<PlanVariant, const char*> kNames[] = {{PlanVariant::kNgdf, "ngdf"},
                                                                   {PlanVariant::kNgdfKnownAxes, "ngdf_known_axes"},
                                                                   {PlanVariant::kO1, "o1"},
                                                                   {PlanVariant::kNoAdam, "no_adam"},
                                                                   {PlanVariant::kNoInitialIk, "no_initial_ik"}};
};

// Why a trial failed (or that it did not).
enum class TrialOutcome : int8_t { kSuccess = 0, kIk = 1, kCollision = 2, kClosing = 3, kLift = 4 };
template <>
struct EnumTable<TrialOutcome> {
  static constexpr std::pair<TrialOutcome, const char*> kNames[] = {{TrialOutcome::kSuccess, "success"},
                                                                    {TrialOutcome::kIk, "ik"},
                                                                    {TrialOutcome::kCollision, "collision"},
                                                                    {TrialOutcome::kClosing, "closing"},
                                                                    {TrialOutcome::kLift, "lift"}};
};

// Each trial holds a rendered cloud and its plans in memory (about 0.1 MB): a million trials of
// one object are about 100 GB, more than a workstation holds.
inline constexpr int64_t kMaxPlanTrials = 100'000;

struct PlanStageOptions {
  PathOption model;                       // "" = this workdir's exported members
  std::vector<PathOption> oracle_models;  // fields in the object's axes, for ngdf_known_axes
  std::vector<std::string> objects;       // empty = the model's training objects
  int64_t trials = 30;                    // orientations per object (at most kMaxPlanTrials)
  int64_t seed = 0;
  std::vector<std::string> variants{"ngdf", "o1", "no_adam", "no_initial_ik"};
  std::vector<double> object_position{0.5, 0.0, 0.5};
  std::vector<double> start{0, -1.285, 0, -2.356, 0, 1.571, 0.785, 0.04, 0.04};
  int64_t iterations = 500;
  double step_size = 0.03;
  double step_decay = 0.999;
  double smoothness_weight = 0.01;
  double goal_weight = 1000.0;
  double obstacle_weight = 0.1;
  double ik_standoff_m = 0.28;
  double clearance_weight = 0.0;
  bool finger_collisions = false;
  int64_t finger_free_waypoints = 0;
  double finger_epsilon_m = 0.0;
  bool standoff_approach = false;
  int64_t standoff_iterations = 100;
  double clearance_margin_m = 0.003;
  int64_t steps_per_waypoint = 130;
  int64_t solver_iterations = 50;
  bool coupled_fingers = false;
  int64_t restarts = 1;  // plans per trial for the field planners; the lowest final goal cost is kept
  double restart_angle_deg = 45.0;
  int64_t pictures = 2;  // trials per object drawn, every variant

  template <class V>
  void Visit(V& v) {
    v("model", model, "exported field to plan with; empty = this workdir's export (every member)");
    v("oracle_models", oracle_models,
      "exported fields trained in the object's axes (cloud_axes: object), averaged, for ngdf_known_axes");
    v("objects", objects, "object ids to plan for; empty = the model's training objects");
    v("trials", trials, "orientations per object (uniform on SO(3), seeded)");
    v("seed", seed, "seed of the orientations (mixed with the recipe seed)");
    v("variants", variants, "planners to run: ngdf, ngdf_known_axes, o1, no_adam, no_initial_ik");
    v("object_position", object_position, "where the object sits in the robot's base frame [x, y, z] (m)");
    v("start", start, "the robot's start configuration (7 arm joints, 2 fingers)");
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
    v("steps_per_waypoint", steps_per_waypoint, "simulation steps per waypoint in the execution check");
    v("solver_iterations", solver_iterations,
      "Bullet solver iterations of the execution check (0 = the relabel stage's shake test's)");
    v("coupled_fingers", coupled_fingers,
      "the execution check's fingers mirrored about the palm, as the Franka hand's one motor drives them (false: "
      "two independent finger motors, as the shake test's and the original's)");
    v("restarts", restarts,
      "plans per trial for the field planners (ngdf, ngdf_known_axes, no_adam): the first from the original's "
      "initial IK target, each other from that target turned by restart_angle_deg about a seeded random axis "
      "through the cloud mean; the plan kept is the collision-free one whose final grasp has the lowest goal cost "
      "(the field's distance), before the standoff approach (1 = the original's single plan)");
    v("restart_angle_deg", restart_angle_deg, "the turn of the initial IK target for restarts after the first (deg)");
    v("pictures", pictures, "trials per object drawn in reach_<object>_<trial>_<variant>.png");
  }
  std::string Check() const;
  std::vector<PlanVariant> Variants() const;
};

class PlanStage : public StageWithOptions<PlanStageOptions> {
 public:
  std::string name() const override { return "plan"; }
  // The field (this workdir's export, which reaches train, render and ingest) and the filter's
  // positives for o1.
  std::vector<std::string> dependencies() const override { return {"export", "filter"}; }
  bool gathers_objects() const override { return true; }
  int schema_version() const override { return 1; }
  std::string description() const override {
    return "reach-and-grasp plans for a Franka Panda with the field as goal, checked in Bullet (Table II)";
  }
  bool parallel_items() const override { return false; }
  std::vector<StageItem> ListItems(const StageContext& context) override;
  std::vector<std::filesystem::path> ItemOutputs(const StageContext& context, const StageItem& item) const override;
  nlohmann::json RunItem(const StageContext& context, const StageItem& item) override;
  std::vector<std::string> OwnedPatterns() const override { return {"reach_*.png", "timing.csv", "timing.md"}; }

 protected:
  // 0.1.0, 2026-12-24: one plan per trial is the stage as it was.
  std::vector<std::string> LateOptions() const override { return {"restarts", "restart_angle_deg"}; }
};

// One reach-and-grasp for a captured cloud (perception/capture.h): `cloud`'s world is the robot's
// base frame and its object frame the camera's; `obstacle` (the surface's SDF, camera frame) is
// the collision cost; the plan (the ngdf variant: the field sees only the cloud) is executed
// in Bullet on `check_mesh` (camera frame) and its final grasp shake-tested there. `picture`
// (when not empty) gets the plan's PNG.
struct CapturePlan {
  TrialOutcome outcome = TrialOutcome::kIk;
  std::string shake;  // the final grasp's shake test phase
  bool ik_ok = false;
  double field_distance = -1;  // the field's mean distance at the final grasp (m)
  double embed_seconds = 0, plan_seconds = 0;
  double min_clearance = 1;  // of the trajectory to the obstacle SDF (m; < 0: penetration)
  double pushed_m = 0;       // how far the execution check's approach pushed the object
  Eigen::MatrixXd trajectory;
};
// `world_from_object`: the object's pose estimated from the capture (the registered mesh), which a
// field in the object's axes needs; without it the field must fix its frame from the cloud alone.
CapturePlan PlanCapture(const PlanStageOptions& options, const ShakeTestOptions& shake,
                        const std::vector<std::filesystem::path>& models, const CloudSample& cloud,
                        const std::optional<Eigen::Isometry3d>& world_from_object, const SdfGrid& obstacle,
                        const TriangleMesh& check_mesh, const std::string& name, const std::filesystem::path& picture);

std::unique_ptr<Stage> MakePlanStage();

}  // namespace ngdf
