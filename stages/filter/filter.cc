#include "stages/filter/filter.h"

#include "core/atomic_file.h"
#include "core/gripper.h"
#include "core/labels_file.h"
#include "core/object_file.h"
#include "physics/mesh_queries.h"
#include "stages/sample_grasps/sample_grasps.h"

namespace ngdf {

std::string FilterOptions::Check() const {
  if (max_cosine < -1 || max_cosine > 1) return "'max_cosine' must be in [-1, 1]";
  if (pad_rays < 1 || pad_rays > 15) return "'pad_rays' must be in 1..15";
  if (pad_half_y_m < 0 || pad_half_z_m < 0) return "pad grid extents must be >= 0";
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

nlohmann::json FilterStage::RunItem(const StageContext& context, const StageItem& item) {
  ObjectRecord object = ReadObjectFile(context.UpstreamItemPath("ingest", item.id));
  const LabelsRecord labels = ReadLabelsFile(context.UpstreamItemPath("relabel", item.id));
  UseGraspSource(context, labels.grasp_source, object);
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
  CommitFileAtomic(context.ItemPath(item.id), [&](const std::filesystem::path& temporary) {
    WriteValidGraspsFile(temporary, record);
  });
  return {{"bullet_positives", record.positives}, {"valid", record.grasp_index.size()},
          {"no_contact", record.no_contact}, {"rejected_normals", record.rejected},
          {"pass_rate", record.positives ? double(record.grasp_index.size()) / double(record.positives) : 0.0}};
}

std::unique_ptr<Stage> MakeFilterStage() { return std::make_unique<FilterStage>(); }

}  // namespace ngdf
