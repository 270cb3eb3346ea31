// The sampler (frames, augmentation, step-determined batches), the training loop (learns,
// resumes bit-exactly, same bytes for a fixed thread count) and the planner's loader.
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
#include "trainer/checkpoint.h"
#include "trainer/trainer.h"
#include "trainer/training_set.h"

namespace ngdf {
namespace {

Eigen::Isometry3d RandomPose(Random& random, double radius) {
  return MakeIsometry(UniformRotation(random), UniformInBall(random, radius));
}

// Queries around two positives, labelled like the queries stage does (nearest under the mean
// per-point distance), stored in float as the file stores them.
QueriesRecord SyntheticQueries(int rows, uint64_t seed) {
  Random random(seed);
  QueriesRecord q;
  q.object_id = "synthetic";
  q.positives = {RandomPose(random, 0.05), RandomPose(random, 0.05)};
  q.positive_source_index = {0, 1};
  for (int r = 0; r < rows; ++r) {
    const Eigen::Isometry3d pose = RandomPose(random, 0.3);
    const Eigen::Quaterniond quaternion = QuaternionFromMatrix(pose.linear());
    for (int k = 0; k < 3; ++k) q.positions.push_back(static_cast<float>(pose.translation()[k]));
    for (double v : {quaternion.w(), quaternion.x(), quaternion.y(), quaternion.z()})
      q.quaternions.push_back(static_cast<float>(v));
    const Eigen::Isometry3d stored = q.Pose(r);
    int best = 0;
    ControlDistances best_distances;
    double best_mean = INFINITY;
    for (int g = 0; g < 2; ++g) {
      const ControlDistances d = ControlPointDistances(stored, q.positives[size_t(g)]);
      if (d.mean() < best_mean) best_mean = d.mean(), best = g, best_distances = d;
    }
    q.nearest.push_back(best);
    q.flipped.push_back(0);
    for (int k = 0; k < 6; ++k) q.distances.push_back(static_cast<float>(best_distances[k]));
    q.is_positive.push_back(0);
    q.validation.push_back(r % 10 == 0);
  }
  return q;
}

TrainingObject SyntheticObject(int rows, uint64_t seed, bool with_cloud) {
  TrainingObject object;
  object.queries = SyntheticQueries(rows, seed);
  if (with_cloud) {
    Random random(seed + 1);
    for (int c = 0; c < 3; ++c) {
      CloudSample sample;
      sample.world_from_object = MakeIsometry(UniformRotation(random), Eigen::Vector3d(0, 0, 0.8));
      sample.cloud_mean = Eigen::Vector3d(0.01 * c, -0.02, 0.81);
      object.clouds.push_back(sample);
    }
  }
  return object;
}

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

MlpConfig TinyModel(int64_t input_dim) {
  MlpConfig model;
  model.input_dim = input_dim;
  model.hidden_width = 32;
  model.hidden_layers = 3;
  model.weight_norm_layers = {1, 2, 3};
  return model;
}

TrainOptions TinyTraining(int64_t steps) {
  TrainOptions options;
  options.batch_size = 16;
  options.steps = steps;
  options.learning_rate = 1e-3;
  options.log_every = 10;
  options.validate_every = 25;
  options.checkpoint_every = 1000;
  return options;
}

TEST(TrainerTest, LearnsTheSyntheticField) {
  TrainingSet data({SyntheticObject(600, 4, false)}, SamplerOptions{}, 0);
  Trainer trainer(TinyModel(7), data, TinyTraining(400), 0, 1);
  const double before = trainer.Validate();
  const TrainSummary summary = trainer.Run();
  EXPECT_TRUE(summary.finished);
  EXPECT_EQ(summary.step, 400);
  EXPECT_LT(summary.final_validation_loss, 0.6 * before) << "before " << before;
  EXPECT_NEAR(summary.final_validation_loss, trainer.Validate(), 1e-12);
}

// Issue 24, 4: a diverged training stops at the step where the loss stops being finite, so no
// NaN model reaches export.
TEST(TrainerTest, ANonFiniteLossStopsTrainingNamingTheStep) {
  TrainingSet data({SyntheticObject(600, 4, false)}, SamplerOptions{}, 0);
  TrainOptions options = TinyTraining(400);
  options.learning_rate = 1e12;
  Trainer trainer(TinyModel(7), data, options, 0, 1);
  try {
    trainer.Run();
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("training step "), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("not finite"), std::string::npos) << e.what();
  }
}

TEST(TrainerTest, KilledAndResumedTrainingEqualsTheUninterruptedRun) {
  SamplerOptions options;
  options.frame = PoseFrame::kCloud;
  options.rotation_augmentation = 0.7;
  const testing::ScratchDir scratch("trainer_resume");
  auto make_data = [&] { return TrainingSet({SyntheticObject(300, 5, true)}, options, 11); };
  TrainingSet straight_data = make_data();
  Trainer straight(TinyModel(7), straight_data, TinyTraining(60), 11, 2);
  straight.Run();

  TrainingSet first_data = make_data();
  Trainer first(TinyModel(7), first_data, TinyTraining(60), 11, 2);
  TrainCallbacks stop_at_30;
  stop_at_30.should_stop = [&] { return first.step() == 30; };
  EXPECT_FALSE(first.Run(stop_at_30).finished);
  const auto path = scratch.path() / "step_30.h5";
  WriteCheckpoint(path, first.Snapshot("stamp"));

  TrainingSet second_data = make_data();
  Trainer second(TinyModel(7), second_data, TinyTraining(60), 11, 2);
  const TrainingCheckpoint loaded = ReadCheckpoint(path);
  EXPECT_EQ(loaded.stamp, "stamp");
  EXPECT_EQ(loaded.step, 30);
  second.Restore(loaded);
  EXPECT_TRUE(second.Run().finished);
  EXPECT_EQ(second.params(), straight.params());
  const auto a = second.Snapshot("s"), b = straight.Snapshot("s");
  EXPECT_EQ(a.first_moment, b.first_moment);
  EXPECT_EQ(a.second_moment, b.second_moment);
  ASSERT_EQ(a.history.size(), b.history.size());
  for (size_t i = 0; i < a.history.size(); ++i) {
    EXPECT_EQ(a.history[i].train_loss, b.history[i].train_loss);
    EXPECT_EQ(a.history[i].validation_loss, b.history[i].validation_loss);
  }
  // And the files: same state, same bytes.
  WriteCheckpoint(scratch.path() / "a.h5", a);
  WriteCheckpoint(scratch.path() / "b.h5", b);
  EXPECT_EQ(testing::FileBytes(scratch.path() / "a.h5"), testing::FileBytes(scratch.path() / "b.h5"));
}

TEST(TrainerTest, CosineScheduleAnnealsFromTheRateToZeroAndNamesABadSchedule) {
  TrainOptions options = TinyTraining(100);
  EXPECT_EQ(LearningRateScale(options.learning_rate_schedule, 37, 100), 1.0) << "constant is the default";
  options.learning_rate_schedule = LearningRateSchedule::kCosine;
  EXPECT_EQ(LearningRateScale(options.learning_rate_schedule, 0, 100), 1.0);
  EXPECT_NEAR(LearningRateScale(options.learning_rate_schedule, 50, 100), 0.5, 1e-15);
  EXPECT_NEAR(LearningRateScale(options.learning_rate_schedule, 25, 100), 0.5 * (1 + std::sqrt(0.5)), 1e-15);
  EXPECT_GT(LearningRateScale(options.learning_rate_schedule, 99, 100), 0.0);
  EXPECT_LT(LearningRateScale(options.learning_rate_schedule, 99, 100), 1e-3);
  for (int64_t step = 1; step < 100; ++step)
    EXPECT_LT(LearningRateScale(options.learning_rate_schedule, step, 100),
              LearningRateScale(options.learning_rate_schedule, step - 1, 100))
        << step;
  try {
    ReadOptions(YAML::Load("{learning_rate_schedule: linear}"), "stages.train", PathContext{}, options);
    ADD_FAILURE() << "a linear schedule was accepted";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what())
                  .find("'stages.train.learning_rate_schedule' must be constant or cosine, got 'linear'"),
              std::string::npos)
        << error.what();
  }
}

