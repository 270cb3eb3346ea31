// How well an object's cloud latents fix its axes, for cloud_axes: latent_fit: for each object
// axis (x, y, z), a readout fitted as FitAxisReadout fits z (ridge least squares on the first
// 80% of the clouds, the training clouds of CloudSplit's default), and the angle between the
// direction it reads and the true axis, on the training and the held-out clouds.
//   build/tests/frame_probe WORKDIR [RIDGE]
// WORKDIR holds render/ and embed/ (a run with the encoder); every object in render/ is probed.
// Beside it, the cloud's own principal axes (no latent): the angle of the object's z from the
// nearest of the three, and which one that is (largest, middle, smallest spread), sign ignored.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "field/network_frame.h"
#include "io/clouds_file.h"
#include "io/latents_file.h"

#include <Eigen/Eigenvalues>

using namespace ngdf;

namespace {

double Quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, size_t(q * double(v.size())))];
}

void ProbePrincipalAxes(const CloudsRecord& clouds) {
  std::vector<double> angle[3];
  for (const CloudSample& cloud : clouds.samples) {
    Eigen::Matrix3d spread = Eigen::Matrix3d::Zero();
    for (int64_t i = 0; i < cloud.points.rows(); ++i) {
      const Eigen::Vector3d p = cloud.points.row(i).transpose().cast<double>();
      spread += p * p.transpose();
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(spread);  // ascending
    const Eigen::Vector3d z = cloud.world_from_object.linear().col(2);
    for (int k = 0; k < 3; ++k)
      angle[k].push_back(std::acos(std::min(1.0, std::abs(eigen.eigenvectors().col(2 - k).dot(z)))) * 180 / M_PI);
  }
  std::printf(
      "  cloud principal axes (largest / middle / smallest spread) from object z, median: %.1f / %.1f / "
      "%.1f deg, 90%%: %.1f / %.1f / %.1f\n",
      Quantile(angle[0], 0.5), Quantile(angle[1], 0.5), Quantile(angle[2], 0.5), Quantile(angle[0], 0.9),
      Quantile(angle[1], 0.9), Quantile(angle[2], 0.9));
}

// cloud_axes: revolution. The angle of the fitted z from the object's z (signed), and the
// azimuth of the fitted x about the object's z: its circular mean and the angles from it.
void ProbeRevolutionAxes(const CloudsRecord& clouds) {
  std::vector<double> z_angle, azimuth;
  Eigen::Vector2d mean_direction = Eigen::Vector2d::Zero();
  for (const CloudSample& cloud : clouds.samples) {
    const Eigen::Matrix3d object_from_fit = cloud.world_from_object.linear().transpose() * RevolutionAxes(cloud.points);
    z_angle.push_back(std::acos(std::clamp(object_from_fit(2, 2), -1.0, 1.0)) * 180 / M_PI);
    azimuth.push_back(std::atan2(object_from_fit(1, 0), object_from_fit(0, 0)));
    mean_direction += Eigen::Vector2d(std::cos(azimuth.back()), std::sin(azimuth.back()));
  }
  const double mean_azimuth = std::atan2(mean_direction.y(), mean_direction.x());
  std::vector<double> turn;
  for (double a : azimuth) turn.push_back(std::abs(std::remainder(a - mean_azimuth, 2 * M_PI)) * 180 / M_PI);
  int flipped = 0;
  for (double a : z_angle) flipped += a > 90;
  std::printf(
      "  revolution axes: z from object z median %.1f deg, 90%% %.1f (%d of %zu beyond 90) | x about z: mean "
      "%.1f deg, from it median %.1f, 90%% %.1f\n",
      Quantile(z_angle, 0.5), Quantile(z_angle, 0.9), flipped, z_angle.size(), mean_azimuth * 180 / M_PI,
      Quantile(turn, 0.5), Quantile(turn, 0.9));
}

void Probe(const std::filesystem::path& render, const std::filesystem::path& embed, double ridge) {
  const CloudsRecord clouds = ReadCloudsFile(render);
  std::printf("%s: %zu clouds\n", clouds.object_id.c_str(), clouds.samples.size());
  ProbePrincipalAxes(clouds);
  ProbeRevolutionAxes(clouds);
  if (!std::filesystem::exists(embed)) return;
  const LatentsRecord latents = ReadLatentsFile(embed);
  const int64_t n = int64_t(clouds.samples.size());
  const int64_t training = CloudSplit{}.TrainingClouds(n);
  std::printf("  latent readouts fitted on the first %lld clouds\n", (long long)training);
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
