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
#include "planner/observation.h"
#include "planner/reach_grasp.h"
#include "planner/sdf_grid.h"
#include "planner/trajectory_optimizer.h"
#include "robot/inverse_kinematics.h"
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

// What a field makes of a trial's cloud: its network frame, latent and the cloud in that frame.
struct FieldView {
  Eigen::Isometry3d network_from_base = Eigen::Isometry3d::Identity();
  std::vector<float> latent;
  std::vector<Eigen::Vector3d> points;
};

struct Trial {
  int object = 0;
  int index = 0;
  CloudSample cloud;        // rendered at the trial's pose: world_from_object, cloud_mean (base frame)
  FieldView field, oracle;  // observed once per trial, shared by every variant
};

struct TrialResult {
  TrialOutcome outcome = TrialOutcome::kIk;
  double field_distance = -1;  // the field's mean distance at the final hand pose
  double plan_seconds = 0;     // IK and optimisation
  double min_clearance = 1;    // of the final trajectory to the object (SDF)
  double pushed_m = 0;
  bool ik_ok = false;
  ShakePhase shake = ShakePhase::kCollision;  // the final grasp's shake test (when planned)
  Eigen::MatrixXd trajectory;                 // waypoints x dof (empty when nothing was planned)
};

// What every worker shares: the robot, the fields, the options.
struct Shared {
  explicit Shared(const PlanStageOptions& o) : options(o) {}
  const PlanStageOptions& options;
  const RobotModel& robot = RobotModel::Panda();
  int hand = -1;
  Eigen::VectorXd start;
  std::unique_ptr<GraspField> field, oracle;
  ShakeTestOptions shake;
  std::vector<BodySphere> spheres;
  std::vector<ObjectScene> objects;
  std::vector<Trial> trials;
  std::vector<PlanVariant> variants;
};

// Per worker: evaluators, a robot data and a shake tester per object.
struct Worker {
  std::unique_ptr<GraspFieldEvaluator> field, oracle;
  std::unique_ptr<RobotData> data;
  std::vector<std::unique_ptr<ShakeTester>> testers;
};

TrajectoryOptions OptimizerOptions(const PlanStageOptions& o, PlanVariant variant) {
  TrajectoryOptions t;
  t.iterations = int(o.iterations);
  t.step_size = o.step_size;
  t.step_decay = o.step_decay;
  t.smoothness_weight = o.smoothness_weight;
  t.goal_weight = o.goal_weight;
  t.obstacle_min_weight = o.obstacle_weight;
  t.include_fingers = o.finger_collisions;
  t.finger_free_tail = int(o.finger_free_waypoints);
  t.finger_epsilon = o.finger_epsilon_m;
  if (variant == PlanVariant::kNoAdam || variant == PlanVariant::kO1) t.update = UpdateRule::kPlain;
  if (variant == PlanVariant::kO1) {
    t.fixed_tail = 5;  // the standoffs, held by the goal-set projection
    t.goal_tolerance = 1e-4;
  }
  return t;
}

// The field's view of a trial's cloud (field: the cloud alone; oracle: the object's axes from the
// true pose).
FieldView ViewOf(const GraspField& field, const CloudSample& cloud) {
  const CloudObservation seen = ObserveCloud(field, field.info().frame == PoseFrame::kCloud ? &cloud : nullptr);
  FieldView view;
  view.latent = seen.latent;
  view.points = seen.points;
  view.network_from_base = field.info().frame == PoseFrame::kObject
                               ? Eigen::Isometry3d(seen.network_from_object * cloud.world_from_object.inverse())
                               : seen.network_from_world;
  return view;
}

