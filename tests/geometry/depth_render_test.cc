// The depth camera's error model (geometry/depth_render.h): depth-dependent noise, loss at grazing
// incidence, disparity-like quantisation, each measured on rendered planes; and the old effects'
// draws unchanged when the new ones are off.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "geometry/depth_render.h"
#include "geometry/geometry.h"
#include "tests/test_util.h"

namespace ngdf {
namespace {

// A square of half side `half` facing the camera (the camera at the origin looking down +z) at
// `depth`, tilted by `tilt_deg` about the camera's x axis.
TriangleMesh Plane(double depth, double tilt_deg, double half = 2.0) {
  TriangleMesh mesh;
  mesh.vertices.resize(4, 3);
  mesh.vertices << -half, -half, 0, half, -half, 0, half, half, 0, -half, half, 0;
  mesh.faces.resize(2, 3);
  mesh.faces << 0, 1, 2, 0, 2, 3;
  TransformMesh(mesh, MakeIsometry(RotationX(tilt_deg * M_PI / 180), Eigen::Vector3d(0, 0, depth)));
  return mesh;
}

CameraModel Camera() {
  CameraModel camera;
  camera.width = 64;
  camera.height = 48;
  camera.fx = camera.fy = 60;
  camera.cx = 32;
  camera.cy = 24;
  camera.near_m = 0.1;
  camera.far_m = 10;
  return camera;
}

double DepthSpread(const DepthImage& noisy, const DepthImage& clean) {
  double sum = 0, sum2 = 0;
  int n = 0;
  for (size_t i = 0; i < noisy.depth.size(); ++i)
    if (noisy.depth[i] > 0 && clean.depth[i] > 0) {
      const double d = double(noisy.depth[i]) - double(clean.depth[i]);
      sum += d;
      sum2 += d * d;
      ++n;
    }
  return std::sqrt(sum2 / n - (sum / n) * (sum / n));
}

TEST(SensorEffects, NoiseGrowsWithTheSquareOfTheDepth) {
  SensorEffects effects;
  effects.depth_noise_m = 0.001;
  effects.depth_noise_per_m2 = 0.002;
  for (double z : {1.0, 2.0}) {
    const DepthImage clean = RenderDepth(Plane(z, 0), Camera());
    DepthImage noisy = clean;
    Random random(3);
    ApplySensorEffects(noisy, effects, random);
    EXPECT_NEAR(DepthSpread(noisy, clean), 0.001 + 0.002 * z * z, 0.1 * (0.001 + 0.002 * z * z)) << "z " << z;
  }
}

TEST(SensorEffects, SteepSurfacesLoseMorePixelsThanFacingOnes) {
  SensorEffects effects;
  effects.grazing_dropout = 1.0;
  effects.grazing_start_deg = 60;
  const CameraModel camera = Camera();
  const auto kept_fraction = [&](double tilt) {
    const TriangleMesh mesh = Plane(2.0, tilt, 0.5);  // within the near and far planes at 80 deg
    DepthImage image = RenderDepth(mesh, camera);
    const std::vector<float> incidence = IncidenceCosines(image, mesh, Eigen::Isometry3d::Identity(), camera);
    int before = 0, after = 0;
    for (float d : image.depth) before += d > 0;
    EXPECT_GT(before, 50) << "tilt " << tilt;
    Random random(5);
    ApplySensorEffects(image, effects, random, &incidence);
    for (float d : image.depth) after += d > 0;
    return double(after) / before;
  };
  // Facing: every pixel within 60 deg of the normal is kept. At 80 deg the rays meet the plane
  // at 80 +- a few deg: about (80 - 60) / 30 of them lost.
  EXPECT_EQ(kept_fraction(0), 1.0);
  const double steep = kept_fraction(80);
  EXPECT_GT(steep, 0.15);
  EXPECT_LT(steep, 0.55);
  // grazing_dropout needs the cosines.
  DepthImage image = RenderDepth(Plane(2.0, 0), camera);
  Random random(1);
  EXPECT_THROW(ApplySensorEffects(image, effects, random), std::exception);
}

TEST(SensorEffects, QuantisedDepthsTakeFewValuesWhoseStepsGrowWithDepth) {
  SensorEffects effects;
  effects.depth_quantization_per_m2 = 0.01;
  // Tilted about x and turned about the optical axis, so that depth varies along rows and columns.
  TriangleMesh mesh = Plane(0, 30, 0.5);
  TransformMesh(mesh, MakeIsometry(RotationZ(0.5), Eigen::Vector3d(0, 0, 1.5)));
  const DepthImage clean = RenderDepth(mesh, Camera());
  DepthImage image = clean;
  Random random(2);
  ApplySensorEffects(image, effects, random);
  std::vector<float> before, after;
  for (size_t i = 0; i < clean.depth.size(); ++i)
    if (clean.depth[i] > 0) {
      before.push_back(clean.depth[i]);
      after.push_back(image.depth[i]);
    }
  ASSERT_GT(before.size(), 300u);
  const auto distinct = [](std::vector<float> v) {
    std::sort(v.begin(), v.end());
    return std::vector<float>(v.begin(), std::unique(v.begin(), v.end()));
  };
  const std::vector<float> levels = distinct(after);
  EXPECT_GT(distinct(before).size(), 300u);
  // The depths span about 1.25-1.75 m: levels 1 / (n c), about 0.016-0.031 m apart, so some 20.
  EXPECT_LT(levels.size(), 30u);
  EXPECT_GT(levels.size(), 5u);
  for (size_t i = 1; i < levels.size(); ++i) {
    const double gap = double(levels[i]) - double(levels[i - 1]), z = levels[i];
    EXPECT_GT(gap, 0.5 * 0.01 * z * z) << z;
    EXPECT_LT(gap, 1.5 * 0.01 * z * z) << z;
  }
  // Each level within half a step of its pixels' true depths.
  for (size_t i = 0; i < before.size(); ++i)
    EXPECT_LE(std::abs(after[i] - before[i]), 0.5 * 0.01 * 1.8 * 1.8 + 1e-6) << before[i];
}

TEST(SensorEffects, TheOldEffectsDrawTheSameNumbersWhenTheNewOnesAreOff) {
  const DepthImage clean = RenderDepth(Plane(1.2, 20), Camera());
  DepthImage a = clean, b = clean;
  Random ra(9), rb(9);
  ApplySensorEffects(a, SensorEffects{0.002, 0.05, 0.0}, ra);
  SensorEffects same;
  same.depth_noise_m = 0.002;
  same.dropout = 0.05;
  ApplySensorEffects(b, same, rb);
  EXPECT_EQ(a.depth, b.depth);
  // The float arithmetic of the constant noise: depth + float(sigma * noise).
  DepthImage c = clean;
  Random rc(9);
  ApplySensorEffects(c, same, rc);
  Random check(9);
  for (size_t i = 0; i < clean.depth.size(); ++i) {
    if (clean.depth[i] <= 0) continue;
    const double noise = check.Normal(), drop = check.Uniform();
    if (drop < 0.05) continue;
    EXPECT_EQ(c.depth[i], std::max(0.0f, clean.depth[i] + float(0.002 * noise)));
  }
}

}  // namespace
}  // namespace ngdf
