// A signed distance field of a triangle mesh on a regular grid, sized as the original's SDFGen
// files (ngdf-facts 7.6): with e the mesh's largest extent, dim = clamp(32 e / 0.2, 32, 100)
// cells along it, delta = e / dim, and min(int(20 e / 0.2), 30) cells of padding on every side.
// Values sit at cell centres: exact point-triangle distances in a band around the surface, the
// distance to the closest surface point of the nearest band cell farther out (a Felzenszwalb-
// Huttenlocher feature transform), negative inside by ray parity (majority of the three axes).
// Lookups are OMG's: cell-centred trilinear interpolation, 1.0 outside the grid.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "geometry/mesh.h"

namespace ngdf {

struct SdfOptions {
  int min_cells = 32;  // along the largest extent
  int max_cells = 100;
  double cells_per_metre_scale = 32.0 / 0.2;  // dim = scale * extent, then clamped
  int max_padding_cells = 30;
  double padding_per_metre = 20.0 / 0.2;  // padding = min(int(this * extent), max_padding_cells)
  int band_cells = 3;                     // exact distances within this many cells of a triangle's bounding box
  void Check() const;                     // throws InputError naming the bad field
};

struct SdfGrid {
  Eigen::Vector3d min_corner = Eigen::Vector3d::Zero();  // the grid's corner (not a cell centre)
  double delta = 0;                                      // cell edge, m
  Eigen::Vector3i cells = Eigen::Vector3i::Zero();
  std::vector<float> values;  // x fastest, then y, then z

  float at(int i, int j, int k) const { return values[size_t(i + cells.x() * (j + int64_t(cells.y()) * k))]; }
  Eigen::Vector3d CellCenter(int i, int j, int k) const {
    return min_corner + delta * Eigen::Vector3d(i + 0.5, j + 0.5, k + 0.5);
  }
  // Trilinear value at a point (1.0 outside the grid, as OMG reads it).
  double Value(const Eigen::Vector3d& point) const;
  // The value and the analytic gradient of the trilinear interpolant (zero outside the grid).
  double ValueAndGradient(const Eigen::Vector3d& point, Eigen::Vector3d* gradient) const;
  // The value and OMG's gradient: central differences of Value at +-1 cell along each axis.
  double ValueAndCentralGradient(const Eigen::Vector3d& point, Eigen::Vector3d* gradient) const;
};

SdfGrid BuildSdf(const TriangleMesh& mesh, const SdfOptions& options = {});

// The unsigned distance from a point to a triangle (Ericson's closest-point regions), and the
// closest point.
double PointTriangleDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                             const Eigen::Vector3d& c, Eigen::Vector3d* closest);

}  // namespace ngdf
