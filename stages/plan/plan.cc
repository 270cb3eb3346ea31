#include "stages/plan/plan.h"

#include "stages/plan/plan_trials.h"

#include <chrono>
#include <memory>

#include "core/error.h"
#include "core/hash.h"
#include "core/log.h"
#include "core/progress.h"
#include "core/random.h"
#include "core/thread_pool.h"
#include "field/model_file.h"
#include "geometry/sdf_grid.h"
#include "io/grasps_file.h"
#include "io/object_file.h"
#include "physics/shake.h"
#include "planner/reach_grasp.h"
#include "rendering/cloud_render.h"
#include "stages/checkpoint_folder.h"
#include "stages/export/export.h"
#include "stages/relabel/relabel.h"

namespace ngdf {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// Per worker: a planner per variant, the cloud-only field's evaluator, a robot data and a shake
// tester per object.
struct Worker {
  std::vector<std::unique_ptr<GraspPlanner>> planners;
  std::unique_ptr<GraspFieldEvaluator> field;
  std::unique_ptr<RobotData> data;
  std::vector<std::unique_ptr<ShakeTester>> testers;
};

void SetUpWorker(const PlanRun& s, Worker& w) {
  if (w.data) return;
  w.data = std::make_unique<RobotData>(s.robot.model);
  w.field = std::make_unique<GraspFieldEvaluator>(*s.field);
  for (PlanVariant v : s.variants)
    w.planners.push_back(MakeGraspPlanner(
        EnumName(v), v == PlanVariant::kNgdfKnownAxes ? s.oracle.get() : s.field.get(), s.options.planner));
  w.testers.resize(s.objects.size());
}

TrialOutcome OutcomeOf(ExecutionOutcome outcome) {
  switch (outcome) {
    case ExecutionOutcome::kSuccess:
      return TrialOutcome::kSuccess;
    case ExecutionOutcome::kCollision:
      return TrialOutcome::kCollision;
    case ExecutionOutcome::kClosing:
      return TrialOutcome::kClosing;
    default:
      return TrialOutcome::kLift;
  }
}

// The table's outcome of a plan the planner itself failed.
TrialOutcome OutcomeOf(GraspPlanStatus status) {
  switch (status) {
    case GraspPlanStatus::kNoIk:
      return TrialOutcome::kIk;
    case GraspPlanStatus::kInCollision:
      return TrialOutcome::kCollision;
    default:
      return TrialOutcome::kNotConverged;
  }
}

GraspPlanningProblem ProblemOf(const PlanRun& s, const Trial& trial, PlanVariant variant, const Obstacle& obstacle) {
  const ObjectScene& scene = s.objects[size_t(trial.object)];
  GraspPlanningProblem problem;
  problem.start = s.start;
  problem.cloud = &trial.cloud;
  problem.base_from_object = trial.cloud.world_from_object;
  problem.obstacle = &obstacle;
  problem.seed = HashBytes(scene.id);
  problem.sequence = trial.index;
  if (variant == PlanVariant::kO1) {
    for (const Eigen::Isometry3d& grasp : scene.positives)
      problem.known_grasps.push_back(trial.cloud.world_from_object * grasp * HandFromGrasp().inverse());
  } else {
    problem.view = variant == PlanVariant::kNgdfKnownAxes ? &trial.oracle : &trial.field;
  }
  return problem;
}

TrialResult RunTrial(const PlanRun& s, Worker& w, const Trial& trial, size_t variant, const CancellationToken* cancel) {
  const ObjectScene& scene = s.objects[size_t(trial.object)];
  Obstacle obstacle;
  obstacle.sdf = &scene.sdf;
  obstacle.object_from_base = trial.cloud.world_from_object.inverse();
  const GraspPlanningProblem problem = ProblemOf(s, trial, s.variants[variant], obstacle);
  const PlanSummary plan =
      w.planners[variant]->Plan(problem, Termination::WithBudget(s.options.planner.time_budget_s, cancel));
  if (plan.status == GraspPlanStatus::kCancelled) throw Cancelled();
  TrialResult result;
  result.status = plan.status;
  result.ik_ok = plan.ik_ok;
  result.plan_seconds = plan.timings.total_s;
  result.min_clearance = plan.min_clearance;
  result.member_spread = plan.member_spread;
  result.closing_points = plan.closing_points;
  result.trajectory = plan.trajectory;
  if (result.trajectory.size() == 0) return result;
  // The cloud-only field's distance at the final hand pose, for every variant.
  w.field->SetLatent(trial.field.latent.data());
  Twist unused;
  result.field_distance = FieldGoal(*w.field, trial.field.network_from_base).Evaluate(plan.base_from_hand, &unused);
  auto& tester = w.testers[size_t(trial.object)];
  if (!tester) tester = std::make_unique<ShakeTester>(scene.object.mesh, DefaultFrankaHand(), s.shake);
  // Executed whatever the planner's status, so that the table can say what its checks caught.
  const SweptRobot swept = SweepMotion(s.start, result.trajectory, w.data.get());
  const ExecutionPath path =
      ExecutionPathInObject(trial.cloud.world_from_object.inverse(), swept.base_from_grasp, swept.arm_spheres);
  const ExecutionResult executed = tester->Execute(path, s.options.execution.Execution());
  result.pushed_m = executed.pushed_m;
  result.executed = OutcomeOf(executed.outcome);
  result.outcome = plan.ok() ? result.executed : OutcomeOf(plan.status);
  // The relabel stage's shake test of the final grasp alone: what a label would say of it.
  result.shake = tester->Test(path.object_from_hand.back()).phase;
  LOG_DEBUG("plan: " << scene.id << " trial " << trial.index << " " << plan.BriefReport() << "; executed "
                     << EnumName(result.executed) << ", shake test " << ToString(result.shake) << ", pushed "
                     << executed.pushed_m << " m, opening " << executed.opening_m << " m, slip after closing "
                     << executed.slip_m << " m, cloud-only field " << result.field_distance << " m");
  return result;
}

void LoadObjects(const StageContext& context, const std::vector<std::string>& ids, PlanRun& s) {
  for (const std::string& id : ids) {
    ObjectScene scene;
    scene.id = id;
    scene.object = ReadObjectFile(context.UpstreamItemPath("ingest", id));
    const auto clock = Clock::now();
    scene.sdf = BuildSdf(scene.object.mesh);
    LOG_INFO("plan: " << id << ": SDF " << scene.sdf.cells.x() << " x " << scene.sdf.cells.y() << " x "
                      << scene.sdf.cells.z() << " (" << scene.sdf.delta * 1000 << " mm cells) in "
                      << SecondsSince(clock) << " s");
    scene.positives = ReadValidGraspsFile(context.UpstreamItemPath("filter", id)).object_from_grasp;
    s.objects.push_back(std::move(scene));
  }
}

// Every trial's scene: the orientation and cloud come from the render stage's sampler with the
// object at object_position (the cameras look at it there).
void DrawTrials(const StageContext& context, PlanRun& s) {
  RenderOptions render;
  render.object_position = s.options.object_position;
  const std::vector<CameraModel> cameras = render.Cameras();
  const uint64_t seed = MixSeed(context.seed, 0x706c616e00000000ULL + uint64_t(s.options.seed));
  for (size_t o = 0; o < s.objects.size(); ++o)
    for (int t = 0; t < int(s.options.trials); ++t) {
      if (context.cancel && context.cancel->IsCancelled()) throw Cancelled();
      Trial trial;
      trial.object = int(o);
      trial.index = t;
      trial.cloud = RenderCloudSample(s.objects[o].object, render, cameras, SampleSeed(seed, s.objects[o].id, t));
      s.trials.push_back(std::move(trial));
    }
}

}  // namespace

