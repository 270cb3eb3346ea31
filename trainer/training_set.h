// The sampler: joins an object's labelled queries (ngdf.queries) with its rendered clouds
// (ngdf.clouds) and turns rows into network inputs and targets.
//
// Input of one row: the tip pose (wrist * wrist_from_tip) in the network frame, encoded as
// position + rotation (quaternion w >= 0 or two columns), followed by the shape latent. The
// target: the 6 per-control-point L1 distances to the row's nearest positive (m).
// Frames (field/network_frame.h): `object` uses the object frame of ngdf.object (one fixed object pose, no cloud);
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
// targets are then recomputed in the rotated frame against the same grasp. `augmentation_axes: z`
// draws R = Rz(c) alone: with cloud_axes: object, the field is told the object's axis but not its
// turn about it (what a cloud of a surface of revolution can tell at best); with axes read from the
// cloud (which cancel the full augmentation), the turn is applied after them, so the field must
// read the turn about the cloud's z from the latent.
// Every row's random draws are seeded by (seed, epoch, row), so a batch depends only on the
// step number: resuming needs no generator state.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/enum_names.h"
#include "field/network_frame.h"
#include "geometry/geometry.h"
#include "io/clouds_file.h"
#include "io/queries_file.h"

namespace ngdf {

// Which rotations the augmentation draws.
enum class AugmentationAxes {
  kAll,  // Rx(a) Ry(b) Rz(c), the original's
  kZ,    // Rz(c): turns about the network frame's z
};
template <>
struct EnumTable<AugmentationAxes> {
  static constexpr std::pair<AugmentationAxes, const char*> kNames[] = {{AugmentationAxes::kAll, "all"},
                                                                        {AugmentationAxes::kZ, "z"}};
};

struct SamplerOptions {
  PoseFrame frame = PoseFrame::kObject;
  LatentSource latent = LatentSource::kNone;
  int64_t latent_dim = 768;
  double rotation_augmentation = 0.0;  // probability per training row (the original: 0.7)
  AugmentationAxes augmentation_axes = AugmentationAxes::kAll;
  RotationEncoding rotation_encoding = RotationEncoding::kQuaternion;
  int64_t max_validation_rows = 20000;       // validation rows used (evenly spaced over all of them)
  CloudAxes cloud_axes = CloudAxes::kWorld;  // the axes of the cloud frame
  double held_out_clouds = 0.2;    // fraction of each object's clouds kept for validation (the original's 0.2)
  double latent_fit_ridge = 1e-3;  // cloud_axes: latent_fit: ridge weight of the readout's least squares
  double memory_budget_mb = 4096;  // query rows held at once; beyond it they are streamed
  int64_t stream_chunk_rows = 65536;

  template <class V>
  void Visit(V& v) {
    v("frame", frame, "pose frame: object (fixed object pose, no clouds) or cloud (network frame of a rendered cloud)");
    v("latent", latent,
      "shape input: none, zero (a zero latent of latent_dim, the encoder-free ablation) or cached (the embed stage's "
      "latent of the row's cloud; needs frame: cloud)");
    v("latent_dim", latent_dim, "latent size when latent is not none");
    v("rotation_augmentation", rotation_augmentation,
      "probability of the original's random rotation per training row (needs frame: cloud)");
    v("augmentation_axes", augmentation_axes,
      "rotations of the augmentation: all (the original's Euler angles about x, y and z) or z (turns about the network "
      "frame's z alone: with cloud_axes: object, the field knows the object's axis but not its turn about it; with "
      "axes "
      "read from the cloud, which cancel the full augmentation, the turn follows them, so the field must read the turn "
      "from the latent)");
    v("rotation_encoding", rotation_encoding, "network rotation input: quaternion (w >= 0, the paper's) or two_column");
    v("max_validation_rows", max_validation_rows, "validation rows used per evaluation (evenly spaced)");
    v("cloud_axes", cloud_axes,
      "axes of the cloud frame: world (as the planner sees a cloud), object (the original's training frame), latent "
      "(read from the cloud's latent), latent_fit (z read from the latent by a readout fitted to the training "
      "clouds' object z), revolution (fitted to the cloud's points as a surface of revolution: z its axis away from "
      "the closed end, x toward the farthest part, as a mug's handle) or frame_head (z and x read from the latent by "
      "the encoder's frame head, stages.pretrain.frame_loss_weight)");
    v("held_out_clouds", held_out_clouds,
      "fraction of each object's clouds (the last ones) held out of training, for validation and the level-set "
      "evaluation");
    v("latent_fit_ridge", latent_fit_ridge,
      "cloud_axes: latent_fit: ridge weight of the readout's least squares (latents scaled to unit norm)");
    v("memory_budget_mb", memory_budget_mb,
      "MiB of query rows held in memory; when the objects' rows need more, they are streamed from the query files: "
      "each epoch shuffles the chunks, reads them in windows of half the budget and shuffles each window's rows");
    v("stream_chunk_rows", stream_chunk_rows, "rows per chunk when streaming (the unit of the chunk shuffle)");
  }
  std::string Check() const;
  bool AxesFromLatent() const { return ngdf::AxesFromLatent(cloud_axes); }
  bool AxesFromCloud() const { return ngdf::AxesFromCloud(cloud_axes); }
  int64_t PoseFeatures() const;
  int64_t InputDim() const;
  CloudSplit split() const { return CloudSplit{held_out_clouds}; }
  int64_t TrainingClouds(int64_t clouds) const { return split().TrainingClouds(clouds); }
  int64_t FirstEvaluationCloud(int64_t clouds) const { return split().FirstEvaluationCloud(clouds); }
};

struct TrainingObject {
  QueriesRecord queries;  // streamed: the header and positives only, the rows read from queries_path
  std::filesystem::path queries_path;
  std::vector<CloudSample> clouds;  // empty in the object frame
  std::vector<float> latents;       // (clouds, latent_dim) for latent: cached
};

class TrainingSet {
 public:
  // `frame_readout`: cloud_axes: frame_head: the encoder's frame head (2 x latent_dim / 3 weights).
  TrainingSet(std::vector<TrainingObject> objects, const SamplerOptions& options, uint64_t seed,
              std::vector<double> frame_readout = {});

