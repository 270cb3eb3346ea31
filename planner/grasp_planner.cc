#include "planner/grasp_planner.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/error.h"
#include "core/progress.h"
#include "core/random.h"
#include "geometry/geometry.h"
#include "geometry/gripper.h"
#include "planner/observation.h"
#include "planner/reach_grasp.h"
#include "robot/inverse_kinematics.h"

namespace ngdf {

namespace {

using Clock = std::chrono::steady_clock;

// The trajectory optimiser's settings for a field planner (update rule as configured) or for
// O1's fixed goal (`fixed_goal`: plain steps, the five standoffs held).
TrajectoryOptions OptimizerOptions(const GraspPlannerOptions& o, UpdateRule update, bool fixed_goal) {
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
  t.update = update;
  if (fixed_goal) {
    t.update = UpdateRule::kPlain;
    t.fixed_tail = int(GoalSetOptions().standoffs.size());  // the standoffs, held by the goal-set projection
    t.goal_tolerance = 1e-4;
  }
  return t;
}

void CheckProblem(const GraspPlanningProblem& problem, const std::string& planner) {
  const int dof = Panda().model.dof();
  NGDF_CHECK_INPUT(problem.start.size() == dof, planner << ": the start needs " << dof
                                                        << " joint values (7 arm joints, 2 fingers), got "
                                                        << problem.start.size());
  NGDF_CHECK_INPUT(problem.start.allFinite(), planner << ": the start configuration has a NaN or infinite value");
}

// The kept plan's judgement by the planner's own thresholds (the header's order of statuses).
void Judge(const GraspPlannerOptions& options, bool field_planner, PlanSummary* s) {
  char text[200];
  if (s->optimizer_stop == SolverStatus::kCancelled) {
    s->status = GraspPlanStatus::kCancelled;
    s->message = "cancelled";
  } else if (!s->within_limits) {
    s->status = GraspPlanStatus::kJointLimits;
    s->message = "a waypoint lies outside the joint limits";
  } else if (s->min_clearance < -options.max_penetration_m) {
    s->status = GraspPlanStatus::kInCollision;
    std::snprintf(text, sizeof(text), "the motion enters the obstacle %.4f m deep (max_penetration_m %.4f)",
                  -s->min_clearance, options.max_penetration_m);
    s->message = text;
  } else if (field_planner && !(s->field_distance <= options.max_field_distance_m)) {
    s->status =
        s->optimizer_stop == SolverStatus::kTimeLimit ? GraspPlanStatus::kTimeLimit : GraspPlanStatus::kNotConverged;
    std::snprintf(text, sizeof(text),
                  "the final hand pose is %.4f m from a grasp by the field (max_field_distance_m %.4f)",
                  s->field_distance, options.max_field_distance_m);
    s->message = text;
  } else {
    s->status = GraspPlanStatus::kSuccess;
    s->message.clear();
  }
}

// The final trajectory's summary fields and the dense check (every planner's last step).
void Finish(const GraspPlanningProblem& problem, const GraspPlannerOptions& options, const TrajectorySummary& last,
            bool field_planner, RobotData* data, Clock::time_point begin, PlanSummary* s) {
  const auto clock = Clock::now();
  const PlanningRobot& robot = Panda();
  s->trajectory = last.trajectory;
  s->costs = last.final;
  s->within_limits = last.within_limits;
  s->optimizer_stop = last.status;
  ForwardKinematics(robot.model, s->trajectory.bottomRows(1).transpose(), data);
  s->base_from_hand = data->base_from_link[size_t(robot.hand)];
  if (problem.obstacle)
    s->min_clearance = MotionClearance(*problem.obstacle, problem.start, s->trajectory, options, data);
  if (problem.cloud) s->closing_points = PointsBetweenPads(*problem.cloud, s->base_from_hand);
  s->timings.check_s += SecondsSince(clock);
  Judge(options, field_planner, s);
  s->timings.total_s = SecondsSince(begin);
}

bool Expired(const Termination& termination) {
  return (termination.cancel && termination.cancel->IsCancelled()) || Clock::now() >= termination.deadline;
}

// Whether plan a (with final costs ca) is kept over plan b: free of collisions first, then the
// lower goal cost.
bool BetterPlan(const CostBreakdown& ca, const CostBreakdown& cb) {
  if ((ca.collisions == 0) != (cb.collisions == 0)) return ca.collisions == 0;
  return ca.goal < cb.goal;
}

// The turn of restart k's initial IK target (the identity for the first): restart_angle_deg about
// an axis drawn from the problem's own stream.
Eigen::Matrix3d RestartTurn(const GraspPlanningProblem& problem, double angle_deg, int k) {
  if (k == 0) return Eigen::Matrix3d::Identity();
  Random random(MixSeed(problem.seed ^ 0x7265737461727400ULL, uint64_t(problem.sequence) * 1024 + uint64_t(k)));
  Eigen::Vector3d axis(random.Normal(), random.Normal(), random.Normal());
  axis.normalize();
  return Eigen::AngleAxisd(angle_deg * M_PI / 180, axis).toRotationMatrix();
}

// The field's final grasp reached as O1 reaches its goal: IK at the standoffs behind it (seeded
// from the plan's last waypoint), then steps of O1's optimiser with them held. Leaves the plan
// as it is when a standoff has no IK solution.
void ApproachFromStandoffs(const GraspPlanningProblem& problem, const GraspPlannerOptions& options,
                           const Termination& termination, RobotData* data, TrajectorySummary* plan, int* iterations) {
  const PlanningRobot& robot = Panda();
  GoalSetOptions standoffs;
  standoffs.ik.limit_padding = 0.2;
  const int k = int(standoffs.standoffs.size());
  const Eigen::VectorXd grasp_q = plan->trajectory.bottomRows(1).transpose();
  ForwardKinematics(robot.model, grasp_q, data);
  const Eigen::Isometry3d base_from_hand = data->base_from_link[size_t(robot.hand)];
  TrajectoryProblem approach;
  if (!SolveStandoffs(robot.model, robot.hand, base_from_hand, grasp_q, standoffs, data, &approach.tail)) return;
  approach.start = problem.start;
  approach.end = grasp_q;
  approach.hand_link = robot.hand;
  approach.obstacle = problem.obstacle;
  approach.initial = plan->trajectory;
  approach.initial.bottomRows(k) = approach.tail;
  TrajectoryOptions o = OptimizerOptions(options, UpdateRule::kPlain, true);
  o.iterations = int(options.standoff_iterations);
  TrajectoryOptimizer optimizer(robot.model, o);
  *plan = optimizer.Optimize(approach, termination.cancel, termination.deadline);
  *iterations += plan->iterations;
}

}  // namespace

std::string GraspPlannerOptions::Check(const std::string& prefix) const {
  const auto bad = [&](const std::string& key, const std::string& what) { return prefix + key + " " + what; };
  if (iterations < 1) return bad("iterations", "must be at least 1");
  if (!(step_size > 0)) return bad("step_size", "must be positive");
  if (!(step_decay > 0 && step_decay <= 1)) return bad("step_decay", "must be in (0, 1]");
  if (!(smoothness_weight >= 0) || !std::isfinite(smoothness_weight)) return bad("smoothness_weight", "must be >= 0");
  if (!(goal_weight >= 0) || !std::isfinite(goal_weight)) return bad("goal_weight", "must be >= 0");
  if (!(obstacle_weight >= 0) || !std::isfinite(obstacle_weight)) return bad("obstacle_weight", "must be >= 0");
  if (!std::isfinite(ik_standoff_m)) return bad("ik_standoff_m", "must be finite");
  if (standoff_iterations < 1) return bad("standoff_iterations", "must be at least 1");
  if (finger_free_waypoints < 0 || finger_free_waypoints > TrajectoryOptions().waypoints)
    return bad("finger_free_waypoints",
               "must be in [0, " + std::to_string(TrajectoryOptions().waypoints) + "] (the trajectory's waypoints)");
  if (!(finger_epsilon_m >= 0) || !std::isfinite(finger_epsilon_m)) return bad("finger_epsilon_m", "must be >= 0");
  if (!(clearance_weight >= 0) || !(clearance_margin_m >= 0) || !std::isfinite(clearance_weight) ||
      !std::isfinite(clearance_margin_m))
    return prefix + "clearance_weight and " + prefix + "clearance_margin_m must be >= 0";
  if (restarts < 1 || restarts > 1000) return bad("restarts", "must be in [1, 1000]");
  if (!(restart_angle_deg >= 0 && restart_angle_deg <= 180)) return bad("restart_angle_deg", "must be in [0, 180]");
  if (!(max_field_distance_m > 0)) return bad("max_field_distance_m", "must be positive (m)");
  if (!(max_penetration_m >= 0) || !std::isfinite(max_penetration_m))
    return bad("max_penetration_m", "must be >= 0 (m)");
  if (check_substeps < 1 || check_substeps > 100) return bad("check_substeps", "must be in [1, 100]");
  if (!(time_budget_s >= 0) || !std::isfinite(time_budget_s)) return bad("time_budget_s", "must be >= 0 (s; 0 = none)");
  return "";
}

Termination Termination::WithBudget(double seconds, const CancellationToken* cancel) {
  Termination t;
  t.cancel = cancel;
  if (seconds > 0)
    t.deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
  return t;
}

std::string PlanSummary::BriefReport() const {
  std::ostringstream out;
  out << planner << ": " << EnumName(status);
  if (!message.empty()) out << " (" << message << ")";
  out << ", field distance " << field_distance << " m, clearance " << min_clearance << " m, " << restarts
      << " plan(s), " << iterations << " iterations (" << EnumName(optimizer_stop) << "), " << timings.total_s
      << " s (observe " << timings.observe_s << ", ik " << timings.ik_s << ", optimise " << timings.optimize_s
      << ", approach " << timings.approach_s << ", check " << timings.check_s << ")";
  return out.str();
}

PlanningRobot::PlanningRobot() : model(RobotModel::Panda()) {
  hand = model.Link("panda_hand");
  spheres = BodySpheres(model, {model.Link("panda_leftfinger"), model.Link("panda_rightfinger")});
}

const PlanningRobot& Panda() {
  static const PlanningRobot robot;
  return robot;
}

double MotionClearance(const Obstacle& obstacle, const Eigen::VectorXd& start, const Eigen::MatrixXd& trajectory,
                       const GraspPlannerOptions& options, RobotData* data) {
  const PlanningRobot& robot = Panda();
  const int waypoints = int(trajectory.rows());
  const int substeps = int(options.check_substeps);
  double clearance = 1.0;
  Eigen::VectorXd previous = start;
  for (int t = 0; t < waypoints; ++t) {
    const Eigen::VectorXd next = trajectory.row(t).transpose();
    const bool fingers = options.finger_collisions && t < waypoints - int(options.finger_free_waypoints);
    for (int k = 1; k <= substeps; ++k)
      clearance = std::min(
          clearance, ConfigurationClearance(robot.model, robot.spheres, obstacle,
                                            previous + (next - previous) * (double(k) / substeps), fingers, data));
    previous = next;
  }
  return clearance;
}

int64_t PointsBetweenPads(const CloudSample& cloud, const Eigen::Isometry3d& base_from_hand) {
  const FrankaHand& hand = DefaultFrankaHand();
  const Eigen::Isometry3d hand_from_base = base_from_hand.inverse();
  int64_t count = 0;
  for (int64_t i = 0; i < cloud.points.rows(); ++i) {
    const Eigen::Vector3d q =
        hand_from_base * (cloud.cloud_mean + Eigen::Vector3d(cloud.points.row(i).cast<double>().transpose()));
    count += std::abs(q.x()) < 0.5 * hand.max_opening && std::abs(q.y()) < hand.pad_half_extents.y() &&
             std::abs(q.z() - hand.pad_box_center_z) < hand.pad_half_extents.z();
  }
  return count;
}

SweptRobot SweepMotion(const Eigen::VectorXd& start, const Eigen::MatrixXd& trajectory, RobotData* data) {
  const PlanningRobot& robot = Panda();
  SweptRobot swept;
  for (int t = -1; t < trajectory.rows(); ++t) {
    const Eigen::VectorXd q = t < 0 ? start : Eigen::VectorXd(trajectory.row(t).transpose());
    ForwardKinematics(robot.model, q, data);
    swept.base_from_grasp.push_back(data->base_from_link[size_t(robot.hand)] * HandFromGrasp());
    std::vector<Eigen::Vector4d> arm;
    for (const BodySphere& sphere : robot.spheres) {
      if (sphere.finger || sphere.link == robot.hand) continue;
      Eigen::Vector4d v;
      v << data->base_from_link[size_t(sphere.link)] * sphere.center, sphere.radius;
      arm.push_back(v);
    }
    swept.arm_spheres.push_back(std::move(arm));
  }
  return swept;
}

std::vector<std::vector<Eigen::Vector4d>> RobotSpheresAt(const Eigen::MatrixXd& trajectory,
                                                         const std::vector<int>& rows, RobotData* data) {
  const PlanningRobot& robot = Panda();
  std::vector<std::vector<Eigen::Vector4d>> out;
  for (int k : rows) {
    NGDF_CHECK(k >= 0 && k < trajectory.rows(), "RobotSpheresAt: row " << k << " of " << trajectory.rows());
    ForwardKinematics(robot.model, trajectory.row(k).transpose(), data);
    std::vector<Eigen::Vector4d> spheres;
    for (const BodySphere& b : robot.spheres) {
      Eigen::Vector4d v;
      v << data->base_from_link[size_t(b.link)] * b.center, b.radius;
      spheres.push_back(v);
    }
    out.push_back(std::move(spheres));
  }
  return out;
}

std::unique_ptr<GraspField> LoadPlanningField(const std::vector<std::filesystem::path>& paths,
                                              const std::string& what) {
  NGDF_CHECK_INPUT(!paths.empty(), what << ": no field given");
  for (const std::filesystem::path& p : paths)
    NGDF_CHECK_INPUT(std::filesystem::exists(p), what << ": " << p.string() << " does not exist");
  auto field = std::make_unique<GraspField>(GraspField::LoadEnsemble(paths));
  NGDF_CHECK_INPUT(field->info().latent != LatentSource::kCached || field->has_encoder(),
                   paths[0].string() << ": latent 'cached' but the file has no encoder to embed a new cloud");
  return field;
}

CloudSample ObservedCloud(const std::vector<Eigen::Vector3d>& base_points, const Eigen::Isometry3d& base_from_object) {
  NGDF_CHECK_INPUT(!base_points.empty(), "the observed cloud has no points");
  CloudSample cloud;
  cloud.world_from_object = base_from_object;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < base_points.size(); ++i) {
    NGDF_CHECK_INPUT(base_points[i].allFinite(), "the observed cloud's point " << i << " is not finite");
    sum += base_points[i];
  }
  cloud.cloud_mean = sum / double(base_points.size());
  cloud.points.resize(int64_t(base_points.size()), 3);
  for (size_t i = 0; i < base_points.size(); ++i)
    cloud.points.row(int64_t(i)) = (base_points[i] - cloud.cloud_mean).cast<float>().transpose();
  return cloud;
}

