// The plan stage's trials and results, between stages/plan/plan.cc (which draws the trials and
// plans them) and plan_results.cc (which writes plan.h5, the tables, the timings and the
// pictures). Internal to the stage.
#pragma once

#include <Eigen/Geometry>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "geometry/sdf_grid.h"
#include "io/clouds_file.h"
#include "io/object_file.h"
#include "physics/shake.h"
#include "pipeline/stage.h"
#include "planner/grasp_planner.h"
#include "stages/plan/plan.h"

namespace ngdf {

// One object: its mesh, SDF, filtered positives, and the per-trial scenes.
struct ObjectScene {
  std::string id;
  ObjectRecord object;
  SdfGrid sdf;
  std::vector<Eigen::Isometry3d> positives;  // object_from_grasp, ACRONYM convention
};

struct Trial {
  int object = 0;
  int index = 0;
  CloudSample cloud;        // rendered at the trial's pose: world_from_object, cloud_mean (base frame)
  FieldView field, oracle;  // observed once per trial, shared by every variant
};

struct TrialResult {
  TrialOutcome outcome = TrialOutcome::kIk;
  TrialOutcome executed = TrialOutcome::kIk;        // the execution check's alone
  GraspPlanStatus status = GraspPlanStatus::kNoIk;  // the planner's judgement of its plan
  double field_distance = -1;                       // the cloud-only field's mean distance at the final hand pose
  double plan_seconds = 0;                          // the planner's total
  double min_clearance = 1;                         // of the final motion to the object (SDF, checked densely)
  double pushed_m = 0;
  double member_spread = -1;    // the planner's ensemble spread at the final pose (-1: none)
  int64_t closing_points = -1;  // cloud points between the pads at the final grasp
  bool ik_ok = false;
  ShakePhase shake = ShakePhase::kCollision;  // the final grasp's shake test (when planned)
  Eigen::MatrixXd trajectory;                 // waypoints x dof (empty when nothing was planned)
};

// What every worker shares: the robot, the fields, the options.
struct PlanRun {
  explicit PlanRun(const PlanStageOptions& o) : options(o) {}
  const PlanStageOptions& options;
  const PlanningRobot& robot = Panda();
  Eigen::VectorXd start;
  std::unique_ptr<GraspField> field, oracle;
  ShakeTestOptions shake;
  std::vector<ObjectScene> objects;
  std::vector<Trial> trials;
  std::vector<PlanVariant> variants;
};

// plan.h5, table.md, table.csv, timing.md, timing.csv and the pictures of the first trials;
// returns the manifest's summary. `results[variant][trial]`.
nlohmann::json WritePlanResults(const StageContext& context, const PlanRun& s,
                                const std::vector<std::filesystem::path>& members,
                                const std::vector<std::vector<TrialResult>>& results);

}  // namespace ngdf
