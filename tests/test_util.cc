#include "tests/test_util.h"

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "core/geometry.h"
#include "core/hdf5_file.h"
#include "core/mesh_io.h"
#include "stages/ingest/procedural_shapes.h"

namespace ngdf::testing {
namespace fs = std::filesystem;

ScratchDir::ScratchDir(const std::string& label) {
  static int counter = 0;
  path_ = fs::temp_directory_path() /
          ("ngdf_test_" + label + "_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
  fs::remove_all(path_);
  fs::create_directories(path_);
}

ScratchDir::~ScratchDir() {
  std::error_code ignored;
  fs::remove_all(path_, ignored);
}

TriangleMesh BoxMesh(double size) {
  TriangleMesh mesh;
  mesh.vertices.resize(8, 3);
  for (int v = 0; v < 8; ++v)
    mesh.vertices.row(v) = Eigen::RowVector3d((v & 1) ? 0.5 : -0.5, (v & 2) ? 0.5 : -0.5, (v & 4) ? 0.5 : -0.5) * size;
  mesh.faces.resize(12, 3);
  mesh.faces << 0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7,
      5;
  OrientOutward(mesh);
  return mesh;
}

TriangleMesh BoxMesh(const Eigen::Vector3d& half_extents) {
  TriangleMesh mesh = BoxMesh(1.0);
  for (int k = 0; k < 3; ++k) mesh.vertices.col(k) *= 2 * half_extents[k];
  return mesh;
}

TriangleMesh SphereMesh(double radius, int rings, int segments) {
  std::vector<Eigen::Vector2d> profile;
  for (int i = 0; i <= rings; ++i) {
    const double t = M_PI * i / rings;
    profile.emplace_back(i == 0 || i == rings ? 0.0 : radius * std::sin(t), -radius * std::cos(t));
  }
  TriangleMesh mesh = RevolveProfile(profile, segments);
  OrientOutward(mesh);
  return mesh;
}

void WriteFakeAcronymObject(const fs::path& root, const FakeAcronymObject& object) {
  if (!object.missing_mesh) {
    TriangleMesh mesh = MakeProceduralObject("bottle", std::hash<std::string>{}(object.stem) % 1000, 24);
    mesh.vertices /= object.scale;  // stored in millimetres, as ShapeNet stores arbitrary units
    fs::create_directories((root / object.mesh_file).parent_path());
    SaveMeshObj(mesh, root / object.mesh_file);
  }
  fs::create_directories(root / "grasps");
  const fs::path path = root / "grasps" / (object.stem + ".h5");
  {
    H5File file(path, H5File::Mode::kCreate);
    std::vector<double> transforms(static_cast<size_t>(object.grasps) * 16);
    std::vector<int64_t> labels(static_cast<size_t>(object.grasps));
    for (int i = 0; i < object.grasps; ++i) {
      Random random(static_cast<uint64_t>(i));
      const Eigen::Matrix3d rotation = UniformRotation(random);
      // Approach (z) points at a spot on the bottle's axis, 0.1 m away.
      const Eigen::Vector3d target(0, 0, 0.1);
      const Eigen::Isometry3d pose = MakeIsometry(rotation, target - 0.1 * rotation.col(2));
      IsometryToRowMajor(pose, &transforms[16 * static_cast<size_t>(i)]);
      labels[static_cast<size_t>(i)] = i % 2 == 0 ? 1 : 0;
    }
    if (object.nan_transform && object.grasps > 3) transforms[16 * 3 + 5] = std::nan("");
    if (object.far_transform && object.grasps > 2) transforms[16 * 2 + 3] = 1e300;
    file.Write("grasps/transforms", transforms, {uint64_t(object.grasps), 4, 4});
    file.Write("grasps/qualities/flex/object_in_gripper", labels, {uint64_t(object.grasps)});
    file.WriteString("gripper/type", "panda");
    file.WriteString("object/file", object.mesh_file);
    file.WriteScalar("object/scale", object.scale * object.scale_error);
    file.WriteScalar("object/mass", 0.2);
    file.WriteScalar("object/friction", 1.0);
  }
  if (object.truncate) fs::resize_file(path, fs::file_size(path) / 2);
}

fs::path SharedDataDir() {
  if (const char* env = std::getenv("NGDF_SHARED_DATA")) {
    if (fs::is_directory(env)) return env;
  }
  const fs::path beside = fs::path(NGDF_SOURCE_DIR) / ".." / "shared" / "data";
  if (fs::is_directory(beside / "acronym")) return beside.lexically_normal();
  return {};
}

fs::path NgdfBinary() { return fs::path(NGDF_BINARY_DIR) / "apps" / "ngdf"; }

int RunCommand(const std::string& command, std::string* output) {
  FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (!pipe) return -1;
  std::array<char, 4096> buffer;
  std::string text;
  size_t n;
  while ((n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0) text.append(buffer.data(), n);
  const int status = ::pclose(pipe);
  if (output) *output = text;
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return -1;
}

std::string FileBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream contents;
  contents << in.rdbuf();
  return contents.str();
}

}  // namespace ngdf::testing