bool FieldNeedsObjectPose(const GraspField& field) {
  return field.info().frame == PoseFrame::kObject || field.info().cloud_axes == CloudAxes::kObject;
}

FieldView ObserveForPlanning(const GraspField& field, const CloudSample& cloud,
                             const std::optional<Eigen::Isometry3d>& base_from_object) {
  const bool object_axes = FieldNeedsObjectPose(field);
  NGDF_CHECK_INPUT(!object_axes || base_from_object, "the field is in the object's axes (frame "
                                                         << EnumName(field.info().frame) << ", cloud_axes "
                                                         << EnumName(field.info().cloud_axes)
                                                         << "): the problem needs the object's pose");
  CloudSample seen = cloud;
  if (base_from_object) seen.world_from_object = *base_from_object;
  const CloudObservation observed = ObserveCloud(field, field.info().frame == PoseFrame::kCloud ? &seen : nullptr);
  FieldView view;
  view.latent = observed.latent;
  view.points = observed.points;
  view.network_from_base = field.info().frame == PoseFrame::kObject
                               ? Eigen::Isometry3d(observed.network_from_object * seen.world_from_object.inverse())
                               : observed.network_from_world;
  return view;
}

FieldGraspPlanner::FieldGraspPlanner(const GraspField& field, const GraspPlannerOptions& options,
                                     FieldPlannerConfig config)
    : field_(field), options_(options), config_(std::move(config)), evaluator_(field), data_(Panda().model) {
  if (const std::string message = options_.Check(""); !message.empty()) throw InputError(config_.name + ": " + message);
  evaluator_.SetArithmetic(options_.field_arithmetic);
}

