#include "perception/segmentation.h"

#include <gtest/gtest.h>

#include <functional>

#include "core/depth_render.h"
#include "core/error.h"
#include "core/geometry.h"
#include "core/point_cloud_io.h"
#include "perception/depth_image.h"
#include "tests/test_util.h"

namespace ngdf {
namespace {

namespace fs = std::filesystem;

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

void Append(TriangleMesh& scene, TriangleMesh part, const Eigen::Vector3d& offset) {
  const Eigen::Index v0 = scene.vertices.rows(), f0 = scene.faces.rows();
  part.vertices.rowwise() += offset.transpose();
  scene.vertices.conservativeResize(v0 + part.vertices.rows(), 3);
  scene.vertices.bottomRows(part.vertices.rows()) = part.vertices;
  scene.faces.conservativeResize(f0 + part.faces.rows(), 3);
  scene.faces.bottomRows(part.faces.rows()) = part.faces.array() + int32_t(v0);
}

// A 6 x 6 x 10 cm box on a table (z = 0 is the table top), another box 15 cm away, seen by a
// camera 0.6 m from the first box, pitched down 40 deg, with 1 mm depth noise and 1% dropout.
struct Scene {
  PointsF camera_points;  // camera frame
  std::vector<int> part;  // per point: 0 table, 1 the box, 2 the other box
  Eigen::Isometry3d world_from_camera;
};

// Without the table: a ball alone.
Scene RenderScene(bool with_table = true, double distance = 0.6) {
  TriangleMesh mesh;
  std::vector<int64_t> part_end;
  if (with_table) Append(mesh, testing::BoxMesh(Eigen::Vector3d(0.4, 0.4, 0.01)), {0, 0, -0.01});
  part_end.push_back(mesh.faces.rows());
  if (with_table) {
    Append(mesh, testing::BoxMesh(Eigen::Vector3d(0.03, 0.03, 0.05)), {0, 0, 0.05});
    part_end.push_back(mesh.faces.rows());
    Append(mesh, testing::BoxMesh(Eigen::Vector3d(0.02, 0.04, 0.03)), {0.05, 0.14, 0.03});
  } else {
    Append(mesh, testing::SphereMesh(0.08), {0, 0, 0.05});
    part_end.push_back(mesh.faces.rows());
  }
  CameraModel camera;
  camera.fx = camera.fy = 616;
  camera.cx = 320;
  camera.cy = 240;
  camera.near_m = 0.1;
  camera.world_from_camera = LookAtCamera(Eigen::Vector3d(0, 0, 0.05), distance, (20 * M_PI / 180), (-40 * M_PI / 180));
  DepthImage image = RenderDepth(mesh, camera);
  Random random(7);
  ApplySensorEffects(image, SensorEffects{0.001, 0.01, 0.0}, random);
  Scene scene;
  scene.world_from_camera = camera.world_from_camera;
  std::vector<Eigen::Vector3f> points;
  for (int v = image.v0; v < image.v0 + image.window_h; ++v)
    for (int u = image.u0; u < image.u0 + image.window_w; ++u) {
      const float z = image.at(u, v);
      if (z <= 0) continue;
      points.emplace_back(float((u - camera.cx) * z / camera.fx), float((v - camera.cy) * z / camera.fy), z);
      const int64_t face = image.face_at(u, v);
      scene.part.push_back(face < part_end[0] ? 0 : face < part_end[1] ? 1 : 2);
    }
  scene.camera_points.resize(Eigen::Index(points.size()), 3);
  for (size_t i = 0; i < points.size(); ++i) scene.camera_points.row(Eigen::Index(i)) = points[i].transpose();
  return scene;
}

PointsF PartPoints(const Scene& scene, int part) {
  std::vector<int> rows;
  for (size_t i = 0; i < scene.part.size(); ++i)
    if (scene.part[i] == part) rows.push_back(int(i));
  PointsF out(Eigen::Index(rows.size()), 3);
  for (size_t i = 0; i < rows.size(); ++i) out.row(Eigen::Index(i)) = scene.camera_points.row(rows[i]);
  return out;
}

SegmentOptions SmallSceneOptions() {
  SegmentOptions options;
  options.sample_points = 500;
  return options;
}

TEST(SegmentationTest, KeepsTheBoxOnTheTableAndNotItsNeighbour) {
  const Scene scene = RenderScene();
  const Segmentation s = SegmentObject(scene.camera_points, SmallSceneOptions(), "synthetic");
  // The plane is the table: its normal is the world's z seen from the camera, its offset the
  // camera's height above it.
  const Eigen::Vector3d up = scene.world_from_camera.linear().transpose() * Eigen::Vector3d::UnitZ();
  EXPECT_GT(s.summary.plane.head<3>().dot(up), std::cos((1.0 * M_PI / 180)));
  EXPECT_NEAR(s.summary.plane[3], scene.world_from_camera.translation().z(), 0.003);
  EXPECT_EQ(s.summary.cluster_sizes.size(), 2u);
  const PointAgreement box = ComparePoints(s.object, PartPoints(scene, 1), 0.005);
  EXPECT_GE(box.precision, 0.99);
  EXPECT_GE(box.recall, 0.95);  // the bottom 8 mm of the box goes with the table
  EXPECT_EQ(ComparePoints(s.object, PartPoints(scene, 2), 0.005).precision, 0.0);
  ASSERT_EQ(s.fate.size(), size_t(scene.camera_points.rows()));
  int64_t kept = 0;
  for (const PointFate fate : s.fate) kept += fate == PointFate::kObject;
  EXPECT_EQ(kept, s.object.rows());
  EXPECT_EQ(s.object_indices.size(), size_t(s.object.rows()));
}

TEST(SegmentationTest, AGivenPointChoosesTheOtherCluster) {
  const Scene scene = RenderScene();
  SegmentOptions options = SmallSceneOptions();
  const Eigen::Vector3d neighbour = scene.world_from_camera.inverse() * Eigen::Vector3d(0.05, 0.14, 0.03);
  options.object_point = {neighbour.x(), neighbour.y(), neighbour.z()};
  const Segmentation s = SegmentObject(scene.camera_points, options, "synthetic");
  const PointAgreement other = ComparePoints(s.object, PartPoints(scene, 2), 0.005);
  EXPECT_GE(other.precision, 0.99);
  EXPECT_GE(other.recall, 0.85);  // the bottom 8 mm of its 6 cm go with the table
}

TEST(SegmentationTest, AConstrainedPlaneAxisMustMatchTheTable) {
  const Scene scene = RenderScene();
  SegmentOptions options = SmallSceneOptions();
  const Eigen::Vector3d up = scene.world_from_camera.linear().transpose() * Eigen::Vector3d::UnitZ();
  options.plane_axis = {up.x(), up.y(), up.z()};
  EXPECT_NO_THROW(SegmentObject(scene.camera_points, options, "synthetic"));
  const Eigen::Vector3d side = scene.world_from_camera.linear().transpose() * Eigen::Vector3d::UnitX();
  options.plane_axis = {side.x(), side.y(), side.z()};
  options.plane_axis_tolerance_deg = 10;
  EXPECT_NE(
      ErrorOf([&] { SegmentObject(scene.camera_points, options, "synthetic"); }).find("no supporting plane found"),
      std::string::npos);
}

TEST(SegmentationTest, BadCapturesGiveOneClearErrorEach) {
  const Scene scene = RenderScene();
  SegmentOptions options = SmallSceneOptions();
  options.max_depth_m = 0.2;
  EXPECT_NE(
      ErrorOf([&] { SegmentObject(scene.camera_points, options, "near.npy"); }).find("near.npy: no points between"),
      std::string::npos);
  const Scene floating = RenderScene(false);
  const std::string no_plane = ErrorOf([&] { SegmentObject(floating.camera_points, SmallSceneOptions(), "ball.npy"); });
  EXPECT_NE(no_plane.find("ball.npy: no supporting plane found"), std::string::npos) << no_plane;
  options = SmallSceneOptions();
  options.min_cluster_points = 100000;
  EXPECT_NE(ErrorOf([&] { SegmentObject(scene.camera_points, options, "s"); }).find("no cluster of at least"),
            std::string::npos);
  // Far away the box keeps a few hundred points: the error says how many and what to change.
  const Scene far = RenderScene(true, 2.0);
  options = SmallSceneOptions();
  options.max_depth_m = 3;
  options.sample_points = 1500;
  const std::string small = ErrorOf([&] { SegmentObject(far.camera_points, options, "far.npy"); });
  EXPECT_NE(small.find("far.npy: the object cluster has "), std::string::npos) << small;
  EXPECT_NE(small.find("fewer than the sample_points = 1500"), std::string::npos) << small;
  EXPECT_NE(small.find("bring the camera nearer"), std::string::npos) << small;
  options = SmallSceneOptions();
  options.cluster_voxel_m = 0.05;
  EXPECT_NE(ErrorOf([&] { SegmentObject(scene.camera_points, options, "s"); }).find("cluster_voxel_m must be"),
            std::string::npos);
}

// Done-when 1 of the perception issue: from the depth image alone with default options, the kept
// object agrees with each capture's own object cloud within 5 mm (2026-12-16: precision 1.000 on
// all three; recall blue_mug 0.992, green_bowl 0.991, mustard 0.995).
TEST(SegmentationTest, TheSharedCapturesObjectsAgreeWithTheirOwnSegmentation) {
  const fs::path root = testing::SharedDataDir() / "real-captures";
  if (!fs::exists(root)) GTEST_SKIP() << root << " is not here";
  for (const std::string capture : {"blue_mug", "green_bowl", "mustard"}) {
    const CameraIntrinsics camera = ReadCameraFile(root / (capture + "_camera.json"));
    const PointsF points = BackProject(LoadDepthImage(root / (capture + "_depth.npy"), camera), camera);
    const Segmentation s = SegmentObject(points, SegmentOptions{}, capture);
    const PointAgreement agreement =
        ComparePoints(s.object, LoadPointCloud(root / (capture + "_object.pcd")).points, 0.005);
    EXPECT_GE(agreement.precision, 0.95) << capture;
    EXPECT_GE(agreement.recall, 0.95) << capture;
  }
}

}  // namespace
}  // namespace ngdf