TEST(TrainerTest, CosineTrainingTakesSmallerStepsAndResumesBitExactly) {
  auto make_data = [] { return TrainingSet({SyntheticObject(300, 5, false)}, SamplerOptions{}, 3); };
  TrainOptions cosine = TinyTraining(60);
  cosine.learning_rate_schedule = LearningRateSchedule::kCosine;
  TrainingSet constant_data = make_data(), straight_data = make_data();
  Trainer constant(TinyModel(7), constant_data, TinyTraining(60), 3, 2);
  Trainer straight(TinyModel(7), straight_data, cosine, 3, 2);
  ASSERT_EQ(constant.params(), straight.params()) << "the schedule must not change the initialisation";
  const ParameterVector<float> initial = constant.params();
  constant.Run();
  straight.Run();
  // Every cosine step is at most the constant one (Adam's steps scale with the rate), so the
  // annealed run ends nearer its start.
  double moved_constant = 0, moved_cosine = 0;
  for (size_t i = 0; i < initial.size(); ++i) {
    moved_constant += std::abs(double(constant.params()[i]) - double(initial[i]));
    moved_cosine += std::abs(double(straight.params()[i]) - double(initial[i]));
  }
  EXPECT_LT(moved_cosine, moved_constant);

  TrainingSet first_data = make_data();
  Trainer first(TinyModel(7), first_data, cosine, 3, 2);
  TrainCallbacks stop_at_20;
  stop_at_20.should_stop = [&] { return first.step() == 20; };
  first.Run(stop_at_20);
  TrainingSet second_data = make_data();
  Trainer second(TinyModel(7), second_data, cosine, 3, 2);
  second.Restore(first.Snapshot("s"));
  second.Run();
  EXPECT_EQ(second.params(), straight.params());

  // A schedule's rates depend on the end, so a checkpoint of a run with another length is refused.
  TrainOptions longer = cosine;
  longer.steps = 90;
  TrainingSet longer_data = make_data();
  Trainer resumed_longer(TinyModel(7), longer_data, longer, 3, 2);
  try {
    resumed_longer.Restore(first.Snapshot("s"));
    FAIL() << "resumed a cosine run with another total_steps";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("total_steps"), std::string::npos) << error.what();
  }
}

