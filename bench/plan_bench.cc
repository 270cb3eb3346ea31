// One 500-iteration reach-and-grasp plan with the full-size field (775 -> 8 x 512 -> 6, weight
// norm, random weights) on 1 thread, then two plans at once on 2 threads, and the SDF build of a
// ~2,000-triangle mesh at 100 cells. The peer is shared/bench/peers/plan_loop.py (the original's
// loop on the CPU with the same shapes), run beside it by scripts/bench.sh plan.
//   build/bench/plan_bench [plans]
// RESULT lines: plan_500it_t1 <s/plan>, plan_500it_2x_t2 <s wall for two>, sdf_build_100 <s>.
#include <cstdio>
#include <cstdlib>
#include <thread>
#include <vector>

#include "bench/bench_util.h"
#include "core/random.h"
#include "planner/grasp_field.h"
#include "planner/reach_grasp.h"
#include "planner/sdf_grid.h"
#include "planner/trajectory_optimizer.h"
#include "stages/ingest/procedural_shapes.h"

using namespace ngdf;

namespace {

GraspField FullSizeField() {
  MlpConfig config;
  config.input_dim = 7 + 768;
  config.hidden_width = 512;
  config.hidden_layers = 8;
  config.weight_norm_layers.clear();  // an exported field has its weight norm folded into the weights
  const MlpLayout layout(config);
  ParameterVector<float> params(layout.parameter_count());
  InitializeMlp(layout, 1, params.data());
  // The initialiser zeroes the last layer (a flat field); small noise gives the goal a slope.
  Random random(11);
  for (int64_t i = 0; i < layout.parameter_count(); ++i) params.data()[i] += float(0.02 * (random.Uniform() - 0.5));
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
  return 0;
}
