#include "stages/ingest/ingest.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/hash.h"
#include "core/log.h"
#include "core/strings.h"
#include "geometry/geometry.h"
#include "geometry/procedural_shapes.h"
#include "io/acronym_file.h"
#include "io/hdf5_file.h"
#include "io/mesh_io.h"
#include "io/object_file.h"
#include "perception/surface.h"

namespace ngdf {
namespace fs = std::filesystem;

std::string ObjectSourceOptions::Check() const {
  if (source != ObjectSource::kProcedural && root.empty())
    return std::string("'objects.root' is required for source ") + EnumName(source);
  if (source != ObjectSource::kAcronym && !categories.empty())
    return "'objects.categories' applies to source acronym only";
  if (limit < 0) return "'objects.limit' must be >= 0";
  if (!(scale > 0)) return "'objects.scale' must be > 0";
  if (count < 1) return "'objects.count' must be >= 1";
  if (segments < 8) return "'objects.segments' must be >= 8";
  for (const auto& kind : kinds)
    if (std::find(ProceduralKinds().begin(), ProceduralKinds().end(), kind) == ProceduralKinds().end())
      return "'objects.kinds' has '" + kind + "'; expected mug, bottle or bowl";
  return "";
}

std::string IngestOptions::Check() const {
  if (!(rigid_tolerance > 0)) return "'rigid_tolerance' must be > 0";
  if (!(max_object_size_m > 0)) return "'max_object_size_m' must be > 0";
  if (!(max_grasp_distance_m > 0)) return "'max_grasp_distance_m' must be > 0";
  if (max_grasps < 0) return "'max_grasps' must be >= 0";
  if (!(default_friction >= 0)) return "'default_friction' must be >= 0";
  if (!(density_kg_m3 > 0)) return "'density_kg_m3' must be > 0";
  return "";
}

void IngestStage::Configure(const StageConfig& config) {
  StageWithOptions::Configure(config);
  ReadOptions(config.objects, "objects", *config.paths, sources_);
}

nlohmann::json IngestStage::ResolvedObjects() const {
  return OptionsToJson(const_cast<ObjectSourceOptions&>(sources_));
}

namespace {

// The median of `values` (the lower one of an even count).
double Median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  const auto middle = values.begin() + (values.size() - 1) / 2;
  std::nth_element(values.begin(), middle, values.end());
  return *middle;
}

}  // namespace

double FarthestAlongXTurn(const TriangleMesh& mesh) {
  // Area-uniform surface samples: a coarse mesh's face centres are not symmetric where its faces
  // are not.
  const PointsF points = SampleSurface(mesh, 20000, 1);
  std::vector<double> xs, ys;
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    xs.push_back(points(i, 0));
    ys.push_back(points(i, 1));
  }
  const Eigen::Vector2d axis(Median(std::move(xs)), Median(std::move(ys)));
  double farthest = 0;
  for (Eigen::Index i = 0; i < points.rows(); ++i)
    farthest = std::max(farthest, (points.row(i).head<2>().cast<double>().transpose() - axis).norm());
  Eigen::Vector2d direction = Eigen::Vector2d::Zero();
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    const Eigen::Vector2d d = points.row(i).head<2>().cast<double>().transpose() - axis;
    if (d.norm() >= 0.9 * farthest && d.norm() > 0) direction += d.normalized();
  }
  return direction.norm() > 0 ? std::atan2(direction.y(), direction.x()) : 0.0;
}

