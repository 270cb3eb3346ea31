#include "field/network_frame.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "core/error.h"
#include "geometry/geometry.h"

namespace ngdf {

int64_t CloudSplit::TrainingClouds(int64_t clouds) const {
  const int64_t held_out = static_cast<int64_t>(std::floor(held_out_clouds * double(clouds)));
  return held_out >= clouds ? clouds : std::max<int64_t>(1, clouds - held_out);
}

int64_t CloudSplit::FirstEvaluationCloud(int64_t clouds) const {
  const int64_t training = TrainingClouds(clouds);
  return training < clouds ? training : 0;
}

namespace {

Eigen::Vector3d LatentVector(const float* latent, int64_t channel) {
  return Eigen::Vector3d(latent[3 * channel], latent[3 * channel + 1], latent[3 * channel + 2]);
}

}  // namespace

std::vector<double> FitAxisReadout(const std::vector<const float*>& latents,
                                   const std::vector<Eigen::Vector3d>& object_z_in_world, int64_t latent_dim,
                                   double ridge) {
  NGDF_CHECK(latents.size() == object_z_in_world.size(), "one object axis per latent");
  const int64_t channels = latent_dim / 3;
  // Normal equations of sum_clouds |sum_c w_c z_c / |Z| - axis|^2 + ridge |w|^2.
  Eigen::MatrixXd gram = ridge * Eigen::MatrixXd::Identity(channels, channels);
  Eigen::VectorXd right = Eigen::VectorXd::Zero(channels);
  Eigen::Matrix<double, 3, Eigen::Dynamic> vectors(3, channels);
  for (size_t i = 0; i < latents.size(); ++i) {
    for (int64_t c = 0; c < channels; ++c)
      for (int k = 0; k < 3; ++k) vectors(k, c) = latents[i][3 * c + k];
    const double norm = vectors.norm();
    if (!(norm > 0)) continue;  // a zero latent says nothing about the axis
    vectors /= norm;
    gram.noalias() += vectors.transpose() * vectors;
    right.noalias() += vectors.transpose() * object_z_in_world[i];
  }
  const Eigen::VectorXd weights = gram.ldlt().solve(right);
  return std::vector<double>(weights.data(), weights.data() + channels);
}

Eigen::Vector3d ReadAxis(const float* latent, int64_t latent_dim, const std::vector<double>& axis_readout) {
  NGDF_CHECK_INPUT(static_cast<int64_t>(axis_readout.size()) * 3 == latent_dim,
                   "the axis readout has " << axis_readout.size() << " weights for a latent of " << latent_dim);
  Eigen::Vector3d axis = Eigen::Vector3d::Zero();
  for (int64_t c = 0; c < latent_dim / 3; ++c) axis += axis_readout[size_t(c)] * LatentVector(latent, c);
  const double norm = axis.norm();
  return norm > 0 ? Eigen::Vector3d(axis / norm) : Eigen::Vector3d::Zero();
}

namespace {

Eigen::Matrix3d LatentSecondMoment(const float* latent, int64_t latent_dim) {
  Eigen::Matrix3d second_moment = Eigen::Matrix3d::Zero();
  for (int64_t c = 0; c < latent_dim / 3; ++c) {
    const Eigen::Vector3d z = LatentVector(latent, c);
    second_moment += z * z.transpose();
  }
  return second_moment;
}

}  // namespace

Eigen::Vector3d LatentEigenvalueFractions(const float* latent, int64_t latent_dim) {
  const Eigen::Matrix3d second_moment = LatentSecondMoment(latent, latent_dim);
  const double trace = second_moment.trace();
  if (!(trace > 0)) return Eigen::Vector3d::Zero();
  const Eigen::Vector3d ascending = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(second_moment).eigenvalues();
  return Eigen::Vector3d(ascending[2], ascending[1], std::max(0.0, ascending[0])) / trace;
}

int LatentRank(const Eigen::Vector3d& fractions, double floor) {
  return int(fractions[0] >= floor) + int(fractions[1] >= floor) + int(fractions[2] >= floor);
}

Eigen::Matrix3d LatentAxes(const float* latent, int64_t latent_dim, const PointsF& points,
                           const std::vector<double>* axis_readout) {
  Eigen::Vector3d z_axis;
  if (axis_readout) {
    z_axis = ReadAxis(latent, latent_dim, *axis_readout);
    if (z_axis.isZero(0.0)) return Eigen::Matrix3d::Identity();
  } else {
    const Eigen::Matrix3d second_moment = LatentSecondMoment(latent, latent_dim);
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (int64_t c = 0; c < latent_dim / 3; ++c) sum += LatentVector(latent, c);
    if (!(second_moment.trace() > 0)) return Eigen::Matrix3d::Identity();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> latent_eigen(second_moment);
    z_axis = latent_eigen.eigenvectors().col(2);
    if (z_axis.dot(sum) < 0) z_axis = -z_axis;
  }
  // Across z, the latent of a partially trained encoder is often rank one; the cloud's own spread
  // fixes the turn about z instead.
  const Eigen::Matrix3d across = Eigen::Matrix3d::Identity() - z_axis * z_axis.transpose();
  Eigen::Matrix3d spread = Eigen::Matrix3d::Zero();
  for (int64_t i = 0; i < points.rows(); ++i) {
    const Eigen::Vector3d q = across * points.row(i).transpose().cast<double>();
    spread += q * q.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> cloud_eigen(spread);
  Eigen::Vector3d x_axis = cloud_eigen.eigenvectors().col(2);
  x_axis = (x_axis - x_axis.dot(z_axis) * z_axis).normalized();
  double third_moment = 0;
  for (int64_t i = 0; i < points.rows(); ++i) third_moment += std::pow(points.row(i).cast<double>().dot(x_axis), 3);
  if (third_moment < 0) x_axis = -x_axis;
  Eigen::Matrix3d axes;
  axes.col(0) = x_axis;
  axes.col(1) = z_axis.cross(x_axis);
  axes.col(2) = z_axis;
  return axes;
}

Eigen::Matrix3d FrameHeadAxes(const float* latent, int64_t latent_dim, const std::vector<double>& readout) {
  const int64_t channels = latent_dim / 3;
  NGDF_CHECK(int64_t(readout.size()) == 2 * channels, "the frame head's readout needs " << 2 * channels << " weights");
  Eigen::Vector3d z = Eigen::Vector3d::Zero(), x = Eigen::Vector3d::Zero();
  for (int64_t c = 0; c < channels; ++c) {
    z += readout[size_t(c)] * LatentVector(latent, c);
    x += readout[size_t(channels + c)] * LatentVector(latent, c);
  }
  if (!(z.norm() > 0)) return Eigen::Matrix3d::Identity();
  z.normalize();
  x -= x.dot(z) * z;
  x = x.norm() > 1e-9 * (1 + z.norm()) ? x.normalized() : z.unitOrthogonal();
  Eigen::Matrix3d axes;
  axes.col(0) = x;
  axes.col(1) = z.cross(x);
  axes.col(2) = z;
  return axes;
}

namespace {

// Unoriented unit normals by PCA of each point's `k` nearest neighbours (brute force: the
// encoder's clouds have 1500 points).
std::vector<Eigen::Vector3d> PointNormals(const std::vector<Eigen::Vector3d>& p, int k) {
  const size_t n = p.size();
  std::vector<Eigen::Vector3d> normals(n);
  std::vector<std::pair<double, size_t>> distance(n);
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = 0; j < n; ++j) distance[j] = {(p[j] - p[i]).squaredNorm(), j};
    const size_t neighbours = std::min(n, size_t(k) + 1);
    std::nth_element(distance.begin(), distance.begin() + long(neighbours - 1), distance.end());
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (size_t m = 0; m < neighbours; ++m) mean += p[distance[m].second];
    mean /= double(neighbours);
    Eigen::Matrix3d spread = Eigen::Matrix3d::Zero();
    for (size_t m = 0; m < neighbours; ++m) {
      const Eigen::Vector3d d = p[distance[m].second] - mean;
      spread += d * d.transpose();
    }
    normals[i] = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(spread).eigenvectors().col(0);
  }
  return normals;
}

double Quantile(std::vector<double> values, double q) {
  const size_t k = std::min(values.size() - 1, size_t(q * double(values.size())));
  std::nth_element(values.begin(), values.begin() + long(k), values.end());
  return values[k];
}

struct RevolutionLine {
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  // the axis' nearest point to the origin
};

// The line (a, c) minimising sum_i w_i (a . ((p_i - c) x n_i))^2 = (a . u_i - m . n_i)^2 with
// u_i = p_i x n_i and the moment m = a x c: for fixed a the best m is C^-1 B^T a, and a is the
// least eigenvector of A - B C^-1 B^T. Cauchy weights of the residuals, refitted 10 times.
RevolutionLine FitRevolutionLine(const std::vector<Eigen::Vector3d>& p, const std::vector<Eigen::Vector3d>& n) {
  std::vector<Eigen::Vector3d> u(p.size());
  for (size_t i = 0; i < p.size(); ++i) u[i] = p[i].cross(n[i]);
  std::vector<double> weight(p.size(), 1.0), residual(p.size());
  RevolutionLine line;
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();
  for (int iteration = 0; iteration < 10; ++iteration) {
    Eigen::Matrix3d a = Eigen::Matrix3d::Zero(), b = Eigen::Matrix3d::Zero(), c = Eigen::Matrix3d::Zero();
    for (size_t i = 0; i < p.size(); ++i) {
      a += weight[i] * u[i] * u[i].transpose();
      b += weight[i] * u[i] * n[i].transpose();
      c += weight[i] * n[i] * n[i].transpose();
    }
    c += 1e-9 * (c.trace() + 1e-12) * Eigen::Matrix3d::Identity();
    const Eigen::Matrix3d c_inverse_bt = c.ldlt().solve(b.transpose());
    const Eigen::Matrix3d reduced = a - b * c_inverse_bt;
    line.direction = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(reduced).eigenvectors().col(0);
    moment = c_inverse_bt * line.direction;
    for (size_t i = 0; i < p.size(); ++i) residual[i] = std::abs(line.direction.dot(u[i]) - moment.dot(n[i]));
    const double scale = 1.5 * Quantile(residual, 0.5) + 1e-6;
    for (size_t i = 0; i < p.size(); ++i) weight[i] = 1.0 / (1.0 + std::pow(residual[i] / scale, 2));
  }
  // The moment's component along a is free (a . m adds nothing when every n is across a).
  moment -= moment.dot(line.direction) * line.direction;
  line.point = -line.direction.cross(moment);
  return line;
}

}  // namespace

