#include "stages/queries/queries.h"

#include <algorithm>
#include <cmath>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/hash.h"
#include "core/thread_pool.h"
#include "geometry/geometry.h"
#include "geometry/nearest_grasp.h"
#include "io/grasps_file.h"
#include "io/labels_file.h"
#include "stages/sample_grasps/sample_grasps.h"

namespace ngdf {

std::string QueriesOptions::Check() const {
  if (count < 1) return "'count' must be >= 1";
  // Measured: 1M rows per object make a 42 MB query file (3.1 GB for 73 objects, docs/experiments/data.md).
  constexpr int64_t kMaxCount = 100'000'000;
  if (count > kMaxCount)
    return "'count' must be <= " + std::to_string(kMaxCount) + " per object (got " + std::to_string(count) +
           ": about " + std::to_string(count / 1'000'000 * 42 / 1000) + " GB of queries per object)";
  if (!(radius_m > 0)) return "'radius_m' must be > 0";
  if (validation_fraction < 0 || validation_fraction >= 1) return "'validation_fraction' must be in [0, 1)";
  if (near_fraction < 0 || near_fraction > 1) return "'near_fraction' must be in [0, 1]";
  if (near_position_sigma_m < 0 || near_rotation_sigma_rad < 0) return "near-positive sigmas must be >= 0";
  return "";
}

std::vector<Eigen::Isometry3d> SelectPositives(const ObjectRecord& object, const std::vector<int8_t>& labels,
                                               std::vector<int32_t>* indices) {
  NGDF_CHECK(labels.empty() || labels.size() == object.object_from_grasp.size(), "one label per grasp");
  std::vector<Eigen::Isometry3d> positives;
  for (size_t g = 0; g < labels.size(); ++g) {
    if (labels[g] != 1) continue;
    positives.push_back(object.object_from_grasp[g]);
    if (indices) indices->push_back(static_cast<int32_t>(g));
  }
  return positives;
}

namespace {

constexpr int64_t kBlock = 4096;  // queries drawn from one random stream

// The pose as stored (float position, float unit quaternion with w >= 0), back in double.
Eigen::Isometry3d RoundToStored(const Eigen::Isometry3d& pose, float* position, float* quaternion) {
  const Eigen::Quaterniond q = QuaternionFromMatrix(pose.linear());
  const Eigen::Vector4f qf = Eigen::Vector4f(float(q.w()), float(q.x()), float(q.y()), float(q.z())).normalized();
  for (int d = 0; d < 3; ++d) position[d] = float(pose.translation()[d]);
  for (int d = 0; d < 4; ++d) quaternion[d] = qf[d];
  return MakeIsometry(MatrixFromQuaternion(Eigen::Quaterniond(qf[0], qf[1], qf[2], qf[3])),
                      Eigen::Vector3d(position[0], position[1], position[2]));
}

// A query near a random positive: its position jittered by near_position_sigma_m per axis, its
// rotation turned by a normal rotation vector of near_rotation_sigma_rad per axis.
Eigen::Isometry3d NearQuery(const std::vector<Eigen::Isometry3d>& positives, const QueriesOptions& options,
                            Random& random) {
  const Eigen::Isometry3d& positive = positives[size_t(random.UniformInt(positives.size()))];
  const Eigen::Vector3d jitter(random.Normal(), random.Normal(), random.Normal());
  const Eigen::Vector3d spin =
      options.near_rotation_sigma_rad * Eigen::Vector3d(random.Normal(), random.Normal(), random.Normal());
  const Eigen::Matrix3d turn = spin.norm() > 0 ? Eigen::AngleAxisd(spin.norm(), spin.normalized()).toRotationMatrix()
                                               : Eigen::Matrix3d::Identity();
  return MakeIsometry(positive.linear() * turn, positive.translation() + options.near_position_sigma_m * jitter);
}

// A query uniform over rotations and over the ball of radius_m.
Eigen::Isometry3d UniformQuery(const QueriesOptions& options, Random& random) {
  const Eigen::Matrix3d rotation = UniformRotation(random);
  return MakeIsometry(rotation, UniformInBall(random, options.radius_m));
}

// Validation rows: an exact share of all rows, chosen by a seeded partial shuffle.
void MarkValidationRows(double fraction, uint64_t object_seed, QueriesRecord& r) {
  const int64_t rows = int64_t(r.nearest.size());
  r.validation.assign(size_t(rows), 0);
  const int64_t validation = std::llround(fraction * double(rows));
  std::vector<int64_t> order(static_cast<size_t>(rows));
  for (int64_t i = 0; i < rows; ++i) order[size_t(i)] = i;
  Random split(object_seed, 0x53504c4954ull);  // "SPLIT"
  for (int64_t i = 0; i < validation; ++i) {
    const int64_t j = i + int64_t(split.UniformInt(uint64_t(rows - i)));
    std::swap(order[size_t(i)], order[size_t(j)]);
    r.validation[size_t(order[size_t(i)])] = 1;
  }
}

// Histogram of the mean distance over the drawn queries (bins of 2.5 cm; the last counts
// everything beyond 1 m).
void FillHistogram(const std::vector<NearestGrasp>& nearest, QueriesRecord& r) {
  const double width = 0.025;
  const int bins = 40;
  for (int b = 0; b <= bins; ++b) r.histogram_edges.push_back(b * width);
  r.histogram_counts.assign(size_t(bins + 1), 0);
  for (const NearestGrasp& n : nearest) ++r.histogram_counts[size_t(std::min(bins, int(n.mean() / width)))];
}

}  // namespace

QueriesRecord MakeQueries(const ObjectRecord& object, const std::vector<int8_t>& labels, const QueriesOptions& options,
                          uint64_t seed, ThreadPool* pool, const CancellationToken* cancel) {
  QueriesRecord r;
  r.object_id = object.object_id;
  r.symmetric = options.symmetric;
  r.radius_m = options.radius_m;
  r.positives = SelectPositives(object, labels, &r.positive_source_index);
  if (r.positives.empty())
    throw InputError(object.object_id + ": no positive grasps (stages.queries.positives = " +
                     std::string(EnumName(options.positives)) + ") to label queries against");
  const int64_t queries = options.count;
  const int64_t positives = options.include_positives ? int64_t(r.positives.size()) : 0;
  const int64_t rows = queries + positives;
  r.positions.resize(size_t(3 * rows));
  r.quaternions.resize(size_t(4 * rows));
  r.nearest.assign(size_t(rows), 0);
  r.flipped.assign(size_t(rows), 0);
  r.distances.assign(size_t(6 * rows), 0.0f);
  r.is_positive.assign(size_t(rows), 0);
  const int64_t near = std::llround(options.near_fraction * double(queries));
  r.near_rows = near;

  // Draw, block by block from its own stream, so the result does not depend on the threads.
  std::vector<Eigen::Isometry3d> poses(static_cast<size_t>(queries));
  const uint64_t object_seed = MixSeed(seed, HashBytes(object.object_id));
  const int64_t blocks = (queries + kBlock - 1) / kBlock;
  auto draw = [&](int64_t block, int) {
    Random random(object_seed, uint64_t(block));
    for (int64_t i = block * kBlock; i < std::min(queries, (block + 1) * kBlock); ++i) {
      const Eigen::Isometry3d pose = i < near ? NearQuery(r.positives, options, random) : UniformQuery(options, random);
      poses[size_t(i)] = RoundToStored(pose, &r.positions[size_t(3 * i)], &r.quaternions[size_t(4 * i)]);
    }
  };
  if (pool)
    pool->ParallelFor(blocks, draw, cancel);
  else
    for (int64_t b = 0; b < blocks; ++b) draw(b, 0);

  const NearestGraspIndex index(r.positives, options.symmetric);
  std::vector<NearestGrasp> nearest(static_cast<size_t>(queries));
  index.FindAll(poses, nearest, pool, cancel);
  for (int64_t i = 0; i < queries; ++i) {
    const NearestGrasp& n = nearest[size_t(i)];
    r.nearest[size_t(i)] = n.index;
    r.flipped[size_t(i)] = n.flipped;
    for (int k = 0; k < 6; ++k) r.distances[size_t(6 * i + k)] = float(n.distances[k]);
  }
  for (int64_t g = 0; g < positives; ++g) {
    const int64_t row = queries + g;
    RoundToStored(r.positives[size_t(g)], &r.positions[size_t(3 * row)], &r.quaternions[size_t(4 * row)]);
    r.nearest[size_t(row)] = int32_t(g);
    r.is_positive[size_t(row)] = 1;
  }

  MarkValidationRows(options.validation_fraction, object_seed, r);
  FillHistogram(nearest, r);
  return r;
}

nlohmann::json QueriesStage::RunItem(const StageContext& context, const StageItem& item) {
  const ObjectRecord object = ReadObjectFile(context.UpstreamItemPath("ingest", item.id));
  ObjectRecord positives_from = object;
  std::vector<int8_t> labels = object.source_labels;
  if (options_.positives != PositivesSource::kSource) {
    const LabelsRecord relabelled = ReadLabelsFile(context.UpstreamItemPath("relabel", item.id));
    UseGraspSource(context, relabelled, positives_from);
    labels = relabelled.success;
    if (options_.positives == PositivesSource::kFilter) {
      labels.assign(labels.size(), 0);
      for (int32_t g : ReadValidGraspsFile(context.UpstreamItemPath("filter", item.id)).grasp_index)
        labels[size_t(g)] = 1;
    }
  }
  const QueriesRecord record =
      MakeQueries(positives_from, labels, options_, context.seed, context.pool, context.cancel);
  CommitFileAtomic(context.ItemPath(item.id),
                   [&](const std::filesystem::path& temporary) { WriteQueriesFile(temporary, record); });
  double sum = 0;
  int64_t drawn = 0;
  for (int64_t i = 0; i < record.rows(); ++i) {
    if (record.is_positive[size_t(i)]) continue;
    double mean = 0;
    for (int k = 0; k < 6; ++k) mean += record.distances[size_t(6 * i + k)] / 6.0;
    sum += mean;
    ++drawn;
  }
  return {{"rows", record.rows()},
          {"positives", record.positives.size()},
          {"mean_distance_m", drawn > 0 ? std::round(sum / double(drawn) * 1e4) / 1e4 : 0.0},
          {"histogram_counts", record.histogram_counts}};
}

std::unique_ptr<Stage> MakeQueriesStage() { return std::make_unique<QueriesStage>(); }

}  // namespace ngdf
