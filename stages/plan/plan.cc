#include "stages/plan/plan.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/geometry.h"
#include "core/grasps_file.h"
#include "core/hash.h"
#include "core/hdf5_file.h"
#include "core/log.h"
#include "core/object_file.h"
#include "core/progress.h"
#include "core/random.h"
#include "core/strings.h"
#include "core/thread_pool.h"
#include "field/model_file.h"
#include "physics/shake_test.h"
#include "planner/grasp_field.h"
#include "planner/reach_grasp.h"
#include "planner/sdf_grid.h"
#include "planner/trajectory_optimizer.h"
#include "robot/robot_model.h"
#include "stages/checkpoint_folder.h"
#include "stages/export/export.h"
#include "stages/relabel/relabel.h"
#include "stages/render/render.h"
#include "viz/reach_picture.h"

namespace ngdf {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

std::vector<fs::path> ModelPaths(const StageContext& context, const PlanStageOptions& options) {
  if (!options.model.empty()) return {fs::path(options.model.path)};
  std::vector<fs::path> members = ExportedModels(context);
  if (members.empty()) members.push_back(context.StageDir("export") / "ngdf_model.h5");
  return members;
}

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
  bool ik_ok = false;
  ShakePhase shake = ShakePhase::kCollision;  // the final grasp's shake test (when planned)
  Eigen::MatrixXd trajectory;                 // waypoints x dof (empty when nothing was planned)
};

// What every worker shares: the robot, the fields, the options.
struct Shared {
  explicit Shared(const PlanStageOptions& o) : options(o) {}
  const PlanStageOptions& options;
  const PlanningRobot& robot = Panda();
  Eigen::VectorXd start;
  std::unique_ptr<GraspField> field, oracle;
  ShakeTestOptions shake;
  std::vector<ObjectScene> objects;
  std::vector<Trial> trials;
  std::vector<PlanVariant> variants;
};

// Per worker: a planner per variant, the cloud-only field's evaluator, a robot data and a shake
// tester per object.
struct Worker {
  std::vector<std::unique_ptr<GraspPlanner>> planners;
  std::unique_ptr<GraspFieldEvaluator> field;
  std::unique_ptr<RobotData> data;
  std::vector<std::unique_ptr<ShakeTester>> testers;
};