Eigen::Matrix3d RevolutionAxes(const PointsF& points) {
  if (points.rows() < 24) return Eigen::Matrix3d::Identity();
  std::vector<Eigen::Vector3d> p(size_t(points.rows()));
  for (size_t i = 0; i < p.size(); ++i) p[i] = points.row(long(i)).transpose().cast<double>();
  const RevolutionLine line = FitRevolutionLine(p, PointNormals(p, 12));
  Eigen::Vector3d z = line.direction;
  std::vector<Eigen::Vector3d> across(p.size());
  std::vector<double> radius(p.size()), height(p.size());
  for (size_t i = 0; i < p.size(); ++i) {
    const Eigen::Vector3d d = p[i] - line.point;
    height[i] = z.dot(d);
    across[i] = d - height[i] * z;
    radius[i] = across[i].norm();
  }
  // The open end's extreme is its rim, at full radius; the closed end's extreme is a bottom that
  // reaches the axis. z points away from the end whose extreme points (the last 5% of the
  // height) lie nearer the axis on average. A bottom that no camera saw leaves this to chance.
  const auto [low, high] = std::minmax_element(height.begin(), height.end());
  const double band = 0.05 * (*high - *low);
  double low_radius = 0, high_radius = 0;
  size_t low_count = 0, high_count = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    if (height[i] <= *low + band) low_radius += radius[i], ++low_count;
    if (height[i] >= *high - band) high_radius += radius[i], ++high_count;
  }
  if (high_radius / double(high_count) < low_radius / double(low_count)) z = -z;
  // The farthest part from the axis (a handle) fixes the turn about it.
  const double far = 0.9 * Quantile(radius, 0.98);
  Eigen::Vector3d toward = Eigen::Vector3d::Zero();
  size_t far_count = 0;
  for (size_t i = 0; i < p.size(); ++i)
    if (radius[i] >= far) toward += across[i] / radius[i], ++far_count;
  Eigen::Vector3d x = toward / double(std::max<size_t>(far_count, 1));
  if (x.norm() < 0.5) {  // no one far side: the spread across the axis, signed by its third moment
    Eigen::Matrix3d spread = Eigen::Matrix3d::Zero();
    for (const Eigen::Vector3d& q : across) spread += q * q.transpose();
    x = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(spread).eigenvectors().col(2);
    double skew = 0;
    for (const Eigen::Vector3d& q : across) skew += std::pow(q.dot(x), 3);
    if (skew < 0) x = -x;
  }
  x = (x - x.dot(z) * z).normalized();
  Eigen::Matrix3d axes;
  axes.col(0) = x;
  axes.col(1) = z.cross(x);
  axes.col(2) = z;
  return axes;
}

