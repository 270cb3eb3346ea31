// Render benchmark: merged 4-view clouds with farthest point sampling per second on Mug_10f6,
// with 1 and 2 threads, and FPS alone on the peer's input (1500 of 20,000 uniform points).
//   build/bench/render_bench [ACRONYM_ROOT] [CLOUDS]
#include <cstdio>
#include <cstdlib>

#include "bench/bench_util.h"
#include "core/thread_pool.h"
#include "rendering/cloud_render.h"

using namespace ngdf;

int main(int argc, char** argv) {
  const std::filesystem::path root =
      argc > 1 && argv[1][0] != 0 ? std::filesystem::path(argv[1]) : bench::DefaultAcronymRoot();
  const int clouds = argc > 2 ? std::atoi(argv[2]) : 200;
  const ObjectRecord mug = bench::LoadAcronymObject(root, "Mug_10f6e09036350e92b3f21f1137c3c347_0.0002682457830986903");
  RenderOptions options;
  const std::vector<CameraModel> cameras = options.Cameras();
  std::printf("%s\n", bench::MachineLine().c_str());
  std::printf("object Mug_10f6: %lld faces; %d clouds of %d points from %zu cameras %dx%d\n",
              static_cast<long long>(mug.mesh.num_faces()), clouds, options.points, cameras.size(), options.width,
              options.height);
  for (int threads : {1, 2}) {
    ThreadPool pool(threads);
    std::vector<CloudSample> samples(static_cast<size_t>(clouds));
    const double start = bench::Now();
    pool.ParallelFor(clouds, [&](int64_t s, int) {
      samples[size_t(s)] = RenderCloudSample(mug, options, cameras, SampleSeed(0, mug.object_id, int(s)));
    });
    const double seconds = bench::Now() - start;
    double merged = 0;
    for (const auto& sample : samples) merged += sample.merged_points;
    std::printf("render+fps threads=%d: %.1f clouds/s (%.2f ms/cloud, mean %.0f merged points)\n", threads,
                clouds / seconds, 1e3 * seconds / clouds * threads, merged / clouds);
    std::printf("RESULT render_clouds_per_s_t%d %.2f clouds/s\n", threads, clouds / seconds);
  }
  // FPS alone, on the same input as shared/bench/peers/fps.py: uniform in a 0.2 m cube.
  Random random(0);
  PointsF points(20000, 3);
  for (int64_t i = 0; i < points.rows(); ++i)
    for (int d = 0; d < 3; ++d) points(i, d) = float(random.Uniform(-0.1, 0.1));
  const int repeats = 20;
  const double start = bench::Now();
  size_t checksum = 0;
  for (int r = 0; r < repeats; ++r) checksum += size_t(FarthestPointSample(points, 1500, 0).back());
  const double per_cloud = (bench::Now() - start) / repeats;
  std::printf("fps 1500 of 20000, 1 thread: %.4f s/cloud (checksum %zu)\n", per_cloud, checksum);
  std::printf("RESULT fps_ngdf_N20000_K1500_t1 %.5f s/cloud\n", per_cloud);
  return 0;
}
