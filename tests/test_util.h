// Helpers shared by the tests: scratch folders, a tiny fabricated ACRONYM layout, shared data.
#pragma once

#include <Eigen/Geometry>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "geometry/mesh.h"

namespace ngdf::testing {

// A cube of edge `size` centred at the origin, faces outward.
TriangleMesh BoxMesh(double size);
// A box of the given half extents centred at the origin, faces outward.
TriangleMesh BoxMesh(const Eigen::Vector3d& half_extents);
// A UV sphere centred at the origin, faces outward.
TriangleMesh SphereMesh(double radius, int rings = 24, int segments = 48);

// A table scene as a depth camera sees it: a 6 x 6 x 10 cm box on a table (z = 0 is the table
// top), a 4 x 8 x 6 cm box 15 cm beside it, a camera 0.6 m (`distance`) from the first box
// pitched down 40 deg, 1 mm depth noise and 1% dropout (seeded). Without the table: a 8 cm ball
// alone. Points in the camera frame (OpenCV axes), with each point's pixel and part.
struct TableScene {
  std::vector<Eigen::Vector3f> camera_points;
  std::vector<int> part;        // 0 table, 1 the box (or the ball), 2 the other box
  std::vector<int64_t> pixels;  // row-major, 640 x 480
  Eigen::Isometry3d world_from_camera = Eigen::Isometry3d::Identity();
  double fx = 616, fy = 616, cx = 320, cy = 240;
  int width = 640, height = 480;
};
TableScene RenderTableScene(bool with_table = true, double distance = 0.6, double yaw_deg = 20);
// Any mesh (world frame) rendered as TableScene's camera does from `world_from_camera`; a point's
// part is the index of the first of `part_end` (face counts) above its face.
TableScene RenderCapture(const TriangleMesh& mesh, const Eigen::Isometry3d& world_from_camera,
                         const std::vector<int64_t>& part_end = {});
// `part` moved by `offset` appended to `scene`.
void AppendMesh(TriangleMesh& scene, TriangleMesh part, const Eigen::Vector3d& offset = Eigen::Vector3d::Zero());
// The message of the InputError that `f` throws ("" when it throws none).
std::string InputErrorOf(const std::function<void()>& f);
// The scene as a capture in `dir`: NAME_depth.npy (480 x 640 float32 metres) and NAME_camera.json.
void WriteTableCapture(const std::filesystem::path& dir, const std::string& name, const TableScene& scene);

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
