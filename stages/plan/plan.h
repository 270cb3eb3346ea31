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
// (the planners of planner/grasp_planner.h; this stage reads the workspace, draws the trials,
// calls them and writes the files), then run the execution check in Bullet. A plan whose
// planner's status is not success counts as that failure (ik, collision, not_converged), its
// execution's outcome kept beside it. Writes plan/plan.h5 (every trial), table.md and
// table.csv (reproducible to the byte), timing.md and timing.csv (planning times, which are not),
// and reach_<object>_<trial>_<variant>.png for the first `pictures` trials.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/enum_names.h"
#include "io/clouds_file.h"
#include "physics/shake.h"
#include "pipeline/stage.h"
#include "planner/grasp_planner.h"
#include "stages/export/export.h"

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
// The planner's own failures come first: a plan whose status is not success is not counted as a
// success whatever its execution would do (no_ik -> ik, in_collision -> collision, the rest ->
// not_converged); the execution check's outcome is kept beside it in plan.h5.
enum class TrialOutcome : int8_t { kSuccess = 0, kIk = 1, kCollision = 2, kClosing = 3, kLift = 4, kNotConverged = 5 };
template <>
struct EnumTable<TrialOutcome> {
  static constexpr std::pair<TrialOutcome, const char*> kNames[] = {
      {TrialOutcome::kSuccess, "success"},     {TrialOutcome::kIk, "ik"},
      {TrialOutcome::kCollision, "collision"}, {TrialOutcome::kClosing, "closing"},
      {TrialOutcome::kLift, "lift"},           {TrialOutcome::kNotConverged, "not_converged"}};
};

// Each trial holds a rendered cloud and its plans in memory (about 0.1 MB): a million trials of
// one object are about 100 GB, more than a workstation holds.
inline constexpr int64_t kMaxPlanTrials = 100'000;

struct PlanStageOptions {
  std::vector<PathOption> model;          // empty = this workdir's exported members
  std::vector<PathOption> oracle_models;  // fields in the object's axes, for ngdf_known_axes
  std::vector<std::string> objects;       // empty = the model's training objects
  int64_t trials = 30;                    // orientations per object (at most kMaxPlanTrials)
  int64_t seed = 0;
  std::vector<std::string> variants{"ngdf", "o1", "no_adam", "no_initial_ik"};
  std::vector<double> object_position{0.5, 0.0, 0.5};
  std::vector<double> start{0, -1.285, 0, -2.356, 0, 1.571, 0.785, 0.04, 0.04};
  GraspPlannerOptions planner;      // the planner's own keys, at this level of stages.plan
  ExecutionCheckOptions execution;  // the execution check's, likewise
  int64_t pictures = 2;

  template <class V>
  void Visit(V& v) {
    v("model", model,
      "exported fields to plan with, their distances averaged (one path, or a list: an ensemble's members, the "
      "first giving the frame and the encoder); empty = this workdir's export, every member");
    v("oracle_models", oracle_models,
      "exported fields trained in the object's axes (cloud_axes: object), averaged, for ngdf_known_axes");
    v("objects", objects, "object ids to plan for; empty = the model's training objects");
    v("trials", trials, "orientations per object (uniform on SO(3), seeded)");
    v("seed", seed, "seed of the orientations (mixed with the recipe seed)");
    v("variants", variants, "planners to run: ngdf, ngdf_known_axes, o1, no_adam, no_initial_ik");
    v("object_position", object_position, "where the object sits in the robot's base frame [x, y, z] (m)");
    v("start", start, "the robot's start configuration (7 arm joints, 2 fingers)");
    planner.Visit(v);
    execution.Visit(v);
    v("pictures", pictures, "trials per object drawn in reach_<object>_<trial>_<variant>.png");
  }
  std::string Check() const;
  std::vector<PlanVariant> Variants() const;
};

class PlanStage : public StageWithOptions<PlanStageOptions> {
 public:
  // The field (this workdir's export, which reaches train, render and ingest) and the filter's
  // positives for o1.
  PlanStage()
      : StageWithOptions(
            {"plan",
             {"export", "filter"},
             2,
             "reach-and-grasp plans for a Franka Panda with the field as goal, checked in Bullet (Table II)"}) {}
  bool gathers_objects() const override { return true; }
  bool parallel_items() const override { return false; }
  std::vector<StageItem> ListItems(const StageContext& context) override;
  std::vector<std::filesystem::path> ItemOutputs(const StageContext& context, const StageItem& item) const override;
  nlohmann::json RunItem(const StageContext& context, const StageItem& item) override;
  std::vector<std::string> OwnedPatterns() const override { return {"reach_*.png", "timing.csv", "timing.md"}; }

 protected:
  // 0.1.0, 2026-12-24: one plan per trial is the stage as it was.
  nlohmann::json FingerprintOptions() const override {
    nlohmann::json options = StageWithOptions::FingerprintOptions();
    FingerprintModelAsOnePath(options, /*with_ensemble=*/false);
    return options;
  }
  std::vector<std::string> LateOptions() const override {
    return {"restarts", "restart_angle_deg", "field_arithmetic"};
  }
};

std::unique_ptr<Stage> MakePlanStage();

}  // namespace ngdf