  const SamplerOptions& options() const { return options_; }
  // cloud_axes: latent_fit: the readout fitted to the training clouds; frame_head: the encoder's
  // frame head (empty otherwise).
  const std::vector<double>& axis_readout() const { return axis_readout_; }
  int64_t input_dim() const { return options_.InputDim(); }
  int64_t training_rows() const { return streaming_ ? stream_rows_ : static_cast<int64_t>(training_.size()); }
  bool streaming() const { return streaming_; }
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

  // One row as the network sees it (for tests and evaluation; rows in memory only). `rotation`
  // = identity for none.
  void Encode(int object, int64_t row, int cloud, const Eigen::Matrix3d& rotation, float* input, float* target) const;

 private:
  struct RowRef {
    int32_t object;
    int64_t row;
  };
  // Streaming: a run of rows of one object's query file, and a window of chunks read together.
  struct StreamChunk {
    int32_t object;
    int64_t first, rows, training_rows;
  };
  struct StreamWindow {
    int64_t index = -1;
    std::vector<int64_t> chunks;  // into chunks_
    std::vector<QueriesRecord> records;
    std::vector<std::pair<int32_t, int32_t>> order;  // (chunk in window, row in chunk), shuffled
  };

  void CheckObjects() const;
  void ListRowsInMemory();
  void ListRowsStreamed();
  void PrepareStreamedBatch(int64_t epoch, int64_t start, int64_t end);
  void LoadWindow(int64_t epoch, int64_t index);
  int64_t WindowOf(int64_t position) const;
  void FillTrainingRow(int64_t epoch, int object, const QueriesRecord& rows, int64_t local, int64_t row, float* input,
                       float* target) const;
  // `rows` holds the row at `local`; `object` gives the positives, clouds and latents.
  void EncodeRow(int object, const QueriesRecord& rows, int64_t local, int cloud, const Eigen::Matrix3d& rotation,
                 float* input, float* target) const;

  std::vector<TrainingObject> objects_;
  SamplerOptions options_;
  RotationEncoding encoding_;
  uint64_t seed_;
  std::vector<RowRef> training_;
  std::vector<RowRef> validation_;
  // cloud_axes read from the cloud (AxesFromCloud): each cloud's network_from_world axes, read once.
  std::vector<std::vector<Eigen::Matrix3d>> read_axes_;
  std::vector<double> axis_readout_;
  int64_t permutation_epoch_ = -1;
  std::vector<int64_t> permutation_;
  bool streaming_ = false;
  std::vector<StreamChunk> chunks_;
  int64_t window_chunks_ = 1, stream_rows_ = 0, stream_epoch_ = -1;
  std::vector<int64_t> chunk_order_, window_starts_;
  std::vector<StreamWindow> windows_;              // the loaded ones
  std::vector<QueriesRecord> validation_records_;  // streamed: the used validation rows, per object
  std::vector<int64_t> validation_local_;          // streamed: validation_[i]'s row in its record
};

// The original's augmentation rotation (pytransform3d matrix_from_euler_xyz, active form), or a
// turn about z alone.
Eigen::Matrix3d AugmentationRotation(Random& random, AugmentationAxes axes = AugmentationAxes::kAll);

}  // namespace ngdf
