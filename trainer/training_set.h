// The sampler: joins an object's labelled queries (ngdf.queries) with its rendered clouds
// (ngdf.clouds) and turns rows into network inputs and targets.
//
// Input of one row: the tip pose (wrist * wrist_from_tip) in the network frame, encoded as
// position + rotation (quaternion w >= 0 or two columns), followed by the shape latent. The
// target: the 6 per-control-point L1 distances to the row's nearest positive (m).
// Frames: `object` uses the object frame of ngdf.object (one fixed object pose, no cloud);
// `cloud` draws one of the object's training clouds per row and uses its network frame: origin at
// the cloud mean, with world axes (the original's planner) or the object's axes (`cloud_axes:
// object`, the original's training frame "pctr"; the cached latent is then rotated into the
// object's axes too, which the equivariant encoder makes exact) or axes read from the cloud's own
// latent (`cloud_axes: latent`, LatentAxes below: known at planning time, unlike the object's), or
// with z read from the latent by a linear readout fitted to the training clouds' object z axes
// (`cloud_axes: latent_fit`, FitAxisReadout below).
// The last `held_out_clouds` fraction of each object's clouds never reaches a training row: the
// validation rows and the level-set evaluation use them.
// Augmentation (the original's, training rows only): with probability p, R = Rx(a) Ry(b) Rz(c),
// a, b, c ~ U(-pi, pi), left-multiplied onto pose, grasp and cloud about the network origin;
// targets are then recomputed in the rotated frame against the same grasp.
// Every row's random draws are seeded by (seed, epoch, row), so a batch depends only on the
// step number: resuming needs no generator state.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "core/clouds_file.h"
#include "core/geometry.h"
#include "core/queries_file.h"

namespace ngdf {

// cloud_axes values whose network frame is read from each cloud's latent: latent and latent_fit.
inline bool AxesFromLatent(const std::string& cloud_axes) { return cloud_axes == "latent" || cloud_axes == "latent_fit"; }

struct SamplerOptions {
  std::string frame = "object";          // object | cloud
  std::string latent = "none";           // none | zero (zeros of latent_dim) | cached (the embed stage's latents)
  int64_t latent_dim = 768;
  double rotation_augmentation = 0.0;    // probability per training row (the original: 0.7)
  std::string rotation_encoding = "quaternion";  // quaternion | two_column
  int64_t max_validation_rows = 20000;   // validation rows used (evenly spaced over all of them)
  std::string cloud_axes = "world";      // world | object | latent | latent_fit: the axes of the cloud frame
  double held_out_clouds = 0.2;          // fraction of each object's clouds kept for validation (the original's 0.2)
  double latent_fit_ridge = 1e-3;        // cloud_axes: latent_fit: ridge weight of the readout's least squares

