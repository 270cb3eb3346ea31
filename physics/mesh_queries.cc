#include "physics/mesh_queries.h"

#include <BulletCollision/CollisionShapes/btBvhTriangleMeshShape.h>
#include <BulletCollision/CollisionShapes/btTriangleMesh.h>
#include <BulletCollision/NarrowPhaseCollision/btRaycastCallback.h>

#include <limits>

#include "core/error.h"

namespace ngdf {

namespace {

struct NearestHit : btTriangleRaycastCallback {
  NearestHit(const btVector3& from, const btVector3& to) : btTriangleRaycastCallback(from, to) {}
  btScalar reportHit(const btVector3&, btScalar fraction, int, int triangle) override {
    if (fraction < best_fraction) {
      best_fraction = fraction;
      best_triangle = triangle;
    }
    return fraction;
  }
  btScalar best_fraction = 2;
  int best_triangle = -1;
};

// Moller-Trumbore on one triangle, in double; returns t or -1.
double RayTriangle(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& a,
                   const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d e1 = b - a, e2 = c - a, p = d.cross(e2);
  const double det = e1.dot(p);
  if (std::abs(det) < 1e-18) return -1;
  const Eigen::Vector3d s = o - a;
  const double u = s.dot(p) / det;
  const Eigen::Vector3d q = s.cross(e1);
  const double v = d.dot(q) / det;
  const double slack = 1e-9;
  if (u < -slack || v < -slack || u + v > 1 + slack) return -1;
  return e2.dot(q) / det;
}

}  // namespace

struct MeshQueries::Impl {
  btTriangleMesh triangles{true, false};
  std::unique_ptr<btBvhTriangleMeshShape> shape;
  Eigen::Vector3d low, high;
};

MeshQueries::MeshQueries(const TriangleMesh& mesh)
    : mesh_(mesh), normals_(FaceNormals(mesh)), impl_(std::make_unique<Impl>()) {
  NGDF_CHECK(mesh.num_faces() > 0, "mesh queries need a non-empty mesh");
  for (int64_t f = 0; f < mesh.num_faces(); ++f) {
    btVector3 v[3];
    for (int k = 0; k < 3; ++k) {
      const auto p = mesh.vertices.row(mesh.faces(f, k));
      v[k] = btVector3(btScalar(p.x()), btScalar(p.y()), btScalar(p.z()));
    }
    impl_->triangles.addTriangle(v[0], v[1], v[2], false);
  }
  impl_->shape = std::make_unique<btBvhTriangleMeshShape>(&impl_->triangles, true, true);
  impl_->low = mesh.vertices.colwise().minCoeff().transpose();
  impl_->high = mesh.vertices.colwise().maxCoeff().transpose();
}

MeshQueries::~MeshQueries() = default;

RayHit MeshQueries::Cast(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double max_distance) const {
  const Eigen::Vector3d end = origin + max_distance * direction;
  const btVector3 from(btScalar(origin.x()), btScalar(origin.y()), btScalar(origin.z()));
  const btVector3 to(btScalar(end.x()), btScalar(end.y()), btScalar(end.z()));
  NearestHit callback(from, to);
  impl_->shape->performRaycast(&callback, from, to);
  RayHit hit;
  if (callback.best_triangle < 0) return hit;
  // Refine in double on the triangle Bullet found (float BVH, double answer).
  const int64_t f = callback.best_triangle;
  const double t = RayTriangle(origin, direction, mesh_.vertices.row(mesh_.faces(f, 0)),
                               mesh_.vertices.row(mesh_.faces(f, 1)), mesh_.vertices.row(mesh_.faces(f, 2)));
  hit.hit = true;
  hit.distance = t >= 0 ? t : double(callback.best_fraction) * max_distance;
  hit.point = origin + hit.distance * direction;
  hit.normal = normals_.row(f).transpose();
  hit.face = f;
  return hit;
}

bool TriangleOverlapsBox(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                         const Eigen::Vector3d& h) {
  const Eigen::Vector3d v[3] = {a, b, c};
  const Eigen::Vector3d e[3] = {b - a, c - b, a - c};
  // 9 axes: box axes x triangle edges.
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      const Eigen::Vector3d axis = Eigen::Vector3d::Unit(i).cross(e[j]);
      if (axis.squaredNorm() < 1e-30) continue;
      double lo = std::numeric_limits<double>::infinity(), hi = -lo;
      for (const auto& p : v) {
        const double s = axis.dot(p);
        lo = std::min(lo, s);
        hi = std::max(hi, s);
      }
      const double r = h.x() * std::abs(axis.x()) + h.y() * std::abs(axis.y()) + h.z() * std::abs(axis.z());
      if (lo > r || hi < -r) return false;
    }
  }
  // 3 box face normals.
  for (int i = 0; i < 3; ++i) {
    const double lo = std::min({a[i], b[i], c[i]}), hi = std::max({a[i], b[i], c[i]});
    if (lo > h[i] || hi < -h[i]) return false;
  }
  // The triangle's plane.
  const Eigen::Vector3d n = e[0].cross(-e[2]);
  const double d = n.dot(a);
  const double r = h.x() * std::abs(n.x()) + h.y() * std::abs(n.y()) + h.z() * std::abs(n.z());
  return std::abs(d) <= r;
}

bool MeshQueries::BoxTouchesSurface(const Eigen::Isometry3d& mesh_from_box, const Eigen::Vector3d& half_extents) const {
  const Eigen::Isometry3d box_from_mesh = mesh_from_box.inverse();
  // Cheap reject on the mesh's bounding box, then every triangle in the box's frame.
  const Eigen::Vector3d extent = mesh_from_box.linear().cwiseAbs() * half_extents;
  const Eigen::Vector3d center = mesh_from_box.translation();
  if (((center - extent).array() > impl_->high.array()).any() || ((center + extent).array() < impl_->low.array()).any())
    return false;
  for (int64_t f = 0; f < mesh_.num_faces(); ++f) {
    const Eigen::Vector3d a = box_from_mesh * mesh_.vertices.row(mesh_.faces(f, 0)).transpose();
    const Eigen::Vector3d b = box_from_mesh * mesh_.vertices.row(mesh_.faces(f, 1)).transpose();
    const Eigen::Vector3d c = box_from_mesh * mesh_.vertices.row(mesh_.faces(f, 2)).transpose();
    const Eigen::Vector3d lo = a.cwiseMin(b).cwiseMin(c), hi = a.cwiseMax(b).cwiseMax(c);
    if ((lo.array() > half_extents.array()).any() || (hi.array() < -half_extents.array()).any()) continue;
    if (TriangleOverlapsBox(a, b, c, half_extents)) return true;
  }
  // No triangle crosses the box: it is either outside or wholly inside the object.
  return Inside(center);
}

bool MeshQueries::Inside(const Eigen::Vector3d& point) const {
  // Leaving through a face whose normal points along the ray means the point was inside.
  const RayHit hit = Cast(point, Eigen::Vector3d(0.5773502691896258, 0.5773502691896258, 0.5773502691896258),
                          (impl_->high - impl_->low).norm() * 2 + 1.0);
  return hit.hit && hit.normal.dot(Eigen::Vector3d::Ones()) > 0;
}

bool MeshQueries::OpenHandTouches(const Eigen::Isometry3d& mesh_from_hand, const FrankaHand& hand) const {
  for (const Box& box : hand.CollisionBoxes(hand.max_opening))
    if (BoxTouchesSurface(mesh_from_hand * Eigen::Translation3d(box.center), box.half_extents)) return true;
  return false;
}

}  // namespace ngdf