// Runs the variant's optimiser on the problem and fills the result (planning time from `clock`);
// returns the final trajectory's costs.
CostBreakdown Optimize(const Shared& s, PlanVariant variant, const TrajectoryProblem& problem, Clock::time_point clock,
                       const CancellationToken* cancel, TrialResult* result) {
  TrajectoryOptimizer optimizer(s.robot, OptimizerOptions(s.options, variant));
  const TrajectorySummary summary = optimizer.Optimize(problem, cancel);
  if (summary.status == PlanStatus::kCancelled) throw Cancelled();
  result->plan_seconds = SecondsSince(clock);
  result->trajectory = summary.trajectory;
  result->min_clearance = summary.final.min_distance;
  return summary.final;
}

// The field's final grasp reached as O1 reaches its goal: IK at the standoffs behind it (seeded
// from the plan's last waypoint), then steps of O1's optimiser with them held. Keeps the plan as
// it is when a standoff has no IK solution.
void ApproachFromStandoffs(const Shared& s, Worker& w, const Obstacle& obstacle, Clock::time_point clock,
                           const CancellationToken* cancel, TrialResult* result) {
  const GoalSetOptions standoffs;
  const int k = int(standoffs.standoffs.size());
  const Eigen::VectorXd grasp_q = result->trajectory.bottomRows(1).transpose();
  ForwardKinematics(s.robot, grasp_q, w.data.get());
  const Eigen::Isometry3d base_from_hand = w.data->base_from_link[size_t(s.hand)];
  IkOptions ik;
  ik.limit_padding = 0.2;
  TrajectoryProblem problem;
  problem.tail.resize(k, s.robot.dof());
  Eigen::VectorXd seed = grasp_q;
  for (int i = k - 1; i >= 0; --i) {
    const Eigen::Isometry3d target = base_from_hand * Eigen::Translation3d(0, 0, -standoffs.standoffs[size_t(i)]);
    const IkResult solved = SolveIk(s.robot, s.hand, target, seed, ik, w.data.get());
    if (!solved.success) return;
    problem.tail.row(i) = solved.q.transpose();
    seed = solved.q;
  }
  problem.start = s.start;
  problem.end = grasp_q;
  problem.hand_link = s.hand;
  problem.obstacle = &obstacle;
  problem.initial = result->trajectory;
  problem.initial.bottomRows(k) = problem.tail;
  TrajectoryOptions options = OptimizerOptions(s.options, PlanVariant::kO1);
  options.iterations = int(s.options.standoff_iterations);
  TrajectoryOptimizer optimizer(s.robot, options);
  const TrajectorySummary summary = optimizer.Optimize(problem, cancel);
  if (summary.status == PlanStatus::kCancelled) throw Cancelled();
  result->plan_seconds = SecondsSince(clock);
  result->trajectory = summary.trajectory;
  result->min_clearance = summary.final.min_distance;
}

// The turn of restart k's initial IK target (the identity for the first): restart_angle_deg about
// an axis drawn from the trial's own stream, so a trial's restarts do not depend on the others.
Eigen::Matrix3d RestartTurn(const Shared& s, const Trial& trial, int k) {
  if (k == 0) return Eigen::Matrix3d::Identity();
  const std::string& id = s.objects[size_t(trial.object)].id;
  Random random(MixSeed(HashBytes(id) ^ 0x7265737461727400ULL, uint64_t(trial.index) * 1024 + uint64_t(k)));
  Eigen::Vector3d axis(random.Normal(), random.Normal(), random.Normal());
  axis.normalize();
  return Eigen::AngleAxisd(s.options.restart_angle_deg * M_PI / 180, axis).toRotationMatrix();
}

// Whether plan a (with final costs ca) is kept over plan b: free of collisions first, then the
// lower goal cost.
bool BetterPlan(const CostBreakdown& ca, const CostBreakdown& cb) {
  if ((ca.collisions == 0) != (cb.collisions == 0)) return ca.collisions == 0;
  return ca.goal < cb.goal;
}

