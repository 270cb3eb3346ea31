#include "io/object_file.h"

#include "core/error.h"
#include "geometry/geometry.h"
#include "io/hdf5_file.h"

namespace ngdf {

void WriteObjectFile(const std::filesystem::path& path, const ObjectRecord& r) {
  H5File file = CreateSchemaFile(path, kObjectSchema, kObjectSchemaVersion);
  file.SetAttribute("", "object_id", r.object_id);
  file.SetAttribute("", "category", r.category);
  file.SetAttribute("", "source", r.source);
  file.SetAttribute("", "source_mesh", r.source_mesh);
  file.SetAttribute("", "source_grasps", r.source_grasps);

  file.Write("mesh/vertices", r.mesh.vertices.data(), {uint64_t(r.mesh.num_vertices()), 3});
  file.Write("mesh/faces", r.mesh.faces.data(), {uint64_t(r.mesh.num_faces()), 3});
  const auto& p = r.properties;
  file.Write("mesh/bbox_min", p.bbox_min.data(), {3});
  file.Write("mesh/bbox_max", p.bbox_max.data(), {3});
  file.WriteScalar("mesh/area", p.area);
  file.WriteScalar("mesh/volume", p.volume);
  file.SetAttribute("mesh", "watertight", int64_t{p.topology.watertight()});
  file.SetAttribute("mesh", "boundary_edges", p.topology.boundary_edges);
  file.SetAttribute("mesh", "nonmanifold_edges", p.topology.nonmanifold_edges);
  file.SetAttribute("mesh", "misoriented_edges", p.topology.misoriented_edges);
  file.SetAttribute("mesh", "degenerate_faces", p.topology.degenerate_faces);

  file.WriteScalar("object/scale", r.scale);
  file.WriteScalar("object/mass", r.mass_kg);
  file.WriteScalar("object/friction", r.friction);
  double mesh_from_object[16];
  IsometryToRowMajor(r.mesh_from_object, mesh_from_object);
  file.Write("object/mesh_from_object", mesh_from_object, {4, 4}, DatasetOptions{0, 0});

  std::vector<double> grasps(r.object_from_grasp.size() * 16);
  for (size_t g = 0; g < r.object_from_grasp.size(); ++g) IsometryToRowMajor(r.object_from_grasp[g], &grasps[16 * g]);
  file.Write("grasps/object_from_grasp", grasps, {uint64_t(r.object_from_grasp.size()), 4, 4});
  if (!r.source_labels.empty()) {
    NGDF_CHECK(r.source_labels.size() == r.object_from_grasp.size(), "one source label per grasp");
    file.Write("grasps/source_labels", r.source_labels, {uint64_t(r.source_labels.size())});
  }
  file.Close();
}

ObjectRecord ReadObjectFile(const std::filesystem::path& path) {
  H5File file = OpenSchemaFile(path, kObjectSchema, kObjectSchemaVersion);
  ObjectRecord r;
  r.object_id = file.GetStringAttribute("", "object_id");
  r.category = file.GetStringAttribute("", "category");
  r.source = file.GetStringAttribute("", "source");
  r.source_mesh = file.GetStringAttribute("", "source_mesh");
  r.source_grasps = file.GetStringAttribute("", "source_grasps");

  Shape shape;
  const auto vertices = file.Read<double>("mesh/vertices", &shape);
  r.mesh.vertices = Eigen::Map<const Vertices>(vertices.data(), int64_t(shape.at(0)), 3);
  const auto faces = file.Read<int32_t>("mesh/faces", &shape);
  r.mesh.faces = Eigen::Map<const Faces>(faces.data(), int64_t(shape.at(0)), 3);
  auto& p = r.properties;
  const auto bmin = file.Read<double>("mesh/bbox_min"), bmax = file.Read<double>("mesh/bbox_max");
  p.bbox_min = Eigen::Vector3d(bmin.at(0), bmin.at(1), bmin.at(2));
  p.bbox_max = Eigen::Vector3d(bmax.at(0), bmax.at(1), bmax.at(2));
  p.area = file.ReadScalar<double>("mesh/area");
  p.volume = file.ReadScalar<double>("mesh/volume");
  p.topology.boundary_edges = file.GetIntAttribute("mesh", "boundary_edges");
  p.topology.nonmanifold_edges = file.GetIntAttribute("mesh", "nonmanifold_edges");
  p.topology.misoriented_edges = file.GetIntAttribute("mesh", "misoriented_edges");
  p.topology.degenerate_faces = file.GetIntAttribute("mesh", "degenerate_faces");
  p.surface_centroid = Eigen::Vector3d::Zero();  // by construction of the object frame

  r.scale = file.ReadScalar<double>("object/scale");
  r.mass_kg = file.ReadScalar<double>("object/mass");
  r.friction = file.ReadScalar<double>("object/friction");
  r.mesh_from_object = IsometryFromRowMajor(file.Read<double>("object/mesh_from_object").data());

  const auto grasps = file.Read<double>("grasps/object_from_grasp", &shape);
  r.object_from_grasp.resize(shape.at(0));
  for (size_t g = 0; g < r.object_from_grasp.size(); ++g)
    r.object_from_grasp[g] = IsometryFromRowMajor(&grasps[16 * g]);
  if (file.Exists("grasps/source_labels")) r.source_labels = file.Read<int8_t>("grasps/source_labels");
  return r;
}

}  // namespace ngdf
