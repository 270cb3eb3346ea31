#include "physics/arm_shake.h"

#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyGearConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointLimitConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointMotor.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>

#include <cmath>
#include <memory>

#include "core/error.h"
#include "physics/bullet_util.h"
#include "robot/inverse_kinematics.h"

namespace ngdf {
namespace {

constexpr int kObjectGroup = 1, kRobotGroup = 2;
// The reference URDF's finger <contact> and pybullet's default lateral friction of other links.
constexpr btScalar kFingerStiffness = 30000, kFingerDamping = 1000, kLinkFriction = btScalar(0.5);
// The reference's JOINT_GEAR between the fingers: gearRatio -1, erp 0.1, maxForce 50.
constexpr btScalar kGearErp = btScalar(0.1), kGearForce = 50;

// The robot as a fixed-base btMultiBody: multibody link i is the child of model.joints()[i].
struct ArmBody {
  const RobotModel& model;
  std::unique_ptr<btMultiBody> body;
  std::vector<int> index;      // per model link: its multibody index (-1 for the base)
  std::vector<int> q_link;     // per q index: the multibody link it moves
  std::vector<btVector3> com;  // per model link: centre of mass in the link frame
  std::vector<std::unique_ptr<btCollisionShape>> shapes;
  std::vector<std::unique_ptr<btMultiBodyLinkCollider>> colliders;  // per model link, null without shapes

  explicit ArmBody(const RobotModel& m) : model(m), index(size_t(m.num_links()), -1), q_link(size_t(m.dof()), -1) {
    const auto& joints = model.joints();
    NGDF_CHECK(!joints.empty(), "arm: the robot has no joints");
    for (int l = 0; l < model.num_links(); ++l) com.push_back(ToBt(model.inertial(l).center_of_mass));
    const LinkInertial& base = model.inertial(joints[0].parent_link);
    body = std::make_unique<btMultiBody>(int(joints.size()), btScalar(base.mass), ToBt(base.inertia.diagonal()), true,
                                         false);
    btTransform base_pose;
    base_pose.setIdentity();
    base_pose.setOrigin(com[size_t(joints[0].parent_link)]);
    body->setBaseWorldTransform(base_pose);
    for (size_t i = 0; i < joints.size(); ++i) SetupLink(int(i), joints[i]);
    body->finalizeMultiDof();
    body->setLinearDamping(0);
    body->setAngularDamping(0);
    body->setHasSelfCollision(false);
    for (int l = 0; l < model.num_links(); ++l) AddCollider(l);
  }

  void SetupLink(int i, const RobotJoint& j) {
    const LinkInertial& inertial = model.inertial(j.child_link);
    const std::string what = model.source() + ": link '" + model.link_name(j.child_link) + "'";
    if (!(inertial.mass > 0)) throw InputError(what + " needs an <inertial> mass > 0 for the arm shake test");
    if (!inertial.inertia.isDiagonal(1e-12))
      throw InputError(what + ": the arm shake test needs a diagonal <inertia> (principal axes = link axes)");
    index[size_t(j.child_link)] = i;
    if (j.q_index >= 0) q_link[size_t(j.q_index)] = i;
    const int parent = index[size_t(j.parent_link)];
    // Bullet wants the rotation taking parent-frame vectors into the child frame at q = 0, the
    // pivot from the parent's centre of mass (parent frame), and the pivot to the child's centre.
    const btQuaternion child_from_parent = ToBt(j.parent_from_joint).getRotation().inverse();
    const btVector3 pivot = ToBt(Eigen::Vector3d(j.parent_from_joint.translation())) - com[size_t(j.parent_link)];
    const btVector3 mass_center = com[size_t(j.child_link)];
    const btVector3 inertia = ToBt(Eigen::Vector3d(inertial.inertia.diagonal()));
    const btScalar mass = btScalar(inertial.mass);
    if (j.type == JointType::kRevolute)
      body->setupRevolute(i, mass, inertia, parent, child_from_parent, ToBt(j.axis), pivot, mass_center, true);
    else if (j.type == JointType::kPrismatic)
      body->setupPrismatic(i, mass, inertia, parent, child_from_parent, ToBt(j.axis), pivot, mass_center, true);
    else
      body->setupFixed(i, mass, inertia, parent, child_from_parent, pivot, mass_center);
  }