TEST(TrainerTest, RestoreRejectsAnotherConfiguration) {
  TrainingSet data({SyntheticObject(100, 6, false)}, SamplerOptions{}, 0);
  Trainer trainer(TinyModel(7), data, TinyTraining(10), 0, 1);
  TrainingCheckpoint checkpoint = trainer.Snapshot("");
  checkpoint.batch_size = 99;
  try {
    trainer.Restore(checkpoint);
    FAIL() << "restored a checkpoint with another batch size";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("batch_size differs"), std::string::npos) << error.what();
  }
}

TEST(GraspFieldTest, ExportedFieldMatchesTheTrainerAndItsPoseGradientMatchesFiniteDifferences) {
  const testing::ScratchDir scratch("grasp_field");
  TrainingSet data({SyntheticObject(200, 7, false)}, SamplerOptions{}, 0);
  Trainer trainer(TinyModel(7), data, TinyTraining(50), 3, 1);
  trainer.Run();
  TrainingCheckpoint checkpoint = trainer.Snapshot("stamp");
  checkpoint.objects = {"synthetic"};
  WriteModelFile(scratch.path() / "ngdf_model.h5", ModelFromCheckpoint(checkpoint));
  const GraspField field = GraspField::Load(scratch.path() / "ngdf_model.h5");
  EXPECT_EQ(field.info().frame, PoseFrame::kObject);
  EXPECT_EQ(field.info().trained_steps, 50);
  EXPECT_EQ(field.input_dim(), 7);

  // Weight normalisation folded: the same outputs as the training network.
  const int64_t rows = data.validation_rows();
  std::vector<float> inputs(size_t(rows * 7)), targets(size_t(rows * 6)), outputs(size_t(rows * 6));
  data.FillValidation(0, rows, inputs.data(), targets.data());
  GraspFieldEvaluator evaluator(field, 8);
  evaluator.Evaluate(inputs.data(), rows, outputs.data());
  MlpWorkspace<float> ws(trainer.layout(), rows);
  std::copy(inputs.begin(), inputs.end(), ws.input().data());
  MlpForward(trainer.layout(), trainer.params().data(), ws, rows);
  for (int64_t i = 0; i < rows * 6; ++i) EXPECT_NEAR(outputs[size_t(i)], ws.output().data()[i], 1e-5);

  // d(mean distance)/d(input) against central differences of the loaded field.
  Random random(3);
  float input[7];
  field.EncodeWristPose(RandomPose(random, 0.2), input);
  float gradient[7];
  evaluator.MeanDistanceWithGradient(input, gradient);
  for (int k = 0; k < 7; ++k) {
    float up[7], down[7], unused[7];
    std::copy(input, input + 7, up);
    std::copy(input, input + 7, down);
    up[k] += 1e-3f;
    down[k] -= 1e-3f;
    const double numeric =
        (evaluator.MeanDistanceWithGradient(up, unused) - evaluator.MeanDistanceWithGradient(down, unused)) / 2e-3;
    EXPECT_NEAR(gradient[k], numeric, 2e-3 * (1 + std::abs(numeric))) << "input " << k;
  }
  // The planner's path (latent fixed once, pose columns only) gives the same value and gradient.
  evaluator.SetLatent(input + 7);
  float pose_gradient[7];
  const float mean = evaluator.MeanDistanceWithPoseGradient(input, pose_gradient);
  EXPECT_NEAR(mean, evaluator.MeanDistanceWithGradient(input, gradient), 1e-6);
  for (int k = 0; k < 7; ++k) EXPECT_NEAR(pose_gradient[k], gradient[k], 1e-6 * (1 + std::abs(gradient[k])));
}

