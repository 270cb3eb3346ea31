#include "bench/bench_util.h"

#include <cstdlib>
#include <thread>

#include "core/error.h"
#include "geometry/geometry.h"
#include "io/hdf5_file.h"
#include "io/mesh_io.h"

namespace ngdf::bench {

ObjectRecord LoadAcronymObject(const std::filesystem::path& root, const std::string& stem) {
  H5File grasps(root / "grasps" / (stem + ".h5"), H5File::Mode::kRead);
  ObjectRecord r;
  r.object_id = stem;
  r.scale = grasps.ReadScalar<double>("object/scale");
  r.mesh = LoadMesh(root / grasps.ReadString("object/file"), r.scale).mesh;
  OrientOutward(r.mesh);
  const MeshProperties props = ComputeProperties(r.mesh);
  r.mesh_from_object = Translation(props.surface_centroid);
  TransformMesh(r.mesh, r.mesh_from_object.inverse());
  r.properties = ComputeProperties(r.mesh);
  Shape shape;
  const auto transforms = grasps.Read<double>("grasps/transforms", &shape);
  const auto labels = grasps.Read<int64_t>("grasps/qualities/flex/object_in_gripper");
  for (size_t g = 0; g < shape[0]; ++g) {
    r.object_from_grasp.push_back(r.mesh_from_object.inverse() * IsometryFromRowMajor(&transforms[16 * g]));
    r.source_labels.push_back(labels[g] != 0);
  }
  return r;
}

std::filesystem::path DefaultAcronymRoot() {
  if (const char* env = std::getenv("NGDF_SHARED_DATA")) return std::filesystem::path(env) / "acronym";
  return (std::filesystem::path(NGDF_SOURCE_DIR) / ".." / "shared" / "data" / "acronym").lexically_normal();
}

std::string MachineLine() {
  return "machine: " + std::to_string(std::thread::hardware_concurrency()) + " hardware threads";
}

}  // namespace ngdf::bench