  void AddCollider(int link) {
    auto compound = std::make_unique<btCompoundShape>(true);
    // Shapes are placed in the link's centre-of-mass frame, which is Bullet's link frame.
    const Eigen::Vector3d com_offset = -model.inertial(link).center_of_mass;
    for (const CollisionSphere& s : model.spheres()) {
      if (s.link != link) continue;
      shapes.push_back(std::make_unique<btSphereShape>(btScalar(s.radius)));
      btTransform at;
      at.setIdentity();
      at.setOrigin(ToBt(Eigen::Vector3d(s.center + com_offset)));
      compound->addChildShape(at, shapes.back().get());
    }
    for (const CollisionBox& b : model.boxes()) {
      if (b.link != link) continue;
      shapes.push_back(std::make_unique<btBoxShape>(ToBt(b.half_extents)));
      shapes.back()->setMargin(kMargin);
      compound->addChildShape(ToBt(Eigen::Translation3d(com_offset) * b.link_from_box), shapes.back().get());
    }
    colliders.emplace_back();
    if (compound->getNumChildShapes() == 0) return;
    compound->setMargin(kMargin);
    auto collider = std::make_unique<btMultiBodyLinkCollider>(body.get(), index[size_t(link)]);
    collider->setCollisionShape(compound.get());
    collider->setFriction(kLinkFriction);
    shapes.push_back(std::move(compound));
    if (index[size_t(link)] < 0)
      body->setBaseCollider(collider.get());
    else
      body->getLink(index[size_t(link)]).m_collider = collider.get();
    colliders.back() = std::move(collider);
  }

  // Joint positions (zero velocities), link caches and collider poses updated.
  void SetQ(const Eigen::VectorXd& q) {
    for (int i = 0; i < model.dof(); ++i) {
      body->setJointPos(q_link[size_t(i)], btScalar(q[i]));
      body->setJointVel(q_link[size_t(i)], 0);
    }
    btAlignedObjectArray<btQuaternion> world_to_local;
    btAlignedObjectArray<btVector3> local_origin;
    body->forwardKinematics(world_to_local, local_origin);
    body->updateCollisionObjectWorldTransforms(world_to_local, local_origin);
  }

  Eigen::VectorXd Q() const {
    Eigen::VectorXd q(model.dof());
    for (int i = 0; i < model.dof(); ++i) q[i] = body->getJointPos(q_link[size_t(i)]);
    return q;
  }

  // Bullet places a link by its centre-of-mass frame; the link frame sits -com from it.
  Eigen::Isometry3d FromComFrame(const btTransform& world_from_com, int link) const {
    btTransform com_from_link;
    com_from_link.setIdentity();
    com_from_link.setOrigin(-com[size_t(link)]);
    return FromBt(world_from_com * com_from_link);
  }

  // The link frame in the world, from its collider.
  Eigen::Isometry3d LinkPose(int link) const {
    const btMultiBodyLinkCollider* collider = colliders[size_t(link)].get();
    NGDF_CHECK(collider != nullptr, "arm: link " << model.link_name(link) << " has no collider");
    return FromComFrame(collider->getWorldTransform(), link);
  }
};

}  // namespace

Eigen::VectorXd ShakeArmStart() {
  Eigen::VectorXd q(9);
  q << -0.331397102886776, -0.4084196878153061, 0.27958348738965677, -2.100158152658163, 0.10297468164759681,
      1.7272912586478788, 0.6990357829811057, 0.0399, 0.0399;
  return q;
}

std::vector<Eigen::Isometry3d> MultiBodyLinkPoses(const RobotModel& model, const Eigen::VectorXd& q) {
  ArmBody arm(model);
  arm.SetQ(q);
  std::vector<Eigen::Isometry3d> poses;
  for (int l = 0; l < model.num_links(); ++l) {
    const int i = arm.index[size_t(l)];
    poses.push_back(
        arm.FromComFrame(i < 0 ? arm.body->getBaseWorldTransform() : arm.body->getLink(i).m_cachedWorldTransform, l));
  }
  return poses;
}

namespace {

// One world: the arm under its motors and, for a grasp, the floating object.
struct ArmScene {
  const RobotModel& model;
  const ShakeTestOptions& o;
  btDefaultCollisionConfiguration configuration;
  btCollisionDispatcher dispatcher{&configuration};
  btDbvtBroadphase broadphase;
  btMultiBodyConstraintSolver solver;
  btMultiBodyDynamicsWorld world{&dispatcher, &broadphase, &solver, &configuration};
  ArmBody arm;
  std::vector<std::unique_ptr<btMultiBodyJointMotor>> motors;  // per q index
  std::vector<std::unique_ptr<btMultiBodyConstraint>> constraints;
  Eigen::VectorXd target;
  const int hand_link;
  std::vector<int> arm_q, finger_q;
  RobotData data;