Eigen::Matrix3d NetworkFromCloudAxes(const CloudSample& cloud, CloudAxes cloud_axes, const float* latent,
                                     int64_t latent_dim, const std::vector<double>* axis_readout) {
  if (cloud_axes == CloudAxes::kObject) return cloud.world_from_object.linear().transpose();
  if (cloud_axes == CloudAxes::kRevolution) return RevolutionAxes(cloud.points).transpose();
  if (AxesFromLatent(cloud_axes)) {
    NGDF_CHECK_INPUT(latent != nullptr, "cloud_axes: " << EnumName(cloud_axes) << " needs the cloud's latent");
    NGDF_CHECK_INPUT(cloud_axes == CloudAxes::kLatent || axis_readout != nullptr,
                     "cloud_axes: " << EnumName(cloud_axes) << " needs its axis readout");
    if (cloud_axes == CloudAxes::kFrameHead) return FrameHeadAxes(latent, latent_dim, *axis_readout).transpose();
    return LatentAxes(latent, latent_dim, cloud.points, cloud_axes == CloudAxes::kLatent ? nullptr : axis_readout)
        .transpose();
  }
  return Eigen::Matrix3d::Identity();
}

Eigen::Isometry3d NetworkFromObject(const CloudSample& cloud, CloudAxes cloud_axes, const float* latent,
                                    int64_t latent_dim, const std::vector<double>* axis_readout) {
  const Eigen::Isometry3d world_network = Translation(-cloud.cloud_mean) * cloud.world_from_object;
  if (cloud_axes == CloudAxes::kWorld) return world_network;
  if (cloud_axes ==
      CloudAxes::kObject)  // same origin, object axes: only the cloud mean's position in the object frame remains
    return Translation(Eigen::Vector3d(-(cloud.world_from_object.inverse() * cloud.cloud_mean)));
  return NetworkFromObject(cloud, NetworkFromCloudAxes(cloud, cloud_axes, latent, latent_dim, axis_readout));
}

Eigen::Isometry3d NetworkFromObject(const CloudSample& cloud, const Eigen::Matrix3d& network_from_world_axes) {
  Eigen::Isometry3d turn = Eigen::Isometry3d::Identity();
  turn.linear() = network_from_world_axes;
  return turn * Translation(-cloud.cloud_mean) * cloud.world_from_object;
}

}  // namespace ngdf
