// One 500-iteration reach-and-grasp plan with the full-size field (775 -> 8 x 512 -> 6, weight
// norm, random weights) on 1 thread, then two plans at once on 2 threads, and the SDF build of a
// ~2,000-triangle mesh at 100 cells. The peer is shared/bench/peers/plan_loop.py (the original's
// loop on the CPU with the same shapes), run beside it by scripts/bench.sh plan.
//   build/bench/plan_bench [plans]
// Then the recipes' plan through the planner library (planner/grasp_planner.h): the ngdf planner on
// an ensemble of three full-size members in the cloud's revolution axes, the fingers counted
// (table2/base.yaml's keys), the standoff approach, a procedural mug's SDF as the
// obstacle and its vertices as the cloud: median and 95th percentile over the plans, and where
// the time goes, in each field_arithmetic (dense, sparse, sparse_bf16).
// RESULT lines: plan_500it_t1 <s/plan>, plan_500it_2x_t2 <s wall for two>, sdf_build_100 <s>,
// recipe_plan_{median,p95}_t1[_sparse|_sparse_bf16] <s>, recipe_plan_4_restarts_{sequential,batched}_t1 <s>.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "bench/bench_util.h"
#include "core/random.h"
#include "field/model_file.h"
#include "geometry/procedural_shapes.h"
#include "geometry/sdf_grid.h"
#include "planner/grasp_field.h"
#include "planner/grasp_planner.h"
#include "planner/reach_grasp.h"
#include "planner/trajectory_optimizer.h"

using namespace ngdf;

namespace {

// The full-size decoder's weights (random, timing only): the initialiser zeroes the last layer (a
// flat field), so small noise gives the goal a slope.
ParameterVector<float> FullSizeWeights(const MlpConfig& config, uint64_t seed) {
  const MlpLayout layout(config);
  ParameterVector<float> params(layout.parameter_count());
  InitializeMlp(layout, seed, params.data());
  Random random(seed + 10);
  for (int64_t i = 0; i < layout.parameter_count(); ++i) params.data()[i] += float(0.02 * (random.Uniform() - 0.5));
  return params;
}

GraspField FullSizeField() {
  MlpConfig config;
  config.input_dim = 7 + 768;
  config.hidden_width = 512;
  config.hidden_layers = 8;
  config.weight_norm_layers.clear();  // an exported field has its weight norm folded into the weights
  const ParameterVector<float> params = FullSizeWeights(config, 1);
  GraspFieldInfo info;
  info.latent = LatentSource::kZero;
  info.latent_dim = 768;
  return GraspField(config, params, info);
}

struct Scene {
  SdfGrid sdf;
  Obstacle obstacle;
  GraspField field = FullSizeField();
  std::vector<float> latent = std::vector<float>(768);
  Eigen::VectorXd start, end;
  // The mesh scaled so that its grid, like the peer's 0.6 m random grid, holds the arm's reach.
  explicit Scene(TriangleMesh mesh) {
    mesh.vertices *= 4.0;
    SdfOptions options;
    options.min_cells = options.max_cells = 100;
    sdf = BuildSdf(mesh, options);
    obstacle.sdf = &sdf;
    obstacle.object_from_base = Eigen::Translation3d(-0.5, 0, -0.5);
    Random random(3);
    for (float& v : latent) v = float(0.1 * (random.Uniform() - 0.5));
    start.resize(9);
    start << 0, -1.285, 0, -2.356, 0, 1.571, 0.785, 0.04, 0.04;
    end.resize(9);
    end << 0.3, -0.4, 0.2, -2.1, 0.1, 1.7, 0.7, 0.04, 0.04;
  }
};

TrajectorySummary Plan(const Scene& scene) {
  const RobotModel& panda = RobotModel::Panda();
  GraspFieldEvaluator evaluator(scene.field);
  evaluator.SetLatent(scene.latent.data());
  FieldGoal goal(evaluator, Eigen::Isometry3d(Eigen::Translation3d(-0.5, 0, -0.5)));
  TrajectoryOptions options;
  options.iterations = 500;
  TrajectoryOptimizer optimizer(panda, options);
  TrajectoryProblem problem;
  problem.start = scene.start;
  problem.end = scene.end;
  problem.hand_link = panda.Link("panda_hand");
  problem.goal = &goal;
  problem.obstacle = &scene.obstacle;
  return optimizer.Optimize(problem);
}

// The recipes' plan: three members written to `dir` and loaded as the planner loads an export.
struct RecipeScene {
  std::unique_ptr<GraspField> field;
  SdfGrid sdf;
  Obstacle obstacle;
  CloudSample cloud;
  GraspPlannerOptions options;
  explicit RecipeScene(const std::filesystem::path& dir) {
    std::vector<std::filesystem::path> members;
    for (int m = 0; m < 3; ++m) {
      ModelRecord record;
      record.info.frame = PoseFrame::kCloud;
      record.info.cloud_axes = CloudAxes::kRevolution;
      record.info.latent = LatentSource::kZero;
      record.info.latent_dim = 768;
      record.decoder.input_dim = 7 + 768;
      record.decoder.weight_norm_layers.clear();
      record.decoder_params = FullSizeWeights(record.decoder, uint64_t(1 + m));
      members.push_back(dir / ("member_" + std::to_string(m) + ".h5"));
      WriteModelFile(members.back(), record);
    }
    field = LoadPlanningField(members, "plan_bench");
    const TriangleMesh mesh = MakeProceduralObject("mug", 0, 48);
    sdf = BuildSdf(mesh);
    const Eigen::Isometry3d base_from_object(Eigen::Translation3d(0.5, 0, 0.5));
    obstacle.sdf = &sdf;
    obstacle.object_from_base = base_from_object.inverse();
    std::vector<Eigen::Vector3d> points;
    for (int64_t v = 0; v < mesh.num_vertices(); ++v)
      if (mesh.vertices(v, 0) < 0.01) points.push_back(base_from_object * Eigen::Vector3d(mesh.vertices.row(v)));
    cloud = ObservedCloud(points, base_from_object);
    options.finger_collisions = true;
    options.finger_free_waypoints = 5;
    options.finger_epsilon_m = 0.05;
    options.standoff_approach = true;
  }
};

}  // namespace

