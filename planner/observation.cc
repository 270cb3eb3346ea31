#include "planner/observation.h"

#include "core/error.h"
#include "field/network_frame.h"

namespace ngdf {

namespace {

// The cloud's points (centred on its mean, world axes) turned by `axes`, flattened for the encoder.
std::vector<float> TurnedPoints(const CloudSample& cloud, const Eigen::Matrix3f& axes) {
  std::vector<float> points(size_t(cloud.points.rows()) * 3);
  for (int64_t p = 0; p < cloud.points.rows(); ++p) {
    const Eigen::Vector3f q = axes * Eigen::Vector3f(cloud.points(p, 0), cloud.points(p, 1), cloud.points(p, 2));
    for (int k = 0; k < 3; ++k) points[size_t(3 * p + k)] = q[k];
  }
  return points;
}

// Rotates each 3-vector of an equivariant latent by `turn`.
void TurnLatent(const Eigen::Matrix3d& turn, std::vector<float>& latent) {
  for (size_t c = 0; c + 2 < latent.size(); c += 3) {
    const Eigen::Vector3d z = turn * Eigen::Vector3d(latent[c], latent[c + 1], latent[c + 2]);
    for (int k = 0; k < 3; ++k) latent[c + size_t(k)] = static_cast<float>(z[k]);
  }
}

}  // namespace

CloudObservation ObserveCloud(const GraspField& field, const CloudSample* cloud) {
  const GraspFieldInfo& info = field.info();
  CloudObservation seen;
  seen.latent.assign(size_t(info.latent_dim), 0.0f);
  if (info.frame == PoseFrame::kObject) return seen;
  NGDF_CHECK_INPUT(cloud != nullptr, "a field in the cloud frame needs an observed cloud");
  NGDF_CHECK_INPUT(!AxesFromLatent(info.cloud_axes) || info.latent == LatentSource::kCached,
                   "cloud_axes: " << EnumName(info.cloud_axes) << " needs a field with an encoder (latent: cached)");
  // Axes read from the latent itself are known only after embedding in world axes.
  const bool latent_axes = AxesFromLatent(info.cloud_axes);
  // The network axes when the latent is not needed for them (fitted once: revolution's fit reads
  // every point).
  const Eigen::Matrix3d axes =
      latent_axes ? Eigen::Matrix3d(Eigen::Matrix3d::Identity()) : NetworkFromCloudAxes(*cloud, info.cloud_axes);
  if (!latent_axes)
    seen.network_from_object = info.cloud_axes == CloudAxes::kRevolution ? NetworkFromObject(*cloud, axes)
                                                                         : NetworkFromObject(*cloud, info.cloud_axes);
  if (info.latent == LatentSource::kCached) {
    // Embed the cloud as a new observation, in the network frame's axes.
    const std::vector<float> points = TurnedPoints(*cloud, axes.cast<float>());
    seen.latent = field.Embed(points.data(), cloud->points.rows());
    if (latent_axes) {
      const Eigen::Matrix3d turn =
          NetworkFromCloudAxes(*cloud, info.cloud_axes, seen.latent.data(), info.latent_dim, &info.axis_readout);
      seen.network_from_object = NetworkFromObject(*cloud, turn);
      TurnLatent(turn, seen.latent);
    }
  }
  seen.network_from_world = seen.network_from_object * cloud->world_from_object.inverse();
  seen.points.reserve(size_t(cloud->points.rows()));
  for (int64_t p = 0; p < cloud->points.rows(); ++p)
    seen.points.push_back(
        seen.network_from_world *
        (cloud->cloud_mean + Eigen::Vector3d(cloud->points(p, 0), cloud->points(p, 1), cloud->points(p, 2))));
  return seen;
}

}  // namespace ngdf