std::string PlanStageOptions::Check() const {
  if (trials < 1 || trials > kMaxPlanTrials)
    return "stages.plan.trials must be in [1, " + std::to_string(kMaxPlanTrials) + "], got " + std::to_string(trials);
  if (object_position.size() != 3) return "stages.plan.object_position must have 3 values";
  if (start.size() != 9) return "stages.plan.start must have 9 values (7 arm joints, 2 fingers)";
  if (const std::string message = planner.Check("stages.plan."); !message.empty()) return message;
  if (const std::string message = execution.Check("stages.plan."); !message.empty()) return message;
  if (variants.empty()) return "stages.plan.variants must name at least one planner";
  for (const std::string& v : variants)
    if (!FindEnum<PlanVariant>(v))
      return "stages.plan.variants: '" + v + "' is not one of " + EnumChoices<PlanVariant>();
  for (const std::string& v : variants)
    if (v == "ngdf_known_axes" && oracle_models.empty())
      return "stages.plan.variants: ngdf_known_axes needs stages.plan.oracle_models (fields in the object's axes)";
  return "";
}

std::vector<PlanVariant> PlanStageOptions::Variants() const {
  std::vector<PlanVariant> out;
  for (const std::string& v : variants) out.push_back(*FindEnum<PlanVariant>(v));
  return out;
}