int main(int argc, char** argv) {
  const int plans = argc > 1 ? std::atoi(argv[1]) : 3;
  std::printf("INFO %s\n", bench::MachineLine().c_str());
  const TriangleMesh mesh = MakeProceduralObject("mug", 0, 120);  // 2,040 triangles
  double t0 = bench::Now();
  SdfOptions sdf_options;
  sdf_options.min_cells = sdf_options.max_cells = 100;
  const SdfGrid sdf = BuildSdf(mesh, sdf_options);
  const double sdf_seconds = bench::Now() - t0;
  std::printf("INFO sdf: %lld triangles, %d x %d x %d cells in %.3f s\n", (long long)mesh.num_faces(), sdf.cells.x(),
              sdf.cells.y(), sdf.cells.z(), sdf_seconds);
  const Scene scene(mesh);
  std::vector<double> times;
  TrajectorySummary last;
  for (int p = 0; p < plans; ++p) {
    t0 = bench::Now();
    last = Plan(scene);
    times.push_back(bench::Now() - t0);
  }
  std::sort(times.begin(), times.end());
  const double median = times[times.size() / 2];
  std::printf("INFO one plan: %s\n", last.BriefReport().c_str());
  std::printf("METRIC share_field %.3f\n", last.goal_seconds / last.total_seconds);
  std::printf("METRIC share_collision %.3f\n", last.obstacle_seconds / last.total_seconds);
  std::printf("METRIC share_rest %.3f\n", 1 - (last.goal_seconds + last.obstacle_seconds) / last.total_seconds);
  std::printf("METRIC ms_per_iteration %.4g ms\n", 1e3 * median / 500);
  t0 = bench::Now();
  std::thread a([&] { Plan(scene); });
  std::thread b([&] { Plan(scene); });
  a.join();
  b.join();
  const double pair = bench::Now() - t0;
  std::printf("METRIC two_plans_scaling %.2fx\n", 2 * median / pair);
  std::printf("RESULT sdf_build_100 %.6g s\n", sdf_seconds);
  std::printf("RESULT plan_500it_t1 %.6g s/plan\n", median);
  std::printf("RESULT plan_500it_2x_t2 %.6g s\n", pair);

  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "ngdf_plan_bench";
  std::filesystem::create_directories(dir);
  const RecipeScene recipe(dir);
  std::filesystem::remove_all(dir);  // the members are loaded
  GraspPlanningProblem problem;
  problem.start = scene.start;
  problem.cloud = &recipe.cloud;
  problem.obstacle = &recipe.obstacle;
  PlanSummary summary;
  const int recipe_plans = std::max(plans, 5);
  for (const FieldArithmetic arithmetic :
       {FieldArithmetic::kDense, FieldArithmetic::kSparse, FieldArithmetic::kSparseBf16}) {
    GraspPlannerOptions options = recipe.options;
    options.field_arithmetic = arithmetic;
    FieldGraspPlanner planner(*recipe.field, options);
    std::vector<double> recipe_times;
    PlanTimings sum;
    for (int p = 0; p < recipe_plans; ++p) {
      problem.sequence = p;
      summary = planner.Plan(problem, Termination{});
      recipe_times.push_back(summary.timings.total_s);
      sum.observe_s += summary.timings.observe_s;
      sum.ik_s += summary.timings.ik_s;
      sum.optimize_s += summary.timings.optimize_s;
      sum.approach_s += summary.timings.approach_s;
      sum.check_s += summary.timings.check_s;
      sum.total_s += summary.timings.total_s;
    }
    std::sort(recipe_times.begin(), recipe_times.end());
    const double recipe_median = recipe_times[recipe_times.size() / 2];
    const double recipe_p95 =
        recipe_times[std::min(recipe_times.size() - 1, size_t(0.95 * double(recipe_times.size())))];
    const std::string name = EnumName(arithmetic);
    const std::string suffix = arithmetic == FieldArithmetic::kDense ? "" : "_" + name;
    std::printf("INFO recipe plan (3 members, standoff approach, fingers counted, field_arithmetic %s): %s\n",
                name.c_str(), summary.BriefReport().c_str());
    std::printf("METRIC recipe%s_share_observe %.3f\n", suffix.c_str(), sum.observe_s / sum.total_s);
    std::printf("METRIC recipe%s_share_optimize %.3f\n", suffix.c_str(), sum.optimize_s / sum.total_s);
    std::printf("METRIC recipe%s_share_approach %.3f\n", suffix.c_str(), sum.approach_s / sum.total_s);
    std::printf("METRIC recipe%s_share_ik_check %.3f\n", suffix.c_str(), (sum.ik_s + sum.check_s) / sum.total_s);
    std::printf("RESULT recipe_plan_median_t1%s %.6g s (%d plans)\n", suffix.c_str(), recipe_median, recipe_plans);
    std::printf("RESULT recipe_plan_p95_t1%s %.6g s\n", suffix.c_str(), recipe_p95);
  }

  // The field's pass for n hand poses: batched (each member's weights read once) against n
  // one-pose passes, the three members of the recipe's field.
  {
    const std::vector<float> latent(768, 0.01f);
    for (const FieldArithmetic arithmetic : {FieldArithmetic::kSparse, FieldArithmetic::kSparseBf16}) {
      GraspFieldEvaluator evaluator(*recipe.field);
      evaluator.SetLatent(latent.data());
      evaluator.SetArithmetic(arithmetic);
      const Eigen::Isometry3d pose(Eigen::Translation3d(0.0, 0.02, 0.1));
      Twist twist;
      const int reps = 200;
      const double t = bench::Now();
      for (int r = 0; r < reps; ++r) evaluator.MeanDistanceWithWristGradient(pose, &twist);
      std::printf("METRIC field_pass_1_pose_%s %.3f ms\n", EnumName(arithmetic), 1e3 * (bench::Now() - t) / reps);
    }
    GraspFieldEvaluator evaluator(*recipe.field);
    evaluator.SetLatent(latent.data());
    for (int n : {1, 2, 4, 8}) {
      std::vector<Eigen::Isometry3d> poses;
      for (int j = 0; j < n; ++j) poses.emplace_back(Eigen::Translation3d(0.01 * j, 0.02, 0.1));
      std::vector<double> distances;
      std::vector<Twist> twists;
      const int reps = 100;
      double t = bench::Now();
      for (int r = 0; r < reps; ++r) evaluator.MeanDistancesWithWristGradients(poses, &distances, &twists);
      const double batched = (bench::Now() - t) / reps;
      t = bench::Now();
      Twist twist;
      for (int r = 0; r < reps; ++r)
        for (const Eigen::Isometry3d& pose : poses) evaluator.MeanDistanceWithWristGradient(pose, &twist);
      const double single = (bench::Now() - t) / reps;
      std::printf("METRIC field_pass_%d_poses batched %.3f ms, one at a time %.3f ms (%.2fx)\n", n, 1e3 * batched,
                  1e3 * single, single / batched);
    }
  }

  // Four restarts, one after another and optimised together (one batched field pass per iteration).
  for (const bool batch : {false, true}) {
    GraspPlannerOptions options = recipe.options;
    options.restarts = 4;
    options.batch_restarts = batch;
    FieldGraspPlanner restarts(*recipe.field, options);
    std::vector<double> times;
    for (int p = 0; p < 3; ++p) {
      problem.sequence = p;
      summary = restarts.Plan(problem, Termination{});
      times.push_back(summary.timings.total_s);
    }
    std::sort(times.begin(), times.end());
    std::printf("INFO recipe plan, 4 restarts%s: %s\n", batch ? " batched" : "", summary.BriefReport().c_str());
    std::printf("RESULT recipe_plan_4_restarts_%s_t1 %.6g s (median of 3)\n", batch ? "batched" : "sequential",
                times[1]);
  }
  return 0;
}