TEST(GraspFieldTest, PosePathWithAFixedLatentMatchesTheFullGradient) {
  MlpConfig config = TinyModel(7 + 5);
  config.weight_norm_layers.clear();
  const MlpLayout layout(config);
  ParameterVector<float> params(layout.parameter_count());
  InitializeMlp(layout, 4, params.data());
  GraspFieldInfo info;
  info.latent = LatentSource::kZero;
  info.latent_dim = 5;
  const GraspField field(config, params, info);
  GraspFieldEvaluator evaluator(field, 1);
  Random random(8);
  float input[12], gradient[12], pose_gradient[7];
  for (float& v : input) v = static_cast<float>(random.Normal());
  const float full = evaluator.MeanDistanceWithGradient(input, gradient);
  evaluator.SetLatent(input + 7);
  const float fast = evaluator.MeanDistanceWithPoseGradient(input, pose_gradient);
  EXPECT_NEAR(fast, full, 1e-6);
  for (int k = 0; k < 7; ++k) EXPECT_NEAR(pose_gradient[k], gradient[k], 1e-5 * (1 + std::abs(gradient[k]))) << k;
}

TEST(GraspFieldTest, AnEnsembleIsTheMeanOfItsMembersAndItsGradientMatchesFiniteDifferences) {
  const testing::ScratchDir scratch("grasp_field_ensemble");
  TrainingSet data({SyntheticObject(200, 7, false)}, SamplerOptions{}, 0);
  auto train_and_export = [&](const MlpConfig& model, uint64_t seed, const std::string& name) {
    Trainer trainer(model, data, TinyTraining(30), seed, 1);
    trainer.Run();
    TrainingCheckpoint checkpoint = trainer.Snapshot("stamp");
    checkpoint.objects = {"synthetic"};
    WriteModelFile(scratch.path() / name, ModelFromCheckpoint(checkpoint));
    return scratch.path() / name;
  };
  const auto a = train_and_export(TinyModel(7), 3, "a.h5"), b = train_and_export(TinyModel(7), 4, "b.h5");
  const GraspField field_a = GraspField::Load(a), field_b = GraspField::Load(b);
  const GraspField ensemble = GraspField::LoadEnsemble({a, b});
  EXPECT_EQ(field_a.members(), 1);
  EXPECT_EQ(ensemble.members(), 2);

  const int64_t rows = 20;
  std::vector<float> inputs(size_t(rows * 7)), targets(size_t(rows * 6));
  data.FillValidation(0, rows, inputs.data(), targets.data());
  std::vector<float> out_a(size_t(rows * 6)), out_b(out_a), out_mean(out_a), out_alone(out_a);
  GraspFieldEvaluator eval_a(field_a, 8), eval_b(field_b, 8), eval_mean(ensemble, 8);
  eval_a.Evaluate(inputs.data(), rows, out_a.data());
  eval_b.Evaluate(inputs.data(), rows, out_b.data());
  eval_mean.Evaluate(inputs.data(), rows, out_mean.data());
  double largest_gap = 0;
  for (size_t i = 0; i < out_a.size(); ++i) {
    EXPECT_NEAR(out_mean[i], 0.5f * (out_a[i] + out_b[i]), 1e-6);
    largest_gap = std::max(largest_gap, double(std::abs(out_a[i] - out_b[i])));
  }
  EXPECT_GT(largest_gap, 1e-3) << "two initialisations should give two different fields";
  // A one-member ensemble is the field itself, to the bit.
  const GraspField alone = GraspField::LoadEnsemble({a});
  GraspFieldEvaluator eval_alone(alone, 8);
  eval_alone.Evaluate(inputs.data(), rows, out_alone.data());
  EXPECT_EQ(out_alone, out_a);

  // The gradient of the mean, checked against central differences and against the pose path.
  float input[7], gradient[7], unused[7], pose_gradient[7];
  std::copy_n(inputs.data(), 7, input);
  const float mean = eval_mean.MeanDistanceWithGradient(input, gradient);
  float ga[7], gb[7];
  EXPECT_NEAR(mean, 0.5f * (eval_a.MeanDistanceWithGradient(input, ga) + eval_b.MeanDistanceWithGradient(input, gb)),
              1e-6);
  for (int k = 0; k < 7; ++k) {
    float up[7], down[7];
    std::copy_n(input, 7, up);
    std::copy_n(input, 7, down);
    up[k] += 1e-3f;
    down[k] -= 1e-3f;
    const double numeric =
        (eval_mean.MeanDistanceWithGradient(up, unused) - eval_mean.MeanDistanceWithGradient(down, unused)) / 2e-3;
    EXPECT_NEAR(gradient[k], numeric, 2e-3 * (1 + std::abs(numeric))) << "input " << k;
    EXPECT_NEAR(gradient[k], 0.5f * (ga[k] + gb[k]), 1e-6) << "input " << k;
  }
  eval_mean.SetLatent(input + 7);
  EXPECT_NEAR(eval_mean.MeanDistanceWithPoseGradient(input, pose_gradient), mean, 1e-6);
  for (int k = 0; k < 7; ++k) EXPECT_NEAR(pose_gradient[k], gradient[k], 1e-6 * (1 + std::abs(gradient[k]))) << k;

  // A member of another shape is refused, naming both files.
  MlpConfig wider = TinyModel(7);
  wider.hidden_width = 48;
  const auto c = train_and_export(wider, 3, "wider.h5");
  try {
    GraspField::LoadEnsemble({a, c});
    FAIL() << "joined fields of two shapes";
  } catch (const InputError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("wider.h5 cannot join an ensemble with"), std::string::npos) << message;
    EXPECT_NE(message.find("the decoder's shape differs"), std::string::npos) << message;
  }
}