namespace {

// Object ids become file names and manifest keys (JSON): a name that is not UTF-8 is skipped
// with a warning naming it, and the other objects go on.
bool UsableName(const fs::path& path) {
  if (IsValidUtf8(path.filename().string())) return true;
  LOG_WARNING("objects: skipped " << EscapeBytes(path.string()) << ": its name is not valid UTF-8");
  return false;
}

// One object's sizes in range: a mesh scaled by mistake or a corrupt grasp fails
// this object here, with its numbers, rather than every stage after it.
void CheckMagnitudes(const IngestOptions& options, const ObjectRecord& record,
                     const std::vector<Eigen::Isometry3d>& mesh_from_grasp) {
  const std::string& name = record.source_grasps.empty() ? record.source_mesh : record.source_grasps;
  const Eigen::Vector3d& low = record.properties.bbox_min;
  const Eigen::Vector3d& high = record.properties.bbox_max;
  const double size = (high - low).norm();
  if (!std::isfinite(size) || size > options.max_object_size_m)
    throw InputError((name.empty() ? record.object_id : name) + ": the object is " + std::to_string(size) +
                     " m across (bounding-box diagonal), above stages.ingest.max_object_size_m = " +
                     std::to_string(options.max_object_size_m) + "; check its scale");
  const Eigen::Isometry3d object_from_mesh = record.mesh_from_object.inverse();
  for (size_t g = 0; g < mesh_from_grasp.size(); ++g) {
    const Eigen::Vector3d p = object_from_mesh * mesh_from_grasp[g].translation();
    const double outside = (p - p.cwiseMax(low).cwiseMin(high)).norm();
    if (!std::isfinite(outside) || outside > options.max_grasp_distance_m)
      throw InputError(name + ": grasps/transforms[" + std::to_string(g) + "] puts the hand " +
                       std::to_string(outside) +
                       " m outside the object's bounding box, above stages.ingest.max_grasp_distance_m = " +
                       std::to_string(options.max_grasp_distance_m));
  }
}

bool Selected(const ObjectSourceOptions& o, const std::string& id) {
  bool included = false;
  for (const auto& glob : o.include) included = included || GlobMatch(glob, id);
  for (const auto& glob : o.exclude) included = included && !GlobMatch(glob, id);
  return included;
}

// ACRONYM grasp files are named <Category>_<id>_<scale>.h5.
std::string CategoryOf(const std::string& stem) { return stem.substr(0, stem.find('_')); }

std::string Capitalised(std::string word) {
  if (!word.empty()) word[0] = static_cast<char>(std::toupper(word[0]));
  return word;
}

}  // namespace

std::vector<IngestStage::SourceItem> IngestStage::ListSourceItems() const {
  const ObjectSourceOptions& o = sources_;
  std::vector<SourceItem> items;
  if (o.source == ObjectSource::kProcedural) {
    for (const auto& kind : o.kinds)
      for (int i = 0; i < o.count; ++i) {
        char id[64];
        std::snprintf(id, sizeof(id), "procedural_%s_%03d", kind.c_str(), i);
        if (Selected(o, id)) items.push_back(SourceItem{id, "", kind, i});
      }
  } else if (o.source == ObjectSource::kAcronym) {
    const fs::path grasp_dir = fs::path(o.root) / "grasps";
    if (!fs::is_directory(grasp_dir))
      throw InputError("objects.root: " + o.root.path + " has no grasps/ folder (expected the ACRONYM layout)");
    for (const auto& entry : fs::directory_iterator(grasp_dir)) {
      if (entry.path().extension() != ".h5") continue;
      const std::string id = entry.path().stem().string();
      if (!UsableName(entry.path())) continue;
      if (!o.categories.empty() &&
          std::find(o.categories.begin(), o.categories.end(), CategoryOf(id)) == o.categories.end())
        continue;
      if (Selected(o, id)) items.push_back(SourceItem{id, entry.path().string(), "", 0});
    }
  } else {
    if (!fs::is_directory(o.root.path)) throw InputError("objects.root: " + o.root.path + " is not a folder");
    for (const auto& entry : fs::recursive_directory_iterator(o.root.path)) {
      // A link that does not resolve to a file (a symlink loop) is listed, so that its item fails alone.
      std::error_code unresolvable;
      if (!entry.is_regular_file(unresolvable) && !entry.is_symlink(unresolvable)) continue;
      if (!UsableName(entry.path())) continue;
      const std::string relative = entry.path().lexically_relative(fs::path(o.root.path)).string();
      if (!GlobMatch(o.pattern, relative)) continue;
      const std::string id =
          o.id_from == MeshId::kFolder ? entry.path().parent_path().filename().string() : entry.path().stem().string();
      if (Selected(o, id)) items.push_back(SourceItem{id, entry.path().string(), "", 0});
    }
  }
  std::sort(items.begin(), items.end(), [](const SourceItem& a, const SourceItem& b) { return a.id < b.id; });
  for (size_t i = 1; i < items.size(); ++i)
    if (items[i].id == items[i - 1].id)
      throw InputError("objects: two inputs give the object id '" + items[i].id + "' (" + items[i - 1].path + ", " +
                       items[i].path + "); set objects.id_from or narrow objects.pattern");
  if (o.limit > 0 && static_cast<int>(items.size()) > o.limit) items.resize(static_cast<size_t>(o.limit));
  if (items.empty())
    throw InputError("objects: no object matches (source " + std::string(EnumName(o.source)) +
                     (o.source == ObjectSource::kProcedural ? std::string() : ", root " + o.root.path) +
                     ", categories [" + Join(o.categories, ", ") + "], include [" + Join(o.include, ", ") +
                     "], exclude [" + Join(o.exclude, ", ") + "]); check the globs");
  return items;
}

