// A synthetic capture of an ingested object standing upright on a table (z up in its object
// frame), for checking ngdf perceive and plan --capture where the truth is known:
// writes DIR/NAME_depth.npy, DIR/NAME_camera.json (tests/test_util.h's layout) and
// DIR/NAME_reference.obj, the object's mesh in the camera frame.
// Usage: render_capture OBJECT.h5 DIR NAME [turn_deg=0] [yaw_deg=20] [pitch_deg=-40] [distance_m=0.45]
#include <cmath>
#include <iostream>
#include <string>

#include "geometry/depth_render.h"
#include "io/mesh_io.h"
#include "io/object_file.h"
#include "tests/test_util.h"

int main(int argc, char** argv) {
  using namespace ngdf;
  if (argc < 4) {
    std::cerr << "usage: render_capture OBJECT.h5 DIR NAME [turn_deg] [yaw_deg] [pitch_deg] [distance_m]\n";
    return 2;
  }
  auto number = [&](int i, double fallback) { return argc > i ? std::stod(argv[i]) : fallback; };
  const double turn = number(4, 0) * M_PI / 180, yaw = number(5, 20) * M_PI / 180, pitch = number(6, -40) * M_PI / 180,
               distance = number(7, 0.45);
  TriangleMesh object = ReadObjectFile(argv[1]).mesh;
  const double bottom = object.vertices.col(2).minCoeff(), height = object.vertices.col(2).maxCoeff() - bottom;
  const Eigen::Matrix3d rotation = Eigen::AngleAxisd(turn, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  for (Eigen::Index i = 0; i < object.vertices.rows(); ++i) {
    Eigen::Vector3d v = object.vertices.row(i).transpose();
    v.z() -= bottom;
    object.vertices.row(i) = (rotation * v).transpose();
  }
  TriangleMesh scene;
  testing::AppendMesh(scene, testing::BoxMesh(Eigen::Vector3d(0.4, 0.4, 0.01)), {0, 0, -0.01});
  testing::AppendMesh(scene, object);
  const Eigen::Isometry3d world_from_camera = LookAtCamera(Eigen::Vector3d(0, 0, height / 2), distance, yaw, pitch);
  const testing::TableScene capture = testing::RenderCapture(scene, world_from_camera);
  const std::filesystem::path dir = argv[2];
  std::filesystem::create_directories(dir);
  testing::WriteTableCapture(dir, argv[3], capture);
  const Eigen::Isometry3d camera_from_world = world_from_camera.inverse();
  for (Eigen::Index i = 0; i < object.vertices.rows(); ++i)
    object.vertices.row(i) = (camera_from_world * Eigen::Vector3d(object.vertices.row(i))).transpose();
  SaveMeshObj(object, dir / (std::string(argv[3]) + "_reference.obj"));
  std::cout << "wrote " << (dir / argv[3]).string()
            << "_{depth.npy,camera.json,reference.obj}: " << capture.camera_points.size() << " points\n";
  return 0;
}