// NGDF and its ablations: the initial IK (unless no_initial_ik), then the field as goal; with
// restarts, once per turned IK target, keeping the best plan (BetterPlan).
TrialResult PlanWithField(const Shared& s, Worker& w, const Trial& trial, PlanVariant variant, const Obstacle& obstacle,
                          const CancellationToken* cancel) {
  const bool oracle = variant == PlanVariant::kNgdfKnownAxes;
  const FieldView& view = oracle ? trial.oracle : trial.field;
  GraspFieldEvaluator& evaluator = oracle ? *w.oracle : *w.field;
  const auto clock = Clock::now();
  evaluator.SetLatent(view.latent.data());
  FieldGoal goal(evaluator, view.network_from_base);
  goal.SetClearance(&view.points, s.options.clearance_weight, s.options.clearance_margin_m);
  TrajectoryProblem problem;
  problem.start = s.start;
  problem.end = s.start;
  problem.hand_link = s.hand;
  problem.goal = &goal;
  problem.obstacle = &obstacle;
  ForwardKinematics(s.robot, s.start, w.data.get());
  const Eigen::Isometry3d base_from_start_hand = w.data->base_from_link[size_t(s.hand)];
  const int restarts = variant == PlanVariant::kNoInitialIk ? 1 : int(s.options.restarts);
  TrialResult best;
  CostBreakdown best_cost;
  for (int k = 0; k < restarts; ++k) {
    TrialResult result;
    result.ik_ok = true;
    if (variant != PlanVariant::kNoInitialIk) {
      Eigen::Isometry3d turned = base_from_start_hand;
      turned.linear() = RestartTurn(s, trial, k) * base_from_start_hand.linear();
      const Eigen::Isometry3d target = InitialIkTarget(turned, trial.cloud.cloud_mean, s.options.ik_standoff_m);
      IkOptions ik;
      ik.limit_padding = 0.2;
      const IkResult solved = SolveIk(s.robot, s.hand, target, s.start, ik, w.data.get());
      result.ik_ok = solved.success;  // as the original: a failed IK still seeds the first plan
      if (!solved.success && k > 0) continue;
      problem.end = solved.q;
    }
    const CostBreakdown cost = Optimize(s, variant, problem, clock, cancel, &result);
    if (k == 0 || BetterPlan(cost, best_cost)) {
      best = std::move(result);
      best_cost = cost;
    }
  }
  best.plan_seconds = SecondsSince(clock);
  if (s.options.standoff_approach) ApproachFromStandoffs(s, w, obstacle, clock, cancel, &best);
  return best;
}

// O1: the goal nearest the start among the known positives' IK solutions, fixed.
TrialResult PlanToKnownGrasp(const Shared& s, Worker& w, const Trial& trial, const Obstacle& obstacle,
                             const CancellationToken* cancel) {
  const auto clock = Clock::now();
  const ObjectScene& scene = s.objects[size_t(trial.object)];
  std::vector<Eigen::Isometry3d> base_from_hands;
  for (const Eigen::Isometry3d& grasp : scene.positives)
    base_from_hands.push_back(trial.cloud.world_from_object * grasp * HandFromGrasp().inverse());
  GoalSetOptions goals;
  goals.ik.limit_padding = 0.2;
  Random random(MixSeed(HashBytes(scene.id), uint64_t(trial.index)));
  const std::vector<GoalCandidate> candidates =
      KnownGraspGoals(s.robot, s.hand, base_from_hands, s.start, &obstacle, s.spheres, goals, random);
  TrialResult result;
  if (candidates.empty()) {
    result.plan_seconds = SecondsSince(clock);
    return result;  // outcome: ik
  }
  result.ik_ok = true;
  TrajectoryProblem problem;
  problem.start = s.start;
  problem.end = candidates[0].standoff_q.bottomRows(1).transpose();
  problem.hand_link = s.hand;
  problem.obstacle = &obstacle;
  problem.tail = candidates[0].standoff_q;
  Optimize(s, PlanVariant::kO1, problem, clock, cancel, &result);
  return result;
}

