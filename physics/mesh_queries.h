// Geometric queries on a triangle mesh: first hit of a ray (Bullet's triangle BVH, refined in
// double), and whether a box overlaps the surface (an exact separating-axis test).
#pragma once

#include <Eigen/Geometry>
#include <memory>

#include "geometry/gripper.h"
#include "geometry/mesh.h"

namespace ngdf {

struct RayHit {
  bool hit = false;
  double distance = 0.0;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  // the face's normal (outward on oriented meshes)
  int64_t face = -1;
};

class MeshQueries {
 public:
  explicit MeshQueries(const TriangleMesh& mesh);
  ~MeshQueries();
  MeshQueries(const MeshQueries&) = delete;
  MeshQueries& operator=(const MeshQueries&) = delete;

  // First surface hit along origin + t direction (unit), 0 < t <= max_distance. Thread-safe.
  RayHit Cast(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double max_distance) const;
  // True when the box (in the mesh frame: pose of its centre, half extents) overlaps a triangle.
  bool BoxTouchesSurface(const Eigen::Isometry3d& mesh_from_box, const Eigen::Vector3d& half_extents) const;
  // True when the point is inside the (watertight, outward-oriented) mesh.
  bool Inside(const Eigen::Vector3d& point) const;
  // The open hand at a grasp pose touches the mesh (palm or either finger).
  bool OpenHandTouches(const Eigen::Isometry3d& mesh_from_hand, const FrankaHand& hand) const;

  const TriangleMesh& mesh() const { return mesh_; }
  const Vertices& normals() const { return normals_; }

 private:
  struct Impl;
  TriangleMesh mesh_;
  Vertices normals_;
  std::unique_ptr<Impl> impl_;
};

// Akenine-Moller's triangle / axis-aligned box overlap test (box centred at the origin).
bool TriangleOverlapsBox(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                         const Eigen::Vector3d& half_extents);

}  // namespace ngdf