std::vector<StageItem> IngestStage::ListItems(const StageContext& context) {
  std::vector<StageItem> items;
  listed_.clear();
  if (sources_.source != ObjectSource::kProcedural && !sources_.root.path.empty()) {
    // A workdir inside objects.root would list the stages' own outputs as objects on a rerun.
    std::error_code ec;
    const fs::path root = fs::weakly_canonical(fs::path(sources_.root.path), ec);
    const fs::path workdir = fs::weakly_canonical(context.workdir, ec);
    const fs::path relative = workdir.lexically_relative(root);
    if (!root.empty() && !relative.empty() && *relative.begin() != "..")
      throw InputError("workdir " + context.workdir.string() + " lies inside objects.root " + sources_.root.path +
                       "; put the workspace outside the input folder (ingest would read its own outputs)");
  }
  if (!sources_.mass_file.empty()) {
    masses_ = nlohmann::json::parse(ReadFileToString(sources_.mass_file.path), nullptr, false);
    if (masses_.is_discarded()) throw InputError(sources_.mass_file.path + ": not valid JSON");
  }
  for (const auto& source : ListSourceItems()) {
    listed_[source.id] = source;
    Hasher hasher;
    hasher.Add(source.id);
    // A path that cannot be resolved (a symlink loop) hashes as such; its RunItem names the problem.
    std::error_code unresolvable;
    const bool exists = !source.path.empty() && fs::exists(source.path, unresolvable);
    // A FIFO or device is never opened here (open() would wait for a writer); RunItem refuses it.
    const bool readable = exists && fs::is_regular_file(source.path, unresolvable);
    if (readable) hasher.Add(HashFile(source.path));
    if (exists && !readable) hasher.Add("not a regular file");
    if (unresolvable) hasher.Add("unresolvable: " + unresolvable.message());
    if (sources_.source == ObjectSource::kAcronym && readable) {
      // The mesh a grasp file names is an input too. An unreadable file is reported by RunItem.
      try {
        const fs::path mesh = AcronymMeshPath(source.path, sources_.root, ReadAcronymMeshFile(source.path));
        hasher.Add(mesh.string());
        if (fs::exists(mesh)) hasher.Add(HashFile(mesh));
      } catch (const InputError&) {
        hasher.Add("unreadable");
      }
    }
    items.push_back(StageItem{source.id, hasher.Digest()});
  }
  return items;
}

const IngestStage::SourceItem& IngestStage::FindSourceItem(const std::string& id) {
  const auto found = listed_.find(id);
  NGDF_CHECK(found != listed_.end(), "item " << id << " was not listed before it ran");
  return found->second;
}