TEST(GraspFieldTest, LoadNamesTheFileAndTheProblem) {
  const testing::ScratchDir scratch("grasp_field_bad");
  try {
    GraspField::Load(scratch.path() / "absent.h5");
    FAIL();
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("absent.h5: no such model file"), std::string::npos);
  }
}

// Issue 24, 9: the thread count does not change what training computes. The layers are wide
// enough (200 rows) that the members' row blocks end at different places for 1, 2 and 3 threads.
TEST(TrainerTest, TheThreadCountDoesNotChangeTheWeights) {
  MlpConfig model = TinyModel(7);
  model.hidden_width = 200;
  std::vector<ParameterVector<float>> params;
  std::vector<double> losses;
  for (int threads : {1, 2, 3}) {
    TrainingSet data({SyntheticObject(300, 5, false)}, SamplerOptions{}, 3);
    Trainer trainer(model, data, TinyTraining(12), 3, threads);
    const TrainSummary summary = trainer.Run();
    params.push_back(trainer.params());
    losses.push_back(summary.final_validation_loss);
  }
  EXPECT_EQ(params[0], params[1]);
  EXPECT_EQ(params[0], params[2]);
  EXPECT_EQ(losses[0], losses[1]);
  EXPECT_EQ(losses[0], losses[2]);
}

