// Throughput of the VN-PointNet encoder (NDF's sizes), one cloud of 1500 points per thread at a
// time, with 1 and 2 threads:
//   embedding: 100 clouds, goal <= 5 s on 2 threads;
//   training: forward with caches, the occupancy decoder on 1500 points, BCE and both backward
//   passes, as one pretraining sample, with float and with bfloat16 encoder products; goal >= 15
//   clouds/s on 2 threads;
//   training the small encoder of recipes/category/base.yaml and pretrain/acronym_small.yaml
//   (hidden 32, 64 latent 3-vectors, 3 blocks; decoder 128 wide, 3 blocks), float products.
//   build/bench/encoder_bench [clouds] [training clouds]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "core/allocator.h"
#include "core/progress.h"
#include "core/random.h"
#include "geometry/geometry.h"
#include "models/occupancy_decoder.h"
#include "models/thread_team.h"
#include "models/vn_encoder.h"

namespace {
using namespace ngdf;

void Embed(const VnEncoderLayout& layout, const std::vector<float>& params,
           const std::vector<std::vector<float>>& inputs, int64_t points) {
  const int clouds = int(inputs.size());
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
    const double seconds = SecondsSince(start);
    std::printf("INFO %d threads: %.1f GFLOP/s\n", threads,
                2.0 * double(layout.ForwardMacs(points)) * clouds / seconds / 1e9);
    std::printf("RESULT embed_%dclouds_t%d_ngdf %.4g s\n", clouds, threads, seconds);
  }
}

// One pretraining sample per cloud (PretrainSlotGradients' inner loop): encoder forward with
// caches, occupancy logits of `points` queries, BCE, decoder and encoder backward into one
// gradient buffer per thread. Reports the encoder's share of the time on one thread.
void Train(const VnEncoderLayout& layout, const OccupancyDecoderConfig& decoder_config, const char* encoder_name,
           const std::vector<float>& params, const std::vector<std::vector<float>>& inputs, int64_t points, bool bf16) {
  const OccupancyDecoderLayout decoder{decoder_config};
  std::vector<float> decoder_params(size_t(decoder.parameter_count()));
  InitializeOccupancyDecoder(decoder, 1, decoder_params.data());
  std::vector<int8_t> labels(static_cast<size_t>(points));
  for (int64_t i = 0; i < points; ++i) labels[size_t(i)] = int8_t(i % 5 == 0);
  const int clouds = int(inputs.size());
  for (int threads : {1, 2}) {
    ThreadTeam team(threads);
    std::vector<VnEncoderWorkspace<float>> encoder_ws(static_cast<size_t>(threads));
    std::vector<OccupancyDecoderWorkspace<float>> decoder_ws(static_cast<size_t>(threads));
    std::vector<double> encoder_seconds(static_cast<size_t>(threads), 0.0);
    const auto start = std::chrono::steady_clock::now();
    team.Run([&](int member) {
      std::vector<float> grads(size_t(layout.parameter_count())), decoder_grads(decoder_params.size());
      std::vector<float> latent(size_t(layout.config().latent_dim())), latent_grad(latent.size());
      std::vector<float> logits(static_cast<size_t>(points)), logit_grads(logits.size());
      auto& ews = encoder_ws[size_t(member)];
      ews.bf16_products = bf16;
      auto& dws = decoder_ws[size_t(member)];
      for (int c = member; c < clouds; c += threads) {
        const float* cloud = inputs[size_t(c)].data();
        auto mark = std::chrono::steady_clock::now();
        VnEncodeForward(layout, params.data(), cloud, points, ews, latent.data());
        encoder_seconds[size_t(member)] += SecondsSince(mark);
        OccupancyForward(decoder, decoder_params.data(), latent.data(), cloud, points, dws, logits.data());
        BinaryCrossEntropyWithLogits(logits.data(), labels.data(), points, logit_grads.data());
        OccupancyBackward(decoder, decoder_params.data(), dws, logit_grads.data(), decoder_grads.data(),
                          latent_grad.data());
        mark = std::chrono::steady_clock::now();
        VnEncodeBackward(layout, params.data(), ews, latent_grad.data(), grads.data());
        encoder_seconds[size_t(member)] += SecondsSince(mark);
      }
    });
    const double seconds = SecondsSince(start);
    const char* name = bf16 ? "bf16" : "fp32";
    std::printf("INFO %s encoder, %d threads, encoder products %s: encoder forward + backward %.0f%% of the time\n",
                encoder_name, threads, name, 100.0 * encoder_seconds[0] / seconds);
    std::printf("RESULT train_%s_%dclouds_t%d_%s_ngdf %.4g clouds/s\n", encoder_name, clouds, threads, name,
                clouds / seconds);
  }
}
}  // namespace

int main(int argc, char** argv) {
  KeepLargeAllocationsOnTheHeap();
  const int clouds = argc > 1 ? std::atoi(argv[1]) : 100;
  const int training_clouds = argc > 2 ? std::atoi(argv[2]) : 20;
  const int64_t points = 1500;
  const VnEncoderLayout layout{VnEncoderConfig{}};
  std::vector<float> params(size_t(layout.parameter_count()));
  InitializeVnEncoder(layout, 0, params.data());
  Random random(1);
  std::vector<std::vector<float>> inputs(static_cast<size_t>(std::max(clouds, training_clouds)));
  for (auto& cloud : inputs)
    for (int64_t i = 0; i < points; ++i) {
      const Eigen::Vector3d p = UniformInBall(random, 0.08);
      cloud.insert(cloud.end(), {float(p.x()), float(p.y()), float(p.z())});
    }
  std::printf("INFO encoder parameters %lld, %.2f GFLOP per cloud of %lld points (2 x multiply-adds)\n",
              static_cast<long long>(layout.parameter_count()), 2.0 * double(layout.ForwardMacs(points)) / 1e9,
              static_cast<long long>(points));
  Embed(layout, params, {inputs.begin(), inputs.begin() + clouds}, points);
  for (bool bf16 : {false, true}) {
    if (bf16 && !Bf16ProductsAvailable()) {
      std::printf("INFO no AVX512-BF16 on this build or CPU: the bf16 training figure is the scalar fallback\n");
    }
    Train(layout, OccupancyDecoderConfig{}, "ndf", params, {inputs.begin(), inputs.begin() + training_clouds}, points,
          bf16);
  }
  VnEncoderConfig small_config;
  small_config.hidden = 32;
  small_config.latent_channels = 64;
  small_config.blocks = 3;
  OccupancyDecoderConfig small_decoder;
  small_decoder.latent_channels = small_config.latent_channels;
  small_decoder.width = 128;
  small_decoder.blocks = 3;
  const VnEncoderLayout small{small_config};
  std::vector<float> small_params(size_t(small.parameter_count()));
  InitializeVnEncoder(small, 0, small_params.data());
  const int small_clouds = std::min<int>(int(inputs.size()), 10 * training_clouds);
  Train(small, small_decoder, "small", small_params, {inputs.begin(), inputs.begin() + small_clouds}, points, false);
  return 0;
}
