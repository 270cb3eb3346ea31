#include "trainer/training_set.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>

#include "core/control_points.h"
#include "core/error.h"
#include "core/gripper.h"
#include "core/random.h"

namespace ngdf {

std::string SamplerOptions::Check() const {
  std::ostringstream problem;
  const bool cloud = frame == PoseFrame::kCloud;
  if (latent == LatentSource::kCached && !cloud)
    problem << "latent: cached needs frame: cloud (each latent belongs to one rendered cloud)";
  else if (latent != LatentSource::kNone && latent_dim < 1)
    problem << "latent_dim must be >= 1, got " << latent_dim;
  else if (!(rotation_augmentation >= 0 && rotation_augmentation <= 1))
    problem << "rotation_augmentation must be in [0, 1], got " << rotation_augmentation;
  else if (rotation_augmentation > 0 && !cloud)
    problem << "rotation_augmentation needs frame: cloud (in the object frame a rotated pose has no cloud to tell the "
               "network about the rotation)";
  else if (max_validation_rows < 1)
    problem << "max_validation_rows must be >= 1, got " << max_validation_rows;
  else if (AxesFromLatent() && (latent != LatentSource::kCached || !cloud || latent_dim % 3 != 0))
    problem << "cloud_axes: " << EnumName(cloud_axes)
            << " reads the axes from each cloud's latent, so it needs frame: cloud, latent: cached "
               "and a latent_dim that is a multiple of 3";
  else if (!(latent_fit_ridge > 0))
    problem << "latent_fit_ridge must be > 0, got " << latent_fit_ridge;
  else if (!(held_out_clouds >= 0 && held_out_clouds < 1))
    problem << "held_out_clouds must be in [0, 1), got " << held_out_clouds;
  return problem.str();
}

int64_t SamplerOptions::PoseFeatures() const { return 3 + EncodingSize(rotation_encoding); }
int64_t SamplerOptions::InputDim() const { return PoseFeatures() + (latent == LatentSource::kNone ? 0 : latent_dim); }

Eigen::Matrix3d AugmentationRotation(Random& random) {
  const double a = random.Uniform(-M_PI, M_PI), b = random.Uniform(-M_PI, M_PI), c = random.Uniform(-M_PI, M_PI);
  return RotationX(a) * RotationY(b) * RotationZ(c);
}

TrainingSet::TrainingSet(std::vector<TrainingObject> objects, const SamplerOptions& options, uint64_t seed)
    : objects_(std::move(objects)), options_(options), encoding_(options.rotation_encoding), seed_(seed) {
  const std::string problem = options.Check();
  NGDF_CHECK_INPUT(problem.empty(), "sampler options: " << problem);
  std::vector<RowRef> all_validation;
  for (size_t o = 0; o < objects_.size(); ++o) {
    const QueriesRecord& q = objects_[o].queries;
    NGDF_CHECK_INPUT(!q.positives.empty(), "queries of " << q.object_id << " have no positives to learn from");
    NGDF_CHECK_INPUT(options.frame == PoseFrame::kObject || !objects_[o].clouds.empty(),
                     "frame: cloud needs rendered clouds, and " << q.object_id << " has none");
    NGDF_CHECK_INPUT(options.latent != LatentSource::kCached ||
                         objects_[o].latents.size() == objects_[o].clouds.size() * size_t(options.latent_dim),
                     q.object_id << ": " << objects_[o].latents.size() << " cached latent values for "
                                 << objects_[o].clouds.size() << " clouds of latent_dim " << options.latent_dim);
    for (int64_t r = 0; r < q.rows(); ++r)
      (q.validation[r] ? all_validation : training_).push_back(RowRef{static_cast<int32_t>(o), r});
  }
  if (options.cloud_axes == CloudAxes::kLatentFit) {
    // Fitted on the training clouds only: the held-out ones are seen as the planner would.
    std::vector<const float*> latents;
    std::vector<Eigen::Vector3d> object_z;
    for (const TrainingObject& object : objects_)
      for (int64_t c = 0; c < options.TrainingClouds(static_cast<int64_t>(object.clouds.size())); ++c) {
        latents.push_back(object.latents.data() + size_t(c) * size_t(options.latent_dim));
        object_z.push_back(object.clouds[size_t(c)].world_from_object.linear().col(2));
      }
    axis_readout_ = FitAxisReadout(latents, object_z, options.latent_dim, options.latent_fit_ridge);
  }
  if (options.AxesFromLatent()) {
    for (const TrainingObject& object : objects_) {
      std::vector<Eigen::Matrix3d>& axes = latent_axes_.emplace_back();
      for (size_t c = 0; c < object.clouds.size(); ++c)
        axes.push_back(NetworkFromCloudAxes(object.clouds[c], options.cloud_axes,
                                            object.latents.data() + c * size_t(options.latent_dim), options.latent_dim,
                                            &axis_readout_));
    }
  }
  NGDF_CHECK_INPUT(!training_.empty(), "the training set is empty (no query rows outside the validation split)");
  const int64_t keep = std::min<int64_t>(options.max_validation_rows, static_cast<int64_t>(all_validation.size()));
  for (int64_t i = 0; i < keep; ++i)
    validation_.push_back(all_validation[static_cast<size_t>(i * static_cast<int64_t>(all_validation.size()) / keep)]);
}

void TrainingSet::PrepareBatch(int64_t step, int64_t batch) {
  const int64_t per_epoch = steps_per_epoch(batch);
  NGDF_CHECK_INPUT(per_epoch > 0,
                   "batch size " << batch << " is larger than the training set (" << training_rows() << " rows)");
  const int64_t epoch = step / per_epoch;
  if (permutation_epoch_ == epoch) return;
  Random random(MixSeed(seed_, 0x7065726d00000000ULL + static_cast<uint64_t>(epoch)));
  permutation_ = ShuffledIndices(training_.size(), random);
  permutation_epoch_ = epoch;
}

void TrainingSet::Encode(int object, int64_t row, int cloud, const Eigen::Matrix3d& augmentation, float* input,
                         float* target) const {
  // In axes read from the latent, a rotated scene has rotated axes: the augmentation cancels.
  const Eigen::Matrix3d rotation = options_.AxesFromLatent() ? Eigen::Matrix3d::Identity() : augmentation;
  const TrainingObject& item = objects_[static_cast<size_t>(object)];
  const QueriesRecord& q = item.queries;
  Eigen::Isometry3d network_from_object = Eigen::Isometry3d::Identity();
  Eigen::Matrix3d latent_rotation = rotation;
  if (options_.frame == PoseFrame::kCloud) {
    const CloudSample& sample = item.clouds[static_cast<size_t>(cloud)];
    if (options_.AxesFromLatent()) {
      latent_rotation = latent_axes_[static_cast<size_t>(object)][static_cast<size_t>(cloud)];
      network_from_object = NetworkFromObject(sample, latent_rotation);
    } else {
      network_from_object = NetworkFromObject(sample, options_.cloud_axes);
      latent_rotation = rotation * NetworkFromCloudAxes(sample, options_.cloud_axes);
    }
  }
  const bool rotated = !rotation.isIdentity(0.0);
  const bool rotated_latent = !latent_rotation.isIdentity(0.0);
  network_from_object.linear() = rotation * network_from_object.linear();
  network_from_object.translation() = rotation * network_from_object.translation();

  const Eigen::Isometry3d network_from_wrist = network_from_object * q.Pose(row);
  const Eigen::Isometry3d network_from_tip = network_from_wrist * Translation(Eigen::Vector3d(0, 0, kTipOffset));
  for (int k = 0; k < 3; ++k) input[k] = static_cast<float>(network_from_tip.translation()[k]);
  double encoded[6];
  EncodeRotation(network_from_tip.linear(), encoding_, encoded);
  const int rotation_size = EncodingSize(encoding_);
  for (int k = 0; k < rotation_size; ++k) input[3 + k] = static_cast<float>(encoded[k]);
  const int64_t pose_features = options_.PoseFeatures();
  if (options_.latent == LatentSource::kCached) {
    // The encoder is equivariant: the rotated cloud's latent is each 3-vector rotated.
    const float* latent = item.latents.data() + size_t(cloud) * size_t(options_.latent_dim);
    for (int64_t c = 0; c < options_.latent_dim / 3; ++c) {
      const Eigen::Vector3d z(latent[3 * c], latent[3 * c + 1], latent[3 * c + 2]);
      const Eigen::Vector3d rotated = rotated_latent ? Eigen::Vector3d(latent_rotation * z) : z;
      for (int k = 0; k < 3; ++k) input[pose_features + 3 * c + k] = static_cast<float>(rotated[k]);
    }
  } else {
    for (int64_t k = pose_features; k < options_.InputDim(); ++k) input[k] = 0.0f;
  }

  const size_t r = static_cast<size_t>(row);
  if (options_.frame == PoseFrame::kObject && !rotated) {
    for (int k = 0; k < 6; ++k) target[k] = q.distances[6 * r + static_cast<size_t>(k)];
    return;
  }
  // The metric is not rotation invariant: recompute it in the frame the network sees.
  Eigen::Isometry3d object_from_grasp = q.positives[static_cast<size_t>(q.nearest[r])];
  if (q.flipped[r]) object_from_grasp = object_from_grasp * MakeIsometry(RotationZ(M_PI), Eigen::Vector3d::Zero());
  const ControlDistances distances = ControlPointDistances(network_from_wrist, network_from_object * object_from_grasp);
  for (int k = 0; k < 6; ++k) target[k] = static_cast<float>(distances[k]);
}

void TrainingSet::FillTrainingBatch(int64_t step, int64_t batch, int64_t first, int64_t last, float* inputs,
                                    float* targets) const {
  const int64_t per_epoch = steps_per_epoch(batch);
  const int64_t epoch = step / per_epoch;
  NGDF_CHECK(permutation_epoch_ == epoch, "PrepareBatch was not called for step " << step);
  const int64_t start = (step % per_epoch) * batch;
  const int64_t dim = input_dim();
  for (int64_t c = first; c < last; ++c) {
    const RowRef ref = training_[static_cast<size_t>(permutation_[static_cast<size_t>(start + c)])];
    Random random(MixSeed(seed_ ^ (static_cast<uint64_t>(epoch) << 40),
                          static_cast<uint64_t>(ref.object) << 40 ^ static_cast<uint64_t>(ref.row)));
    const auto& clouds = objects_[static_cast<size_t>(ref.object)].clouds;
    const int cloud =
        clouds.empty() ? 0
                       : static_cast<int>(random.UniformInt(uint64_t(options_.TrainingClouds(int64_t(clouds.size())))));
    Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
    if (options_.rotation_augmentation > 0 && random.Uniform() < options_.rotation_augmentation)
      rotation = AugmentationRotation(random);
    Encode(ref.object, ref.row, cloud, rotation, inputs + c * dim, targets + c * 6);
  }
}

void TrainingSet::FillValidation(int64_t begin, int64_t end, float* inputs, float* targets) const {
  const int64_t dim = input_dim();
  for (int64_t i = begin; i < end; ++i) {
    const RowRef ref = validation_[static_cast<size_t>(i)];
    // Held-out clouds when there are any, so validation measures shape generalisation too.
    const int64_t clouds = static_cast<int64_t>(objects_[static_cast<size_t>(ref.object)].clouds.size());
    const int64_t first = options_.FirstEvaluationCloud(clouds);
    const int cloud = clouds == 0 ? 0 : static_cast<int>(first + ref.row % (clouds - first));
    Encode(ref.object, ref.row, cloud, Eigen::Matrix3d::Identity(), inputs + (i - begin) * dim,
           targets + (i - begin) * 6);
  }
}

}  // namespace ngdf