// Issue 23: query rows beyond the memory budget are streamed from the files. An epoch holds the
// same rows, each with the same cloud and rotation, in another order; validation is the same;
// a batch depends on the step alone (a fresh set asked for step k gives step k).
TEST(TrainingSetTest, StreamedRowsAreTheLoadedRowsInAnotherOrder) {
  testing::ScratchDir dir("stream");
  std::vector<TrainingObject> loaded, streamed;
  for (int o = 0; o < 3; ++o) {
    TrainingObject object = SyntheticObject(230 + 40 * o, 20 + o, true);
    object.queries.object_id = "object" + std::to_string(o);
    const auto path = dir.path() / ("q" + std::to_string(o) + ".h5");
    WriteQueriesFile(path, object.queries);
    TrainingObject header = object;
    header.queries = ReadQueriesHeader(path);
    header.queries_path = path;
    loaded.push_back(object);
    streamed.push_back(header);
  }
  SamplerOptions options;
  options.frame = PoseFrame::kCloud;
  options.rotation_augmentation = 0.5;
  options.max_validation_rows = 37;
  options.stream_chunk_rows = 50;
  options.memory_budget_mb = 100.0 * (QueriesRecord::kRowBytes + 8) / 1048576.0;  // windows of one chunk
  TrainingSet memory(loaded, options, 9), stream(streamed, options, 9), resumed(streamed, options, 9);
  ASSERT_TRUE(stream.streaming());
  ASSERT_FALSE(memory.streaming());
  ASSERT_EQ(stream.training_rows(), memory.training_rows());
  ASSERT_EQ(stream.validation_rows(), memory.validation_rows());
  const int64_t dim = memory.input_dim(), batch = 32, steps = memory.steps_per_epoch(batch);
  auto validation = [&](TrainingSet& set) {
    std::vector<float> inputs(dim * set.validation_rows()), targets(6 * set.validation_rows());
    set.FillValidation(0, set.validation_rows(), inputs.data(), targets.data());
    return std::make_pair(inputs, targets);
  };
  EXPECT_EQ(validation(stream), validation(memory));
  // Epoch 1 (not 0: the draws depend on the epoch), every row of it as a column of inputs and targets.
  auto epoch_rows = [&](TrainingSet& set, std::vector<std::vector<float>>* batches) {
    std::vector<std::vector<float>> rows;
    for (int64_t step = steps; step < 2 * steps; ++step) {
      std::vector<float> inputs(dim * batch), targets(6 * batch);
      set.PrepareBatch(step, batch);
      set.FillTrainingBatch(step, batch, 0, batch, inputs.data(), targets.data());
      for (int64_t c = 0; c < batch; ++c) {
        std::vector<float> row(inputs.begin() + c * dim, inputs.begin() + (c + 1) * dim);
        row.insert(row.end(), targets.begin() + c * 6, targets.begin() + (c + 1) * 6);
        rows.push_back(row);
      }
      if (batches) batches->push_back(inputs);
    }
    return rows;
  };
  std::vector<std::vector<float>> stream_batches;
  auto in_memory = epoch_rows(memory, nullptr), in_stream = epoch_rows(stream, &stream_batches);
  EXPECT_NE(in_memory, in_stream);  // another order
  // Both drop the same number of rows at the epoch's end (drop_last), but not the same rows:
  // compare all the rows of a whole number of chunks instead, the epoch's multiset up to that.
  std::sort(in_memory.begin(), in_memory.end());
  std::sort(in_stream.begin(), in_stream.end());
  int64_t common = 0;
  for (size_t i = 0, j = 0; i < in_memory.size() && j < in_stream.size();) {
    if (in_memory[i] == in_stream[j])
      ++common, ++i, ++j;
    else if (in_memory[i] < in_stream[j])
      ++i;
    else
      ++j;
  }
  const int64_t dropped = memory.training_rows() - steps * batch;
  EXPECT_GE(common, steps * batch - dropped) << "rows of one epoch that both orders hold, identically encoded";
  // A fresh streamed set asked for one step of the epoch gives that step.
  const int64_t step = steps + steps / 2;
  std::vector<float> inputs(dim * batch), targets(6 * batch);
  resumed.PrepareBatch(step, batch);
  resumed.FillTrainingBatch(step, batch, 0, batch, inputs.data(), targets.data());
  EXPECT_EQ(inputs, stream_batches[size_t(step - steps)]);
}

