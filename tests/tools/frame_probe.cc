// How well an object's cloud latents fix its axes, for cloud_axes: latent_fit: for each object
// axis (x, y, z), a readout fitted as FitAxisReadout fits z (ridge least squares on the first
// 80% of the clouds, the training clouds of CloudSplit's default), and the angle between the
// direction it reads and the true axis, on the training and the held-out clouds.
//   build/tests/frame_probe WORKDIR [RIDGE]
// WORKDIR holds render/ and embed/ (a run with the encoder); every object in render/ is probed.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "core/clouds_file.h"
#include "core/latents_file.h"
#include "field/network_frame.h"

using namespace ngdf;

namespace {

double Quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, size_t(q * double(v.size())))];
}

void Probe(const std::filesystem::path& render, const std::filesystem::path& embed, double ridge) {
  const CloudsRecord clouds = ReadCloudsFile(render);
  const LatentsRecord latents = ReadLatentsFile(embed);
  const int64_t n = int64_t(clouds.samples.size());
  const int64_t training = CloudSplit{}.TrainingClouds(n);
  std::printf("%s: %lld clouds, %lld for the fit\n", clouds.object_id.c_str(), (long long)n, (long long)training);
  for (int axis = 0; axis < 3; ++axis) {
    std::vector<const float*> inputs;
    std::vector<Eigen::Vector3d> targets;
    for (int64_t i = 0; i < training; ++i) {
      inputs.push_back(latents.latents.data() + i * latents.latent_dim);
      targets.push_back(clouds.samples[size_t(i)].world_from_object.linear().col(axis));
    }
    const std::vector<double> readout = FitAxisReadout(inputs, targets, latents.latent_dim, ridge);
    std::vector<double> fit, held;
    for (int64_t i = 0; i < n; ++i) {
      const Eigen::Vector3d read =
          ReadAxis(latents.latents.data() + i * latents.latent_dim, latents.latent_dim, readout);
      const Eigen::Vector3d truth = clouds.samples[size_t(i)].world_from_object.linear().col(axis);
      (i < training ? fit : held).push_back(std::acos(std::clamp(read.dot(truth), -1.0, 1.0)) * 180 / M_PI);
    }
    std::printf("  object %c: training clouds median %.1f deg, 90%% %.1f | held out median %.1f, 90%% %.1f\n",
                "xyz"[axis], Quantile(fit, 0.5), Quantile(fit, 0.9), held.empty() ? 0.0 : Quantile(held, 0.5),
                held.empty() ? 0.0 : Quantile(held, 0.9));
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: frame_probe WORKDIR [RIDGE]\n");
    return 2;
  }
  const std::filesystem::path workdir = argv[1];
  const double ridge = argc > 2 ? std::atof(argv[2]) : 1e-3;
  try {
    for (const auto& entry : std::filesystem::directory_iterator(workdir / "render")) {
      if (entry.path().extension() != ".h5") continue;
      Probe(entry.path(), workdir / "embed" / entry.path().filename(), ridge);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "frame_probe: %s\n", e.what());
    return 1;
  }
  return 0;
}