PlanSummary FieldGraspPlanner::Plan(const GraspPlanningProblem& problem, const Termination& termination) {
  const auto begin = Clock::now();
  CheckProblem(problem, config_.name);
  const PlanningRobot& robot = Panda();
  PlanSummary summary;
  summary.planner = config_.name;
  FieldView observed;
  const FieldView* view = problem.view;
  if (!view) {
    NGDF_CHECK_INPUT(problem.cloud != nullptr, config_.name << ": the problem has neither a cloud nor a field view");
    observed = ObserveForPlanning(field_, *problem.cloud, problem.base_from_object);
    view = &observed;
    summary.timings.observe_s = SecondsSince(begin);
  }
  NGDF_CHECK_INPUT(view->latent.size() == size_t(field_.info().latent_dim),
                   config_.name << ": the view's latent has " << view->latent.size() << " values, the field takes "
                                << field_.info().latent_dim);
  NGDF_CHECK_INPUT(!config_.initial_ik || problem.cloud != nullptr,
                   config_.name << ": the initial IK needs the cloud's mean (the problem has no cloud)");
  evaluator_.SetLatent(view->latent.data());
  FieldGoal goal(evaluator_, view->network_from_base);
  goal.SetClearance(&view->points, options_.clearance_weight, options_.clearance_margin_m);
  TrajectoryProblem trajectory;
  trajectory.start = problem.start;
  trajectory.end = problem.start;
  trajectory.hand_link = robot.hand;
  trajectory.goal = &goal;
  trajectory.obstacle = problem.obstacle;
  ForwardKinematics(robot.model, problem.start, &data_);
  const Eigen::Isometry3d base_from_start_hand = data_.base_from_link[size_t(robot.hand)];
  const int restarts = config_.initial_ik ? int(options_.restarts) : 1;
  const TrajectoryOptions trajectory_options = OptimizerOptions(options_, config_.update, false);
  TrajectorySummary best;
  bool have_best = false;
  const auto keep = [&](TrajectorySummary plan, bool ik_ok) {
    summary.iterations += plan.iterations;
    ++summary.restarts;
    if (!have_best || BetterPlan(plan.final, best.final)) {
      best = std::move(plan);
      summary.ik_ok = ik_ok;
      have_best = true;
    }
  };
  // Restart k's end configuration: the initial IK of the turned target (false: no solution).
  const auto initial_ik = [&](int k, Eigen::VectorXd* end) {
    const auto ik_clock = Clock::now();
    Eigen::Isometry3d turned = base_from_start_hand;
    turned.linear() = RestartTurn(problem, options_.restart_angle_deg, k) * base_from_start_hand.linear();
    const Eigen::Isometry3d target = InitialIkTarget(turned, problem.cloud->cloud_mean, options_.ik_standoff_m);
    IkOptions ik;
    ik.limit_padding = 0.2;
    const IkResult solved = SolveIk(robot.model, robot.hand, target, problem.start, ik, &data_);
    summary.timings.ik_s += SecondsSince(ik_clock);
    *end = solved.q;
    return solved.success;
  };
  if (options_.batch_restarts && restarts > 1) {
    std::vector<TrajectoryProblem> batch;
    std::vector<bool> ik_ok;
    for (int k = 0; k < restarts; ++k) {
      const bool solved = initial_ik(k, &trajectory.end);
      if (!solved && k > 0) continue;  // as below: a failed IK seeds only the first plan
      batch.push_back(trajectory);
      ik_ok.push_back(solved);
    }
    const auto optimize_clock = Clock::now();
    std::vector<TrajectorySummary> plans = TrajectoryOptimizer::OptimizeTogether(
        robot.model, trajectory_options, batch, goal, termination.cancel, termination.deadline);
    summary.timings.optimize_s += SecondsSince(optimize_clock);
    for (size_t k = 0; k < plans.size(); ++k) keep(std::move(plans[k]), ik_ok[k]);
  } else {
    for (int k = 0; k < restarts; ++k) {
      if (k > 0 && Expired(termination)) break;
      bool ik_ok = true;
      if (config_.initial_ik) {
        ik_ok = initial_ik(k, &trajectory.end);  // as the original: a failed IK still seeds the first plan
        if (!ik_ok && k > 0) continue;
      }
      const auto optimize_clock = Clock::now();
      TrajectoryOptimizer optimizer(robot.model, trajectory_options);
      TrajectorySummary plan = optimizer.Optimize(trajectory, termination.cancel, termination.deadline);
      summary.timings.optimize_s += SecondsSince(optimize_clock);
      keep(std::move(plan), ik_ok);
      if (best.status == SolverStatus::kCancelled) break;
    }
  }
  if (options_.standoff_approach && best.status != SolverStatus::kCancelled) {
    const auto approach_clock = Clock::now();
    ApproachFromStandoffs(problem, options_, termination, &data_, &best, &summary.iterations);
    summary.timings.approach_s = SecondsSince(approach_clock);
  }
  // The planner's own field at the final hand pose.
  const auto check_clock = Clock::now();
  ForwardKinematics(robot.model, best.trajectory.bottomRows(1).transpose(), &data_);
  Twist unused;
  FieldGoal distance(evaluator_, view->network_from_base);
  summary.field_distance = distance.Evaluate(data_.base_from_link[size_t(robot.hand)], &unused);
  if (field_.members() > 1) {
    const std::vector<double> members = evaluator_.MemberDistances(
        view->network_from_base * data_.base_from_link[size_t(robot.hand)] * HandFromGrasp());
    summary.member_spread =
        *std::max_element(members.begin(), members.end()) - *std::min_element(members.begin(), members.end());
  }
  summary.timings.check_s += SecondsSince(check_clock);
  Finish(problem, options_, best, true, &data_, begin, &summary);
  return summary;
}