std::vector<StageItem> PlanStage::ListItems(const StageContext& context) {
  const std::vector<fs::path> models = FieldPaths(context, options_.model);
  for (const PathOption& given : options_.model)
    NGDF_CHECK_INPUT(fs::exists(given.path), "stages.plan.model: " << given.path << " does not exist");
  if (!fs::exists(models[0])) return {};
  const std::vector<std::string> requested =
      options_.objects.empty() ? ReadModelInfo(models[0]).objects : options_.objects;
  std::vector<StageItem> items = SingleItemOver(context, {"filter"}, requested, "stages.plan.objects", "plan");
  RelabelOptions relabel = RecipeRelabelOptions(context);
  const std::string shake = OptionsToJson(relabel).dump();
  for (auto& item : items) {
    Hasher hasher;
    hasher.Add(item.input_hash).Add(shake);
    for (const fs::path& m : models) hasher.Add(HashFile(m));
    for (const PathOption& m : options_.oracle_models)
      if (fs::exists(m.path)) hasher.Add(HashFile(m));
    item.input_hash = hasher.Digest();
  }
  return items;
}

std::vector<fs::path> PlanStage::ItemOutputs(const StageContext& context, const StageItem&) const {
  return {context.stage_dir / "plan.h5", context.stage_dir / "table.md", context.stage_dir / "table.csv"};
}

nlohmann::json PlanStage::RunItem(const StageContext& context, const StageItem&) {
  PlanRun s(options_);
  s.variants = options_.Variants();
  s.start = Eigen::Map<const Eigen::VectorXd>(options_.start.data(), 9);
  const std::vector<fs::path> members = FieldPaths(context, options_.model);
  s.field = LoadPlanningField(members, "stages.plan.model");
  if (!options_.oracle_models.empty()) {
    s.oracle = LoadPlanningField(std::vector<fs::path>(options_.oracle_models.begin(), options_.oracle_models.end()),
                                 "stages.plan.oracle_models");
    NGDF_CHECK_INPUT(
        FieldNeedsObjectPose(*s.oracle),
        "stages.plan.oracle_models: " << options_.oracle_models[0].path
                                      << " is not in the object's axes (frame object or cloud_axes object)");
  }
  s.shake = RecipeRelabelOptions(context).shake;
  LoadObjects(context, options_.objects.empty() ? s.field->info().objects : options_.objects, s);
  DrawTrials(context, s);
  // Each field embeds each trial's cloud once; every variant plans from that view.
  context.pool->ParallelFor(
      int64_t(s.trials.size()),
      [&](int64_t t, int) {
        Trial& trial = s.trials[size_t(t)];
        trial.field = ObserveForPlanning(*s.field, trial.cloud, trial.cloud.world_from_object);
        if (s.oracle) trial.oracle = ObserveForPlanning(*s.oracle, trial.cloud, trial.cloud.world_from_object);
      },
      context.cancel);
  std::vector<std::vector<TrialResult>> results(s.variants.size(), std::vector<TrialResult>(s.trials.size()));
  std::vector<Worker> workers(size_t(context.pool->size()));
  const int64_t jobs = int64_t(s.trials.size() * s.variants.size());
  context.pool->ParallelFor(
      jobs,
      [&](int64_t job, int worker) {
        Worker& w = workers[size_t(worker)];
        SetUpWorker(s, w);
        const size_t trial = size_t(job) / s.variants.size(), variant = size_t(job) % s.variants.size();
        results[variant][trial] = RunTrial(s, w, s.trials[trial], variant, context.cancel);
      },
      context.cancel);
  if (context.cancel && context.cancel->IsCancelled()) throw Cancelled();
  return WritePlanResults(context, s, members, results);
}

std::unique_ptr<Stage> MakePlanStage() { return std::make_unique<PlanStage>(); }

}  // namespace ngdf
