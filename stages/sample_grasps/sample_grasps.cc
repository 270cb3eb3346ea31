#include "stages/sample_grasps/sample_grasps.h"

#include <algorithm>
#include <cmath>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/hash.h"
#include "geometry/geometry.h"
#include "geometry/gripper.h"
#include "physics/mesh_queries.h"

namespace ngdf {

std::string SampleGraspsOptions::Check() const {
  if (candidates < 1 || candidates > 10'000'000) return "'candidates' must be in [1, 10000000] per object";
  if (standoff_jitter_m < 0 || clearance_m < 0) return "'standoff_jitter_m' and 'clearance_m' must be >= 0";
  if (max_attempts_per_candidate < 1) return "'max_attempts_per_candidate' must be >= 1";
  return "";
}

GraspsRecord SampleAntipodalGrasps(const ObjectRecord& object, const SampleGraspsOptions& options, uint64_t seed,
                                   SamplingSummary* summary, const CancellationToken* cancel) {
  const FrankaHand& hand = DefaultFrankaHand();
  const TriangleMesh& mesh = object.mesh;
  const MeshQueries queries(mesh);
  GraspsRecord record;
  record.object_id = object.object_id;
  record.source = "sampled";
  // Area-weighted face choice.
  std::vector<double> cumulative(size_t(mesh.num_faces()));
  double total = 0;
  for (int64_t f = 0; f < mesh.num_faces(); ++f) {
    const Eigen::Vector3d a = mesh.vertices.row(mesh.faces(f, 0)), b = mesh.vertices.row(mesh.faces(f, 1)),
                          c = mesh.vertices.row(mesh.faces(f, 2));
    total += 0.5 * (b - a).cross(c - a).norm();
    cumulative[size_t(f)] = total;
  }
  Random random(MixSeed(seed, HashBytes(object.object_id)), 0x47524153ull);  // "GRAS"
  SamplingSummary counts;
  const int64_t budget = int64_t(options.candidates) * options.max_attempts_per_candidate;
  while (int(record.object_from_grasp.size()) < options.candidates && counts.attempts < budget) {
    if (cancel && counts.attempts % 4096 == 0) cancel->ThrowIfCancelled();
    ++counts.attempts;
    const double pick = random.Uniform() * total;
    const int64_t f = std::min<int64_t>(
        mesh.num_faces() - 1, std::lower_bound(cumulative.begin(), cumulative.end(), pick) - cumulative.begin());
    double u = random.Uniform(), v = random.Uniform();
    if (u + v > 1) u = 1 - u, v = 1 - v;
    const Eigen::Vector3d a = mesh.vertices.row(mesh.faces(f, 0)), b = mesh.vertices.row(mesh.faces(f, 1)),
                          c = mesh.vertices.row(mesh.faces(f, 2));
    const Eigen::Vector3d p = a + u * (b - a) + v * (c - a);
    const Eigen::Vector3d n = queries.normals().row(f).transpose();
    // Into the object along -n: the opposite surface within the opening.
    const RayHit opposite = queries.Cast(p - 1e-6 * n, -n, hand.max_opening);
    if (!opposite.hit) {
      ++counts.no_opposite;
      continue;
    }
    if (opposite.distance > hand.max_opening - options.clearance_m || opposite.distance < 1e-4) {
      ++counts.too_wide;
      continue;
    }
    const Eigen::Vector3d x = (opposite.point - p).normalized();
    // Approach: a random direction perpendicular to the closing axis (random roll about it).
    Eigen::Vector3d z;
    do {
      const Eigen::Vector3d r(random.Normal(), random.Normal(), random.Normal());
      z = r - r.dot(x) * x;
    } while (z.norm() < 1e-6);
    z.normalize();
    Eigen::Matrix3d rotation;
    rotation.col(0) = x;
    rotation.col(1) = z.cross(x);
    rotation.col(2) = z;
    const double standoff =
        hand.pad_box_center_z + random.Uniform(-options.standoff_jitter_m, options.standoff_jitter_m);
    const Eigen::Vector3d middle = 0.5 * (p + opposite.point);
    const Eigen::Isometry3d grasp = MakeIsometry(rotation, middle - standoff * z);
    if (queries.OpenHandTouches(grasp, hand)) {
      ++counts.hand_collides;
      continue;
    }
    record.object_from_grasp.push_back(grasp);
    record.contacts.push_back(p);
    record.contacts.push_back(opposite.point);
  }
  if (summary) *summary = counts;
  return record;
}

nlohmann::json SampleGraspsStage::RunItem(const StageContext& context, const StageItem& item) {
  const ObjectRecord object = ReadObjectFile(context.UpstreamItemPath("ingest", item.id));
  GraspsRecord record;
  SamplingSummary counts;
  if (!object.object_from_grasp.empty()) {
    record.object_id = object.object_id;
    record.source = "ingest";
    record.object_from_grasp = object.object_from_grasp;
  } else {
    record = SampleAntipodalGrasps(object, options_, context.seed, &counts, context.cancel);
  }
  CommitFileAtomic(context.ItemPath(item.id),
                   [&](const std::filesystem::path& temporary) { WriteGraspsFile(temporary, record); });
  return {{"source", record.source},
          {"grasps", record.object_from_grasp.size()},
          {"attempts", counts.attempts},
          {"rejected_hand_collides", counts.hand_collides},
          {"rejected_too_wide", counts.too_wide},
          {"rejected_no_opposite", counts.no_opposite}};
}

std::unique_ptr<Stage> MakeSampleGraspsStage() { return std::make_unique<SampleGraspsStage>(); }

void UseGraspSource(const StageContext& context, const LabelsRecord& labels, ObjectRecord& object) {
  UseGraspSource(context,
                 ParseEnum<GraspSet>(labels.grasp_source, "the relabel stage's grasp_source of " + object.object_id),
                 object);
}

void UseGraspSource(const StageContext& context, GraspSet source, ObjectRecord& object) {
  if (source == GraspSet::kIngest) return;
  const GraspsRecord grasps = ReadGraspsFile(context.UpstreamItemPath("sample_grasps", object.object_id));
  if (grasps.source == "ingest") return;  // the object had its own grasps and labels
  object.object_from_grasp = grasps.object_from_grasp;
  object.source_labels.clear();
}

}  // namespace ngdf
