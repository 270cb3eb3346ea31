#include "stages/filter/filter.h"

#include <cmath>
#include <memory>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/geometry.h"
#include "core/gripper.h"
#include "core/hash.h"
#include "core/labels_file.h"
#include "core/object_file.h"
#include "core/random.h"
#include "core/thread_pool.h"
#include "physics/mesh_queries.h"
#include "physics/shake.h"
#include "pipeline/options.h"
#include "stages/relabel/relabel.h"
#include "stages/sample_grasps/sample_grasps.h"

namespace ngdf {

std::string FilterOptions::Check() const {
  if (max_cosine < -1 || max_cosine > 1) return "'max_cosine' must be in [-1, 1]";
  if (pad_rays < 1 || pad_rays > 15) return "'pad_rays' must be in 1..15";
  if (pad_half_y_m < 0 || pad_half_z_m < 0) return "pad grid extents must be >= 0";
  if (robust_offsets < 0) return "'robust_offsets' must be >= 0";
  if (!(robust_position_sigma_m >= 0) || !(robust_rotation_sigma_rad >= 0)) return "robust_*_sigma values must be >= 0";
  if (!(robust_min_held >= 0 && robust_min_held <= 1)) return "'robust_min_held' must be in [0, 1]";
  return "";
}

ContactCheck CheckContacts(const MeshQueries& mesh, const Eigen::Isometry3d& g, const FilterOptions& options) {
  const FrankaHand& hand = DefaultFrankaHand();
  ContactCheck check;
  const Eigen::Vector3d x = g.linear().col(0);
  for (int side = 0; side < 2; ++side) {
    const double sign = side == 0 ? 1.0 : -1.0;
    double nearest = hand.max_opening + 1;
    for (int i = 0; i < options.pad_rays; ++i) {
      for (int j = 0; j < options.pad_rays; ++j) {
        const double fy = options.pad_rays == 1 ? 0.0 : -1.0 + 2.0 * i / (options.pad_rays - 1);
        const double fz = options.pad_rays == 1 ? 0.0 : -1.0 + 2.0 * j / (options.pad_rays - 1);
        const Eigen::Vector3d on_pad(sign * 0.5 * hand.max_opening, fy * options.pad_half_y_m,
                                     hand.pad_box_center_z + fz * options.pad_half_z_m);
        // The pad moves toward the centre: along -sign x.
        const RayHit hit = mesh.Cast(g * on_pad, -sign * x, hand.max_opening);
        if (hit.hit && hit.distance < nearest) {
          nearest = hit.distance;
          check.points[side] = hit.point;
          check.normals[side] = hit.normal;
        }
      }
    }
    if (nearest > hand.max_opening) return check;
  }
  check.contact = true;
  check.cosine = check.normals[0].dot(check.normals[1]);
  return check;
}

Eigen::Isometry3d OffsetGrasp(const Eigen::Isometry3d& object_from_grasp, const FilterOptions& options, uint64_t seed,
                              int64_t grasp_index, int trial) {
  Random random(MixSeed(MixSeed(seed, 0x726f627573740000ULL + static_cast<uint64_t>(grasp_index)), uint64_t(trial)));
  Eigen::Vector3d rotation_vector, shift;
  for (int k = 0; k < 3; ++k) rotation_vector[k] = options.robust_rotation_sigma_rad * random.Normal();
  for (int k = 0; k < 3; ++k) shift[k] = options.robust_position_sigma_m * random.Normal();
  const double angle = rotation_vector.norm();
  const Eigen::Matrix3d turn =
      angle > 0 ? Eigen::AngleAxisd(angle, rotation_vector / angle).toRotationMatrix() : Eigen::Matrix3d::Identity();
  // The turn is about the grasp's own origin, in its own axes.
  return MakeIsometry(object_from_grasp.linear() * turn, object_from_grasp.translation() + shift);
}

std::vector<int32_t> CountOffsetsHeld(const TriangleMesh& mesh, const std::vector<Eigen::Isometry3d>& object_from_grasp,
                                      const std::vector<int32_t>& grasp_index, const FilterOptions& options,
                                      const ShakeTestOptions& shake, uint64_t seed, ThreadPool& pool,
                                      const CancellationToken* cancel) {
  NGDF_CHECK(object_from_grasp.size() == grasp_index.size(), "one grasp index per grasp");
  const int64_t grasps = static_cast<int64_t>(object_from_grasp.size());
  const int trials = options.robust_offsets;
  std::vector<uint8_t> held(size_t(grasps * trials), 0);
  std::vector<std::unique_ptr<ShakeTester>> testers(static_cast<size_t>(pool.size()));
  pool.ParallelFor(
      grasps * trials,
      [&](int64_t index, int worker) {
        auto& tester = testers[size_t(worker)];
        if (!tester) tester = std::make_unique<ShakeTester>(mesh, DefaultFrankaHand(), shake);
        const int64_t g = index / trials;
        const Eigen::Isometry3d moved =
            OffsetGrasp(object_from_grasp[size_t(g)], options, seed, grasp_index[size_t(g)], int(index % trials));
        held[size_t(index)] = tester->Test(moved).success() ? 1 : 0;
      },
      cancel);
  std::vector<int32_t> counts(size_t(grasps), 0);
  for (int64_t i = 0; i < grasps * trials; ++i) counts[size_t(i / trials)] += held[size_t(i)];
  return counts;
}

namespace {

// Drops the grasps of `record` of which fewer than robust_min_held of the offset copies pass.
void KeepRobustGrasps(const ObjectRecord& object, const FilterOptions& options, const ShakeTestOptions& shake,
                      uint64_t seed, ThreadPool& pool, const CancellationToken* cancel, ValidGraspsRecord& record) {
  const std::vector<int32_t> counts =
      CountOffsetsHeld(object.mesh, record.object_from_grasp, record.grasp_index, options, shake, seed, pool, cancel);
  const int needed = static_cast<int>(std::ceil(options.robust_min_held * options.robust_offsets - 1e-9));
  ValidGraspsRecord kept;
  kept.object_id = record.object_id;
  kept.positives = record.positives;
  kept.no_contact = record.no_contact;
  kept.rejected = record.rejected;
  for (size_t g = 0; g < counts.size(); ++g) {
    if (counts[g] < needed) {
      ++kept.not_robust;
      continue;
    }
    kept.grasp_index.push_back(record.grasp_index[g]);
    kept.object_from_grasp.push_back(record.object_from_grasp[g]);
    for (size_t side = 0; side < 2; ++side) {
      kept.contacts.push_back(record.contacts[2 * g + side]);
      kept.normals.push_back(record.normals[2 * g + side]);
    }
    kept.cosine.push_back(record.cosine[g]);
    kept.offsets_held.push_back(counts[g]);
  }
  record = std::move(kept);
}

}  // namespace

std::vector<StageItem> FilterStage::ListItems(const StageContext& context) {
  std::vector<StageItem> items = Stage::ListItems(context);
  if (options_.robust_offsets > 0) {
    // The robustness test runs relabel's shake test, so its options are inputs too.
    RelabelOptions relabel = RecipeRelabelOptions(context);
    const std::string shake = OptionsToJson(relabel).dump();
    for (auto& item : items) item.input_hash = Hasher().Add(item.input_hash).Add(shake).Digest();
  }
  return items;
}

nlohmann::json FilterStage::RunItem(const StageContext& context, const StageItem& item) {
  ObjectRecord object = ReadObjectFile(context.UpstreamItemPath("ingest", item.id));
  const LabelsRecord labels = ReadLabelsFile(context.UpstreamItemPath("relabel", item.id));
  UseGraspSource(context, labels, object);
  const MeshQueries mesh(object.mesh);
  ValidGraspsRecord record;
  record.object_id = item.id;
  for (size_t g = 0; g < labels.success.size() && g < object.object_from_grasp.size(); ++g) {
    if (!labels.success[g]) continue;
    ++record.positives;
    const ContactCheck check = CheckContacts(mesh, object.object_from_grasp[g], options_);
    if (!check.contact) {
      ++record.no_contact;
      continue;
    }
    if (check.cosine > options_.max_cosine) {
      ++record.rejected;
      continue;
    }
    record.grasp_index.push_back(int32_t(g));
    record.object_from_grasp.push_back(object.object_from_grasp[g]);
    record.contacts.push_back(check.points[0]);
    record.contacts.push_back(check.points[1]);
    record.normals.push_back(check.normals[0]);
    record.normals.push_back(check.normals[1]);
    record.cosine.push_back(check.cosine);
  }
  if (options_.robust_offsets > 0)
    KeepRobustGrasps(object, options_, RecipeRelabelOptions(context).shake, context.seed, *context.pool, context.cancel,
                     record);
  CommitFileAtomic(context.ItemPath(item.id),
                   [&](const std::filesystem::path& temporary) { WriteValidGraspsFile(temporary, record); });
  return {{"bullet_positives", record.positives},
          {"valid", record.grasp_index.size()},
          {"no_contact", record.no_contact},
          {"rejected_normals", record.rejected},
          {"not_robust", record.not_robust},
          {"pass_rate", record.positives ? double(record.grasp_index.size()) / double(record.positives) : 0.0}};
}

std::unique_ptr<Stage> MakeFilterStage() { return std::make_unique<FilterStage>(); }

}  // namespace ngdf
