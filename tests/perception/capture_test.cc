#include "perception/capture.h"

#include <gtest/gtest.h>

#include <fstream>

#include "core/error.h"
#include "geometry/geometry.h"
#include "tests/test_util.h"

namespace ngdf {
namespace {

namespace fs = std::filesystem;

std::string Sixteen(const Eigen::Isometry3d& pose) {
  double m[16];
  IsometryToRowMajor(pose, m);
  std::string out = "[";
  for (int i = 0; i < 16; ++i) out += (i ? ", " : "") + std::to_string(m[i]);
  return out + "]";
}

PerceiveOptions SmallOptions() {
  PerceiveOptions options;
  options.segment.sample_points = 500;
  options.surface.max_points = 3000;
  return options;
}

// Two depth images of the table scene from opposite sides, merged in the first camera's frame:
// the box is seen all round, so its surface lies nearer its true faces than one view's.
TEST(CaptureTest, TwoViewsMergeInTheFirstCamerasFrame) {
  testing::ScratchDir dir("views");
  const testing::TableScene a = testing::RenderTableScene(true, 0.6, 20), b = testing::RenderTableScene(true, 0.6, 200);
  testing::WriteTableCapture(dir.path(), "a", a);
  testing::WriteTableCapture(dir.path(), "b", b);
  const Eigen::Isometry3d first_from_b = a.world_from_camera.inverse() * b.world_from_camera;
  std::ofstream(dir / "views.json") << R"({"views": [{"depth": "a_depth.npy", "camera": "a_camera.json"},
    {"depth": "b_depth.npy", "camera": "b_camera.json", "first_from_camera": )"
                                    << Sixteen(first_from_b) << "}]}";
  const Capture merged = LoadCapture(dir / "views.json");
  EXPECT_EQ(merged.views, 2);
  EXPECT_EQ(size_t(merged.camera_points.rows()), a.camera_points.size() + b.camera_points.size());
  EXPECT_EQ(merged.viewpoints.rows(), merged.camera_points.rows());
  // A point of the second view lands on the same world point as in its own frame.
  const Eigen::Vector3d world_b = b.world_from_camera * b.camera_points[0].cast<double>();
  const Eigen::Vector3d merged_b =
      merged.camera_points.row(Eigen::Index(a.camera_points.size())).transpose().cast<double>();
  EXPECT_LT((a.world_from_camera * merged_b - world_b).norm(), 1e-5);
  const Perception both = Perceive(merged, SmallOptions());
  const Perception one = Perceive(LoadCapture(dir / "a_depth.npy"), SmallOptions());
  // The box's true faces (first camera frame) against each surface.
  TriangleMesh box = testing::BoxMesh(Eigen::Vector3d(0.03, 0.03, 0.05));
  for (Eigen::Index i = 0; i < box.vertices.rows(); ++i)
    box.vertices.row(i) =
        (a.world_from_camera.inverse() * (Eigen::Vector3d(box.vertices.row(i)) + Eigen::Vector3d(0, 0, 0.05)))
            .transpose();
  const PointsF truth = SampleSurface(box, 20000, 1);
  const double merged_p95 = NearestDistanceStats(truth, SampleSurface(both.surface, 20000, 2)).p95;
  const double single_p95 = NearestDistanceStats(truth, SampleSurface(one.surface, 20000, 2)).p95;
  EXPECT_LT(merged_p95, single_p95) << merged_p95 << " " << single_p95;
  EXPECT_LT(merged_p95, 0.5 * single_p95) << merged_p95 << " " << single_p95;
  EXPECT_GT(both.segmentation.object.rows(), one.segmentation.object.rows());
}

TEST(CaptureTest, BadViewFilesGiveOneClearErrorEach) {
  testing::ScratchDir dir("views_bad");
  std::ofstream(dir / "empty.json") << R"({"views": []})";
  try {
    LoadCapture(dir / "empty.json");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("expected {\"views\": ["), std::string::npos) << e.what();
  }
  std::ofstream(dir / "pose.json") << R"({"views": [{"cloud": "x.pcd", "first_from_camera": [1, 2]}]})";
  testing::WriteTableCapture(dir.path(), "x", testing::RenderTableScene());
  std::ofstream(dir / "both.json") << R"({"views": [{"depth": "x_depth.npy", "cloud": "x.pcd"}]})";
  try {
    LoadCapture(dir / "both.json");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("views[0] needs one of 'depth' or 'cloud'"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ngdf
