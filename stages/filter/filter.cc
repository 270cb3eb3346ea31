#include "stages/filter/filter.h"

#include <cmath>
#include <memory>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/hash.h"
#include "core/random.h"
#include "core/thread_pool.h"
#include "geometry/geometry.h"
#include "geometry/gripper.h"
#include "io/labels_file.h"
#include "io/object_file.h"
#include "physics/mesh_queries.h"
#include "physics/shake.h"
#include "pipeline/options.h"
#include "stages/relabel/relabel.h"
#include "stages/sample_grasps/sample_grasps.h"

namespace ngdf {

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
