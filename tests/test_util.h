// Helpers shared by the tests: scratch folders, a tiny fabricated ACRONYM layout, shared data.
#pragma once

#include <Eigen/Geometry>
#include <filesystem>
#include <string>
#include <vector>

#include "core/mesh.h"

namespace ngdf::testing {

// A cube of edge `size` centred at the origin, faces outward.
TriangleMesh BoxMesh(double size);
// A box of the given half extents centred at the origin, faces outward.
TriangleMesh BoxMesh(const Eigen::Vector3d& half_extents);
// A UV sphere centred at the origin, faces outward.
TriangleMesh SphereMesh(double radius, int rings = 24, int segments = 48);

// A fresh empty folder under the system temp dir, removed by the destructor.
class ScratchDir {
 public:
  explicit ScratchDir(const std::string& label);
  ~ScratchDir();
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

struct FakeAcronymObject {
  std::string stem;       // e.g. "Mug_fake0_0.001"
  std::string mesh_file;  // relative to root, e.g. "meshes/Mug/fake0.obj"
  double scale = 0.001;   // mesh units are mm
  int grasps = 20;
  bool nan_transform = false;  // grasp 3 gets a NaN
  bool far_transform = false;  // grasp 2's translation is 1e300 m
  double scale_error = 1.0;    // object/scale says scale x this (a wrong unit)
  bool truncate = false;       // cut the file in half after writing
  bool missing_mesh = false;   // do not write the mesh
};

// Writes root/grasps/<stem>.h5 in the ACRONYM schema and root/<mesh_file> (a procedural shape in
// millimetres). Grasp i sits 0.1 m from the centre along a direction made from i; FleX labels
// alternate 1, 0.
void WriteFakeAcronymObject(const std::filesystem::path& root, const FakeAcronymObject& object);

// The shared test data folder ($NGDF_SHARED_DATA or <source>/../shared/data), "" when absent.
std::filesystem::path SharedDataDir();

// The built ngdf binary.
std::filesystem::path NgdfBinary();

// Runs a shell command, returns its exit status; stdout+stderr go to `output` when given.
int RunCommand(const std::string& command, std::string* output = nullptr);

std::string FileBytes(const std::filesystem::path& path);

}  // namespace ngdf::testing
