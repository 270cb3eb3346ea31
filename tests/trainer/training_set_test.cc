// The sampler: frames (object axes, cloud axes of every kind, the frame head), augmentation,
// held-out clouds, step-determined batches, and the latent's eigenvalue fractions.
#include <gtest/gtest.h>

#include <thread>

#include <algorithm>
#include <cmath>
#include <set>

#include "core/error.h"
#include "core/random.h"
#include "geometry/control_points.h"
#include "geometry/farthest_point_sampling.h"
#include "geometry/geometry.h"
#include "geometry/gripper.h"
#include "io/queries_file.h"
#include "pipeline/options.h"
#include "planner/grasp_field.h"
#include "stages/export/export.h"
#include "tests/test_util.h"
#include "tests/trainer/synthetic_objects.h"
#include "trainer/checkpoint.h"
#include "trainer/trainer.h"
#include "trainer/training_set.h"

namespace ngdf {
namespace {

using namespace trainer_testing;

TEST(TrainingSetTest, ObjectFrameRowsAreTheTipPoseAndTheStoredDistances) {
  SamplerOptions options;
  TrainingSet data({SyntheticObject(50, 1, false)}, options, 0);
  EXPECT_EQ(data.input_dim(), 7);
  EXPECT_EQ(data.training_rows(), 45);
  EXPECT_EQ(data.validation_rows(), 5);
  const QueriesRecord q = SyntheticQueries(50, 1);
  float input[7], target[6];
  data.Encode(0, 3, 0, Eigen::Matrix3d::Identity(), input, target);
  const Eigen::Isometry3d tip = q.Pose(3) * Translation(Eigen::Vector3d(0, 0, kTipOffset));
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(input[k], tip.translation()[k], 1e-6);
  const Eigen::Quaterniond quaternion = QuaternionFromMatrix(tip.linear());
  EXPECT_GE(input[3], 0.0f);
  EXPECT_NEAR(input[3], quaternion.w(), 1e-6);
  EXPECT_NEAR(input[6], quaternion.z(), 1e-6);
  for (int k = 0; k < 6; ++k) EXPECT_EQ(target[k], q.distances[size_t(18 + k)]);
}

// augmentation_axes: z turns the frame about its z alone; all draws the three Euler angles.
TEST(TrainingSetTest, ZAugmentationTurnsAboutTheNetworkZOnly) {
  Random random(3), same(3);
  double largest = 0;
  for (int i = 0; i < 20; ++i) {
    const Eigen::Matrix3d r = AugmentationRotation(random, AugmentationAxes::kZ);
    EXPECT_LT((r * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitZ()).norm(), 1e-12);
    EXPECT_LT((r.transpose() * r - Eigen::Matrix3d::Identity()).norm(), 1e-12);
    largest = std::max(largest, Eigen::AngleAxisd(r).angle());
  }
  EXPECT_GT(largest, 2.5) << "turns are drawn over the whole circle";
  EXPECT_GT((AugmentationRotation(same) * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitZ()).norm(), 1e-3);
}

TEST(TrainingSetTest, RotatedRowsRecomputeTheMetricInTheRotatedFrame) {
  SamplerOptions options;
  options.frame = PoseFrame::kCloud;
  options.latent = LatentSource::kZero;
  options.latent_dim = 5;
  options.rotation_augmentation = 0.7;
  const TrainingObject object = SyntheticObject(40, 2, true);
  TrainingSet data({object}, options, 0);
  EXPECT_EQ(data.input_dim(), 12);
  Random random(9);
  const Eigen::Matrix3d rotation = AugmentationRotation(random);
  float input[12], target[6];
  data.Encode(0, 7, 2, rotation, input, target);
  const QueriesRecord& q = object.queries;
  const CloudSample& cloud = object.clouds[2];
  Eigen::Isometry3d network_from_object = Translation(-cloud.cloud_mean) * cloud.world_from_object;
  network_from_object = MakeIsometry(rotation, Eigen::Vector3d::Zero()) * network_from_object;
  const Eigen::Isometry3d network_from_wrist = network_from_object * q.Pose(7);
  const ControlDistances expected =
      ControlPointDistances(network_from_wrist, network_from_object * q.positives[size_t(q.nearest[7])]);
  double changed = 0;
  for (int k = 0; k < 6; ++k) {
    EXPECT_NEAR(target[k], expected[k], 1e-6);
    changed += std::abs(target[k] - q.distances[size_t(42 + k)]);
  }
  EXPECT_GT(changed, 1e-3) << "the L1 metric is not rotation invariant, so the targets must change";
  const Eigen::Vector3d tip = (network_from_wrist * Translation(Eigen::Vector3d(0, 0, kTipOffset))).translation();
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(input[k], tip[k], 1e-6);
  for (int k = 7; k < 12; ++k) EXPECT_EQ(input[k], 0.0f);
}

TEST(TrainingSetTest, ObjectAxesFrameKeepsTheObjectsAxesAndRotatesTheCachedLatent) {
  SamplerOptions options;
  options.frame = PoseFrame::kCloud;
  options.cloud_axes = CloudAxes::kObject;
  options.latent = LatentSource::kCached;
  options.latent_dim = 6;
  TrainingObject object = SyntheticObject(40, 3, true);
  Random random(4);
  for (size_t i = 0; i < object.clouds.size() * 6; ++i) object.latents.push_back(static_cast<float>(random.Normal()));
  TrainingSet data({object}, options, 0);
  float input[13], target[6];
  data.Encode(0, 5, 1, Eigen::Matrix3d::Identity(), input, target);
  const CloudSample& cloud = object.clouds[1];
  const Eigen::Matrix3d object_from_world = cloud.world_from_object.linear().transpose();
  const Eigen::Vector3d mean_in_object = cloud.world_from_object.inverse() * cloud.cloud_mean;
  const Eigen::Isometry3d object_from_tip = object.queries.Pose(5) * Translation(Eigen::Vector3d(0, 0, kTipOffset));
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(input[k], object_from_tip.translation()[k] - mean_in_object[k], 1e-6);
  const Eigen::Quaterniond rotation = QuaternionFromMatrix(object_from_tip.linear());
  EXPECT_NEAR(input[3], rotation.w(), 1e-6);
  EXPECT_NEAR(input[4], rotation.x(), 1e-6);
  // A translation leaves the L1 metric alone: the targets are the stored ones.
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(target[k], object.queries.distances[size_t(30 + k)], 1e-6);
  for (int c = 0; c < 2; ++c) {
    const Eigen::Vector3d z(object.latents[6 + 3 * c], object.latents[6 + 3 * c + 1], object.latents[6 + 3 * c + 2]);
    const Eigen::Vector3d expected = object_from_world * z;
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(input[7 + 3 * c + k], expected[k], 1e-5);
  }
}

// Issue 22: the rank diagnostic of a latent (ngdf inspect of an embed file).
TEST(TrainingSetTest, LatentEigenvalueFractionsCountTheDirectionsALatentSpans) {
  Random random(13);
  std::vector<float> one_direction(30), planar(30), generic(30), turned(30);
  const Eigen::Vector3d u = Eigen::Vector3d(1, 2, -2).normalized(), v = Eigen::Vector3d(2, 1, 2).normalized();
  const Eigen::Matrix3d turn = UniformRotation(random);
  for (int c = 0; c < 10; ++c) {
    const Eigen::Vector3d a = random.Normal() * u, b = random.Normal() * u + 0.5 * random.Normal() * v;
    const Eigen::Vector3d g(random.Normal(), random.Normal(), random.Normal()), t = turn * g;
    for (int k = 0; k < 3; ++k) {
      one_direction[size_t(3 * c + k)] = float(a[k]);
      planar[size_t(3 * c + k)] = float(b[k]);
      generic[size_t(3 * c + k)] = float(g[k]);
      turned[size_t(3 * c + k)] = float(t[k]);
    }
  }
  const Eigen::Vector3d f1 = LatentEigenvalueFractions(one_direction.data(), 30);
  EXPECT_NEAR(f1[0], 1.0, 1e-6);
  EXPECT_EQ(LatentRank(f1), 1);
  const Eigen::Vector3d f2 = LatentEigenvalueFractions(planar.data(), 30);
  EXPECT_EQ(LatentRank(f2), 2) << f2.transpose();
  EXPECT_LT(f2[2], 1e-6);
  const Eigen::Vector3d f3 = LatentEigenvalueFractions(generic.data(), 30);
  EXPECT_EQ(LatentRank(f3), 3) << f3.transpose();
  EXPECT_NEAR(f3.sum(), 1.0, 1e-12);
  EXPECT_GE(f3[0], f3[1]);
  EXPECT_GE(f3[1], f3[2]);
  EXPECT_LT((LatentEigenvalueFractions(turned.data(), 30) - f3).norm(), 1e-6);  // rotation invariant
  const std::vector<float> zero(30, 0.0f);
  EXPECT_TRUE(LatentEigenvalueFractions(zero.data(), 30).isZero(0.0));
  EXPECT_EQ(LatentRank(Eigen::Vector3d::Zero()), 0);
}

// Sampler options for rows in the cloud frame with the given axes, latent_dim 12, augmentation 0.7.
SamplerOptions CloudAxesOptions(CloudAxes cloud_axes, LatentSource latent) {
  SamplerOptions options;
  options.frame = PoseFrame::kCloud;
  options.cloud_axes = cloud_axes;
  options.latent = latent;
  options.latent_dim = 12;
  options.rotation_augmentation = 0.7;
  return options;
}

// Row 4 of object 0 encoded with cloud `cloud`, plain and under `augmentation`: in axes read from
// the cloud the two must be the same to the bit. Returns the plain input row (19 values).
std::vector<float> ExpectAugmentationCancels(const TrainingSet& data, int cloud, const Eigen::Matrix3d& augmentation) {
  float plain[19], plain_target[6], augmented[19], augmented_target[6];
  data.Encode(0, 4, cloud, Eigen::Matrix3d::Identity(), plain, plain_target);
  data.Encode(0, 4, cloud, augmentation, augmented, augmented_target);
  for (int k = 0; k < 19; ++k) EXPECT_EQ(plain[k], augmented[k]) << k;
  for (int k = 0; k < 6; ++k) EXPECT_EQ(plain_target[k], augmented_target[k]) << k;
  return std::vector<float>(plain, plain + 19);
}

TEST(TrainingSetTest, LatentAxesTurnWithTheCloudAndCancelTheAugmentation) {
  Random random(12);
  std::vector<float> latent(12);
  for (auto& value : latent) value = static_cast<float>(random.Normal());
  PointsF points(40, 3);
  for (int64_t i = 0; i < points.rows(); ++i)  // a lopsided blob: every moment is generic
    for (int k = 0; k < 3; ++k)
      points(i, k) = static_cast<float>((0.02 + 0.01 * k) * random.Normal() + (k == 0 ? 0.004 * double(i % 3) : 0.0));
  const Eigen::Matrix3d axes = LatentAxes(latent.data(), 12, points);
  EXPECT_LT((axes.transpose() * axes - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  EXPECT_NEAR(axes.determinant(), 1.0, 1e-12);
  const std::vector<float> zero(12, 0.0f);
  EXPECT_TRUE(LatentAxes(zero.data(), 12, points).isIdentity(0.0));
  for (int trial = 0; trial < 3; ++trial) {
    const Eigen::Matrix3d turn = UniformRotation(random);
    std::vector<float> turned_latent(12);
    for (int c = 0; c < 4; ++c) {
      const Eigen::Vector3d z = turn * Eigen::Vector3d(latent[3 * c], latent[3 * c + 1], latent[3 * c + 2]);
      for (int k = 0; k < 3; ++k) turned_latent[size_t(3 * c + k)] = static_cast<float>(z[k]);
    }
    const PointsF turned_points = (points.cast<double>() * turn.transpose()).cast<float>();
    EXPECT_LT((LatentAxes(turned_latent.data(), 12, turned_points) - turn * axes).norm(), 1e-5) << trial;
  }
  // Rows in these axes: the pose and latent are read in the latent's axes, and an augmentation
  // rotation changes nothing.
  SamplerOptions options = CloudAxesOptions(CloudAxes::kLatent, LatentSource::kCached);
  TrainingObject object = SyntheticObject(40, 6, true);
  for (auto& cloud : object.clouds) {
    cloud.points = points;
    object.latents.insert(object.latents.end(), latent.begin(), latent.end());
  }
  TrainingSet data({object}, options, 0);
  const std::vector<float> plain = ExpectAugmentationCancels(data, 1, AugmentationRotation(random));
  const CloudSample& cloud = object.clouds[1];
  const Eigen::Isometry3d world_from_tip =
      cloud.world_from_object * object.queries.Pose(4) * Translation(Eigen::Vector3d(0, 0, kTipOffset));
  const Eigen::Vector3d expected = axes.transpose() * (world_from_tip.translation() - cloud.cloud_mean);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(plain[k], expected[k], 1e-6);
  const Eigen::Vector3d first = axes.transpose() * Eigen::Vector3d(latent[0], latent[1], latent[2]);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(plain[7 + k], first[k], 1e-5);
  // Turns about z alone do not cancel: they follow the latent's axes, the tip position and the
  // latent's 3-vectors turned about that frame's z together.
  options.augmentation_axes = AugmentationAxes::kZ;
  TrainingSet turned_data({object}, options, 0);
  const Eigen::Matrix3d turn = RotationZ(0.9);
  float turned[19], turned_target[6], unturned[19], unturned_target[6];
  turned_data.Encode(0, 4, 1, turn, turned, turned_target);
  turned_data.Encode(0, 4, 1, Eigen::Matrix3d::Identity(), unturned, unturned_target);
  const Eigen::Vector3d tip = turn * expected, turned_first = turn * first;
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(unturned[k], plain[k], 1e-6);
    EXPECT_NEAR(turned[k], tip[k], 1e-6);
    EXPECT_NEAR(turned[7 + k], turned_first[k], 1e-5);
  }
  double changed = 0;
  for (int k = 0; k < 6; ++k) changed += std::abs(turned_target[k] - unturned_target[k]);
  EXPECT_GT(changed, 1e-4) << "the control-point metric is not invariant to the turn";
  options.latent = LatentSource::kZero;
  EXPECT_NE(options.Check().find("cloud_axes: latent"), std::string::npos);
}

// A stand-in for an equivariant encoder: each cloud's latent is the same four object-frame
// vectors turned into its world axes and scaled, so the object's z is an exact combination.
std::vector<float> TurnedChannels(const Eigen::Matrix3d& world_from_object, double scale) {
  const Eigen::Vector3d channels[4] = {{0.3, -0.2, 0.5}, {-0.1, 0.4, 0.2}, {0.6, 0.1, -0.3}, {0.05, 0.2, 0.1}};
  std::vector<float> latent;
  for (const auto& channel : channels) {
    const Eigen::Vector3d turned = scale * (world_from_object * channel);
    for (int k = 0; k < 3; ++k) latent.push_back(static_cast<float>(turned[k]));
  }
  return latent;
}

TEST(TrainingSetTest, FittedAxisReadoutFindsTheObjectAxisOfUnseenClouds) {
  Random random(31);
  std::vector<std::vector<float>> latents;
  std::vector<const float*> pointers;
  std::vector<Eigen::Vector3d> object_z;
  for (int c = 0; c < 30; ++c) {
    const Eigen::Matrix3d world_from_object = UniformRotation(random);
    latents.push_back(TurnedChannels(world_from_object, 0.5 + random.Uniform(0, 2)));
    object_z.push_back(world_from_object.col(2));
  }
  for (const auto& latent : latents) pointers.push_back(latent.data());
  const std::vector<double> readout = FitAxisReadout(pointers, object_z, 12, 1e-9);
  ASSERT_EQ(readout.size(), 4u);
  for (int trial = 0; trial < 5; ++trial) {  // rotations the fit never saw
    const Eigen::Matrix3d world_from_object = UniformRotation(random);
    const std::vector<float> latent = TurnedChannels(world_from_object, 3.0);
    EXPECT_LT((ReadAxis(latent.data(), 12, readout) - world_from_object.col(2)).norm(), 1e-5) << trial;
  }
  const std::vector<float> zero(12, 0.0f);
  EXPECT_TRUE(ReadAxis(zero.data(), 12, readout).isZero(0.0));
  EXPECT_TRUE(LatentAxes(zero.data(), 12, PointsF::Zero(3, 3), &readout).isIdentity(0.0));
  EXPECT_THROW(ReadAxis(zero.data(), 9, readout), Error);

  // The axes built on the readout's z turn with the cloud.
  PointsF points(40, 3);
  for (int64_t i = 0; i < points.rows(); ++i)
    for (int k = 0; k < 3; ++k)
      points(i, k) = static_cast<float>((0.02 + 0.01 * k) * random.Normal() + (k == 0 ? 0.004 * double(i % 3) : 0.0));
  const Eigen::Matrix3d world_from_object = UniformRotation(random);
  const std::vector<float> latent = TurnedChannels(world_from_object, 1.0);
  const Eigen::Matrix3d axes = LatentAxes(latent.data(), 12, points, &readout);
  EXPECT_LT((axes.col(2) - world_from_object.col(2)).norm(), 1e-5);
  EXPECT_NEAR(axes.determinant(), 1.0, 1e-9);
  const Eigen::Matrix3d turn = UniformRotation(random);
  const std::vector<float> turned_latent = TurnedChannels(turn * world_from_object, 1.0);
  const PointsF turned_points = (points.cast<double>() * turn.transpose()).cast<float>();
  EXPECT_LT((LatentAxes(turned_latent.data(), 12, turned_points, &readout) - turn * axes).norm(), 1e-5);
}

TEST(TrainingSetTest, LatentFitAxesAreFittedOnTrainingCloudsAndCancelTheAugmentation) {
  SamplerOptions options = CloudAxesOptions(CloudAxes::kLatentFit, LatentSource::kCached);
  options.held_out_clouds = 0.34;  // of 3 clouds: the last one is held out
  options.latent_fit_ridge = 1e-9;
  TrainingObject object = SyntheticObject(40, 7, true);
  Random random(5);
  for (auto& cloud : object.clouds) {
    cloud.points = PointsF(20, 3);
    for (int64_t i = 0; i < 20; ++i)
      for (int k = 0; k < 3; ++k) cloud.points(i, k) = static_cast<float>((0.01 + 0.01 * k) * random.Normal());
    const std::vector<float> latent = TurnedChannels(cloud.world_from_object.linear(), 1.0);
    object.latents.insert(object.latents.end(), latent.begin(), latent.end());
  }
  const TrainingSet data({object}, options, 0);
  ASSERT_EQ(data.axis_readout().size(), 4u);
  // A held-out cloud's latent never reaches the fit.
  TrainingObject changed = object;
  for (size_t v = 24; v < 36; ++v) changed.latents[v] = -7.0f * changed.latents[v] + 1.0f;
  EXPECT_EQ(TrainingSet({changed}, options, 0).axis_readout(), data.axis_readout());
  changed = object;
  changed.latents[0] += 0.5f;
  EXPECT_NE(TrainingSet({changed}, options, 0).axis_readout(), data.axis_readout());
  // The network frame's z is the object's z, read from the latent of the held-out cloud too.
  for (int c = 0; c < 3; ++c) {
    const Eigen::Isometry3d network_from_object = NetworkFromObject(
        object.clouds[size_t(c)], CloudAxes::kLatentFit, object.latents.data() + 12 * c, 12, &data.axis_readout());
    EXPECT_LT((network_from_object.linear().col(2) - Eigen::Vector3d::UnitZ()).norm(), 1e-4) << c;  // the object z
  }
  Random augmentation(9);
  ExpectAugmentationCancels(data, 2, AugmentationRotation(augmentation));
  EXPECT_THROW(NetworkFromCloudAxes(object.clouds[0], CloudAxes::kLatentFit, object.latents.data(), 12), Error);
  options.latent_fit_ridge = 0;
  EXPECT_NE(options.Check().find("latent_fit_ridge must be > 0"), std::string::npos);
  options.latent_fit_ridge = 1e-3;
  options.latent = LatentSource::kZero;
  EXPECT_NE(options.Check().find("cloud_axes: latent_fit"), std::string::npos);
}

TEST(TrainingSetTest, FrameHeadAxesAreTheEncodersAndCancelTheAugmentation) {
  // A readout that names the object's z and x exactly from TurnedChannels' four 3-vectors.
  const Eigen::Vector3d channels[4] = {{0.3, -0.2, 0.5}, {-0.1, 0.4, 0.2}, {0.6, 0.1, -0.3}, {0.05, 0.2, 0.1}};
  Eigen::Matrix<double, 3, 4> a;
  for (int c = 0; c < 4; ++c) a.col(c) = channels[c];
  // The least-norm solutions of a w = t: w = a^T (a a^T)^-1 t.
  const Eigen::Matrix3d gram_inverse = (a * a.transpose()).inverse();
  const Eigen::Vector4d wz = a.transpose() * (gram_inverse * Eigen::Vector3d::UnitZ());
  const Eigen::Vector4d wx = a.transpose() * (gram_inverse * Eigen::Vector3d(2, 0, 0.5));
  std::vector<double> readout(wz.data(), wz.data() + 4);
  readout.insert(readout.end(), wx.data(), wx.data() + 4);
  SamplerOptions options = CloudAxesOptions(CloudAxes::kFrameHead, LatentSource::kCached);
  TrainingObject object = SyntheticObject(40, 7, true);
  for (auto& cloud : object.clouds) {
    const std::vector<float> latent = TurnedChannels(cloud.world_from_object.linear(), 1.0);
    object.latents.insert(object.latents.end(), latent.begin(), latent.end());
  }
  EXPECT_THROW(TrainingSet({object}, options, 0), InputError);  // no frame head given
  const TrainingSet data({object}, options, 0, readout);
  EXPECT_EQ(data.axis_readout(), readout);
  for (int c = 0; c < 3; ++c) {
    // The x read is made orthogonal to z: the object's own axes, so network = object axes.
    const Eigen::Isometry3d network_from_object = NetworkFromObject(object.clouds[size_t(c)], CloudAxes::kFrameHead,
                                                                    object.latents.data() + 12 * c, 12, &readout);
    EXPECT_LT((network_from_object.linear() - Eigen::Matrix3d::Identity()).norm(), 1e-5) << c;
    const Eigen::Matrix3d axes = FrameHeadAxes(object.latents.data() + 12 * c, 12, readout);
    EXPECT_LT((axes.transpose() * axes - Eigen::Matrix3d::Identity()).norm(), 1e-12);
    EXPECT_NEAR(axes.determinant(), 1.0, 1e-12);
  }
  Random augmentation(9);
  ExpectAugmentationCancels(data, 2, AugmentationRotation(augmentation));
  EXPECT_THROW(NetworkFromCloudAxes(object.clouds[0], CloudAxes::kFrameHead, object.latents.data(), 12), Error);
  const std::vector<float> zero(12, 0.0f);
  EXPECT_EQ(FrameHeadAxes(zero.data(), 12, readout), Eigen::Matrix3d::Identity());
  EXPECT_EQ(AxisReadoutSize(CloudAxes::kFrameHead, 12), 8);
  EXPECT_EQ(AxisReadoutSize(CloudAxes::kLatentFit, 12), 4);
  EXPECT_EQ(AxisReadoutSize(CloudAxes::kRevolution, 12), 0);
}

// Points on a mug in its own axes (z up, the handle toward +x), centred on their mean: the outer
// and inner walls, the rim, the outer and inner bottoms and a handle loop, 6,000 drawn by area and
// farthest-point sampled to 1,500 as the render stage samples; `seen_side` > -1 keeps only the
// points at x >= seen_side * radius (a partial view).
PointsF SyntheticMugPoints(Random& random, double seen_side = -2) {
  std::vector<Eigen::Vector3d> points;
  const double radius = 0.04, wall = 0.004, height = 0.09;
  auto keep = [&](const Eigen::Vector3d& p) {
    if (p.x() >= seen_side * radius) points.push_back(p);
  };
  for (int i = 0; i < 6000; ++i) {
    const double u = random.Uniform(), angle = 2 * M_PI * random.Uniform(), h = height * random.Uniform();
    const Eigen::Vector2d around(std::cos(angle), std::sin(angle));
    if (u < 0.40) {
      keep({radius * around.x(), radius * around.y(), h});
    } else if (u < 0.72) {
      keep({(radius - wall) * around.x(), (radius - wall) * around.y(), wall + (height - wall) * h / height});
    } else if (u < 0.75) {
      const double r = radius - wall * random.Uniform();
      keep({r * around.x(), r * around.y(), height});
    } else if (u < 0.85) {
      const double r = radius * std::sqrt(random.Uniform());
      keep({r * around.x(), r * around.y(), 0.0});
    } else if (u < 0.92) {
      const double r = (radius - wall) * std::sqrt(random.Uniform());
      keep({r * around.x(), r * around.y(), wall});
    } else {  // the handle: a half torus in the xz plane outside the wall
      const double loop = M_PI * (random.Uniform() - 0.5), tube = 2 * M_PI * random.Uniform();
      const Eigen::Vector3d centre(radius + 0.018 * std::cos(loop), 0, height / 2 + 0.025 * std::sin(loop));
      const Eigen::Vector3d out(std::cos(loop), 0, std::sin(loop));
      keep(centre + 0.006 * (std::cos(tube) * out + std::sin(tube) * Eigen::Vector3d::UnitY()));
    }
  }
  PointsF drawn(long(points.size()), 3);
  for (size_t i = 0; i < points.size(); ++i) drawn.row(long(i)) = points[i].transpose().cast<float>();
  const std::vector<int32_t> kept = FarthestPointSample(drawn, 1500);
  PointsF out(long(kept.size()), 3);
  for (size_t i = 0; i < kept.size(); ++i) out.row(long(i)) = drawn.row(kept[i]);
  const Eigen::RowVector3f mean = out.colwise().mean();
  out.rowwise() -= mean;
  return out;
}

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180 / M_PI;
}

TEST(TrainingSetTest, RevolutionAxesFindAMugsAxisAndHandleAndTurnWithTheCloud) {
  Random random(21);
  const PointsF mug = SyntheticMugPoints(random);
  const Eigen::Matrix3d axes = RevolutionAxes(mug);
  EXPECT_LT((axes.transpose() * axes - Eigen::Matrix3d::Identity()).norm(), 1e-9);
  EXPECT_NEAR(axes.determinant(), 1.0, 1e-9);
  EXPECT_LT(AngleDeg(axes.col(2), Eigen::Vector3d::UnitZ()), 1.0);  // the axis, away from the bottom
  EXPECT_LT(AngleDeg(axes.col(0), Eigen::Vector3d::UnitX()), 3.0);  // toward the handle
  for (int trial = 0; trial < 3; ++trial) {
    const Eigen::Matrix3d turn = UniformRotation(random);
    const PointsF turned = (mug.cast<double>() * turn.transpose()).cast<float>();
    EXPECT_LT((RevolutionAxes(turned) - turn * axes).norm(), 1e-4) << trial;
  }
  // Half the mug seen, the handle side: the walls still fix the axis and the handle the turn.
  Random half_random(22);
  const Eigen::Matrix3d half = RevolutionAxes(SyntheticMugPoints(half_random, 0.0));
  EXPECT_LT(AngleDeg(half.col(2), Eigen::Vector3d::UnitZ()), 5.0);
  EXPECT_LT(AngleDeg(half.col(0), Eigen::Vector3d::UnitX()), 5.0);
  EXPECT_TRUE(RevolutionAxes(PointsF::Zero(10, 3)).isIdentity(0.0));

  // Rows in these axes, with or without a latent: an augmentation rotation changes nothing.
  SamplerOptions options = CloudAxesOptions(CloudAxes::kRevolution, LatentSource::kZero);
  EXPECT_EQ(options.Check(), "");
  TrainingObject object = SyntheticObject(40, 6, true);
  for (auto& cloud : object.clouds)
    cloud.points = (mug.cast<double>() * cloud.world_from_object.linear().transpose()).cast<float>();
  TrainingSet data({object}, options, 0);
  ExpectAugmentationCancels(data, 1, AugmentationRotation(random));
  // The network frame is the mug's own, up to the fit.
  const CloudSample& cloud = object.clouds[1];
  const Eigen::Isometry3d network_from_object = NetworkFromObject(cloud, CloudAxes::kRevolution);
  EXPECT_LT(AngleDeg(network_from_object.linear().col(2), Eigen::Vector3d::UnitZ()), 1.0);
}

TEST(TrainingSetTest, HeldOutCloudsNeverReachATrainingRow) {
  SamplerOptions options;
  options.frame = PoseFrame::kCloud;
  options.latent = LatentSource::kCached;
  options.latent_dim = 3;
  options.held_out_clouds = 0.34;  // 1 of the 3 clouds
  EXPECT_EQ(options.TrainingClouds(3), 2);
  EXPECT_EQ(options.TrainingClouds(1), 1);  // never every cloud
  TrainingObject object = SyntheticObject(200, 5, true);
  object.latents = {0, 0, 1, 0, 0, 2, 0, 0, 3};  // the z component names the cloud
  TrainingSet data({object}, options, 0);
  std::vector<float> inputs(10 * 16), targets(6 * 16);
  std::set<int> seen;
  for (int64_t step = 0; step < 10; ++step) {
    data.PrepareBatch(step, 16);
    data.FillTrainingBatch(step, 16, 0, 16, inputs.data(), targets.data());
    for (int c = 0; c < 16; ++c) seen.insert(int(std::lround(inputs[size_t(c * 10 + 9)])));
  }
  EXPECT_EQ(seen, (std::set<int>{1, 2}));
  std::vector<float> validation(10 * size_t(data.validation_rows())),
      validation_targets(6 * size_t(data.validation_rows()));
  data.FillValidation(0, data.validation_rows(), validation.data(), validation_targets.data());
  for (int64_t r = 0; r < data.validation_rows(); ++r) EXPECT_EQ(validation[size_t(r * 10 + 9)], 3.0f);
}

TEST(TrainingSetTest, BatchesDependOnlyOnTheStep) {
  SamplerOptions options;
  options.frame = PoseFrame::kCloud;
  options.rotation_augmentation = 0.7;
  TrainingSet a({SyntheticObject(100, 3, true)}, options, 5);
  TrainingSet b({SyntheticObject(100, 3, true)}, options, 5);
  std::vector<float> inputs_a(7 * 8), targets_a(6 * 8), inputs_b(7 * 8), targets_b(6 * 8);
  for (int64_t step = 0; step < 30; ++step) {  // 11 steps per epoch: crosses two epochs
    a.PrepareBatch(step, 8);
    a.FillTrainingBatch(step, 8, 0, 8, inputs_a.data(), targets_a.data());
  }
  b.PrepareBatch(29, 8);
  b.FillTrainingBatch(29, 8, 0, 4, inputs_b.data(), targets_b.data());
  b.FillTrainingBatch(29, 8, 4, 8, inputs_b.data(), targets_b.data());
  EXPECT_EQ(inputs_a, inputs_b);
  EXPECT_EQ(targets_a, targets_b);
  b.PrepareBatch(18, 8);
  b.FillTrainingBatch(18, 8, 0, 8, inputs_b.data(), targets_b.data());
  EXPECT_NE(inputs_a, inputs_b);
}

TEST(TrainingSetTest, OptionsNameTheirProblem) {
  SamplerOptions options;
  options.rotation_augmentation = 0.7;  // object frame: nothing tells the network about the rotation
  EXPECT_NE(options.Check().find("rotation_augmentation needs frame: cloud"), std::string::npos);
  // A mode is an enum: an unknown name is refused while reading, with the valid names.
  SamplerOptions read;
  const PathContext paths;
  try {
    ReadOptions(YAML::Load("{frame: world}"), "stages.train", paths, read);
    ADD_FAILURE() << "frame: world was accepted";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("'stages.train.frame' must be object or cloud, got 'world'"),
              std::string::npos)
        << error.what();
  }
  SamplerOptions cloud;
  cloud.frame = PoseFrame::kCloud;
  EXPECT_THROW(TrainingSet({SyntheticObject(10, 1, false)}, cloud, 0), ngdf::InputError);
}

}  // namespace
}  // namespace ngdf