  template <class V> void Visit(V& v) {
    v("frame", frame, "pose frame: object (fixed object pose, no clouds) or cloud (network frame of a rendered cloud)");
    v("latent", latent, "shape input: none, zero (a zero latent of latent_dim, the encoder-free ablation) or cached (the embed stage's latent of the row's cloud; needs frame: cloud)");
    v("latent_dim", latent_dim, "latent size when latent is not none");
    v("rotation_augmentation", rotation_augmentation, "probability of the original's random rotation per training row (needs frame: cloud)");
    v("rotation_encoding", rotation_encoding, "network rotation input: quaternion (w >= 0, the paper's) or two_column");
    v("max_validation_rows", max_validation_rows, "validation rows used per evaluation (evenly spaced)");
    v("cloud_axes", cloud_axes, "axes of the cloud frame: world (as the planner sees a cloud), object (the original's training frame), latent (read from the cloud's latent) or latent_fit (z read from the latent by a readout fitted to the training clouds' object z)");
    v("held_out_clouds", held_out_clouds, "fraction of each object's clouds (the last ones) held out of training, for validation and the level-set evaluation");
    v("latent_fit_ridge", latent_fit_ridge, "cloud_axes: latent_fit: ridge weight of the readout's least squares (latents scaled to unit norm)");
  }
  std::string Check() const;
  bool AxesFromLatent() const { return ngdf::AxesFromLatent(cloud_axes); }
  int64_t PoseFeatures() const;
  int64_t InputDim() const;
  // Clouds [0, TrainingClouds(n)) feed training rows, the rest are held out (none held out when
  // that would leave no training cloud).
  int64_t TrainingClouds(int64_t clouds) const;
  // The first cloud validation and evaluation draw from: the first held-out one, or 0 (every
  // cloud) when none is held out.
  int64_t FirstEvaluationCloud(int64_t clouds) const;
};

// The network frame of a rendered cloud, as a transform from the object frame. `latent` is the
// cloud's latent in world axes (latent_dim values), read only by cloud_axes: latent and
// latent_fit; `axis_readout` (latent_dim / 3 weights) only by latent_fit.
Eigen::Isometry3d NetworkFromObject(const CloudSample& cloud, const std::string& cloud_axes,
                                    const float* latent = nullptr, int64_t latent_dim = 0,
                                    const std::vector<double>* axis_readout = nullptr);
// The same for network axes given as a rotation from the world's axes.
Eigen::Isometry3d NetworkFromObject(const CloudSample& cloud, const Eigen::Matrix3d& network_from_world_axes);
// The rotation from the cloud's stored points (world axes) to the network frame's axes.
Eigen::Matrix3d NetworkFromCloudAxes(const CloudSample& cloud, const std::string& cloud_axes,
                                     const float* latent = nullptr, int64_t latent_dim = 0,
                                     const std::vector<double>* axis_readout = nullptr);
// cloud_axes: latent. The axes (columns, in the axes of `latent` and `points`) that a cloud's
// equivariant latent defines: z is the principal direction of its 3-vectors, signed toward their
// sum; x is the principal direction of the centred points across z, signed by their third moment.
// Rotating cloud and latent by R rotates the axes by R, so the network input no longer depends on
// the cloud's orientation and rotation augmentation cancels. A zero latent gives the identity.
// With `axis_readout`, z is the readout's combination of the 3-vectors instead (ReadAxis).
Eigen::Matrix3d LatentAxes(const float* latent, int64_t latent_dim, const PointsF& points,
                           const std::vector<double>* axis_readout = nullptr);

// cloud_axes: latent_fit. A linear map from a latent to a direction, sum_c w_c z_c over its
// 3-vectors z_c: rotating the latent rotates the direction, so it is as equivariant as the
// encoder. FitAxisReadout chooses the weights w (latent_dim / 3) by ridge least squares so that,
// over the given clouds, the direction read from each latent (scaled to unit norm) is the
// object's z axis in that cloud's world axes: the clouds' poses are known while training, and
// the readout needs only the latent at planning time. Why: the principal direction of a
// partially trained latent is often not the object's axis (a bottle's swaps between two).
std::vector<double> FitAxisReadout(const std::vector<const float*>& latents,
                                   const std::vector<Eigen::Vector3d>& object_z_in_world, int64_t latent_dim,
                                   double ridge);
// The readout's unit direction for one latent (zero when the combination vanishes).
Eigen::Vector3d ReadAxis(const float* latent, int64_t latent_dim, const std::vector<double>& axis_readout);

struct TrainingObject {
  QueriesRecord queries;
  std::vector<CloudSample> clouds;  // empty in the object frame
  std::vector<float> latents;       // (clouds, latent_dim) for latent: cached
};

class TrainingSet {
 public:
  TrainingSet(std::vector<TrainingObject> objects, const SamplerOptions& options, uint64_t seed);

  const SamplerOptions& options() const { return options_; }
  // cloud_axes: latent_fit: the readout fitted to the training clouds (empty otherwise).
  const std::vector<double>& axis_readout() const { return axis_readout_; }
  int64_t input_dim() const { return options_.InputDim(); }
  int64_t training_rows() const { return static_cast<int64_t>(training_.size()); }
  int64_t validation_rows() const { return static_cast<int64_t>(validation_.size()); }
  int64_t steps_per_epoch(int64_t batch) const { return training_rows() / batch; }  // drop_last

  // Readies the row order of the epoch that batch `step` falls in (call before FillTrainingBatch,
  // outside any thread split).
  void PrepareBatch(int64_t step, int64_t batch);
  // Batch `step` (0-based over the whole run) of size `batch`: columns [first, last) of `inputs`
  // (input_dim x batch, column-major) and `targets` (6 x batch), so threads can split a batch.
  void FillTrainingBatch(int64_t step, int64_t batch, int64_t first, int64_t last, float* inputs, float* targets) const;
  // Validation rows [begin, end) of the used validation set, no augmentation.
  void FillValidation(int64_t begin, int64_t end, float* inputs, float* targets) const;

  // One row as the network sees it (for tests and evaluation). `rotation` = identity for none.
  void Encode(int object, int64_t row, int cloud, const Eigen::Matrix3d& rotation, float* input, float* target) const;

 private:
  struct RowRef {
    int32_t object;
    int64_t row;
  };

  std::vector<TrainingObject> objects_;
  SamplerOptions options_;
  RotationEncoding encoding_;
  uint64_t seed_;
  std::vector<RowRef> training_;
  std::vector<RowRef> validation_;
  // cloud_axes: latent: each cloud's network_from_world axes, read once from its latent.
  std::vector<std::vector<Eigen::Matrix3d>> latent_axes_;
  std::vector<double> axis_readout_;
  int64_t permutation_epoch_ = -1;
  std::vector<int64_t> permutation_;
};

// The original's augmentation rotation (pytransform3d matrix_from_euler_xyz, active form).
Eigen::Matrix3d AugmentationRotation(Random& random);

}  // namespace ngdf