  ArmScene(const RobotModel& m, const ShakeTestOptions& options)
      : model(m), o(options), arm(m), hand_link(m.Link("panda_hand")), data(m) {
    btContactSolverInfo& info = world.getSolverInfo();
    world.setGravity(btVector3(0, 0, 0));
    info.m_numIterations = o.solver_iterations;
    info.m_erp2 = btScalar(0.08);
    info.m_frictionERP = btScalar(0.2);
    info.m_linearSlop = btScalar(1e-5);
    info.m_minimumSolverBatchSize = 0;
    info.m_warmstartingFactor = btScalar(0.1);
    info.m_leastSquaresResidualThreshold = btScalar(1e-7);
    arm_q = model.chain(hand_link);
    for (const RobotJoint& j : model.joints())
      if (j.type == JointType::kPrismatic && j.parent_link == hand_link) finger_q.push_back(j.q_index);
    if (arm_q.empty() || finger_q.size() != 2)
      throw InputError(model.source() +
                       ": the arm shake test needs joints up to 'panda_hand' and two prismatic fingers on it");
    world.addMultiBody(arm.body.get(), kRobotGroup, kObjectGroup);
    for (auto& collider : arm.colliders)
      if (collider) world.addCollisionObject(collider.get(), kRobotGroup, kObjectGroup);
    AddMotorsAndLimits();
    target = ShakeArmStart();
    NGDF_CHECK(target.size() == model.dof(), "arm: the start joints do not fit the model");
    arm.SetQ(target);
    SetTargets();
  }
  ~ArmScene() {
    for (auto& c : constraints) world.removeMultiBodyConstraint(c.get());
    for (auto& c : motors) world.removeMultiBodyConstraint(c.get());
    for (auto& collider : arm.colliders)
      if (collider) world.removeCollisionObject(collider.get());
    world.removeMultiBody(arm.body.get());
  }
  ArmScene(const ArmScene&) = delete;
  ArmScene& operator=(const ArmScene&) = delete;

  void AddMotorsAndLimits() {
    const btScalar impulse = btScalar(o.arm_force_n * o.timestep_s);
    for (int i = 0; i < model.dof(); ++i) {
      const int link = arm.q_link[size_t(i)];
      motors.push_back(std::make_unique<btMultiBodyJointMotor>(arm.body.get(), link, btScalar(0), impulse));
      world.addMultiBodyConstraint(motors.back().get());
      const RobotJoint& j = model.joint_of_q(i);
      if (std::isfinite(j.lower) && std::isfinite(j.upper)) {
        constraints.push_back(std::make_unique<btMultiBodyJointLimitConstraint>(arm.body.get(), link, btScalar(j.lower),
                                                                                btScalar(j.upper)));
        world.addMultiBodyConstraint(constraints.back().get());
      }
    }
    const int a = arm.q_link[size_t(finger_q[0])], b = arm.q_link[size_t(finger_q[1])];
    auto gear = std::make_unique<btMultiBodyGearConstraint>(arm.body.get(), a, arm.body.get(), b, btVector3(0, 0, 0),
                                                            btVector3(0, 0, 0), btMatrix3x3::getIdentity(),
                                                            btMatrix3x3::getIdentity());
    gear->setGearRatio(-1);
    gear->setErp(kGearErp);
    gear->setMaxAppliedImpulse(btScalar(kGearForce * o.timestep_s));
    world.addMultiBodyConstraint(gear.get());
    constraints.push_back(std::move(gear));
  }