// The execution path: the start, then every waypoint, as hand poses and arm spheres in the
// object frame (the hand and fingers are the simulated hand's own bodies).
ExecutionPath PathOf(const Shared& s, Worker& w, const Trial& trial, const Eigen::MatrixXd& trajectory) {
  const Eigen::Isometry3d object_from_base = trial.cloud.world_from_object.inverse();
  ExecutionPath path;
  path.lift_direction = object_from_base.linear() * Eigen::Vector3d::UnitZ();
  for (int t = -1; t < trajectory.rows(); ++t) {
    const Eigen::VectorXd q = t < 0 ? s.start : Eigen::VectorXd(trajectory.row(t).transpose());
    ForwardKinematics(s.robot, q, w.data.get());
    path.object_from_hand.push_back(object_from_base * w.data->base_from_link[size_t(s.hand)] * HandFromGrasp());
    std::vector<Eigen::Vector4d> arm;
    for (const BodySphere& sphere : s.spheres) {
      if (sphere.finger || sphere.link == s.hand) continue;
      Eigen::Vector4d v;
      v << object_from_base * (w.data->base_from_link[size_t(sphere.link)] * sphere.center), sphere.radius;
      arm.push_back(v);
    }
    path.arm_spheres.push_back(std::move(arm));
  }
  return path;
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

TrialResult RunTrial(const Shared& s, Worker& w, const Trial& trial, PlanVariant variant,
                     const CancellationToken* cancel) {
  const ObjectScene& scene = s.objects[size_t(trial.object)];
  Obstacle obstacle;
  obstacle.sdf = &scene.sdf;
  obstacle.object_from_base = trial.cloud.world_from_object.inverse();
  TrialResult result = variant == PlanVariant::kO1 ? PlanToKnownGrasp(s, w, trial, obstacle, cancel)
                                                   : PlanWithField(s, w, trial, variant, obstacle, cancel);
  if (result.trajectory.size() == 0) return result;
  // The cloud-only field's distance at the final hand pose, for every variant.
  w.field->SetLatent(trial.field.latent.data());
  ForwardKinematics(s.robot, result.trajectory.bottomRows(1).transpose(), w.data.get());
  Twist unused;
  result.field_distance =
      FieldGoal(*w.field, trial.field.network_from_base).Evaluate(w.data->base_from_link[size_t(s.hand)], &unused);
  auto& tester = w.testers[size_t(trial.object)];
  if (!tester) tester = std::make_unique<ShakeTester>(scene.object.mesh, DefaultFrankaHand(), s.shake);
  ExecutionOptions execution;
  execution.steps_per_waypoint = int(s.options.steps_per_waypoint);
  execution.solver_iterations = int(s.options.solver_iterations);
  execution.coupled_fingers = s.options.coupled_fingers;
  const ExecutionPath path = PathOf(s, w, trial, result.trajectory);
  const ExecutionResult executed = tester->Execute(path, execution);
  result.pushed_m = executed.pushed_m;
  result.outcome = OutcomeOf(executed.outcome);
  // The relabel stage's shake test of the final grasp alone: what a label would say of it.
  result.shake = tester->Test(path.object_from_hand.back()).phase;
  LOG_DEBUG("plan: " << scene.id << " trial " << trial.index << " " << EnumName(variant) << ": "
                     << EnumName(result.outcome) << ", shake test " << ToString(result.shake) << ", pushed "
                     << executed.pushed_m << " m, opening " << executed.opening_m << " m, slip after closing "
                     << executed.slip_m << " m, clearance " << result.min_clearance << " m, field "
                     << result.field_distance << " m, " << result.plan_seconds << " s");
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
  if (iterations < 1) return "stages.plan.iterations must be at least 1";
  if (!(step_size > 0)) return "stages.plan.step_size must be positive";
  if (!(step_decay > 0 && step_decay <= 1)) return "stages.plan.step_decay must be in (0, 1]";
  if (steps_per_waypoint < 1) return "stages.plan.steps_per_waypoint must be at least 1";
  if (solver_iterations < 0) return "stages.plan.solver_iterations must be >= 0";
  if (standoff_iterations < 1) return "stages.plan.standoff_iterations must be at least 1";
  if (finger_free_waypoints < 0 || finger_free_waypoints > TrajectoryOptions().waypoints)
    return "stages.plan.finger_free_waypoints must be in [0, " + std::to_string(TrajectoryOptions().waypoints) +
           "] (the trajectory's waypoints)";
  if (!(finger_epsilon_m >= 0)) return "stages.plan.finger_epsilon_m must be >= 0";
  if (!(clearance_weight >= 0) || !(clearance_margin_m >= 0))
    return "stages.plan.clearance_weight and clearance_margin_m must be >= 0";
  if (restarts < 1) return "stages.plan.restarts must be at least 1";
  if (!(restart_angle_deg >= 0 && restart_angle_deg <= 180)) return "stages.plan.restart_angle_deg must be in [0, 180]";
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
  int trials = 0, successes = 0, shaken = 0;
  int outcomes[5] = {0, 0, 0, 0, 0};
  double field_distance = 0, plan_seconds = 0;
  int planned = 0;
  void Add(const TrialResult& r) {
    ++trials;
    successes += r.outcome == TrialOutcome::kSuccess;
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
  std::snprintf(line, sizeof(line), "| %s | %s%s | %d/%d = %.3f | %d / %d / %d / %d | %d/%d | %.4f |\n", name.c_str(),
                variant.c_str(), pose_known ? " (pose known)" : "", t.successes, t.trials, rate, t.outcomes[1],
                t.outcomes[2], t.outcomes[3], t.outcomes[4], t.shaken, t.trials, distance);
  md << line;
  csv << name << ',' << variant << ',' << (pose_known ? 1 : 0) << ',' << t.trials << ',' << t.successes << ',' << rate;
  for (int k = 1; k < 5; ++k) csv << ',' << t.outcomes[k];
  csv << ',' << t.shaken << ',' << distance << '\n';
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
  const int waypoints = 30, dof = s.robot.dof();
  for (size_t o = 0; o < s.objects.size(); ++o) {
    const std::string group = "objects/" + s.objects[o].id + "/";
    std::vector<double> poses(per_object * 16);
    for (size_t t = 0; t < per_object; ++t)
      IsometryToRowMajor(s.trials[o * per_object + t].cloud.world_from_object, &poses[t * 16]);
    file.Write<double>(group + "base_from_object", poses, {per_object, 4, 4});
    for (size_t v = 0; v < s.variants.size(); ++v) {
      const std::string g = group + EnumName(s.variants[v]) + "/";
      std::vector<int8_t> outcome, ik, shake;
      std::vector<double> distance, clearance, pushed;
      std::vector<double> trajectories(per_object * waypoints * size_t(dof), std::nan(""));
      for (size_t t = 0; t < per_object; ++t) {
        const TrialResult& r = results[v][o * per_object + t];
        outcome.push_back(int8_t(r.outcome));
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
  ReachPicture picture;
  picture.title = title;
  picture.mesh = s.objects[size_t(trial.object)].object.mesh;
  for (int64_t i = 0; i < picture.mesh.num_vertices(); ++i)
    picture.mesh.vertices.row(i) =
        (trial.cloud.world_from_object * Eigen::Vector3d(picture.mesh.vertices.row(i))).transpose();
  for (int64_t i = 0; i < trial.cloud.points.rows(); ++i)
    picture.cloud.push_back(trial.cloud.cloud_mean + trial.cloud.points.row(i).cast<double>().transpose());
  for (int k : {0, 10, 20, 29}) {
    ForwardKinematics(s.robot, r.trajectory.row(k).transpose(), w.data.get());
    std::vector<Eigen::Vector4d> spheres;
    for (const BodySphere& b : s.spheres) {
      Eigen::Vector4d v4;
      v4 << w.data->base_from_link[size_t(b.link)] * b.center, b.radius;
      spheres.push_back(v4);
    }
    picture.spheres.push_back(std::move(spheres));
  }
  picture.success = r.outcome == TrialOutcome::kSuccess;
  WriteReachPicturePng(path, picture);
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
  md << "| object | planner | execution success | failures: ik / collision / closing / lift | final grasp passes the "
        "shake test | final field distance (m) |\n|---|---|---|---|---|---|\n";
  csv << "object,planner,pose_known,trials,successes,execution_success,ik,collision,closing,lift,shake_test_successes,"
         "field_distance_m\n";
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
    file.SetAttribute("", "schema_version", int64_t{1});
    std::string member_list;
    for (const fs::path& member : members) member_list += member.string() + "\n";
    file.SetAttribute("", "models", member_list);
    file.SetAttribute("", "oracle_models", Join(PathStrings(s.options.oracle_models), "\n"));
    std::vector<std::string> names;
    for (PlanVariant v : s.variants) names.push_back(EnumName(v));
    file.SetAttribute("", "variants", Join(names, ","));
    file.SetAttribute("", "trials", s.options.trials);
    file.SetAttribute("", "iterations", s.options.iterations);
    file.SetAttribute("", "restarts", s.options.restarts);
    file.SetAttribute("", "outcomes", std::string("0 success, 1 ik, 2 collision, 3 closing, 4 lift"));
    WriteTrials(file, s, results);
  });
  WriteFileAtomic(context.stage_dir / "table.csv", csv.str());
  WriteFileAtomic(context.stage_dir / "table.md", md.str());
  WriteFileAtomic(context.stage_dir / "timing.csv", timing_csv.str());
  WriteFileAtomic(context.stage_dir / "timing.md", timing.str());
  LOG_INFO("plan (" << s.options.trials << " orientations per object, " << s.options.iterations
                    << " iterations per plan):\n"
                    << md.str() << timing.str());
  return summary;
}

void SetUpRobot(Shared& s) {
  s.hand = s.robot.Link("panda_hand");
  s.start = Eigen::Map<const Eigen::VectorXd>(s.options.start.data(), 9);
  std::vector<int> fingers{s.robot.Link("panda_leftfinger"), s.robot.Link("panda_rightfinger")};
  s.spheres = BodySpheres(s.robot, fingers);
}

std::unique_ptr<GraspField> LoadFields(const std::vector<fs::path>& paths, const std::string& option) {
  for (const fs::path& p : paths) NGDF_CHECK_INPUT(fs::exists(p), option << ": " << p.string() << " does not exist");
  auto field = std::make_unique<GraspField>(GraspField::LoadEnsemble(paths));
  NGDF_CHECK_INPUT(field->info().latent != LatentSource::kCached || field->has_encoder(),
                   paths[0].string() << ": latent 'cached' but the file has no encoder to embed a new cloud");
  return field;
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
  SetUpRobot(s);
  const std::vector<fs::path> members = ModelPaths(context, options_);
  s.field = LoadFields(members, "stages.plan.model");
  if (!options_.oracle_models.empty()) {
    s.oracle = LoadFields(std::vector<fs::path>(options_.oracle_models.begin(), options_.oracle_models.end()),
                          "stages.plan.oracle_models");
    NGDF_CHECK_INPUT(
        s.oracle->info().frame == PoseFrame::kObject || s.oracle->info().cloud_axes == CloudAxes::kObject,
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
        trial.field = ViewOf(*s.field, trial.cloud);
        if (s.oracle) trial.oracle = ViewOf(*s.oracle, trial.cloud);
      },
      context.cancel);
  std::vector<std::vector<TrialResult>> results(s.variants.size(), std::vector<TrialResult>(s.trials.size()));
  std::vector<Worker> workers(size_t(context.pool->size()));
  const int64_t jobs = int64_t(s.trials.size() * s.variants.size());
  context.pool->ParallelFor(
      jobs,
      [&](int64_t job, int worker) {
        Worker& w = workers[size_t(worker)];
        if (!w.data) {
          w.data = std::make_unique<RobotData>(s.robot);
          w.field = std::make_unique<GraspFieldEvaluator>(*s.field);
          if (s.oracle) w.oracle = std::make_unique<GraspFieldEvaluator>(*s.oracle);
          w.testers.resize(s.objects.size());
        }
        const size_t trial = size_t(job) / s.variants.size(), variant = size_t(job) % s.variants.size();
        results[variant][trial] = RunTrial(s, w, s.trials[trial], s.variants[variant], context.cancel);
      },
      context.cancel);
  if (context.cancel && context.cancel->IsCancelled()) throw Cancelled();
  DrawPictures(context, s, workers[0], results);
  return WriteResults(context, s, members, results);
}

CapturePlan PlanCapture(const PlanStageOptions& options, const ShakeTestOptions& shake,
                        const std::vector<fs::path>& models, const CloudSample& cloud,
                        const std::optional<Eigen::Isometry3d>& world_from_object, const SdfGrid& obstacle,
                        const TriangleMesh& check_mesh, const std::string& name, const fs::path& picture) {
  if (const std::string message = options.Check(); !message.empty()) throw InputError(message);
  Shared s(options);
  s.variants = {PlanVariant::kNgdf};
  SetUpRobot(s);
  s.field = LoadFields(models, "--model");
  s.shake = shake;
  ObjectScene scene;
  scene.id = name;
  scene.object.mesh = check_mesh;
  scene.sdf = obstacle;
  s.objects.push_back(std::move(scene));
  const GraspFieldInfo& info = s.field->info();
  const bool object_axes = info.frame == PoseFrame::kObject || info.cloud_axes == CloudAxes::kObject;
  NGDF_CHECK_INPUT(!object_axes || world_from_object,
                   "--model: the field is in the object's axes, which a capture does not give: register the "
                   "object's mesh (ngdf perceive --reference-mesh) and plan with --registered-pose");
  NGDF_CHECK_INPUT(object_axes || !world_from_object,
                   "--registered-pose: the field fixes its frame from the cloud "
                   "(cloud_axes: "
                       << EnumName(info.cloud_axes) << "); it takes no object pose");
  Trial trial;
  trial.cloud = cloud;
  const auto clock = Clock::now();
  if (world_from_object) {  // the field's view: the estimated object pose where the field needs one
    CloudSample seen = cloud;
    seen.world_from_object = *world_from_object;
    trial.field = ViewOf(*s.field, seen);
  } else {
    trial.field = ViewOf(*s.field, cloud);
  }
  const double embed_seconds = SecondsSince(clock);
  Worker w;
  w.data = std::make_unique<RobotData>(s.robot);
  w.field = std::make_unique<GraspFieldEvaluator>(*s.field);
  w.testers.resize(1);
  const TrialResult r = RunTrial(s, w, trial, PlanVariant::kNgdf, nullptr);
  CapturePlan plan;
  plan.outcome = r.outcome;
  plan.shake = ToString(r.shake);
  plan.ik_ok = r.ik_ok;
  plan.field_distance = r.field_distance;
  plan.embed_seconds = embed_seconds;
  plan.plan_seconds = r.plan_seconds;
  plan.min_clearance = r.min_clearance;
  plan.pushed_m = r.pushed_m;
  plan.trajectory = r.trajectory;
  if (!picture.empty() && r.trajectory.size() > 0)
    DrawTrial(picture, s, w, trial, r, name.substr(0, 40) + ": " + EnumName(r.outcome));
  return plan;
}

std::unique_ptr<Stage> MakePlanStage() { return std::make_unique<PlanStage>(); }

}  // namespace ngdf
