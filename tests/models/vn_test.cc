// Vector-neuron layers and the VN-PointNet encoder: finite-difference gradients in double, and
// SO(3) equivariance of the full-size encoder in float.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <tuple>

#include "core/random.h"
#include "geometry/geometry.h"
#include "io/hdf5_file.h"
#include "models/bf16_products.h"
#include "models/occupancy_decoder.h"
#include "models/vn_encoder.h"
#include "models/vn_layers.h"
#include "trainer/pretrain_checkpoint.h"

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
  const int64_t count = 200;  // blocks run in chunks of 96 points: two whole chunks and a part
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

TEST(Bf16ProductTest, MatchesTheProductOfTheRoundedInputsForEveryShapeAndTail) {
  std::mt19937 random(3);
  std::normal_distribution<double> normal;
  // Rows and columns off the tile sizes (32 x 8), an odd inner size, a transposed pack, and +=.
  for (const auto& [rows, inner, n] : {std::tuple{4, 6, 5}, {45, 37, 19}, {96, 64, 288}}) {
    for (bool transpose : {false, true}) {
      const int64_t source_rows = transpose ? inner : rows, source_cols = transpose ? rows : inner;
      std::vector<float> w(size_t(source_rows * (source_cols + 3))), x(size_t((inner + 2) * n));
      for (auto& v : w) v = float(normal(random));
      for (auto& v : x) v = float(normal(random));
      Bf16PackedMatrix packed;
      packed.Pack(w.data(), source_rows, source_cols, source_cols + 3, transpose);
      ASSERT_EQ(packed.rows(), rows);
      ASSERT_EQ(packed.cols(), inner);
      std::vector<float> c(size_t((rows + 1) * n), 1.0f);
      std::vector<uint16_t> scratch;
      Bf16Product(packed, x.data(), inner + 2, n, c.data(), rows + 1, true, scratch);
      auto rounded = [](float v) {  // bfloat16 rounding to nearest even, back in double
        uint32_t bits = 0;
        std::memcpy(&bits, &v, 4);
        bits = (bits + 0x7fffu + ((bits >> 16) & 1u)) & 0xffff0000u;
        float r = 0;
        std::memcpy(&r, &bits, 4);
        return double(r);
      };
      double worst = 0, largest = 0;
      for (int64_t j = 0; j < n; ++j)
        for (int64_t r = 0; r < rows + 1; ++r) {
          double expected = 1.0;  // the row past the product is left alone
          if (r < rows)
            for (int64_t k = 0; k < inner; ++k) {
              const float wv = transpose ? w[size_t(k * (source_cols + 3) + r)] : w[size_t(r * (source_cols + 3) + k)];
              expected += rounded(wv) * rounded(x[size_t(j * (inner + 2) + k)]);
            }
          worst = std::max(worst, std::abs(double(c[size_t(j * (rows + 1) + r)]) - expected));
          largest = std::max(largest, std::abs(expected));
        }
      EXPECT_LT(worst, 1e-5 * largest) << rows << " x " << inner << " x " << n << " transpose " << transpose;
    }
  }
}

