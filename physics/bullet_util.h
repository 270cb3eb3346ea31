// Bullet helpers shared by the physics module's .cc files (the floating-hand shake test, the
// execution check and the Featherstone arm). Includes Bullet: never include it outside physics/.
#pragma once

#include <btBulletDynamicsCommon.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <memory>
#include <vector>

#include "physics/shake.h"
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

// True when `part` already penetrates `object` deeper than depth_m.
inline bool Penetrates(btCollisionWorld& world, btCollisionObject* part, btCollisionObject* object, double depth_m) {
  AnyContact contact;
  world.contactPairTest(part, object, contact);
  return contact.touching && contact.deepest < -btScalar(depth_m);
}

// The shake test's hold check, for either hand: the pads at least min_opening_m apart, the
// object touching the box between the pads (`region` at world_from_region) and, with
// grasp_from_object_after_close given, the object's slip and largest turn relative to the hand
// since closing within the limits (recorded in `result`).
inline bool HoldCheck(btCollisionWorld& world, btCollisionShape* region, const btTransform& world_from_region,
                      btCollisionObject* object, const ShakeTestOptions& o, double opening_m,
                      const Eigen::Isometry3d* grasp_from_object_after_close,
                      const Eigen::Isometry3d& grasp_from_object_now, ShakeResult& result) {
  result.opening_m = opening_m;
  if (opening_m < o.min_opening_m) return false;
  btCollisionObject probe;
  probe.setCollisionShape(region);
  probe.setWorldTransform(world_from_region);
  AnyContact between;
  world.contactPairTest(&probe, object, between);
  if (!between.touching) return false;
  if (grasp_from_object_after_close == nullptr) return true;
  const Eigen::Isometry3d& before = *grasp_from_object_after_close;
  result.slip_m = (grasp_from_object_now.translation() - before.translation()).norm();
  const double turn = Eigen::AngleAxisd(before.linear().transpose() * grasp_from_object_now.linear()).angle();
  result.angular_slip_rad = std::max(result.angular_slip_rad, turn);
  return result.slip_m <= o.max_slip_m && result.angular_slip_rad <= o.max_angular_slip_rad;
}

// The object's collision model: its voxel shell as one compound of boxes, centred on the
// shell's centre of mass with principal axes, built once and shared by every world.
struct ObjectShape {
  std::vector<ShellBox> shell;
  std::unique_ptr<btCompoundShape> shape;
  std::vector<std::unique_ptr<btBoxShape>> children;
  btTransform object_from_com;
  btVector3 inertia;
  ObjectShape(std::vector<ShellBox> shell_boxes, double mass_kg);
  // A free body of this shape with the options' mass, friction and restitution, no damping.
  std::unique_ptr<btRigidBody> MakeBody(btMotionState* motion, const ShakeTestOptions& o) const {
    btRigidBody::btRigidBodyConstructionInfo info(btScalar(o.object_mass_kg), motion, shape.get(), inertia);
    info.m_friction = btScalar(o.object_friction);
    info.m_restitution = btScalar(o.restitution);
    info.m_linearDamping = 0;
    info.m_angularDamping = 0;
    auto body = std::make_unique<btRigidBody>(info);
    body->setActivationState(DISABLE_DEACTIVATION);
    // Bullet combines spinning and rolling friction as a.spin * b.friction + b.spin * a.friction.
    body->setSpinningFriction(btScalar(o.object_spinning_friction));
    body->setRollingFriction(btScalar(o.object_rolling_friction));
    return body;
  }
};

}  // namespace ngdf
