#include "perception/segmentation.h"

#include <gtest/gtest.h>

#include <functional>

#include "core/error.h"
#include "geometry/depth_render.h"
#include "geometry/geometry.h"
#include "io/point_cloud_io.h"
#include "perception/depth_image.h"
#include "tests/test_util.h"

namespace ngdf {
namespace {

namespace fs = std::filesystem;

std::string ErrorOf(const std::function<void()>& f) { return testing::InputErrorOf(f); }

using Scene = testing::TableScene;

PointsF ToPoints(const std::vector<Eigen::Vector3f>& points) {
  PointsF out(Eigen::Index(points.size()), 3);
  for (size_t i = 0; i < points.size(); ++i) out.row(Eigen::Index(i)) = points[i].transpose();
  return out;
}

Scene RenderScene(bool with_table = true, double distance = 0.6) {
  return testing::RenderTableScene(with_table, distance);
}

PointsF PartPoints(const Scene& scene, int part) {
  std::vector<Eigen::Vector3f> points;
  for (size_t i = 0; i < scene.part.size(); ++i)
    if (scene.part[i] == part) points.push_back(scene.camera_points[i]);
  return ToPoints(points);
}

SegmentOptions SmallSceneOptions() {
  SegmentOptions options;
  options.sample_points = 500;
  return options;
}

TEST(SegmentationTest, KeepsTheBoxOnTheTableAndNotItsNeighbour) {
  const Scene scene = RenderScene();
  const Segmentation s = SegmentObject(ToPoints(scene.camera_points), SmallSceneOptions(), "synthetic");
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
  ASSERT_EQ(s.fate.size(), scene.camera_points.size());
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
  const Segmentation s = SegmentObject(ToPoints(scene.camera_points), options, "synthetic");
  const PointAgreement other = ComparePoints(s.object, PartPoints(scene, 2), 0.005);
  EXPECT_GE(other.precision, 0.99);
  EXPECT_GE(other.recall, 0.85);  // the bottom 8 mm of its 6 cm go with the table
}

TEST(SegmentationTest, AConstrainedPlaneAxisMustMatchTheTable) {
  const Scene scene = RenderScene();
  SegmentOptions options = SmallSceneOptions();
  const Eigen::Vector3d up = scene.world_from_camera.linear().transpose() * Eigen::Vector3d::UnitZ();
  options.plane_axis = {up.x(), up.y(), up.z()};
  EXPECT_NO_THROW(SegmentObject(ToPoints(scene.camera_points), options, "synthetic"));
  const Eigen::Vector3d side = scene.world_from_camera.linear().transpose() * Eigen::Vector3d::UnitX();
  options.plane_axis = {side.x(), side.y(), side.z()};
  options.plane_axis_tolerance_deg = 10;
  EXPECT_NE(ErrorOf([&] {
              SegmentObject(ToPoints(scene.camera_points), options, "synthetic");
            }).find("no supporting plane found"),
            std::string::npos);
}

TEST(SegmentationTest, BadCapturesGiveOneClearErrorEach) {
  const Scene scene = RenderScene();
  SegmentOptions options = SmallSceneOptions();
  options.max_depth_m = 0.2;
  EXPECT_NE(ErrorOf([&] {
              SegmentObject(ToPoints(scene.camera_points), options, "near.npy");
            }).find("near.npy: no points between"),
            std::string::npos);
  const Scene floating = RenderScene(false);
  const std::string no_plane =
      ErrorOf([&] { SegmentObject(ToPoints(floating.camera_points), SmallSceneOptions(), "ball.npy"); });
  EXPECT_NE(no_plane.find("ball.npy: no supporting plane found"), std::string::npos) << no_plane;
  options = SmallSceneOptions();
  options.min_cluster_points = 100000;
  EXPECT_NE(ErrorOf([&] { SegmentObject(ToPoints(scene.camera_points), options, "s"); }).find("no cluster of at least"),
            std::string::npos);
  // Far away the box keeps a few hundred points: the error says how many and what to change.
  const Scene far = RenderScene(true, 2.0);
  options = SmallSceneOptions();
  options.max_depth_m = 3;
  options.sample_points = 1500;
  const std::string small = ErrorOf([&] { SegmentObject(ToPoints(far.camera_points), options, "far.npy"); });
  EXPECT_NE(small.find("far.npy: the object cluster has "), std::string::npos) << small;
  EXPECT_NE(small.find("fewer than the sample_points = 1500"), std::string::npos) << small;
  EXPECT_NE(small.find("bring the camera nearer"), std::string::npos) << small;
  options = SmallSceneOptions();
  options.cluster_voxel_m = 0.05;
  EXPECT_NE(
      ErrorOf([&] { SegmentObject(ToPoints(scene.camera_points), options, "s"); }).find("cluster_voxel_m must be"),
      std::string::npos);
}

// Done-when 1 of the perception issue: from the depth image alone with default options, the kept
// object agrees with each capture's own object cloud within 5 mm (2026-12-16: precision 1.000 on
// all three; recall blue_mug 0.992, green_bowl 0.991, mustard 0.995).
// A tray on the table (10 x 10 cm, 3 cm walls, its floor 3 mm up: inside the plane band) seen from
// above: its floor, visible through the opening, rejoins the object through enclosed_cell_m;
// without it the floor is taken for table. The table around the tray stays out either way.
TEST(SegmentationTest, AFloorSeenThroughTheOpeningRejoinsTheObject) {
  TriangleMesh mesh;
  std::vector<int64_t> part_end;
  testing::AppendMesh(mesh, testing::BoxMesh(Eigen::Vector3d(0.4, 0.4, 0.01)), {0, 0, -0.01});
  part_end.push_back(mesh.faces.rows());
  testing::AppendMesh(mesh, testing::BoxMesh(Eigen::Vector3d(0.05, 0.05, 0.0015)), {0, 0, 0.0015});
  for (int side = 0; side < 4; ++side) {
    const double sign = side % 2 ? 1 : -1;
    const Eigen::Vector3d half = side < 2 ? Eigen::Vector3d(0.002, 0.05, 0.015) : Eigen::Vector3d(0.05, 0.002, 0.015);
    const Eigen::Vector3d at =
        side < 2 ? Eigen::Vector3d(sign * 0.048, 0, 0.015) : Eigen::Vector3d(0, sign * 0.048, 0.015);
    testing::AppendMesh(mesh, testing::BoxMesh(half), at);
  }
  part_end.push_back(mesh.faces.rows());
  const Scene scene = testing::RenderCapture(
      mesh, LookAtCamera(Eigen::Vector3d(0, 0, 0.015), 0.5, 20 * M_PI / 180, -70 * M_PI / 180), part_end);
  const PointsF points = ToPoints(scene.camera_points);
  int64_t tray_points = 0;
  for (const int part : scene.part) tray_points += part == 1;
  auto agreement = [&](double cell) {
    SegmentOptions options;
    options.enclosed_cell_m = cell;
    options.sample_points = 500;
    const Segmentation s = SegmentObject(points, options, "tray");
    int64_t right = 0;
    for (const int32_t i : s.object_indices) right += scene.part[size_t(i)] == 1;
    return std::make_pair(double(right) / double(s.object_indices.size()), double(right) / double(tray_points));
  };
  const auto [precision_on, recall_on] = agreement(SegmentOptions{}.enclosed_cell_m);
  const auto [precision_off, recall_off] = agreement(0.0);
  EXPECT_GE(precision_on, 0.98);
  EXPECT_GE(recall_on, 0.95);
  EXPECT_GE(precision_off, 0.98);
  EXPECT_LT(recall_off, 0.8) << "the floor should be in the plane band here, or the test shows nothing";
}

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
