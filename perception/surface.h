// A surface from a captured object cloud (camera frame, metres): normals or MovingLeastSquares
// smoothing, Poisson reconstruction (PCL), then the vertices Poisson invented far from every
// point (its low-density part, which for a single view is the unseen back) kept, trimmed, or
// refilled as a membrane spanning the seen part: a Laplace solve by CHOLMOD (SuiteSparse,
// through Eigen's CholmodSupport) that keeps the mesh closed, so an SDF can be signed. Optional
// fairing of the whole mesh, (I + lambda L) x = x0, is a CHOLMOD solve too. Also the tools to
// judge a surface: ICP registration of a true mesh to the cloud, and distances between meshes.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "core/enum_names.h"
#include "geometry/farthest_point_sampling.h"
#include "geometry/mesh.h"

namespace ngdf {

enum class UnsupportedFill { kKeep, kTrim, kMembrane };
template <>
struct EnumTable<UnsupportedFill> {
  static constexpr std::pair<UnsupportedFill, const char*> kNames[] = {
      {UnsupportedFill::kKeep, "keep"}, {UnsupportedFill::kTrim, "trim"}, {UnsupportedFill::kMembrane, "membrane"}};
};

struct SurfaceOptions {
  int64_t max_points = 6000;      // the cloud is farthest-point sampled to this many first (0 = all)
  int64_t normal_neighbors = 20;  // normals from this many neighbours (when MLS is off)
  double mls_radius_m = 0.0;      // MovingLeastSquares radius (0 = off)
  int64_t poisson_depth = 6;      // Poisson octree depth
  int64_t samples_per_node = 2;   // Poisson's samples per octree node
  double support_m = 0.01;        // a vertex farther than this from every cloud point is unsupported
  UnsupportedFill unsupported = UnsupportedFill::kMembrane;
  double fairing = 0.5;  // lambda of (I + lambda L) x = x0 over every vertex (0 = off)

  template <class V>
  void Visit(V& v) {
    v("surface_max_points", max_points, "the cloud is farthest-point sampled to this many before Poisson (0 = all)");
    v("surface_normal_neighbors", normal_neighbors, "normals from this many neighbours (when MLS is off)");
    v("surface_mls_radius_m", mls_radius_m, "MovingLeastSquares smoothing radius before Poisson (m; 0 = off)");
    v("surface_poisson_depth", poisson_depth, "Poisson octree depth");
    v("surface_samples_per_node", samples_per_node, "Poisson samples per octree node");
    v("surface_support_m", support_m,
      "a Poisson vertex farther than this from every cloud point is unsupported (low density) (m)");
    v("surface_unsupported", unsupported,
      "what becomes of the unsupported vertices: keep (Poisson's surface), trim (their faces removed; the mesh opens) "
      "or membrane (a CHOLMOD Laplace solve spans them from the supported rim; the mesh stays closed)");
    v("surface_fairing", fairing, "lambda of the fairing solve (I + lambda L) x = x0 over every vertex (0 = off)");
  }
  std::string Check(const std::string& prefix = "") const;
};

struct SurfaceSummary {
  int64_t input_points = 0, poisson_points = 0, vertices = 0, faces = 0, unsupported_vertices = 0, trimmed_faces = 0;
  double seconds_poisson = 0, seconds_fill = 0;
  std::string Report() const;
};

// The surface of `points` (camera frame: the camera at the origin orients the normals, or point
// i's own camera at viewpoints->row(i) for a merged capture of several views).
TriangleMesh ReconstructSurface(const PointsF& points, const SurfaceOptions& options, SurfaceSummary* summary,
                                const PointsF* viewpoints = nullptr);

// `count` points on the mesh, uniform by area, seeded.
PointsF SampleSurface(const TriangleMesh& mesh, int64_t count, uint64_t seed);

// Distances from `queries` to their nearest point of `points`: mean and 95th percentile.
struct DistanceStats {
  double mean = 0, p95 = 0, max = 0;
  int64_t count = 0;
};
DistanceStats NearestDistanceStats(const PointsF& queries, const PointsF& points);

// A true mesh (z up in its own frame) placed on the cloud: upright on the plane (camera frame,
// n toward the camera), under the cloud's centroid, at `yaws` turns about the plane's normal,
// each refined by ICP of the cloud onto the mesh's surface samples; the best by ICP fitness.
struct MeshRegistration {
  Eigen::Isometry3d camera_from_mesh = Eigen::Isometry3d::Identity();
  double fitness = 0;  // ICP's mean squared distance of matched pairs (m^2)
  double rms_m = 0;    // of the cloud to the registered mesh samples
  bool converged = false;
};
MeshRegistration RegisterMesh(const TriangleMesh& mesh, const PointsF& cloud, const Eigen::Vector4d& plane,
                              int yaws = 12);

}  // namespace ngdf