nlohmann::json IngestStage::RunItem(const StageContext& context, const StageItem& item) {
  const SourceItem& source = FindSourceItem(item.id);

  ObjectRecord record;
  record.object_id = source.id;
  record.source = EnumName(sources_.source);
  record.friction = options_.default_friction;
  TriangleMesh mesh;
  std::vector<Eigen::Isometry3d> mesh_from_grasp;

  if (sources_.source == ObjectSource::kAcronym) {
    const AcronymGrasps grasps = ReadAcronymGrasps(source.path, options_.max_grasps, options_.rigid_tolerance);
    record.source_grasps = source.path;
    record.category = CategoryOf(source.id);
    mesh_from_grasp = grasps.mesh_from_grasp;
    record.source_labels = grasps.flex_labels;
    record.scale = grasps.scale;
    if (grasps.mass_kg) record.mass_kg = *grasps.mass_kg;
    if (grasps.friction) record.friction = *grasps.friction;
    const fs::path mesh_path = AcronymMeshPath(source.path, sources_.root, grasps.mesh_file);
    if (!fs::exists(mesh_path))
      throw InputError(source.path + ": object/file names '" + grasps.mesh_file +
                       "', which does not exist (looked for " + mesh_path.string() + ")");
    record.source_mesh = mesh_path.string();
    MeshLoadResult loaded = LoadMesh(mesh_path, record.scale);
    for (const auto& warning : loaded.warnings) LOG_WARNING(warning);
    mesh = std::move(loaded.mesh);
  } else if (sources_.source == ObjectSource::kMeshes) {
    record.source_mesh = source.path;
    record.scale = sources_.scale;
    MeshLoadResult loaded = LoadMesh(source.path, sources_.scale);
    for (const auto& warning : loaded.warnings) LOG_WARNING(warning);
    mesh = std::move(loaded.mesh);
    if (masses_.is_object() && masses_.contains(source.id)) record.mass_kg = masses_.at(source.id).get<double>();
  } else {
    record.category = Capitalised(source.kind);
    mesh = MakeProceduralObject(source.kind, MixSeed(context.seed, static_cast<uint64_t>(source.index)),
                                sources_.segments);
  }

  // Object frame: the area-weighted surface centroid, axes of the mesh.
  OrientOutward(mesh);
  const MeshProperties in_mesh_frame = ComputeProperties(mesh);
  if (options_.require_watertight && !in_mesh_frame.topology.watertight())
    throw InputError(record.source_mesh + ": mesh is " + in_mesh_frame.topology.Describe() +
                     " and stages.ingest.require_watertight is set");
  record.mesh_from_object = Translation(in_mesh_frame.surface_centroid);
  double turn = 0;
  if (options_.canonical_turn == CanonicalTurn::kFarthestAlongX) {
    TriangleMesh centred = mesh;
    TransformMesh(centred, record.mesh_from_object.inverse());
    turn = FarthestAlongXTurn(centred);
    record.mesh_from_object = record.mesh_from_object * Eigen::AngleAxisd(turn, Eigen::Vector3d::UnitZ());
  }
  TransformMesh(mesh, record.mesh_from_object.inverse());
  record.mesh = std::move(mesh);
  record.properties = ComputeProperties(record.mesh);
  CheckMagnitudes(options_, record, mesh_from_grasp);
  for (const auto& pose : mesh_from_grasp) record.object_from_grasp.push_back(record.mesh_from_object.inverse() * pose);
  if (record.mass_kg <= 0 && record.properties.topology.watertight() && record.properties.volume > 0)
    record.mass_kg = options_.density_kg_m3 * record.properties.volume;

  CommitFileAtomic(context.ItemPath(item.id), [&](const fs::path& temporary) { WriteObjectFile(temporary, record); });

  int positives = 0;
  for (int8_t label : record.source_labels) positives += label;
  nlohmann::json summary;
  summary["grasps"] = record.object_from_grasp.size();
  if (!record.source_labels.empty()) summary["flex_positives"] = positives;
  summary["faces"] = record.mesh.num_faces();
  summary["watertight"] = record.properties.topology.watertight();
  if (options_.canonical_turn != CanonicalTurn::kNone) summary["turn_deg"] = turn * 180 / M_PI;
  return summary;
}

std::unique_ptr<Stage> MakeIngestStage() { return std::make_unique<IngestStage>(); }

}  // namespace ngdf