  void SetTargets() {
    for (int i = 0; i < model.dof(); ++i) {
      motors[size_t(i)]->setPositionTarget(btScalar(target[i]), btScalar(o.arm_position_gain));
      motors[size_t(i)]->setVelocityTarget(0, btScalar(o.arm_velocity_gain));
    }
  }

  void Step() {
    for (int i = 0; i < model.dof(); ++i) {
      const int link = arm.q_link[size_t(i)];
      const double damping = model.joint_of_q(i).damping;
      if (damping > 0) arm.body->addJointTorque(link, btScalar(-damping * arm.body->getJointVel(link)));
    }
    world.stepSimulation(btScalar(o.timestep_s), 0, btScalar(o.timestep_s));
  }
};

// The shake test's grasp on an ArmScene.
struct ArmGrasp {
  ArmScene& scene;
  const ObjectShape& object;
  const FrankaHand& hand;
  const ShakeTestOptions& o;
  btDefaultMotionState object_motion;
  std::unique_ptr<btRigidBody> body;
  btBoxShape region_shape;
  Eigen::Isometry3d hand_from_object_after_close = Eigen::Isometry3d::Identity();

  ArmGrasp(ArmScene& s, const ObjectShape& shape, const FrankaHand& h, const Eigen::Isometry3d& object_from_grasp)
      : scene(s),
        object(shape),
        hand(h),
        o(s.o),
        object_motion(
            ToBt(Eigen::Isometry3d(s.arm.LinkPose(s.hand_link) * HandFromGrasp() * object_from_grasp.inverse())) *
            shape.object_from_com),
        region_shape(btVector3(btScalar(0.5 * h.max_opening), btScalar(h.pad_half_extents.y()),
                               btScalar(h.pad_half_extents.z()))) {
    region_shape.setMargin(kMargin);
    body = object.MakeBody(&object_motion, o);
    scene.world.addRigidBody(body.get(), kObjectGroup, kRobotGroup);
    for (int q : scene.finger_q) {
      btMultiBodyLinkCollider* finger = scene.arm.colliders[size_t(scene.model.joint_of_q(q).child_link)].get();
      NGDF_CHECK(finger != nullptr, "arm: a finger has no collision shape");
      finger->setFriction(btScalar(o.pad_friction));
      finger->setSpinningFriction(btScalar(o.torsional_friction_m));
      finger->setRollingFriction(btScalar(o.pad_rolling_friction));
      finger->setContactStiffnessAndDamping(kFingerStiffness, kFingerDamping);
      finger->setCollisionFlags(finger->getCollisionFlags() | btCollisionObject::CF_HAS_FRICTION_ANCHOR);
    }
  }
  ~ArmGrasp() { scene.world.removeRigidBody(body.get()); }
  ArmGrasp(const ArmGrasp&) = delete;
  ArmGrasp& operator=(const ArmGrasp&) = delete;

  Eigen::Isometry3d WorldFromGrasp() const { return scene.arm.LinkPose(scene.hand_link) * HandFromGrasp(); }

  Eigen::Isometry3d GraspFromObject() const {
    return Eigen::Isometry3d(WorldFromGrasp().inverse() *
                             FromBt(body->getWorldTransform() * object.object_from_com.inverse()));
  }

  double Opening() const {
    const Eigen::VectorXd q = scene.arm.Q();
    return q[scene.finger_q[0]] + q[scene.finger_q[1]];
  }

  // The open hand must not already be inside the object (up to one voxel of the shell).
  bool OpenHandCollides() {
    for (int link : {scene.hand_link, scene.model.joint_of_q(scene.finger_q[0]).child_link,
                     scene.model.joint_of_q(scene.finger_q[1]).child_link})
      if (Penetrates(scene.world, scene.arm.colliders[size_t(link)].get(), body.get(), o.voxel_m)) return true;
    return false;
  }

