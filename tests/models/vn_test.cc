// Vector-neuron layers and the VN-PointNet encoder: finite-difference gradients in double, and
// SO(3) equivariance of the full-size encoder in float.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/geometry.h"
#include "core/random.h"
#include "models/occupancy_decoder.h"
#include "models/vn_encoder.h"
#include "models/vn_layers.h"

namespace ngdf {
namespace {

using MatrixD = VnMatrix<double>;

TEST(VnLayersTest, LeakyReluGradientsMatchFiniteDifferences) {
  std::mt19937 random(1);
  std::normal_distribution<double> normal;
  const int64_t channels = 5, points = 4;
  MatrixD p(channels, 3 * points), d(channels, 3 * points), weights(channels, 3 * points);
  for (int64_t i = 0; i < p.size(); ++i)
    p.data()[i] = normal(random), d.data()[i] = normal(random), weights.data()[i] = normal(random);
  for (double slope : {0.0, 0.2}) {
    MatrixD y, dot, norm, dp, dd;
    VnLeakyForward(p, d, slope, y, dot, norm);
    EXPECT_GT((dot.array() < 0).count(), 0);  // both branches are exercised
    EXPECT_GT((dot.array() >= 0).count(), 0);
    VnLeakyBackward(p, d, dot, norm, slope, weights, dp, dd);
    auto loss = [&](const MatrixD& pp, const MatrixD& dd2) {
      MatrixD yy, a, b;
      VnLeakyForward(pp, dd2, slope, yy, a, b);
      return (yy.array() * weights.array()).sum();
    };
    for (int64_t i = 0; i < p.size(); ++i) {
      MatrixD up = p, down = p;
      up.data()[i] += 1e-6;
      down.data()[i] -= 1e-6;
      EXPECT_NEAR(dp.data()[i], (loss(up, d) - loss(down, d)) / 2e-6, 1e-6 * (1 + std::abs(dp.data()[i]))) << "p " << i;
      MatrixD dup = d, ddown = d;
      dup.data()[i] += 1e-6;
      ddown.data()[i] -= 1e-6;
      EXPECT_NEAR(dd.data()[i], (loss(p, dup) - loss(p, ddown)) / 2e-6, 1e-6 * (1 + std::abs(dd.data()[i])))
          << "d " << i;
    }
  }
}

VnEncoderConfig TinyEncoder() {
  VnEncoderConfig config;
  config.neighbours = 4;
  config.hidden = 4;
  config.latent_channels = 3;
  config.blocks = 2;
  config.conv_pos_slope = 0.1;  // both leaky kinds get a slope, so no gradient is exactly zero
  return config;
}

TEST(VnEncoderTest, GradientsOfEveryTensorMatchFiniteDifferences) {
  const VnEncoderLayout layout(TinyEncoder());
  std::vector<double> params(size_t(layout.parameter_count()));
  InitializeVnEncoder(layout, 3, params.data());
  std::mt19937 random(2);
  std::normal_distribution<double> normal;
  for (auto& value : params) value += 0.1 * normal(random);  // fc_1 away from its zero start
  const int64_t count = 10;
  std::vector<double> points(3 * count), weights(size_t(layout.config().latent_dim()));
  for (auto& value : points) value = 0.05 * normal(random);
  for (auto& value : weights) value = normal(random);
  VnEncoderWorkspace<double> ws;
  std::vector<double> latent(weights.size()), grads(params.size(), 0.0);
  VnEncodeForward(layout, params.data(), points.data(), count, ws, latent.data());
  VnEncodeBackward(layout, params.data(), ws, weights.data(), grads.data());
  auto loss = [&] {
    VnEncoderWorkspace<double> scratch;
    std::vector<double> out(weights.size());
    VnEncodeForward(layout, params.data(), points.data(), count, scratch, out.data());
    double sum = 0;
    for (size_t i = 0; i < out.size(); ++i) sum += out[i] * weights[i];
    return sum;
  };
  for (const auto& tensor : layout.tensors()) {
    double worst = 0;
    for (int64_t i = tensor.offset; i < tensor.offset + tensor.size(); ++i) {
      const double saved = params[size_t(i)];
      params[size_t(i)] = saved + 1e-6;
      const double up = loss();
      params[size_t(i)] = saved - 1e-6;
      const double down = loss();
      params[size_t(i)] = saved;
      const double numeric = (up - down) / 2e-6;
      worst = std::max(worst, std::abs(numeric - grads[size_t(i)]) / std::max(1e-4, std::abs(numeric)));
    }
    EXPECT_LT(worst, 1e-4) << tensor.name;
  }
}

TEST(VnEncoderTest, RotatingTheCloudRotatesTheLatent) {
  const VnEncoderLayout layout{VnEncoderConfig{}};  // NDF's sizes: 128 hidden, 256 x 3 latent, k = 20
  std::vector<float> params(size_t(layout.parameter_count()));
  InitializeVnEncoder(layout, 5, params.data());
  Random random(7);
  for (auto& value : params) value += static_cast<float>(0.02 * random.Normal());  // fc_1 != 0
  const int64_t count = 300;
  std::vector<float> points(3 * count);
  for (int64_t i = 0; i < count; ++i) {  // a noisy ellipsoid shell, centred like the network frame
    const Eigen::Vector3d direction = UniformInBall(random, 1.0).normalized();
    for (int k = 0; k < 3; ++k) points[size_t(3 * i + k)] = static_cast<float>(direction[k] * (0.03 + 0.02 * k));
  }
  VnEncoderWorkspace<float> ws;
  std::vector<float> latent(size_t(layout.config().latent_dim())), rotated_latent(latent.size());
  VnEncodeForward(layout, params.data(), points.data(), count, ws, latent.data());
  for (int trial = 0; trial < 3; ++trial) {
    const Eigen::Matrix3d rotation = UniformRotation(random);
    std::vector<float> rotated(points.size());
    for (int64_t i = 0; i < count; ++i) {
      const Eigen::Vector3d p(points[size_t(3 * i)], points[size_t(3 * i + 1)], points[size_t(3 * i + 2)]);
      const Eigen::Vector3d q = rotation * p;
      for (int k = 0; k < 3; ++k) rotated[size_t(3 * i + k)] = static_cast<float>(q[k]);
    }
    VnEncodeForward(layout, params.data(), rotated.data(), count, ws, rotated_latent.data());
    double difference = 0, norm = 0;
    for (int64_t c = 0; c < layout.config().latent_channels; ++c) {
      const Eigen::Vector3d z(latent[size_t(3 * c)], latent[size_t(3 * c + 1)], latent[size_t(3 * c + 2)]);
      const Eigen::Vector3d expected = rotation * z;
      for (int k = 0; k < 3; ++k) {
        difference += std::pow(rotated_latent[size_t(3 * c + k)] - expected[k], 2);
        norm += expected[k] * expected[k];
      }
    }
    EXPECT_LT(std::sqrt(difference / norm), 1e-4) << "trial " << trial;
    // The cache-free embedding path gives the training path's latent.
    std::vector<float> inference(latent.size());
    VnEncodeInference(layout, params.data(), rotated.data(), count, ws, inference.data());
    double gap = 0;
    for (size_t i = 0; i < inference.size(); ++i)
      gap = std::max(gap, double(std::abs(inference[i] - rotated_latent[i])));
    EXPECT_LT(gap, 1e-4 * std::sqrt(norm / double(latent.size())) + 1e-6);
    EXPECT_GT(norm, 1e-6);
  }
}

TEST(OccupancyDecoderTest, GradientsOfParametersAndLatentMatchFiniteDifferences) {
  OccupancyDecoderConfig config;
  config.latent_channels = 3;
  config.width = 5;
  config.blocks = 2;
  const OccupancyDecoderLayout layout(config);
  std::vector<double> params(static_cast<size_t>(layout.parameter_count()));
  InitializeOccupancyDecoder(layout, 1, params.data());
  std::mt19937 random(4);
  std::normal_distribution<double> normal;
  for (auto& value : params) value += 0.2 * normal(random);
  const int64_t count = 6;
  std::vector<double> latent(9), points(3 * count), weights(count);
  for (auto& v : latent) v = normal(random);
  for (auto& v : points) v = 0.05 * normal(random);
  for (auto& v : weights) v = normal(random);
  OccupancyDecoderWorkspace<double> ws;
  std::vector<double> logits(count), grads(params.size(), 0.0), latent_grad(9);
  OccupancyForward(layout, params.data(), latent.data(), points.data(), count, ws, logits.data());
  OccupancyBackward(layout, params.data(), ws, weights.data(), grads.data(), latent_grad.data());
  auto loss = [&] {
    OccupancyDecoderWorkspace<double> scratch;
    std::vector<double> out(count);
    OccupancyForward(layout, params.data(), latent.data(), points.data(), count, scratch, out.data());
    double sum = 0;
    for (int64_t t = 0; t < count; ++t) sum += out[size_t(t)] * weights[size_t(t)];
    return sum;
  };
  auto check = [&](std::vector<double>& values, const std::vector<double>& analytic, const std::string& what) {
    for (size_t i = 0; i < values.size(); ++i) {
      const double saved = values[i];
      values[i] = saved + 1e-6;
      const double up = loss();
      values[i] = saved - 1e-6;
      const double down = loss();
      values[i] = saved;
      EXPECT_NEAR(analytic[i], (up - down) / 2e-6, 1e-6 * (1 + std::abs(analytic[i]))) << what << " " << i;
    }
  };
  check(params, grads, "parameter");
  check(latent, latent_grad, "latent");
  // Rotating latent and points together leaves the logits unchanged (invariant features).
  const Eigen::Matrix3d rotation = RotationZ(0.7) * RotationX(-1.1);
  std::vector<double> rotated_latent(9), rotated_points(points.size()), rotated_logits(count);
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d z =
        rotation * Eigen::Vector3d(latent[size_t(3 * i)], latent[size_t(3 * i + 1)], latent[size_t(3 * i + 2)]);
    for (int k = 0; k < 3; ++k) rotated_latent[size_t(3 * i + k)] = z[k];
  }
  for (int64_t t = 0; t < count; ++t) {
    const Eigen::Vector3d p =
        rotation * Eigen::Vector3d(points[size_t(3 * t)], points[size_t(3 * t + 1)], points[size_t(3 * t + 2)]);
    for (int k = 0; k < 3; ++k) rotated_points[size_t(3 * t + k)] = p[k];
  }
  OccupancyForward(layout, params.data(), rotated_latent.data(), rotated_points.data(), count, ws,
                   rotated_logits.data());
  for (int64_t t = 0; t < count; ++t) EXPECT_NEAR(rotated_logits[size_t(t)], logits[size_t(t)], 1e-9);
}

TEST(OccupancyDecoderTest, BinaryCrossEntropyIsStableAndItsGradientIsSigmoidMinusLabel) {
  const double logits[] = {-40.0, 0.0, 3.0, 40.0};
  const int8_t labels[] = {0, 1, 1, 0};
  double grads[4];
  const double loss = BinaryCrossEntropyWithLogits(logits, labels, 4, grads);
  EXPECT_NEAR(loss, (0.0 + std::log(2.0) + std::log1p(std::exp(-3.0)) + 40.0) / 4, 1e-9);
  EXPECT_NEAR(grads[1], (0.5 - 1.0) / 4, 1e-12);
  EXPECT_NEAR(grads[3], 1.0 / 4, 1e-12);
}

TEST(VnEncoderTest, NeighboursIncludeThePointAndBreakTiesByIndex) {
  const float points[] = {0, 0, 0, 1, 0, 0, -1, 0, 0, 3, 0, 0};
  int32_t neighbours[4 * 3];
  NearestNeighbours(points, 4, 3, neighbours);
  EXPECT_EQ(neighbours[0], 0);
  EXPECT_EQ(neighbours[1], 1);  // 1 and 2 are equally far: the lower index first
  EXPECT_EQ(neighbours[2], 2);
  EXPECT_EQ(neighbours[9], 3);
  EXPECT_EQ(neighbours[10], 1);
}

}  // namespace
}  // namespace ngdf
