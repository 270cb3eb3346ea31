#include "geometry/procedural_shapes.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "geometry/mesh.h"

namespace ngdf {
namespace {

TEST(ProceduralShapes, RevolvedCylinderHasTheRightVolume) {
  const TriangleMesh cylinder = RevolveProfile({{0, 0}, {1, 0}, {1, 2}, {0, 2}}, 256);
  const MeshProperties p = ComputeProperties(cylinder);
  EXPECT_TRUE(p.topology.watertight()) << p.topology.Describe();
  EXPECT_NEAR(std::abs(p.volume), 2 * M_PI, 2 * M_PI * 1e-3);
}

TEST(ProceduralShapes, EveryKindIsWatertightAndRealisticallySized) {
  for (const auto& kind : ProceduralKinds()) {
    for (uint64_t seed : {0, 1, 2}) {
      SCOPED_TRACE(kind + " seed " + std::to_string(seed));
      TriangleMesh mesh = MakeProceduralObject(kind, seed, 32);
      OrientOutward(mesh);
      const MeshProperties p = ComputeProperties(mesh);
      EXPECT_TRUE(p.topology.watertight()) << p.topology.Describe();
      EXPECT_GT(p.volume, 0.0);
      const Eigen::Vector3d extent = p.bbox_max - p.bbox_min;
      EXPECT_NEAR(p.bbox_min.z(), 0.0, 1e-12);  // stands on z = 0
      if (kind == "mug") {
        EXPECT_GT(extent.z(), 0.07);
        EXPECT_LT(extent.z(), 0.12);
        EXPECT_GT(extent.x(), extent.y());  // the handle sticks out along +x
      } else if (kind == "bottle") {
        EXPECT_GT(extent.z(), 0.18);
        EXPECT_LT(extent.z(), 0.26);
        EXPECT_LT(extent.x(), 0.08);  // fits the 0.08 m hand opening
      } else {
        EXPECT_GT(extent.x(), 0.13);
        EXPECT_LT(extent.z(), 0.07);
      }
    }
  }
}

TEST(ProceduralShapes, SeedDecidesTheShape) {
  const TriangleMesh a = MakeProceduralObject("bowl", 5, 24), b = MakeProceduralObject("bowl", 5, 24);
  const TriangleMesh c = MakeProceduralObject("bowl", 6, 24);
  EXPECT_EQ(a.vertices, b.vertices);
  EXPECT_NE(a.vertices, c.vertices);
  EXPECT_THROW(MakeProceduralObject("teapot", 0, 24), InputError);
}

}  // namespace
}  // namespace ngdf