void SetUpWorker(const Shared& s, Worker& w) {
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

GraspPlanningProblem ProblemOf(const Shared& s, const Trial& trial, PlanVariant variant, const Obstacle& obstacle) {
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

TrialResult RunTrial(const Shared& s, Worker& w, const Trial& trial, size_t variant, const CancellationToken* cancel) {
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

void LoadObjects(const StageContext& context, const std::vector<std::string>& ids, Shared& s) {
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
void DrawTrials(const StageContext& context, Shared& s) {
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

namespace {

// Counts of one (object or all, variant) cell of the tables.
struct Tally {
  int trials = 0, successes = 0, shaken = 0, executed = 0;
  int outcomes[6] = {0, 0, 0, 0, 0, 0};
  double field_distance = 0, plan_seconds = 0;
  int planned = 0;
  void Add(const TrialResult& r) {
    ++trials;
    successes += r.outcome == TrialOutcome::kSuccess;
    executed += r.trajectory.size() > 0 && r.executed == TrialOutcome::kSuccess;
    shaken += r.trajectory.size() > 0 && r.shake == ShakePhase::kSuccess;
    ++outcomes[int(r.outcome)];
    plan_seconds += r.plan_seconds;
    if (r.field_distance >= 0) {
      field_distance += r.field_distance;
      ++planned;
    }
  }
};

bool PoseKnown(const Shared& s, PlanVariant variant) {
  if (variant == PlanVariant::kO1 || variant == PlanVariant::kNgdfKnownAxes) return true;
  const GraspFieldInfo& info = s.field->info();
  return info.frame == PoseFrame::kObject || info.cloud_axes == CloudAxes::kObject;
}

void TableRow(const std::string& name, const std::string& variant, bool pose_known, const Tally& t,
              std::ostringstream& md, std::ostringstream& csv) {
  const double rate = t.trials ? double(t.successes) / t.trials : 0;
  const double distance = t.planned ? t.field_distance / t.planned : -1.0;
  char line[512];
  std::snprintf(line, sizeof(line), "| %s | %s%s | %d/%d = %.3f | %d / %d / %d / %d / %d | %d/%d | %d/%d | %.4f |\n",
                name.c_str(), variant.c_str(), pose_known ? " (pose known)" : "", t.successes, t.trials, rate,
                t.outcomes[1], t.outcomes[2], t.outcomes[3], t.outcomes[4], t.outcomes[5], t.executed, t.trials,
                t.shaken, t.trials, distance);
  md << line;
  csv << name << ',' << variant << ',' << (pose_known ? 1 : 0) << ',' << t.trials << ',' << t.successes << ',' << rate;
  for (int k = 1; k < 6; ++k) csv << ',' << t.outcomes[k];
  csv << ',' << t.executed << ',' << t.shaken << ',' << distance << '\n';
}

// Planning times vary from run to run, so they live apart from the reproducible tables.
void TimingRow(const std::string& name, const std::string& variant, const Tally& t, std::ostringstream& md) {
  char line[256];
  std::snprintf(line, sizeof(line), "| %s | %s | %d | %.3f |\n", name.c_str(), variant.c_str(), t.trials,
                t.trials ? t.plan_seconds / t.trials : 0.0);
  md << line;
}

void WriteTrials(H5File& file, const Shared& s, const std::vector<std::vector<TrialResult>>& results) {
  const size_t per_object = size_t(s.options.trials);
  const int waypoints = 30, dof = s.robot.model.dof();
  for (size_t o = 0; o < s.objects.size(); ++o) {
    const std::string group = "objects/" + s.objects[o].id + "/";
    std::vector<double> poses(per_object * 16);
    for (size_t t = 0; t < per_object; ++t)
      IsometryToRowMajor(s.trials[o * per_object + t].cloud.world_from_object, &poses[t * 16]);
    file.Write<double>(group + "base_from_object", poses, {per_object, 4, 4});
    for (size_t v = 0; v < s.variants.size(); ++v) {
      const std::string g = group + EnumName(s.variants[v]) + "/";
      std::vector<int8_t> outcome, executed, status, ik, shake;
      std::vector<double> distance, clearance, pushed;
      std::vector<double> trajectories(per_object * waypoints * size_t(dof), std::nan(""));
      for (size_t t = 0; t < per_object; ++t) {
        const TrialResult& r = results[v][o * per_object + t];
        outcome.push_back(int8_t(r.outcome));
        executed.push_back(r.trajectory.size() ? int8_t(r.executed) : int8_t(-1));
        status.push_back(int8_t(r.status));
        ik.push_back(r.ik_ok);
        shake.push_back(r.trajectory.size() ? int8_t(r.shake) : int8_t(-1));
        distance.push_back(r.field_distance);
        clearance.push_back(r.min_clearance);
        pushed.push_back(r.pushed_m);
        for (int w = 0; w < r.trajectory.rows(); ++w)
          for (int i = 0; i < dof; ++i)
            trajectories[(t * waypoints + size_t(w)) * size_t(dof) + size_t(i)] = r.trajectory(w, i);
      }
      file.Write<int8_t>(g + "outcome", outcome, {per_object});
      file.Write<int8_t>(g + "executed_outcome", executed, {per_object});
      file.Write<int8_t>(g + "planner_status", status, {per_object});
      file.Write<int8_t>(g + "ik_ok", ik, {per_object});
      file.Write<int8_t>(g + "shake_phase", shake, {per_object});
      file.Write<double>(g + "field_distance_m", distance, {per_object});
      file.Write<double>(g + "min_clearance_m", clearance, {per_object});
      file.Write<double>(g + "pushed_m", pushed, {per_object});
      file.Write<double>(g + "trajectory", trajectories, {per_object, size_t(waypoints), size_t(dof)});
    }
  }
}

// One trial's picture: the arm at four waypoints, the object's mesh and the cloud, in the base frame.
void DrawTrial(const fs::path& path, const Shared& s, Worker& w, const Trial& trial, const TrialResult& r,
               const std::string& title) {
  WriteReachPicturePng(path, ReachPictureOf(title, s.objects[size_t(trial.object)].object.mesh, trial.cloud,
                                            RobotSpheresAt(r.trajectory, {0, 10, 20, 29}, w.data.get()),
                                            r.outcome == TrialOutcome::kSuccess));
}

void DrawPictures(const StageContext& context, const Shared& s, Worker& w,
                  const std::vector<std::vector<TrialResult>>& results) {
  const size_t per_object = size_t(s.options.trials);
  for (size_t o = 0; o < s.objects.size(); ++o)
    for (size_t t = 0; t < std::min(per_object, size_t(s.options.pictures)); ++t)
      for (size_t v = 0; v < s.variants.size(); ++v) {
        const TrialResult& r = results[v][o * per_object + t];
        if (r.trajectory.size() == 0) continue;
        const std::string variant = EnumName(s.variants[v]);
        DrawTrial(
            context.stage_dir / ("reach_" + s.objects[o].id + "_" + std::to_string(t) + "_" + variant + ".png"), s, w,
            s.trials[o * per_object + t], r,
            s.objects[o].id.substr(0, 40) + " trial " + std::to_string(t) + " " + variant + ": " + EnumName(r.outcome));
      }
}

nlohmann::json WriteResults(const StageContext& context, const Shared& s, const std::vector<fs::path>& members,
                            const std::vector<std::vector<TrialResult>>& results) {
  std::ostringstream md, csv;
  md << "| object | planner | success | failures: ik / collision / closing / lift / not converged | execution "
        "success, every plan executed | final grasp passes the shake test | final field distance (m) |\n"
        "|---|---|---|---|---|---|---|\n";
  csv << "object,planner,pose_known,trials,successes,execution_success,ik,collision,closing,lift,not_converged,"
         "executed_successes,shake_test_successes,field_distance_m\n";
  std::ostringstream timing, timing_csv;
  timing << "| object | planner | trials | planning time per plan (s) |\n|---|---|---|---|\n";
  timing_csv << "object,planner,trial,plan_seconds\n";
  nlohmann::json summary = nlohmann::json::object();
  const size_t per_object = size_t(s.options.trials);
  for (size_t v = 0; v < s.variants.size(); ++v) {
    Tally all;
    for (size_t o = 0; o < s.objects.size(); ++o) {
      Tally one;
      for (size_t t = 0; t < per_object; ++t) one.Add(results[v][o * per_object + t]);
      for (size_t t = 0; t < per_object; ++t) {
        all.Add(results[v][o * per_object + t]);
        timing_csv << s.objects[o].id << ',' << EnumName(s.variants[v]) << ',' << t << ','
                   << results[v][o * per_object + t].plan_seconds << '\n';
      }
      TableRow(s.objects[o].id, EnumName(s.variants[v]), PoseKnown(s, s.variants[v]), one, md, csv);
      TimingRow(s.objects[o].id, EnumName(s.variants[v]), one, timing);
    }
    if (s.objects.size() > 1) {
      TableRow("all", EnumName(s.variants[v]), PoseKnown(s, s.variants[v]), all, md, csv);
      TimingRow("all", EnumName(s.variants[v]), all, timing);
    }
    summary[EnumName(s.variants[v])] = {{"execution_success", all.trials ? double(all.successes) / all.trials : 0},
                                        {"trials", all.trials},
                                        {"plan_seconds", all.trials ? all.plan_seconds / all.trials : 0}};
  }
  CommitFileAtomic(context.stage_dir / "plan.h5", [&](const fs::path& temporary) {
    H5File file(temporary, H5File::Mode::kCreate);
    file.SetAttribute("", "schema", std::string("ngdf.plan"));
    file.SetAttribute("", "schema_version", int64_t{2});
    std::string member_list;
    for (const fs::path& member : members) member_list += member.string() + "\n";
    file.SetAttribute("", "models", member_list);
    file.SetAttribute("", "oracle_models", Join(PathStrings(s.options.oracle_models), "\n"));
    std::vector<std::string> names;
    for (PlanVariant v : s.variants) names.push_back(EnumName(v));
    file.SetAttribute("", "variants", Join(names, ","));
    file.SetAttribute("", "trials", s.options.trials);
    file.SetAttribute("", "iterations", s.options.planner.iterations);
    file.SetAttribute("", "restarts", s.options.planner.restarts);
    file.SetAttribute("", "outcomes", std::string("0 success, 1 ik, 2 collision, 3 closing, 4 lift, 5 not_converged"));
    std::string statuses;
    for (const auto& [status, name] : EnumTable<GraspPlanStatus>::kNames)
      statuses += (statuses.empty() ? "" : ", ") + std::to_string(int(status)) + " " + name;
    file.SetAttribute("", "planner_statuses", statuses);
    WriteTrials(file, s, results);
  });
  WriteFileAtomic(context.stage_dir / "table.csv", csv.str());
  WriteFileAtomic(context.stage_dir / "table.md", md.str());
  WriteFileAtomic(context.stage_dir / "timing.csv", timing_csv.str());
  WriteFileAtomic(context.stage_dir / "timing.md", timing.str());
  LOG_INFO("plan (" << s.options.trials << " orientations per object, " << s.options.planner.iterations
                    << " iterations per plan):\n"
                    << md.str() << timing.str());
  return summary;
}

}  // namespace

std::vector<StageItem> PlanStage::ListItems(const StageContext& context) {
  const std::vector<fs::path> models = ModelPaths(context, options_);
  if (!fs::exists(models[0])) {
    NGDF_CHECK_INPUT(options_.model.empty(), "stages.plan.model: " << models[0].string() << " does not exist");
    return {};
  }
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
  Shared s(options_);
  s.variants = options_.Variants();
  s.start = Eigen::Map<const Eigen::VectorXd>(options_.start.data(), 9);
  const std::vector<fs::path> members = ModelPaths(context, options_);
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
  SetUpWorker(s, workers[0]);
  DrawPictures(context, s, workers[0], results);
  return WriteResults(context, s, members, results);
}

std::unique_ptr<Stage> MakePlanStage() { return std::make_unique<PlanStage>(); }

}  // namespace ngdf