  // The floating test's checks: pads apart, the object between them, slip within the limits.
  bool Held(bool check_slip, ShakeResult& result) {
    const btTransform world_from_region =
        ToBt(Eigen::Isometry3d(WorldFromGrasp() * Eigen::Translation3d(0, 0, hand.pad_box_center_z)));
    const Eigen::Isometry3d now = check_slip ? GraspFromObject() : Eigen::Isometry3d::Identity();
    return HoldCheck(scene.world, &region_shape, world_from_region, body.get(), o, Opening(),
                     check_slip ? &hand_from_object_after_close : nullptr, now, result);
  }

  bool Close(ShakeResult& result) {
    for (int q : scene.finger_q) scene.target[q] = 0;
    scene.SetTargets();
    for (int s = 0; s < o.close_steps; ++s) scene.Step();
    if (!Held(false, result)) return false;
    hand_from_object_after_close = GraspFromObject();
    return true;
  }

  // Each half: IK targets `steps` times, moving linear_shake_m down the world's z (then up) from
  // where the hand is, the hand turned to Rx(pi); each target held for `repeat` steps.
  void LinearShake(int steps, int repeat) {
    IkOptions ik;
    Eigen::Isometry3d goal = Eigen::Isometry3d::Identity();
    goal.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
    for (double direction : {-1.0, +1.0}) {
      const Eigen::Vector3d from = scene.arm.LinkPose(scene.hand_link).translation();
      for (int s = 1; s <= steps; ++s) {
        goal.translation() = from + Eigen::Vector3d(0, 0, direction * o.linear_shake_m * s / steps);
        const IkResult solved = SolveIk(scene.model, scene.hand_link, goal, scene.arm.Q(), ik, &scene.data);
        for (int q : scene.arm_q) scene.target[q] = solved.q[q];
        scene.SetTargets();
        for (int r = 0; r < repeat; ++r) scene.Step();
      }
    }
  }

  // Joint 7's target turned by the full angle in `steps` steps, then back.
  void RotationalShake() {
    const int joint7 = scene.arm_q.back();
    const double base = scene.target[joint7], full = o.rotational_shake_deg * M_PI / 180.0;
    for (int direction : {+1, -1})
      for (int s = 1; s <= o.rotational_steps; ++s) {
        const double u = double(s) / o.rotational_steps;
        scene.target[joint7] = base + full * (direction > 0 ? u : 1.0 - u);
        scene.SetTargets();
        scene.Step();
      }
  }
};

}  // namespace

std::vector<double> ArmMotorResponse(const RobotModel& model, const ShakeTestOptions& options, int q_index,
                                     double offset, int steps) {
  ArmScene scene(model, options);
  scene.target[q_index] += offset;
  scene.SetTargets();
  std::vector<double> positions;
  for (int s = 0; s < steps; ++s) {
    scene.Step();
    positions.push_back(scene.arm.Q()[q_index]);
  }
  return positions;
}

ShakeResult ArmShakeTest(const RobotModel& model, const ObjectShape& object, const FrankaHand& hand,
                         const ShakeTestOptions& options, const Eigen::Isometry3d& object_from_grasp) {
  ArmScene scene(model, options);
  ArmGrasp grasp(scene, object, hand, object_from_grasp);
  ShakeResult result;
  if (grasp.OpenHandCollides()) {
    result.phase = ShakePhase::kCollision;
    result.opening_m = grasp.Opening();
    return result;
  }
  if (!grasp.Close(result)) {
    result.phase = ShakePhase::kClosing;
    return result;
  }
  const int repeat = std::max(1, options.linear2_steps / options.linear_steps);
  grasp.LinearShake(options.linear_steps, 1);
  if (!grasp.Held(true, result)) {
    result.phase = ShakePhase::kLinear;
    return result;
  }
  grasp.RotationalShake();
  if (!grasp.Held(true, result)) {
    result.phase = ShakePhase::kRotational;
    return result;
  }
  grasp.LinearShake(options.linear2_steps / repeat, repeat);
  result.phase = grasp.Held(true, result) ? ShakePhase::kSuccess : ShakePhase::kLinear2;
  return result;
}

}  // namespace ngdf
