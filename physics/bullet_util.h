// Bullet helpers shared by the physics module's .cc files (the floating-hand shake test, the
// execution check and the Featherstone arm). Includes Bullet: never include it outside physics/.
#pragma once

#include <btBulletDynamicsCommon.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <memory>
#include <vector>

#include "physics/voxel_shell.h"

namespace ngdf {

inline btVector3 ToBt(const Eigen::Vector3d& v) { return btVector3(btScalar(v.x()), btScalar(v.y()), btScalar(v.z())); }

inline btTransform ToBt(const Eigen::Isometry3d& pose) {
  const Eigen::Matrix3d& r = pose.linear();
  btMatrix3x3 basis(btScalar(r(0, 0)), btScalar(r(0, 1)), btScalar(r(0, 2)), btScalar(r(1, 0)), btScalar(r(1, 1)),
                    btScalar(r(1, 2)), btScalar(r(2, 0)), btScalar(r(2, 1)), btScalar(r(2, 2)));
  return btTransform(basis, ToBt(Eigen::Vector3d(pose.translation())));
}

inline Eigen::Isometry3d FromBt(const btTransform& t) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  const btMatrix3x3& b = t.getBasis();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) pose.linear()(i, j) = b[i][j];
  pose.translation() = Eigen::Vector3d(t.getOrigin().x(), t.getOrigin().y(), t.getOrigin().z());
  return pose;
}

// Collision margin of every shape the physics module builds.
constexpr btScalar kMargin = btScalar(0.0005);

// Records whether two objects touch and the deepest penetration (negative distance).
struct AnyContact : btCollisionWorld::ContactResultCallback {
  btScalar deepest = 0;
  bool touching = false;
  btScalar addSingleResult(btManifoldPoint& point, const btCollisionObjectWrapper*, int, int,
                           const btCollisionObjectWrapper*, int, int) override {
    touching = true;
    deepest = std::min(deepest, point.getDistance());
    return 0;
  }
};

// The object's collision model: its voxel shell as one compound of boxes, centred on the
// shell's centre of mass with principal axes, built once and shared by every world.
struct ObjectShape {
  std::vector<ShellBox> shell;
  std::unique_ptr<btCompoundShape> shape;
  std::vector<std::unique_ptr<btBoxShape>> children;
  btTransform object_from_com;
  btVector3 inertia;
  ObjectShape(std::vector<ShellBox> shell_boxes, double mass_kg);
};

}  // namespace ngdf