KnownGraspPlanner::KnownGraspPlanner(const GraspPlannerOptions& options) : options_(options), data_(Panda().model) {
  if (const std::string message = options_.Check(""); !message.empty()) throw InputError("o1: " + message);
}

PlanSummary KnownGraspPlanner::Plan(const GraspPlanningProblem& problem, const Termination& termination) {
  const auto begin = Clock::now();
  CheckProblem(problem, "o1");
  const PlanningRobot& robot = Panda();
  PlanSummary summary;
  summary.planner = "o1";
  GoalSetOptions goals;
  goals.ik.limit_padding = 0.2;
  Random random(MixSeed(problem.seed, uint64_t(problem.sequence)));
  const std::vector<GoalCandidate> candidates = KnownGraspGoals(
      robot.model, robot.hand, problem.known_grasps, problem.start, problem.obstacle, robot.spheres, goals, random);
  summary.timings.ik_s = SecondsSince(begin);
  if (candidates.empty()) {
    summary.status = GraspPlanStatus::kNoIk;
    summary.message = problem.known_grasps.empty() ? "the problem has no known grasps"
                                                   : "none of the " + std::to_string(problem.known_grasps.size()) +
                                                         " known grasps has IK at its standoffs clear of the obstacle";
    summary.timings.total_s = SecondsSince(begin);
    return summary;
  }
  summary.ik_ok = true;
  TrajectoryProblem trajectory;
  trajectory.start = problem.start;
  trajectory.end = candidates[0].standoff_q.bottomRows(1).transpose();
  trajectory.hand_link = robot.hand;
  trajectory.obstacle = problem.obstacle;
  trajectory.tail = candidates[0].standoff_q;
  const auto optimize_clock = Clock::now();
  TrajectoryOptimizer optimizer(robot.model, OptimizerOptions(options_, UpdateRule::kPlain, true));
  const TrajectorySummary plan = optimizer.Optimize(trajectory, termination.cancel, termination.deadline);
  summary.timings.optimize_s = SecondsSince(optimize_clock);
  summary.iterations = plan.iterations;
  summary.restarts = 1;
  Finish(problem, options_, plan, false, &data_, begin, &summary);
  return summary;
}

std::vector<std::string> GraspPlannerNames() { return {"ngdf", "ngdf_known_axes", "o1", "no_adam", "no_initial_ik"}; }

std::unique_ptr<GraspPlanner> MakeGraspPlanner(const std::string& name, const GraspField* field,
                                               const GraspPlannerOptions& options) {
  if (name == "o1") return std::make_unique<KnownGraspPlanner>(options);
  FieldPlannerConfig config;
  config.name = name;
  if (name == "no_adam") {
    config.update = UpdateRule::kPlain;
  } else if (name == "no_initial_ik") {
    config.initial_ik = false;
  } else if (name != "ngdf" && name != "ngdf_known_axes") {
    std::string names;
    for (const std::string& n : GraspPlannerNames()) names += (names.empty() ? "" : ", ") + n;
    throw InputError("planner '" + name + "' is not one of " + names);
  }
  NGDF_CHECK_INPUT(field != nullptr, "planner " << name << " needs a grasp field");
  return std::make_unique<FieldGraspPlanner>(*field, options, config);
}

}  // namespace ngdf
