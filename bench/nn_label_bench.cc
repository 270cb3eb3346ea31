// Nearest-grasp labels: 1M random query poses within 0.5 m of Mug_10f6 against its FleX
// positives (about 1300, the peer's G), with 1 and 2 threads, plain and symmetric, checked
// against a double brute force on a prefix. Peer: shared/bench/peers/nn_label.py.
//   build/bench/nn_label_bench [ACRONYM_ROOT] [QUERIES]
#include <sys/resource.h>

#include <cstdio>
#include <cstdlib>

#include "bench/bench_util.h"
#include "core/thread_pool.h"
#include "geometry/geometry.h"
#include "geometry/nearest_grasp.h"

using namespace ngdf;

int main(int argc, char** argv) {
  const std::filesystem::path root =
      argc > 1 && argv[1][0] != 0 ? std::filesystem::path(argv[1]) : bench::DefaultAcronymRoot();
  const int64_t count = argc > 2 ? std::atoll(argv[2]) : 1000000;
  const ObjectRecord mug = bench::LoadAcronymObject(root, "Mug_10f6e09036350e92b3f21f1137c3c347_0.0002682457830986903");
  std::vector<Eigen::Isometry3d> positives;
  for (size_t g = 0; g < mug.object_from_grasp.size(); ++g)
    if (mug.source_labels[g]) positives.push_back(mug.object_from_grasp[g]);
  Random random(0);
  std::vector<Eigen::Isometry3d> queries(static_cast<size_t>(count));
  for (auto& q : queries) q = MakeIsometry(UniformRotation(random), UniformInBall(random, 0.5));
  std::printf("%s\n", bench::MachineLine().c_str());
  std::printf("queries %lld, positives %zu (Mug_10f6 FleX)\n", static_cast<long long>(count), positives.size());
  for (bool symmetric : {false, true}) {
    const NearestGraspIndex index(positives, symmetric);
    for (int threads : {1, 2}) {
      ThreadPool pool(threads);
      std::vector<NearestGrasp> results(queries.size());
      const double start = bench::Now();
      index.FindAll(queries, results, &pool);
      const double seconds = bench::Now() - start;
      // Check a prefix against a double brute force.
      const int check = 2000;
      int agree = 0;
      double worst = 0;
      for (int i = 0; i < check; ++i) {
        double best = 1e30;
        int32_t best_index = -1;
        for (size_t g = 0; g < positives.size(); ++g) {
          double d = ControlPointDistances(queries[size_t(i)], positives[g]).mean();
          if (symmetric) d = std::min(d, SymmetricControlPointDistances(queries[size_t(i)], positives[g]).mean());
          if (d < best) best = d, best_index = int32_t(g);
        }
        agree += best_index == results[size_t(i)].index;
        worst = std::max(worst, std::abs(results[size_t(i)].mean() - best));
      }
      struct rusage usage;
      getrusage(RUSAGE_SELF, &usage);
      std::printf(
          "%s threads=%d: %.3f s, %.0f queries/s; first %d: index agreement %.4f, max |d - d_ref| %.2g; "
          "%lld exact rechecks; peak RSS %.0f MiB\n",
          symmetric ? "symmetric" : "plain    ", threads, seconds, count / seconds, check, agree / double(check), worst,
          static_cast<long long>(index.exact_rechecks()), usage.ru_maxrss / 1024.0);
      std::printf("RESULT nnlabel_ngdf_%s_Q%lld_G%zu_t%d %.6g queries/s\n", symmetric ? "symmetric" : "plain",
                  static_cast<long long>(count), positives.size(), threads, count / seconds);
    }
  }
  return 0;
}
