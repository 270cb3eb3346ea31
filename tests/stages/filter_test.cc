#include "stages/filter/filter.h"

#include <gtest/gtest.h>

#include "tests/test_util.h"

#include "core/random.h"
#include "core/thread_pool.h"
#include "geometry/geometry.h"
#include "geometry/procedural_shapes.h"
#include "io/object_file.h"
#include "physics/mesh_queries.h"
#include "physics/shake.h"
#include "stages/sample_grasps/sample_grasps.h"

namespace ngdf {
namespace {

// A prism whose two side faces meet at `angle` (a wedge), extruded along y, apex on +z.
TriangleMesh Wedge(double angle_rad) {
  const double h = 0.06, half = h * std::tan(angle_rad / 2);
  TriangleMesh mesh;
  mesh.vertices.resize(6, 3);
  // Triangle cross-section in x-z: apex (0, h/2), base corners (+-half, -h/2); y from -0.03 to 0.03.
  const double xs[3] = {0, half, -half}, zs[3] = {h / 2, -h / 2, -h / 2};
  for (int side = 0; side < 2; ++side)
    for (int k = 0; k < 3; ++k) mesh.vertices.row(3 * side + k) = Eigen::RowVector3d(xs[k], side ? 0.03 : -0.03, zs[k]);
  mesh.faces.resize(8, 3);
  mesh.faces << 0, 1, 2, 3, 5, 4, 0, 3, 4, 0, 4, 1, 0, 2, 5, 0, 5, 3, 1, 4, 5, 1, 5, 2;
  OrientOutward(mesh);
  return mesh;
}

// The pads (z = 0.085 in the hand) at the object's origin.
Eigen::Isometry3d CentredGrasp(const Eigen::Matrix3d& rotation) {
  return MakeIsometry(rotation, -0.085 * rotation.col(2));
}

TEST(Filter, SquareGraspOnABoxPasses) {
  const MeshQueries box(testing::BoxMesh(0.05));
  const ContactCheck check = CheckContacts(box, CentredGrasp(Eigen::Matrix3d::Identity()), FilterOptions{});
  ASSERT_TRUE(check.contact);
  EXPECT_NEAR(check.cosine, -1.0, 1e-12);
  EXPECT_NEAR(check.points[0].x(), 0.025, 1e-9);
  EXPECT_NEAR(check.points[1].x(), -0.025, 1e-9);
}

TEST(Filter, GraspAcrossAThirtyDegreeWedgeIsRejected) {
  // Closing along x across the two slanted faces: normals 15 degrees off opposing each.
  const MeshQueries wedge(Wedge(30 * M_PI / 180));
  const ContactCheck check = CheckContacts(wedge, CentredGrasp(Eigen::Matrix3d::Identity()), FilterOptions{});
  ASSERT_TRUE(check.contact);
  EXPECT_NEAR(check.cosine, -std::cos(30 * M_PI / 180), 1e-9);
  EXPECT_GT(check.cosine, FilterOptions{}.max_cosine);
}

TEST(Filter, AnyGraspThroughASphereCentrePasses) {
  const MeshQueries sphere(testing::SphereMesh(0.03, 32, 64));
  Random random(4);
  for (int i = 0; i < 50; ++i) {
    const ContactCheck check = CheckContacts(sphere, CentredGrasp(UniformRotation(random)), FilterOptions{});
    ASSERT_TRUE(check.contact);
    EXPECT_LE(check.cosine, -0.98);
  }
}

TEST(Filter, PadsThatMissTheMeshHaveNoContact) {
  const MeshQueries box(testing::BoxMesh(0.05));
  const ContactCheck check = CheckContacts(
      box, Translation(Eigen::Vector3d(0, 0.2, 0)) * CentredGrasp(Eigen::Matrix3d::Identity()), FilterOptions{});
  EXPECT_FALSE(check.contact);
}

TEST(FilterRobustness, OffsetCopiesAreSeededPerGraspAndSizedBySigma) {
  FilterOptions options;
  const Eigen::Isometry3d grasp = MakeIsometry(RotationX(0.3), Eigen::Vector3d(0.01, -0.02, 0.1));
  options.robust_position_sigma_m = 0;
  options.robust_rotation_sigma_rad = 0;
  EXPECT_TRUE(OffsetGrasp(grasp, options, 3, 17, 0).isApprox(grasp, 0.0));
  options = FilterOptions{};
  EXPECT_TRUE(OffsetGrasp(grasp, options, 3, 17, 2).isApprox(OffsetGrasp(grasp, options, 3, 17, 2), 0.0));
  EXPECT_FALSE(OffsetGrasp(grasp, options, 3, 17, 2).isApprox(OffsetGrasp(grasp, options, 3, 17, 3), 1e-9));
  EXPECT_FALSE(OffsetGrasp(grasp, options, 3, 17, 2).isApprox(OffsetGrasp(grasp, options, 3, 18, 2), 1e-9));
  double position_squares = 0, angle_squares = 0;
  const int trials = 3000;
  for (int t = 0; t < trials; ++t) {
    const Eigen::Isometry3d moved = OffsetGrasp(grasp, options, 3, 17, t);
    position_squares += (moved.translation() - grasp.translation()).squaredNorm();
    angle_squares += std::pow(Eigen::AngleAxisd(grasp.linear().transpose() * moved.linear()).angle(), 2);
  }
  // Three independent Gaussian components each.
  EXPECT_NEAR(std::sqrt(position_squares / (3 * trials)), options.robust_position_sigma_m,
              0.05 * options.robust_position_sigma_m);
  EXPECT_NEAR(std::sqrt(angle_squares / (3 * trials)), options.robust_rotation_sigma_rad,
              0.05 * options.robust_rotation_sigma_rad);
}

TEST(FilterRobustness, ASquareBoxGraspHoldsUnderSmallOffsetsAndNotUnderLargeOnes) {
  // The hand base 0.097 m below a 6 cm box's centre (as in relabel_test): square, and 3 cm
  // past its edge, where the pads close on nothing.
  const TriangleMesh box = testing::BoxMesh(0.06);
  const std::vector<Eigen::Isometry3d> grasps = {Translation(Eigen::Vector3d(0, 0, -0.097)),
                                                 Translation(Eigen::Vector3d(0, 0.065, -0.097))};
  const std::vector<int32_t> index = {4, 9};
  FilterOptions options;
  options.robust_offsets = 4;
  const ShakeTestOptions shake;
  ThreadPool one(1), two(2);
  const std::vector<int32_t> small = CountOffsetsHeld(box, grasps, index, options, shake, 0, two);
  EXPECT_EQ(small, (std::vector<int32_t>{4, 0}));
  options.robust_offsets = 8;
  options.robust_position_sigma_m = 0.03;
  const std::vector<int32_t> large = CountOffsetsHeld(box, grasps, index, options, shake, 0, two);
  EXPECT_LT(large[0], 8) << "offsets of 3 cm slide the pads off the box or the palm into it";
  EXPECT_EQ(CountOffsetsHeld(box, grasps, index, options, shake, 0, one), large) << "threads change nothing";
  EXPECT_NE(FilterOptions{.robust_min_held = 1.5}.Check().find("robust_min_held"), std::string::npos);
}

TEST(SampleGrasps, CandidatesNeverTouchTheOpenHand) {
  ObjectRecord object;
  object.object_id = "bottle";
  object.mesh = MakeProceduralObject("bottle", 2, 32);
  OrientOutward(object.mesh);
  TransformMesh(object.mesh, Translation(-ComputeProperties(object.mesh).surface_centroid));
  SampleGraspsOptions options;
  options.candidates = 100;
  SamplingSummary summary;
  const GraspsRecord grasps = SampleAntipodalGrasps(object, options, 3, &summary);
  ASSERT_EQ(grasps.object_from_grasp.size(), 100u);
  EXPECT_GT(summary.hand_collides, 0);  // the exact test did reject some
  // Independent check: dense surface points never fall inside a hand box.
  Random random(5);
  std::vector<Eigen::Vector3d> surface;
  for (int64_t f = 0; f < object.mesh.num_faces(); ++f)
    for (int s = 0; s < 6; ++s) {
      double u = random.Uniform(), v = random.Uniform();
      if (u + v > 1) u = 1 - u, v = 1 - v;
      const Eigen::Vector3d a = object.mesh.vertices.row(object.mesh.faces(f, 0)),
                            b = object.mesh.vertices.row(object.mesh.faces(f, 1)),
                            c = object.mesh.vertices.row(object.mesh.faces(f, 2));
      surface.push_back(a + u * (b - a) + v * (c - a));
    }
  const FrankaHand& hand = DefaultFrankaHand();
  int inside = 0;
  for (const auto& grasp : grasps.object_from_grasp) {
    const Eigen::Isometry3d hand_from_object = grasp.inverse();
    for (const auto& p : surface)
      for (const ngdf::Box& box : hand.CollisionBoxes(hand.max_opening))
        inside += ((hand_from_object * p - box.center).cwiseAbs() - box.half_extents).maxCoeff() < 0;
  }
  EXPECT_EQ(inside, 0);
  // The contacts are antipodal: the closing axis joins them, and they sit between the pads.
  for (size_t g = 0; g < grasps.object_from_grasp.size(); ++g) {
    const Eigen::Vector3d joined = (grasps.contacts[2 * g + 1] - grasps.contacts[2 * g]).normalized();
    EXPECT_NEAR(std::abs(joined.dot(grasps.object_from_grasp[g].linear().col(0))), 1.0, 1e-9);
    EXPECT_LT((grasps.contacts[2 * g + 1] - grasps.contacts[2 * g]).norm(), hand.max_opening);
  }
  // Same seed, same candidates.
  const GraspsRecord again = SampleAntipodalGrasps(object, options, 3);
  EXPECT_TRUE(again.object_from_grasp[57].isApprox(grasps.object_from_grasp[57], 0.0));
}

TEST(MeshQueries, TriangleBoxOverlapAgreesWithSampling) {
  Random random(6);
  int disagreements = 0;
  for (int trial = 0; trial < 300; ++trial) {
    Eigen::Vector3d v[3];
    for (auto& p : v) p = Eigen::Vector3d(random.Uniform(-2, 2), random.Uniform(-2, 2), random.Uniform(-2, 2));
    const Eigen::Vector3d h(0.5, 0.7, 0.9);
    bool sampled = false;
    for (int s = 0; s < 20000 && !sampled; ++s) {
      double u = random.Uniform(), w = random.Uniform();
      if (u + w > 1) u = 1 - u, w = 1 - w;
      const Eigen::Vector3d p = v[0] + u * (v[1] - v[0]) + w * (v[2] - v[0]);
      sampled = (p.cwiseAbs() - h).maxCoeff() <= 0;
    }
    // Sampling can miss a sliver of overlap but never invent one.
    const bool exact = TriangleOverlapsBox(v[0], v[1], v[2], h);
    if (sampled && !exact) ++disagreements;
  }
  EXPECT_EQ(disagreements, 0);
}

}  // namespace
}  // namespace ngdf
