#include "perception/surface.h"

#include <gtest/gtest.h>

#include "geometry/depth_render.h"
#include "geometry/sdf_grid.h"
#include "tests/test_util.h"

namespace ngdf {
namespace {

// A 4 cm ball 0.5 m in front of a camera, seen from one side (camera frame).
PointsF SeenBall(TriangleMesh* ball) {
  *ball = testing::SphereMesh(0.04, 48, 96);
  ball->vertices.col(2).array() += 0.5;
  CameraModel camera;
  camera.fx = camera.fy = 616;
  camera.near_m = 0.1;
  const DepthImage image = RenderDepth(*ball, camera);
  return BackProject(image, camera);  // world = camera here
}

TEST(SurfaceTest, TheMembraneKeepsPoissonsFacesAndTheSeenSide) {
  TriangleMesh ball;
  const PointsF seen = SeenBall(&ball);
  ASSERT_GT(seen.rows(), 5000);
  const PointsF truth = SampleSurface(ball, 20000, 1);
  SurfaceOptions options;
  SurfaceSummary summary;
  const TriangleMesh membrane = ReconstructSurface(seen, options, &summary);
  EXPECT_GT(summary.unsupported_vertices, 0);  // the unseen back
  // The membrane moves vertices only: Poisson's faces all stay (trimming removes some, below).
  SurfaceOptions keep = options;
  keep.unsupported = UnsupportedFill::kKeep;
  EXPECT_EQ(ReconstructSurface(seen, keep, nullptr).num_faces(), membrane.num_faces());
  // The seen side: every cloud point lies near the surface, and the surface near the ball where
  // it is supported.
  EXPECT_LT(NearestDistanceStats(seen, SampleSurface(membrane, 20000, 2)).p95, 0.002);
  options.unsupported = UnsupportedFill::kTrim;
  options.fairing = 0;
  const TriangleMesh trimmed = ReconstructSurface(seen, options, &summary);
  EXPECT_GT(summary.trimmed_faces, 0);
  EXPECT_EQ(trimmed.num_faces() + summary.trimmed_faces, membrane.num_faces());
  EXPECT_LT(NearestDistanceStats(SampleSurface(trimmed, 20000, 3), truth).p95, 0.006);
  // The closed surface gives a signed distance field: negative inside, positive outside.
  const SdfGrid sdf = BuildSdf(membrane);
  EXPECT_LT(sdf.Value(Eigen::Vector3d(0, 0, 0.47)), 0);
  EXPECT_GT(sdf.Value(Eigen::Vector3d(0, 0, 0.42)), 0);
  options.poisson_depth = 2;
  EXPECT_NE(options.Check("perceive.").find("perceive.surface_poisson_depth must be in 4..12"), std::string::npos);
}

TEST(SurfaceTest, AMeshRegisteredToItsOwnViewLandsWhereItWas) {
  // A box standing on a plane, seen from above at an angle: the mesh put back from a coarse start.
  TriangleMesh box = testing::BoxMesh(Eigen::Vector3d(0.03, 0.02, 0.05));
  box.vertices.col(2).array() += 0.05;  // standing on z = 0
  const Eigen::Isometry3d world_from_camera = LookAtCamera(Eigen::Vector3d(0, 0, 0.05), 0.5, 0.4, -0.6);
  TriangleMesh seen_box = box;
  for (Eigen::Index i = 0; i < box.vertices.rows(); ++i)
    seen_box.vertices.row(i) = (world_from_camera.inverse() * Eigen::Vector3d(box.vertices.row(i))).transpose();
  CameraModel camera;
  camera.fx = camera.fy = 616;
  camera.near_m = 0.1;
  const PointsF cloud = BackProject(RenderDepth(seen_box, camera), camera);
  const Eigen::Vector3d up = world_from_camera.linear().transpose() * Eigen::Vector3d::UnitZ();
  Eigen::Vector4d plane;
  plane << up, -up.dot(world_from_camera.inverse() * Eigen::Vector3d::Zero());
  const MeshRegistration r = RegisterMesh(box, cloud, plane);
  EXPECT_LT(r.rms_m, 0.001);
  // The box's symmetries aside, its corners land on the true ones.
  const Eigen::Isometry3d camera_from_box = world_from_camera.inverse();
  for (Eigen::Index i = 0; i < box.vertices.rows(); ++i) {
    const Eigen::Vector3d placed = r.camera_from_mesh * Eigen::Vector3d(box.vertices.row(i));
    double nearest = 1;
    for (Eigen::Index j = 0; j < box.vertices.rows(); ++j)
      nearest = std::min(nearest, (placed - camera_from_box * Eigen::Vector3d(box.vertices.row(j))).norm());
    EXPECT_LT(nearest, 0.003) << i;
  }
}

}  // namespace
}  // namespace ngdf
