// How far from a positive a pose may be and still pass the shake test: each positive of a
// workdir's queries file (the positives the field was trained on) is moved by Gaussian offsets
// of growing size and tested again with the relabel stage's default options. The level-set
// evaluation's success can be no better than this at its train-set error.
//   build/bench/positive_robustness_bench WORKDIR OBJECT_ID [TRIALS_PER_POSITIVE] [THREADS]
#include <cstdio>
#include <cstdlib>

#include "bench/bench_util.h"
#include "core/random.h"
#include "core/thread_pool.h"
#include "geometry/control_points.h"
#include "geometry/geometry.h"
#include "geometry/gripper.h"
#include "io/object_file.h"
#include "io/queries_file.h"
#include "physics/shake.h"

using namespace ngdf;

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s WORKDIR OBJECT_ID [TRIALS_PER_POSITIVE] [THREADS]\n", argv[0]);
    return 2;
  }
  const std::filesystem::path workdir = argv[1];
  const std::string id = argv[2];
  const int trials = argc > 3 ? std::atoi(argv[3]) : 4;
  const int threads = argc > 4 ? std::atoi(argv[4]) : 2;
  const ObjectRecord object = ReadObjectFile(workdir / "ingest" / (id + ".h5"));
  const QueriesRecord queries = ReadQueriesFile(workdir / "queries" / (id + ".h5"));
  std::printf("%s\n%s: %zu positives, %d offsets each, %d threads\n", bench::MachineLine().c_str(), id.c_str(),
              queries.positives.size(), trials, threads);
  ThreadPool pool(threads);
  std::vector<std::unique_ptr<ShakeTester>> testers(static_cast<size_t>(pool.size()));
  const ShakeTestOptions options;
  // (position sigma m, rotation sigma rad) per level.
  const double levels[][2] = {{0, 0}, {0.0025, 0.025}, {0.005, 0.05}, {0.01, 0.1}};
  for (const auto& level : levels) {
    const int64_t count = int64_t(queries.positives.size()) * (level[0] > 0 ? trials : 1);
    std::vector<int> success(size_t(count), 0);
    std::vector<double> distance(size_t(count), 0);
    const double start = bench::Now();
    pool.ParallelFor(count, [&](int64_t index, int worker) {
      auto& tester = testers[size_t(worker)];
      if (!tester) tester = std::make_unique<ShakeTester>(object.mesh, DefaultFrankaHand(), options);
      const Eigen::Isometry3d& positive = queries.positives[size_t(index % int64_t(queries.positives.size()))];
      Random random(MixSeed(7, uint64_t(index)));
      const Eigen::Vector3d axis_angle(random.Normal(), random.Normal(), random.Normal());
      const Eigen::Vector3d shift(random.Normal(), random.Normal(), random.Normal());
      const Eigen::Matrix3d turn =
          level[1] > 0 ? Eigen::AngleAxisd(level[1] * axis_angle.norm(), axis_angle.normalized()).toRotationMatrix()
                       : Eigen::Matrix3d::Identity();
      const Eigen::Isometry3d moved = MakeIsometry(positive.linear() * turn, positive.translation() + level[0] * shift);
      distance[size_t(index)] = ControlPointDistances(moved, positive).mean();
      success[size_t(index)] = tester->Test(moved).success();
    });
    double mean_distance = 0;
    int held = 0;
    for (int64_t i = 0; i < count; ++i)
      mean_distance += distance[size_t(i)] / double(count), held += success[size_t(i)];
    std::printf("offset sigma %.1f mm / %.1f deg: mean control-point distance %.4f m, %d/%lld hold = %.3f (%.1f s)\n",
                level[0] * 1000, level[1] * 180 / M_PI, mean_distance, held, static_cast<long long>(count),
                double(held) / double(count), bench::Now() - start);
    std::printf("RESULT positive_robustness %s sigma_mm=%.1f success=%.3f distance_m=%.4f\n", id.c_str(),
                level[0] * 1000, double(held) / double(count), mean_distance);
  }
  return 0;
}