// Issue 23: data-parallel training. Rank 0 trains; ranks 1.. serve in threads of this process
// (an InProcessGroup), as MPI ranks do in separate processes (tests/tools/mpi_train_test.sh).
struct GroupRun {
  ParameterVector<float> params;
  std::vector<HistoryRow> history;
  TrainingCheckpoint at_step_4;
};

GroupRun TrainInGroup(int ranks, int64_t micro_batches, int threads, const TrainingCheckpoint* resume = nullptr) {
  MlpConfig model = TinyModel(7);
  model.hidden_width = 96;
  TrainOptions options = TinyTraining(9);
  options.batch_size = 21;  // leaves of unequal rows
  options.micro_batches = micro_batches;
  options.checkpoint_every = 4;
  options.validate_every = 3;
  InProcessGroup group(ranks);
  std::vector<std::thread> serving;
  for (int r = 1; r < ranks; ++r) serving.emplace_back([&, r] { ServeDataParallelJobs(group.Rank(r)); });
  GroupRun result;
  {
    TrainingSet data({SyntheticObject(300, 5, false)}, SamplerOptions{}, 3);
    Trainer trainer(model, data, options, 3, threads, &group.Rank(0));
    if (resume) trainer.Restore(*resume);
    TrainCallbacks callbacks;
    callbacks.checkpoint = [&](const TrainingCheckpoint& c) {
      if (c.step == 4) result.at_step_4 = c;
    };
    trainer.Run(callbacks);
    result.params = trainer.params();
    result.history = trainer.history();
  }
  EndDataParallelJobs(group.Rank(0));
  for (auto& thread : serving) thread.join();
  return result;
}

void ExpectSameRun(const GroupRun& a, const GroupRun& b, const std::string& what) {
  EXPECT_EQ(a.params, b.params) << what;
  ASSERT_EQ(a.history.size(), b.history.size()) << what;
  for (size_t i = 0; i < a.history.size(); ++i) {
    EXPECT_EQ(a.history[i].train_loss, b.history[i].train_loss) << what << ", history row " << i;
    EXPECT_EQ(a.history[i].validation_loss, b.history[i].validation_loss) << what << ", history row " << i;
  }
}

TEST(TrainerTest, TheRankCountDoesNotChangeTheWeights) {
  const GroupRun one = TrainInGroup(1, 4, 1);
  ExpectSameRun(one, TrainInGroup(2, 4, 1), "2 ranks");
  ExpectSameRun(one, TrainInGroup(3, 4, 2), "3 ranks of 2 threads");
  ExpectSameRun(one, TrainInGroup(4, 4, 1), "4 ranks");
  // The micro-batches are what the sum is over: one product over the batch rounds otherwise.
  const GroupRun unsplit = TrainInGroup(1, 1, 1);
  EXPECT_NE(one.params, unsplit.params);
  EXPECT_NEAR(one.history.back().validation_loss, unsplit.history.back().validation_loss, 1e-4);
}

TEST(TrainerTest, ACheckpointOfOneRankCountResumesUnderAnother) {
  const GroupRun whole = TrainInGroup(2, 4, 1);
  ASSERT_EQ(whole.at_step_4.step, 4);
  ExpectSameRun(whole, TrainInGroup(1, 4, 2, &whole.at_step_4), "2 ranks resumed as 1");
  ExpectSameRun(whole, TrainInGroup(3, 4, 1, &whole.at_step_4), "2 ranks resumed as 3");
}

TEST(TrainerTest, MoreRanksThanMicroBatchesIsRefusedNamingTheOption) {
  InProcessGroup group(3);
  TrainingSet data({SyntheticObject(300, 5, false)}, SamplerOptions{}, 3);
  TrainOptions options = TinyTraining(2);
  options.micro_batches = 2;
  try {
    Trainer trainer(TinyModel(7), data, options, 3, 1, &group.Rank(0));
    FAIL() << "3 ranks with 2 micro-batches were accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("micro_batches >= 3"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ngdf
