#include "trainer/training_set.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>

#include "core/error.h"
#include "core/random.h"
#include "geometry/control_points.h"
#include "geometry/gripper.h"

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
  else if (!(memory_budget_mb > 0))
    problem << "memory_budget_mb must be > 0, got " << memory_budget_mb;
  else if (stream_chunk_rows < 1)
    problem << "stream_chunk_rows must be >= 1, got " << stream_chunk_rows;
  return problem.str();
}

int64_t SamplerOptions::PoseFeatures() const { return 3 + EncodingSize(rotation_encoding); }
int64_t SamplerOptions::InputDim() const { return PoseFeatures() + (latent == LatentSource::kNone ? 0 : latent_dim); }

Eigen::Matrix3d AugmentationRotation(Random& random, AugmentationAxes axes) {
  if (axes == AugmentationAxes::kZ) return RotationZ(random.Uniform(-M_PI, M_PI));
  const double a = random.Uniform(-M_PI, M_PI), b = random.Uniform(-M_PI, M_PI), c = random.Uniform(-M_PI, M_PI);
  return RotationX(a) * RotationY(b) * RotationZ(c);
}

TrainingSet::TrainingSet(std::vector<TrainingObject> objects, const SamplerOptions& options, uint64_t seed,
                         std::vector<double> frame_readout)
    : objects_(std::move(objects)), options_(options), encoding_(options.rotation_encoding), seed_(seed) {
  const std::string problem = options.Check();
  NGDF_CHECK_INPUT(problem.empty(), "sampler options: " << problem);
  CheckObjects();
  streaming_ = !objects_.empty() && !objects_[0].queries_path.empty() && objects_[0].queries.rows() == 0;
  if (streaming_)
    ListRowsStreamed();
  else
    ListRowsInMemory();
  if (options.cloud_axes == CloudAxes::kFrameHead) {
    NGDF_CHECK_INPUT(int64_t(frame_readout.size()) == AxisReadoutSize(options.cloud_axes, options.latent_dim),
                     "cloud_axes: frame_head needs the encoder's frame head ("
                         << AxisReadoutSize(options.cloud_axes, options.latent_dim) << " weights), got "
                         << frame_readout.size() << ": pretrain with stages.pretrain.frame_loss_weight > 0");
    axis_readout_ = std::move(frame_readout);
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
  if (options.AxesFromCloud()) {
    for (const TrainingObject& object : objects_) {
      std::vector<Eigen::Matrix3d>& axes = read_axes_.emplace_back();
      for (size_t c = 0; c < object.clouds.size(); ++c) {
        // Axes read from the points alone (revolution) need no latent, and a zero latent has none stored.
        const float* latent = object.latents.empty() ? nullptr : object.latents.data() + c * size_t(options.latent_dim);
        axes.push_back(
            NetworkFromCloudAxes(object.clouds[c], options.cloud_axes, latent, options.latent_dim, &axis_readout_));
      }
    }
  }
  NGDF_CHECK_INPUT(training_rows() > 0, "the training set is empty (no query rows outside the validation split)");
}

void TrainingSet::CheckObjects() const {
  for (const TrainingObject& object : objects_) {
    const QueriesRecord& q = object.queries;
    NGDF_CHECK_INPUT(!q.positives.empty(), "queries of " << q.object_id << " have no positives to learn from");
    NGDF_CHECK_INPUT(options_.frame == PoseFrame::kObject || !object.clouds.empty(),
                     "frame: cloud needs rendered clouds, and " << q.object_id << " has none");
    NGDF_CHECK_INPUT(options_.latent != LatentSource::kCached ||
                         object.latents.size() == object.clouds.size() * size_t(options_.latent_dim),
                     q.object_id << ": " << object.latents.size() << " cached latent values for "
                                 << object.clouds.size() << " clouds of latent_dim " << options_.latent_dim);
    NGDF_CHECK_INPUT(object.queries_path.empty() == (objects_[0].queries_path.empty()),
                     "training objects must all be in memory or all streamed");
  }
}

void TrainingSet::ListRowsInMemory() {
  std::vector<RowRef> all_validation;
  for (size_t o = 0; o < objects_.size(); ++o) {
    const QueriesRecord& q = objects_[o].queries;
    for (int64_t r = 0; r < q.rows(); ++r)
      (q.validation[r] ? all_validation : training_).push_back(RowRef{static_cast<int32_t>(o), r});
  }
  const int64_t keep = std::min<int64_t>(options_.max_validation_rows, static_cast<int64_t>(all_validation.size()));
  for (int64_t i = 0; i < keep; ++i)
    validation_.push_back(all_validation[static_cast<size_t>(i * static_cast<int64_t>(all_validation.size()) / keep)]);
}

// The same validation rows as in memory (every k-th of the validation split over the objects in
// order), read once and kept; the training rows listed as chunks with their training-row counts.
// The validation column is read whole (1 byte a row), the rest one chunk at a time.
void TrainingSet::ListRowsStreamed() {
  const int64_t chunk = options_.stream_chunk_rows;
  struct Part {  // a chunk of a file and its validation rows
    int32_t object;
    int64_t first, rows, validation;
  };
  std::vector<Part> parts;
  int64_t total_validation = 0;
  for (size_t o = 0; o < objects_.size(); ++o) {
    const std::vector<int8_t> flags = ReadQueriesValidation(objects_[o].queries_path);
    const int64_t rows = static_cast<int64_t>(flags.size());
    for (int64_t first = 0; first < rows; first += chunk) {
      const int64_t count = std::min(chunk, rows - first);
      const int64_t validation =
          std::count_if(flags.begin() + first, flags.begin() + first + count, [](int8_t v) { return v != 0; });
      parts.push_back(Part{int32_t(o), first, count, validation});
      if (count > validation) chunks_.push_back(StreamChunk{int32_t(o), first, count, count - validation});
      stream_rows_ += count - validation;
      total_validation += validation;
    }
  }
  const int64_t keep = std::min<int64_t>(options_.max_validation_rows, total_validation);
  validation_records_.resize(objects_.size());
  int64_t next = 0, seen = 0;  // the next pick (index into the validation split) and the split rows passed
  for (const Part& part : parts) {
    if (next >= keep) break;
    // Only chunks holding a pick are read.
    if (next * total_validation / keep >= seen + part.validation) {
      seen += part.validation;
      continue;
    }
    const QueriesRecord rows = ReadQueriesRows(objects_[size_t(part.object)].queries_path, part.first, part.rows);
    QueriesRecord& kept = validation_records_[size_t(part.object)];
    for (int64_t r = 0; r < rows.rows() && next < keep; ++r) {
      if (!rows.validation[size_t(r)]) continue;
      if (seen == next * total_validation / keep) {
        validation_.push_back(RowRef{part.object, part.first + r});
        validation_local_.push_back(kept.rows());
        kept.AppendRow(rows, r);
        ++next;
      }
      ++seen;
    }
  }
  const double budget_rows = options_.memory_budget_mb * 1048576.0 / double(QueriesRecord::kRowBytes + 8);
  window_chunks_ = std::max<int64_t>(1, static_cast<int64_t>(budget_rows / 2 / double(chunk)));
}

void TrainingSet::PrepareBatch(int64_t step, int64_t batch) {
  const int64_t per_epoch = steps_per_epoch(batch);
  NGDF_CHECK_INPUT(per_epoch > 0,
                   "batch size " << batch << " is larger than the training set (" << training_rows() << " rows)");
  const int64_t epoch = step / per_epoch;
  if (streaming_) {
    const int64_t start = (step % per_epoch) * batch;
    return PrepareStreamedBatch(epoch, start, start + batch);
  }
  if (permutation_epoch_ == epoch) return;
  Random random(MixSeed(seed_, 0x7065726d00000000ULL + static_cast<uint64_t>(epoch)));
  permutation_ = ShuffledIndices(training_.size(), random);
  permutation_epoch_ = epoch;
}

int64_t TrainingSet::WindowOf(int64_t position) const {
  return std::upper_bound(window_starts_.begin(), window_starts_.end(), position) - window_starts_.begin() - 1;
}

// An epoch's row order when streaming: the chunks shuffled, cut into windows of window_chunks_
// chunks, each window's training rows shuffled; a batch reads the one or two windows it spans.
void TrainingSet::PrepareStreamedBatch(int64_t epoch, int64_t start, int64_t end) {
  if (stream_epoch_ != epoch) {
    Random random(MixSeed(seed_, 0x6368756e6b000000ULL + static_cast<uint64_t>(epoch)));
    chunk_order_ = ShuffledIndices(chunks_.size(), random);
    window_starts_.assign(1, 0);
    for (size_t c = 0; c < chunk_order_.size(); c += size_t(window_chunks_)) {
      int64_t rows = 0;
      for (size_t k = c; k < std::min(chunk_order_.size(), c + size_t(window_chunks_)); ++k)
        rows += chunks_[size_t(chunk_order_[k])].training_rows;
      window_starts_.push_back(window_starts_.back() + rows);
    }
    windows_.clear();
    stream_epoch_ = epoch;
  }
  const int64_t first = WindowOf(start), last = WindowOf(end - 1);
  std::erase_if(windows_, [&](const StreamWindow& w) { return w.index < first || w.index > last; });
  for (int64_t w = first; w <= last; ++w)
    if (std::none_of(windows_.begin(), windows_.end(), [&](const StreamWindow& loaded) { return loaded.index == w; }))
      LoadWindow(epoch, w);
}

void TrainingSet::LoadWindow(int64_t epoch, int64_t index) {
  StreamWindow& window = windows_.emplace_back();
  window.index = index;
  const size_t begin = size_t(index * window_chunks_);
  const size_t end = std::min(chunk_order_.size(), begin + size_t(window_chunks_));
  for (size_t k = begin; k < end; ++k) {
    const StreamChunk& chunk = chunks_[size_t(chunk_order_[k])];
    window.chunks.push_back(chunk_order_[k]);
    QueriesRecord& rows = window.records.emplace_back(
        ReadQueriesRows(objects_[size_t(chunk.object)].queries_path, chunk.first, chunk.rows));
    int64_t training = 0;
    for (int64_t r = 0; r < rows.rows(); ++r) {
      if (rows.validation[size_t(r)]) continue;
      window.order.emplace_back(int32_t(k - begin), int32_t(r));
      ++training;
    }
    NGDF_CHECK_INPUT(training == chunk.training_rows, objects_[size_t(chunk.object)].queries_path.string()
                                                          << " changed while training: rows " << chunk.first << ".."
                                                          << chunk.first + chunk.rows << " hold " << training
                                                          << " training rows, " << chunk.training_rows << " before");
  }
  Random random(MixSeed(seed_, 0x77696e646f770000ULL ^ (static_cast<uint64_t>(epoch) << 24) ^ uint64_t(index)));
  const std::vector<int64_t> permutation = ShuffledIndices(window.order.size(), random);
  std::vector<std::pair<int32_t, int32_t>> shuffled(window.order.size());
  for (size_t i = 0; i < permutation.size(); ++i) shuffled[i] = window.order[size_t(permutation[i])];
  window.order = std::move(shuffled);
}

void TrainingSet::Encode(int object, int64_t row, int cloud, const Eigen::Matrix3d& augmentation, float* input,
                         float* target) const {
  NGDF_CHECK(!streaming_, "TrainingSet::Encode needs the rows in memory");
  EncodeRow(object, objects_[static_cast<size_t>(object)].queries, row, cloud, augmentation, input, target);
}

void TrainingSet::EncodeRow(int object, const QueriesRecord& rows, int64_t local, int cloud,
                            const Eigen::Matrix3d& augmentation, float* input, float* target) const {
  // In axes read from the cloud, a rotated scene has rotated axes: the augmentation cancels. Turns
  // about z alone are applied after those axes instead, so the field must read the turn about the
  // cloud's z from the latent rather than from the frame's x.
  const bool cancels = options_.AxesFromCloud() && options_.augmentation_axes == AugmentationAxes::kAll;
  const Eigen::Matrix3d rotation = cancels ? Eigen::Matrix3d::Identity() : augmentation;
  const TrainingObject& item = objects_[static_cast<size_t>(object)];
  const QueriesRecord& q = rows;
  const int64_t row = local;
  Eigen::Isometry3d network_from_object = Eigen::Isometry3d::Identity();
  Eigen::Matrix3d latent_rotation = rotation;
  if (options_.frame == PoseFrame::kCloud) {
    const CloudSample& sample = item.clouds[static_cast<size_t>(cloud)];
    if (options_.AxesFromCloud()) {
      const Eigen::Matrix3d& network_from_world = read_axes_[static_cast<size_t>(object)][static_cast<size_t>(cloud)];
      network_from_object = NetworkFromObject(sample, network_from_world);
      latent_rotation = cancels ? network_from_world : Eigen::Matrix3d(rotation * network_from_world);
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
  Eigen::Isometry3d object_from_grasp = item.queries.positives[static_cast<size_t>(q.nearest[r])];
  if (q.flipped[r]) object_from_grasp = object_from_grasp * MakeIsometry(RotationZ(M_PI), Eigen::Vector3d::Zero());
  const ControlDistances distances = ControlPointDistances(network_from_wrist, network_from_object * object_from_grasp);
  for (int k = 0; k < 6; ++k) target[k] = static_cast<float>(distances[k]);
}

void TrainingSet::FillTrainingRow(int64_t epoch, int object, const QueriesRecord& rows, int64_t local, int64_t row,
                                  float* input, float* target) const {
  // Seeded by the row itself, not its place in the epoch: streamed or not, a row gets the same
  // cloud and rotation.
  Random random(MixSeed(seed_ ^ (static_cast<uint64_t>(epoch) << 40),
                        static_cast<uint64_t>(object) << 40 ^ static_cast<uint64_t>(row)));
  const auto& clouds = objects_[static_cast<size_t>(object)].clouds;
  const int cloud =
      clouds.empty() ? 0
                     : static_cast<int>(random.UniformInt(uint64_t(options_.TrainingClouds(int64_t(clouds.size())))));
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  if (options_.rotation_augmentation > 0 && random.Uniform() < options_.rotation_augmentation)
    rotation = AugmentationRotation(random, options_.augmentation_axes);
  EncodeRow(object, rows, local, cloud, rotation, input, target);
}

void TrainingSet::FillTrainingBatch(int64_t step, int64_t batch, int64_t first, int64_t last, float* inputs,
                                    float* targets) const {
  const int64_t per_epoch = steps_per_epoch(batch);
  const int64_t epoch = step / per_epoch;
  NGDF_CHECK((streaming_ ? stream_epoch_ : permutation_epoch_) == epoch,
             "PrepareBatch was not called for step " << step);
  const int64_t start = (step % per_epoch) * batch;
  const int64_t dim = input_dim();
  for (int64_t c = first; c < last; ++c) {
    if (!streaming_) {
      const RowRef ref = training_[static_cast<size_t>(permutation_[static_cast<size_t>(start + c)])];
      FillTrainingRow(epoch, ref.object, objects_[size_t(ref.object)].queries, ref.row, ref.row, inputs + c * dim,
                      targets + c * 6);
      continue;
    }
    const int64_t position = start + c, w = WindowOf(position);
    const auto window =
        std::find_if(windows_.begin(), windows_.end(), [&](const StreamWindow& x) { return x.index == w; });
    NGDF_CHECK(window != windows_.end(), "window " << w << " of step " << step << " is not loaded");
    const auto [k, r] = window->order[size_t(position - window_starts_[size_t(w)])];
    const StreamChunk& chunk = chunks_[size_t(window->chunks[size_t(k)])];
    FillTrainingRow(epoch, chunk.object, window->records[size_t(k)], r, chunk.first + r, inputs + c * dim,
                    targets + c * 6);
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
    const QueriesRecord& rows =
        streaming_ ? validation_records_[size_t(ref.object)] : objects_[size_t(ref.object)].queries;
    EncodeRow(ref.object, rows, streaming_ ? validation_local_[size_t(i)] : ref.row, cloud, Eigen::Matrix3d::Identity(),
              inputs + (i - begin) * dim, targets + (i - begin) * 6);
  }
}

}  // namespace ngdf
