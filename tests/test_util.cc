#include "tests/test_util.h"

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "core/error.h"
#include "geometry/depth_render.h"
#include "geometry/geometry.h"
#include "geometry/procedural_shapes.h"
#include "io/hdf5_file.h"
#include "io/mesh_io.h"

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

void AppendMesh(TriangleMesh& scene, TriangleMesh part, const Eigen::Vector3d& offset) {
  const Eigen::Index v0 = scene.vertices.rows(), f0 = scene.faces.rows();
  part.vertices.rowwise() += offset.transpose();
  scene.vertices.conservativeResize(v0 + part.vertices.rows(), 3);
  scene.vertices.bottomRows(part.vertices.rows()) = part.vertices;
  scene.faces.conservativeResize(f0 + part.faces.rows(), 3);
  scene.faces.bottomRows(part.faces.rows()) = part.faces.array() + int32_t(v0);
}

std::string InputErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TableScene RenderCapture(const TriangleMesh& mesh, const Eigen::Isometry3d& world_from_camera,
                         const std::vector<int64_t>& part_end) {
  TableScene scene;
  CameraModel camera;
  camera.fx = scene.fx;
  camera.fy = scene.fy;
  camera.cx = scene.cx;
  camera.cy = scene.cy;
  camera.near_m = 0.1;
  camera.world_from_camera = world_from_camera;
  DepthImage image = RenderDepth(mesh, camera);
  Random random(7);
  ApplySensorEffects(image, SensorEffects{0.001, 0.01, 0.0}, random);
  scene.world_from_camera = world_from_camera;
  for (int v = image.v0; v < image.v0 + image.window_h; ++v)
    for (int u = image.u0; u < image.u0 + image.window_w; ++u) {
      const float z = image.at(u, v);
      if (z <= 0) continue;
      scene.camera_points.emplace_back(float((u - camera.cx) * z / camera.fx), float((v - camera.cy) * z / camera.fy),
                                       z);
      const int64_t face = image.face_at(u, v);
      int part = int(part_end.size());
      for (size_t k = 0; k < part_end.size(); ++k)
        if (face < part_end[k]) {
          part = int(k);
          break;
        }
      scene.part.push_back(part);
      scene.pixels.push_back(int64_t(v) * camera.width + u);
    }
  return scene;
}

TableScene RenderTableScene(bool with_table, double distance, double yaw_deg) {
  TriangleMesh mesh;
  std::vector<int64_t> part_end;
  if (with_table) AppendMesh(mesh, BoxMesh(Eigen::Vector3d(0.4, 0.4, 0.01)), {0, 0, -0.01});
  part_end.push_back(mesh.faces.rows());
  if (with_table) {
    AppendMesh(mesh, BoxMesh(Eigen::Vector3d(0.03, 0.03, 0.05)), {0, 0, 0.05});
    part_end.push_back(mesh.faces.rows());
    AppendMesh(mesh, BoxMesh(Eigen::Vector3d(0.02, 0.04, 0.03)), {0.05, 0.14, 0.03});
  } else {
    AppendMesh(mesh, SphereMesh(0.08), {0, 0, 0.05});
    part_end.push_back(mesh.faces.rows());
  }
  return RenderCapture(
      mesh, LookAtCamera(Eigen::Vector3d(0, 0, 0.05), distance, yaw_deg * M_PI / 180, -40 * M_PI / 180), part_end);
}

void WriteTableCapture(const fs::path& dir, const std::string& name, const TableScene& scene) {
  std::vector<float> depth(size_t(scene.width) * size_t(scene.height), 0.0f);
  for (size_t i = 0; i < scene.pixels.size(); ++i) depth[size_t(scene.pixels[i])] = scene.camera_points[i].z();
  std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': (" + std::to_string(scene.height) + ", " +
                       std::to_string(scene.width) + "), }";
  while ((10 + header.size() + 1) % 64 != 0) header += ' ';
  header += '\n';
  std::ofstream out(dir / (name + "_depth.npy"), std::ios::binary);
  out.write("\x93NUMPY\x01\x00", 8);
  const uint16_t length = uint16_t(header.size());
  out.write(reinterpret_cast<const char*>(&length), 2);
  out << header;
  out.write(reinterpret_cast<const char*>(depth.data()), std::streamsize(depth.size() * sizeof(float)));
  std::ofstream(dir / (name + "_camera.json"))
      << "{\"intrinsics_matrix\": [[" << scene.fx << ", 0, " << scene.cx << "], [0, " << scene.fy << ", " << scene.cy
      << "], [0, 0, 1]], \"depth_shape\": [" << scene.height << ", " << scene.width
      << "], \"depth_units\": \"metres\"}\n";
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
