// Embedding throughput of the VN-PointNet encoder (NDF's sizes): 100 clouds of 1500 points,
// one cloud per thread at a time, with 1 and 2 threads. Goal: 100 clouds in <= 5 s on 2 threads.
//   build/bench/encoder_bench [clouds]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "core/allocator.h"
#include "core/geometry.h"
#include "core/random.h"
#include "models/thread_team.h"
#include "models/vn_encoder.h"

int main(int argc, char** argv) {
  ngdf::KeepLargeAllocationsOnTheHeap();
  using namespace ngdf;
  const int clouds = argc > 1 ? std::atoi(argv[1]) : 100;
  const int64_t points = 1500;
  const VnEncoderLayout layout{VnEncoderConfig{}};
  std::vector<float> params(size_t(layout.parameter_count()));
  InitializeVnEncoder(layout, 0, params.data());
  Random random(1);
  std::vector<std::vector<float>> inputs(static_cast<size_t>(clouds));
  for (auto& cloud : inputs)
    for (int64_t i = 0; i < points; ++i) {
      const Eigen::Vector3d p = UniformInBall(random, 0.08);
      cloud.insert(cloud.end(), {float(p.x()), float(p.y()), float(p.z())});
    }
  std::printf("INFO encoder parameters %lld, %.2f GFLOP per cloud of %lld points (2 x multiply-adds)\n",
              static_cast<long long>(layout.parameter_count()), 2.0 * double(layout.ForwardMacs(points)) / 1e9,
              static_cast<long long>(points));
  for (int threads : {1, 2}) {
    ThreadTeam team(threads);
    std::vector<VnEncoderWorkspace<float>> workspaces(static_cast<size_t>(threads));
    std::vector<float> latents(size_t(clouds * layout.config().latent_dim()));
    const auto start = std::chrono::steady_clock::now();
    team.Run([&](int member) {
      for (int c = member; c < clouds; c += threads)
        VnEncodeInference(layout, params.data(), inputs[size_t(c)].data(), points, workspaces[size_t(member)],
                          latents.data() + size_t(c) * size_t(layout.config().latent_dim()));
    });
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("INFO %d threads: %.1f GFLOP/s\n", threads,
                2.0 * double(layout.ForwardMacs(points)) * clouds / seconds / 1e9);
    std::printf("RESULT embed_%dclouds_t%d_ngdf %.4g s\n", clouds, threads, seconds);
  }
  return 0;
}
