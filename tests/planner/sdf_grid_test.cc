// The object SDF against a brute force (every triangle, winding-number sign), its sizing rule,
// and its lookups: 1.0 outside the grid, the trilinear gradient against finite differences.
#include <gtest/gtest.h>

#include <cmath>

#include "core/random.h"
#include "geometry/procedural_shapes.h"
#include "geometry/sdf_grid.h"
#include "io/sdf_file.h"
#include "stages/occupancy/occupancy.h"
#include "tests/test_util.h"

namespace ngdf {
namespace {

double BruteForceDistance(const TriangleMesh& mesh, const Eigen::Vector3d& p) {
  double best = 1e9;
  for (int64_t f = 0; f < mesh.num_faces(); ++f)
    best = std::min(best,
                    PointTriangleDistance(p, mesh.vertices.row(mesh.faces(f, 0)), mesh.vertices.row(mesh.faces(f, 1)),
                                          mesh.vertices.row(mesh.faces(f, 2)), nullptr));
  return best;
}

TEST(SdfGrid, MatchesABruteForceOnAMug) {
  const TriangleMesh mesh = MakeProceduralObject("mug", 3, 24);
  const SdfGrid grid = BuildSdf(mesh);
  const double extent = (mesh.vertices.colwise().maxCoeff() - mesh.vertices.colwise().minCoeff()).maxCoeff();
  EXPECT_NEAR(grid.delta, extent / std::clamp(int(32 * extent / 0.2), 32, 100), 1e-12);
  int checked = 0, sign_errors = 0;
  double worst = 0;
  Random random(7);
  for (int n = 0; n < 3000; ++n) {
    const int i = int(random.UniformInt(uint64_t(grid.cells.x()))),
              j = int(random.UniformInt(uint64_t(grid.cells.y()))),
              k = int(random.UniformInt(uint64_t(grid.cells.z())));
    const Eigen::Vector3d c = grid.CellCenter(i, j, k);
    const double truth = BruteForceDistance(mesh, c);
    const bool inside = WindingNumber(mesh, c) >= 0.5;
    const double value = grid.at(i, j, k);
    worst = std::max(worst, std::abs(std::abs(value) - truth));
    if ((value < 0) != inside && truth > 0.5 * grid.delta) ++sign_errors;
    ++checked;
  }
  EXPECT_EQ(checked, 3000);
  EXPECT_EQ(sign_errors, 0);
  // Beyond the exact band the distance is to the nearest band cell's closest point.
  EXPECT_LT(worst, 0.25 * grid.delta);
}

TEST(SdfGrid, LooksUpOneOutsideAndHasTheTrilinearGradient) {
  const TriangleMesh mesh = MakeProceduralObject("bottle", 1, 24);
  const SdfGrid grid = BuildSdf(mesh);
  EXPECT_EQ(grid.Value(grid.min_corner - Eigen::Vector3d::Constant(0.01)), 1.0);
  Eigen::Vector3d g;
  EXPECT_EQ(grid.ValueAndGradient(Eigen::Vector3d(5, 5, 5), &g), 1.0);
  EXPECT_EQ(g.norm(), 0.0);
  // At a cell centre the value is the stored one.
  EXPECT_NEAR(grid.Value(grid.CellCenter(10, 12, 14)), grid.at(10, 12, 14), 1e-6);
  Random random(3);
  const Eigen::Vector3d lo = mesh.vertices.colwise().minCoeff(), hi = mesh.vertices.colwise().maxCoeff();
  for (int n = 0; n < 50; ++n) {
    Eigen::Vector3d p;
    for (int d = 0; d < 3; ++d) p[d] = lo[d] + (hi[d] - lo[d]) * random.Uniform();
    const double v = grid.ValueAndGradient(p, &g);
    EXPECT_NEAR(v, grid.Value(p), 1e-12);
    const double h = 1e-4 * grid.delta;
    for (int d = 0; d < 3; ++d) {
      Eigen::Vector3d e = Eigen::Vector3d::Zero();
      e[d] = h;
      EXPECT_NEAR(g[d], (grid.Value(p + e) - grid.Value(p - e)) / (2 * h), 1e-3);
    }
    Eigen::Vector3d central;
    grid.ValueAndCentralGradient(p, &central);
    EXPECT_LT((central - g).norm(), 0.5 + 0.5 * g.norm());  // a smoothed version of the same slope
  }
}

}  // namespace
}  // namespace ngdf

namespace ngdf {
namespace {

TEST(SdfGrid, AFileHoldsTheGridExactly) {
  const SdfGrid grid = BuildSdf(testing::BoxMesh(0.05));
  testing::ScratchDir dir("sdf");
  WriteSdfFile(dir / "sdf.h5", grid);
  const SdfGrid back = ReadSdfFile(dir / "sdf.h5");
  EXPECT_EQ(back.cells, grid.cells);
  EXPECT_EQ(back.min_corner, grid.min_corner);
  EXPECT_EQ(back.delta, grid.delta);
  EXPECT_EQ(back.values, grid.values);
}

}  // namespace
}  // namespace ngdf
