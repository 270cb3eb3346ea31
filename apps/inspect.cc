#include "apps/inspect.h"

#include <iomanip>
#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/hdf5_file.h"
#include "core/mesh_io.h"
#include "core/object_file.h"
#include "pipeline/manifest.h"

namespace ngdf {
namespace fs = std::filesystem;

namespace {

std::string Vec(const Eigen::Vector3d& v) {
  std::ostringstream out;
  out << std::setprecision(6) << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
  return out.str();
}

void PrintMeshProperties(const MeshProperties& p, std::ostream& out) {
  out << "  bbox min     " << Vec(p.bbox_min) << " m\n";
  out << "  bbox max     " << Vec(p.bbox_max) << " m\n";
  out << "  extent       " << Vec(p.bbox_max - p.bbox_min) << " m\n";
  out << "  area         " << p.area << " m^2\n";
  out << "  volume       " << p.volume << " m^3\n";
  out << "  topology     " << p.topology.Describe() << "\n";
}

void InspectObject(const fs::path& path, std::ostream& out) {
  const ObjectRecord r = ReadObjectFile(path);
  out << path.string() << ": ngdf.object v" << kObjectSchemaVersion << "\n";
  out << "  object_id    " << r.object_id << "\n";
  out << "  category     " << (r.category.empty() ? "-" : r.category) << "\n";
  out << "  source       " << r.source << "\n";
  if (!r.source_mesh.empty()) out << "  source mesh  " << r.source_mesh << "\n";
  if (!r.source_grasps.empty()) out << "  source file  " << r.source_grasps << "\n";
  out << "  scale        " << std::setprecision(10) << r.scale << std::setprecision(6) << "\n";
  out << "  mass         " << r.mass_kg << " kg, friction " << r.friction << "\n";
  out << "  mesh         " << r.mesh.num_vertices() << " vertices, " << r.mesh.num_faces() << " faces\n";
  out << " in the object frame (origin at the surface centroid):\n";
  PrintMeshProperties(r.properties, out);
  out << "  centroid in the scaled mesh frame " << Vec(r.mesh_from_object.translation()) << " m\n";
  out << "  bbox in the scaled mesh frame     " << Vec(r.mesh_from_object * r.properties.bbox_min) << " .. "
      << Vec(r.mesh_from_object * r.properties.bbox_max) << " m\n";
  int positives = 0;
  for (int8_t l : r.source_labels) positives += l;
  out << "  grasps       " << r.object_from_grasp.size() << "\n";
  if (!r.source_labels.empty())
    out << "  FleX labels  " << positives << " positive, " << (r.source_labels.size() - positives) << " negative\n";
}

void InspectAcronym(const H5File& file, std::ostream& out) {
  const Shape shape = file.DatasetShape("grasps/transforms");
  out << file.path().string() << ": ACRONYM grasp file\n";
  out << "  grasps       " << shape.at(0) << "\n";
  if (file.Exists("grasps/qualities/flex/object_in_gripper")) {
    const auto labels = file.Read<int64_t>("grasps/qualities/flex/object_in_gripper");
    int64_t positives = 0;
    for (int64_t l : labels) positives += l != 0;
    out << "  FleX labels  " << positives << " positive, " << labels.size() - positives << " negative\n";
  }
  if (file.Exists("object/file")) out << "  mesh         " << file.ReadString("object/file") << "\n";
  if (file.Exists("object/scale")) out << "  scale        " << std::setprecision(10) << file.ReadScalar<double>("object/scale") << "\n";
  if (file.Exists("object/mass")) out << "  mass         " << file.ReadScalar<double>("object/mass") << " kg\n";
}

void ListTree(const H5File& file, const std::string& group, std::ostream& out, int depth) {
  for (const auto& name : file.List(group)) {
    const std::string child = group == "/" ? "/" + name : group + "/" + name;
    out << std::string(static_cast<size_t>(2 * depth + 2), ' ') << name;
    if (file.IsDataset(child)) {
      out << "  " << ShapeToString(file.DatasetShape(child)) << "\n";
    } else {
      out << "/\n";
      ListTree(file, child, out, depth + 1);
    }
  }
}

void InspectManifest(const fs::path& path, std::ostream& out) {
  const Manifest m = ReadManifest(path);
  int done = 0, failed = 0;
  for (const auto& [id, item] : m.items) (item.status == ItemStatus::kDone ? done : failed) += 1;
  out << path.string() << ": manifest of stage '" << m.stage << "' (ngdf " << m.ngdf_version << ")\n";
  out << "  fingerprint  " << m.fingerprint << "\n";
  out << "  items        " << done << " done, " << failed << " failed\n";
  for (const auto& [id, item] : m.items)
    if (item.status == ItemStatus::kFailed) out << "  failed: " << id << ": " << item.error << "\n";
}

}  // namespace

void InspectFile(const fs::path& path, std::ostream& out) {
  if (!fs::exists(path)) throw InputError(path.string() + ": no such file");
  const std::string extension = path.extension().string();
  if (extension == ".json") return InspectManifest(path, out);
  if (extension == ".h5" || extension == ".hdf5") {
    H5File file(path, H5File::Mode::kRead);
    if (file.HasAttribute("", "schema") && file.GetStringAttribute("", "schema") == kObjectSchema) {
      file.Close();
      return InspectObject(path, out);
    }
    if (file.Exists("grasps/transforms") && file.Exists("object/file")) return InspectAcronym(file, out);
    out << path.string() << ": HDF5 file";
    if (file.HasAttribute("", "schema")) out << " (" << file.GetStringAttribute("", "schema") << ")";
    out << "\n";
    ListTree(file, "/", out, 0);
    return;
  }
  // Anything else: try it as a mesh.
  const MeshLoadResult loaded = LoadMesh(path);
  for (const auto& warning : loaded.warnings) out << "  warning: " << warning << "\n";
  out << path.string() << ": mesh, " << loaded.mesh.num_vertices() << " vertices, " << loaded.mesh.num_faces()
      << " faces (" << loaded.merged_vertices << " duplicate vertices merged), file units\n";
  const MeshProperties p = ComputeProperties(loaded.mesh);
  PrintMeshProperties(p, out);
  out << "  centroid     " << Vec(p.surface_centroid) << "\n";
}

}  // namespace ngdf