// Through the chunked passes, float products give double's gradients to 1e-4 per tensor (measured
// here 2026-12-16: at most 1.5e-5). bfloat16 products give the latent to 1e-2 and gradients
// that point the same way (cosine >= 0.9 per tensor) but are further off the earlier the layer:
// measured 0.4-31% relative error, cosine 0.95-1.00, the worst in block 0 and conv_pos.
TEST(VnEncoderTest, FloatAndBf16GradientsAgainstDouble) {
  VnEncoderConfig config;
  config.neighbours = 8;
  config.hidden = 32;
  config.latent_channels = 16;
  config.blocks = 3;
  const VnEncoderLayout layout(config);
  std::vector<double> params(size_t(layout.parameter_count()));
  InitializeVnEncoder(layout, 3, params.data());
  std::mt19937 random(5);
  std::normal_distribution<double> normal;
  for (auto& value : params) value += 0.02 * normal(random);
  const int64_t count = 200;
  std::vector<double> points(3 * count), weights(size_t(layout.config().latent_dim()));
  for (auto& value : points) value = 0.05 * normal(random);
  for (auto& value : weights) value = normal(random);
  VnEncoderWorkspace<double> exact_ws;
  std::vector<double> latent(weights.size()), grads(params.size(), 0.0);
  VnEncodeForward(layout, params.data(), points.data(), count, exact_ws, latent.data());
  VnEncodeBackward(layout, params.data(), exact_ws, weights.data(), grads.data());
  auto to_float = [](const std::vector<double>& v) { return std::vector<float>(v.begin(), v.end()); };
  const std::vector<float> params_f = to_float(params), points_f = to_float(points), weights_f = to_float(weights);
  // Relative error and cosine of got against exact.
  auto compare = [](const float* got, const double* exact, int64_t size) {
    double difference = 0, norm = 0, got_norm = 0, dot = 0;
    for (int64_t i = 0; i < size; ++i) {
      difference += std::pow(got[i] - exact[i], 2);
      norm += exact[i] * exact[i];
      got_norm += double(got[i]) * got[i];
      dot += got[i] * exact[i];
    }
    return std::pair{std::sqrt(difference / norm), dot / std::sqrt(norm * got_norm)};
  };
  for (bool bf16 : {false, true}) {
    VnEncoderWorkspace<float> ws;
    ws.bf16_products = bf16;
    std::vector<float> latent_f(weights.size()), grads_f(params.size(), 0.0f);
    VnEncodeForward(layout, params_f.data(), points_f.data(), count, ws, latent_f.data());
    VnEncodeBackward(layout, params_f.data(), ws, weights_f.data(), grads_f.data());
    EXPECT_LT(compare(latent_f.data(), latent.data(), int64_t(latent.size())).first, bf16 ? 1e-2 : 1e-5);
    for (const auto& tensor : layout.tensors()) {
      const auto [error, cosine] = compare(grads_f.data() + tensor.offset, grads.data() + tensor.offset, tensor.size());
      if (bf16)
        EXPECT_GT(cosine, 0.9) << tensor.name << " (relative error " << error << ")";
      else
        EXPECT_LT(error, 1e-4) << tensor.name;
    }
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

// Golden values from a PyTorch port of NDF's VNN_ResnetPointnet and DecoderInner
// (scripts/make_vn_fixture.py, tests/data/vn_fixture.h5): the same weights, a 96-point cloud and
// 40 query points; the port computes in float64, the C++ in float.
TEST(VnEncoderTest, EncoderAndDecoderMatchAPyTorchPortOfNdfsNetwork) {
  const std::string path = std::string(NGDF_SOURCE_DIR) + "/tests/data/vn_fixture.h5";
  const EncoderFile file = ReadEncoderFile(path, false);
  const H5File golden(path, H5File::Mode::kRead);
  const std::vector<float> cloud = golden.Read<float>("golden/cloud"), points = golden.Read<float>("golden/points");
  const std::vector<double> latent = golden.Read<double>("golden/latent"),
                            logits = golden.Read<double>("golden/logits");
  const VnEncoderLayout encoder(file.encoder);
  const OccupancyDecoderLayout decoder(file.decoder);
  ASSERT_EQ(int64_t(latent.size()), file.encoder.latent_dim());
  VnEncoderWorkspace<float> ws;
  std::vector<float> ours(latent.size()), trained(latent.size());
  VnEncodeInference(encoder, file.state.params.data(), cloud.data(), int64_t(cloud.size() / 3), ws, ours.data());
  VnEncodeForward(encoder, file.state.params.data(), cloud.data(), int64_t(cloud.size() / 3), ws, trained.data());
  double largest = 0;
  for (double v : latent) largest = std::max(largest, std::abs(v));
  ASSERT_GT(largest, 0.0);
  for (size_t i = 0; i < latent.size(); ++i) {
    EXPECT_NEAR(ours[i], latent[i], 1e-4 * largest) << "latent " << i << " (inference path)";
    EXPECT_NEAR(trained[i], latent[i], 1e-4 * largest) << "latent " << i << " (training path)";
  }
  // The decoder from the port's latent, so its error is its own.
  const std::vector<float> z(latent.begin(), latent.end());
  OccupancyDecoderWorkspace<float> dws;
  std::vector<float> out(logits.size());
  OccupancyForward(decoder, file.state.params.data() + encoder.parameter_count(), z.data(), points.data(),
                   int64_t(points.size() / 3), dws, out.data());
  for (size_t i = 0; i < logits.size(); ++i)
    EXPECT_NEAR(out[i], logits[i], 1e-4 * std::max(1.0, std::abs(logits[i]))) << "logit " << i;
}

}  // namespace
}  // namespace ngdf
