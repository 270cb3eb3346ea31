#include "physics/shake.h"

#include <cmath>
#include <vector>

#include "core/error.h"
#include "physics/arm_shake.h"
#include "physics/bullet_util.h"

namespace ngdf {

const char* ToString(ShakePhase phase) {
  switch (phase) {
    case ShakePhase::kSuccess:
      return "success";
    case ShakePhase::kCollision:
      return "collision";
    case ShakePhase::kClosing:
      return "closing";
    case ShakePhase::kLinear:
      return "linear";
    case ShakePhase::kRotational:
      return "rotational";
    default:
      return "linear2";
  }
}

const char* ToString(ExecutionOutcome outcome) {
  switch (outcome) {
    case ExecutionOutcome::kSuccess:
      return "success";
    case ExecutionOutcome::kCollision:
      return "collision";
    case ExecutionOutcome::kClosing:
      return "closing";
    default:
      return "lift";
  }
}

namespace {

// Smooth 0 -> 1 with zero velocity and acceleration at both ends (minimum jerk).
double MinimumJerk(double u) { return u * u * u * (10.0 + u * (-15.0 + 6.0 * u)); }

}  // namespace

ShakePath PlanShakePath(const ShakeTestOptions& o) {
  ShakePath path;
  // Offsets along and about the same axis commute, so one pose per step holds both.
  double depth = 0, angle = 0;
  auto push = [&] {
    path.depth.push_back(depth);
    path.angle.push_back(angle);
  };
  const double gain = o.hand_position_gain;
  auto linear = [&](int steps) {
    for (int direction : {+1, -1}) {
      const double from = depth;
      for (int s = 1; s <= steps; ++s) {
        if (gain > 0) {
          depth += gain * (from + direction * o.linear_shake_m * s / steps - depth);
        } else {
          const double u = MinimumJerk(double(s) / steps);
          depth = o.linear_shake_m * (direction > 0 ? u : 1.0 - u);
        }
        push();
      }
    }
  };
  linear(o.linear_steps);
  path.phase_end[0] = path.depth.size();
  // The rotation's target turns back from the full angle (the reference steps joint 7's target
  // up and down), not from where a lagging hand is.
  const double full_angle = o.rotational_shake_deg * M_PI / 180.0;
  for (int direction : {+1, -1}) {
    for (int s = 1; s <= o.rotational_steps; ++s) {
      const double u = double(s) / o.rotational_steps;
      if (gain > 0) {
        angle += gain * (full_angle * (direction > 0 ? u : 1.0 - u) - angle);
      } else {
        angle = full_angle * (direction > 0 ? MinimumJerk(u) : 1.0 - MinimumJerk(u));
      }
      push();
    }
  }
  path.phase_end[1] = path.depth.size();
  linear(o.linear2_steps);
  path.phase_end[2] = path.depth.size();
  return path;
}

ObjectShape::ObjectShape(std::vector<ShellBox> shell_boxes, double mass_kg) : shell(std::move(shell_boxes)) {
  // Children weighted by volume give the shell's centre of mass and principal inertia.
  btCompoundShape raw(false, int(shell.size()));
  std::vector<btScalar> masses;
  double volume = 0;
  for (const auto& box : shell) volume += 8 * box.half_extents.prod();
  for (const auto& box : shell) {
    children.push_back(std::make_unique<btBoxShape>(ToBt(box.half_extents)));
    children.back()->setMargin(kMargin);
    btTransform at;
    at.setIdentity();
    at.setOrigin(ToBt(box.center));
    raw.addChildShape(at, children.back().get());
    masses.push_back(btScalar(mass_kg * 8 * box.half_extents.prod() / volume));
  }
  btTransform principal;
  raw.calculatePrincipalAxisTransform(masses.data(), principal, inertia);
  object_from_com = principal;
  shape = std::make_unique<btCompoundShape>(true, int(shell.size()));
  const btTransform com_from_object = principal.inverse();
  for (int i = 0; i < raw.getNumChildShapes(); ++i)
    shape->addChildShape(com_from_object * raw.getChildTransform(i), raw.getChildShape(i));
  shape->setMargin(kMargin);
}

struct ShakeTester::Impl {
  FrankaHand hand;
  ShakeTestOptions options;
  ObjectShape object;  // rebuilt bodies reuse it
  btBoxShape palm_shape, finger_shape, region_shape;

  Impl(const TriangleMesh& mesh, const FrankaHand& h, const ShakeTestOptions& o)
      : hand(h),
        options(o),
        object(VoxelShell(mesh, o.voxel_m), o.object_mass_kg),
        palm_shape(ToBt(h.palm.half_extents)),
        finger_shape(ToBt(h.pad_half_extents)),
        region_shape(btVector3(btScalar(0.5 * h.max_opening), btScalar(h.pad_half_extents.y()),
                               btScalar(h.pad_half_extents.z()))) {
    palm_shape.setMargin(kMargin);
    finger_shape.setMargin(kMargin);
    region_shape.setMargin(kMargin);
  }
};

ShakeTester::ShakeTester(const TriangleMesh& mesh, const FrankaHand& hand, const ShakeTestOptions& options)
    : impl_(std::make_unique<Impl>(mesh, hand, options)) {}
ShakeTester::~ShakeTester() = default;
int64_t ShakeTester::shell_boxes() const { return static_cast<int64_t>(impl_->object.shell.size()); }

namespace {

// How far two fingers' midpoint lies from the palm point `middle_in_palm` along the palm's
// closing axis x.
btScalar FingerPairOffset(const btRigidBody& palm, const btRigidBody& a, const btRigidBody& b,
                          const btVector3& middle_in_palm) {
  const btTransform& pose = palm.getWorldTransform();
  const btVector3 middle = 0.5 * (a.getCenterOfMassPosition() + b.getCenterOfMassPosition());
  return (middle - pose * middle_in_palm).dot(pose.getBasis().getColumn(0));
}

// The Franka hand's fingers are coupled (one motor drives both, mirrored): a one-row constraint
// that keeps the two fingers symmetric about the palm, (p0 + p1 - 2 c) . x = 0 with c the palm
// point between the open fingers and x the palm's closing axis. Without it the two force-limited
// finger motors leave the finger pair free to slide together along x (a neutral mode), and a
// weightless object held between them drifts with the pair.
class FingerCoupling : public btTypedConstraint {
 public:
  FingerCoupling(btRigidBody& palm, btRigidBody& finger0, btRigidBody& finger1, const btVector3& middle_in_palm)
      : btTypedConstraint(CONTACT_CONSTRAINT_TYPE, finger0, finger1), palm_(palm), middle_in_palm_(middle_in_palm) {}
  void getInfo1(btConstraintInfo1* info) override {
    info->m_numConstraintRows = 1;
    info->nub = 0;
  }
  void getInfo2(btConstraintInfo2* info) override {
    const btTransform& palm = palm_.getWorldTransform();
    const btVector3 x = palm.getBasis().getColumn(0);
    for (int k = 0; k < 3; ++k) {
      info->m_J1linearAxis[k] = x[k];
      info->m_J2linearAxis[k] = x[k];
    }
    // The palm's own velocity at the middle point (kinematic: Bullet derives it from its motion).
    const btVector3 palm_velocity =
        palm_.getLinearVelocity() +
        palm_.getAngularVelocity().cross(palm * middle_in_palm_ - palm_.getCenterOfMassPosition());
    const btScalar error = 2 * FingerPairOffset(palm_, m_rbA, m_rbB, middle_in_palm_);
    info->m_constraintError[0] = 2 * palm_velocity.dot(x) - info->fps * info->erp * error;
  }
  void setParam(int, btScalar, int) override {}
  btScalar getParam(int, int) const override { return 0; }

 private:
  btRigidBody& palm_;
  btVector3 middle_in_palm_;
};

}  // namespace

// The world is the hand's starting frame; the object is placed at the grasp's inverse.
struct ShakeTester::Scene {
  const Impl& m;
  const ShakeTestOptions& o;
  btDefaultCollisionConfiguration configuration;
  btCollisionDispatcher dispatcher{&configuration};
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  btDiscreteDynamicsWorld world{&dispatcher, &broadphase, &solver, &configuration};
  btDefaultMotionState object_motion;
  std::unique_ptr<btRigidBody> object;
  btTransform palm_pose;
  btDefaultMotionState palm_motion;
  std::unique_ptr<btRigidBody> palm;
  std::vector<std::unique_ptr<btDefaultMotionState>> finger_motion;
  std::vector<std::unique_ptr<btRigidBody>> fingers;
  std::vector<std::unique_ptr<btSliderConstraint>> sliders;
  std::unique_ptr<FingerCoupling> coupling;  // the execution check's, when coupled_fingers
  btVector3 finger_middle_in_palm{0, 0, 0};  // the open fingers' midpoint in the palm's frame
  Eigen::Isometry3d palm_start = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d hand_from_object_after_close = Eigen::Isometry3d::Identity();
  // The execution check's arm: kinematic spheres, placed in the world (= the first hand frame).
  std::vector<std::unique_ptr<btSphereShape>> arm_shapes;
  std::vector<std::unique_ptr<btDefaultMotionState>> arm_motion;
  std::vector<std::unique_ptr<btRigidBody>> arm;

  Scene(const Impl& impl, const Eigen::Isometry3d& object_from_grasp)
      : m(impl),
        o(impl.options),
        object_motion(ToBt(object_from_grasp.inverse()) * impl.object.object_from_com),
        palm_pose(PalmPose(impl)),
        palm_motion(palm_pose) {
    world.setGravity(btVector3(0, 0, 0));
    world.getSolverInfo().m_numIterations = o.solver_iterations;
    AddObject();
    AddPalm();
    for (int side : {+1, -1}) AddFinger(side);
    world.addRigidBody(object.get());
    world.addRigidBody(palm.get());
    for (auto& finger : fingers) world.addRigidBody(finger.get());
    for (auto& slider : sliders) world.addConstraint(slider.get(), true);
    palm_start = FromBt(palm_pose);
    finger_middle_in_palm =
        palm_pose.inverse() * (0.5 * (fingers[0]->getCenterOfMassPosition() + fingers[1]->getCenterOfMassPosition()));
  }
  ~Scene() {
    if (coupling) world.removeConstraint(coupling.get());
    for (auto& body : arm) world.removeRigidBody(body.get());
    for (auto& slider : sliders) world.removeConstraint(slider.get());
    for (auto& finger : fingers) world.removeRigidBody(finger.get());
    world.removeRigidBody(palm.get());
    world.removeRigidBody(object.get());
  }
  Scene(const Scene&) = delete;
  Scene& operator=(const Scene&) = delete;

  static btTransform PalmPose(const Impl& impl) {
    btTransform pose;
    pose.setIdentity();
    pose.setOrigin(ToBt(impl.hand.palm.center));
    return pose;
  }

  void AddObject() { object = m.object.MakeBody(&object_motion, o); }

  void AddPalm() {
    palm = std::make_unique<btRigidBody>(
        btRigidBody::btRigidBodyConstructionInfo(0, &palm_motion, const_cast<btBoxShape*>(&m.palm_shape)));
    palm->setCollisionFlags(palm->getCollisionFlags() | btCollisionObject::CF_KINEMATIC_OBJECT);
    palm->setActivationState(DISABLE_DEACTIVATION);
    palm->setFriction(btScalar(o.pad_friction));
  }

  // A finger on a slider along the hand's x axis, open, its motor off until Close().
  void AddFinger(int side) {
    btVector3 finger_inertia;
    const_cast<btBoxShape&>(m.finger_shape).calculateLocalInertia(btScalar(o.finger_mass_kg), finger_inertia);
    const Box open = m.hand.Finger(side, m.hand.max_opening);
    btTransform pose;
    pose.setIdentity();
    pose.setOrigin(ToBt(open.center));
    finger_motion.push_back(std::make_unique<btDefaultMotionState>(pose));
    btRigidBody::btRigidBodyConstructionInfo info(btScalar(o.finger_mass_kg), finger_motion.back().get(),
                                                  const_cast<btBoxShape*>(&m.finger_shape), finger_inertia);
    info.m_friction = btScalar(o.pad_friction);
    info.m_linearDamping = 0;
    info.m_angularDamping = 0;
    fingers.push_back(std::make_unique<btRigidBody>(info));
    fingers.back()->setActivationState(DISABLE_DEACTIVATION);
    fingers.back()->setSpinningFriction(btScalar(o.torsional_friction_m));
    fingers.back()->setRollingFriction(btScalar(o.pad_rolling_friction));
    // Slider frames at the open finger position, x pointing to the centre.
    btTransform in_palm, in_finger;
    in_palm.setIdentity();
    in_finger.setIdentity();
    if (side < 0) {
      in_palm.setBasis(btMatrix3x3(-1, 0, 0, 0, -1, 0, 0, 0, 1));
      in_finger.setBasis(btMatrix3x3(-1, 0, 0, 0, -1, 0, 0, 0, 1));
    }
    in_palm.setOrigin(ToBt(Eigen::Vector3d(open.center - m.hand.palm.center)));
    sliders.push_back(std::make_unique<btSliderConstraint>(*palm, *fingers.back(), in_palm, in_finger, true));
    btSliderConstraint& slider = *sliders.back();
    // Travel from open (0) to the centre (-max_opening / 2) along the slider's x.
    slider.setLowerLinLimit(btScalar(-0.5 * m.hand.max_opening));
    slider.setUpperLinLimit(0);
    slider.setLowerAngLimit(0);
    slider.setUpperAngLimit(0);
    slider.setPoweredLinMotor(false);
    slider.setMaxLinMotorForce(btScalar(o.finger_force_n));
    slider.setTargetLinMotorVelocity(btScalar(-o.closing_speed_mps));
  }

  double Opening() const {
    const btVector3 a = fingers[0]->getCenterOfMassPosition(), b = fingers[1]->getCenterOfMassPosition();
    const btVector3 x = palm->getWorldTransform().getBasis().getColumn(0);
    return double((a - b).dot(x)) - 2 * m.hand.pad_half_extents.x();
  }

  // How far the fingers' midpoint lies from where it was between the open fingers, along the
  // closing axis.
  double FingerOffset() const {
    return double(FingerPairOffset(*palm, *fingers[0], *fingers[1], finger_middle_in_palm));
  }

  Eigen::Isometry3d HandFromObject() const {
    const Eigen::Isometry3d world_from_hand = FromBt(palm->getWorldTransform()) * palm_start.inverse();
    return Eigen::Isometry3d(world_from_hand.inverse() *
                             FromBt(object->getWorldTransform() * m.object.object_from_com.inverse()));
  }

  void Step() { world.stepSimulation(btScalar(o.timestep_s), 1, btScalar(o.timestep_s)); }

  // Phase 1: the open hand must not already be inside the object (up to one voxel of the shell).
  bool OpenHandCollides() {
    for (btRigidBody* part : {palm.get(), fingers[0].get(), fingers[1].get()})
      if (Penetrates(world, part, object.get(), o.voxel_m)) return true;
    return false;
  }

  // Held: pads apart and the object still in the space between them, not far from where it was
  // after closing (check_slip).
  bool Held(bool check_slip, ShakeResult& result) {
    btTransform offset;
    offset.setIdentity();
    offset.setOrigin(ToBt(Eigen::Vector3d(Eigen::Vector3d(0, 0, m.hand.pad_box_center_z) - m.hand.palm.center)));
    const Eigen::Isometry3d now = check_slip ? HandFromObject() : Eigen::Isometry3d::Identity();
    return HoldCheck(world, const_cast<btBoxShape*>(&m.region_shape), palm->getWorldTransform() * offset, object.get(),
                     o, Opening(), check_slip ? &hand_from_object_after_close : nullptr, now, result);
  }

  // Phase 2: power the finger motors for close_steps; then remember where the object sits.
  bool Close(ShakeResult& result) {
    for (auto& slider : sliders) slider->setPoweredLinMotor(true);
    for (int s = 0; s < o.close_steps; ++s) Step();
    if (!Held(false, result)) return false;
    hand_from_object_after_close = HandFromObject();
    return true;
  }

  // Phases 3-5: the hand follows the shake path's steps [begin, end).
  void Follow(const ShakePath& path, size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) {
      const Eigen::Isometry3d world_from_hand =
          Eigen::Translation3d(0, 0, path.depth[i]) * Eigen::AngleAxisd(path.angle[i], Eigen::Vector3d::UnitZ());
      palm_motion.setWorldTransform(ToBt(world_from_hand * palm_start));
      Step();
    }
  }
};

namespace {

btTransform At(const Eigen::Vector3d& position) {
  btTransform t;
  t.setIdentity();
  t.setOrigin(ToBt(position));
  return t;
}

Eigen::Isometry3d Interpolate(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double u) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = Eigen::Quaterniond(a.linear()).slerp(u, Eigen::Quaterniond(b.linear())).toRotationMatrix();
  pose.translation() = (1 - u) * a.translation() + u * b.translation();
  return pose;
}

}  // namespace

// The execution check on the shake test's scene: its world is the first waypoint's hand frame.
struct ShakeTester::Execution {
  Scene& scene;
  const ExecutionPath& path;
  const Eigen::Isometry3d world_from_object;

  void AddArm() {
    for (const Eigen::Vector4d& sphere : path.arm_spheres[0]) {
      scene.arm_shapes.push_back(std::make_unique<btSphereShape>(btScalar(sphere[3])));
      scene.arm_motion.push_back(std::make_unique<btDefaultMotionState>(At(world_from_object * sphere.head<3>())));
      auto body = std::make_unique<btRigidBody>(
          btRigidBody::btRigidBodyConstructionInfo(0, scene.arm_motion.back().get(), scene.arm_shapes.back().get()));
      body->setCollisionFlags(body->getCollisionFlags() | btCollisionObject::CF_KINEMATIC_OBJECT);
      body->setActivationState(DISABLE_DEACTIVATION);
      scene.world.addRigidBody(body.get());
      scene.arm.push_back(std::move(body));
    }
  }

  void PlaceHand(const Eigen::Isometry3d& object_from_hand) {
    scene.palm_motion.setWorldTransform(ToBt(world_from_object * object_from_hand * scene.palm_start));
  }

  // Waypoint w-1 to w in steps, hand and spheres interpolated.
  void Move(size_t w, int steps) {
    const auto& from = path.arm_spheres[w - 1];
    const auto& to = path.arm_spheres[w];
    for (int s = 1; s <= steps; ++s) {
      const double u = double(s) / steps;
      PlaceHand(Interpolate(path.object_from_hand[w - 1], path.object_from_hand[w], u));
      for (size_t b = 0; b < scene.arm.size() && b < from.size() && b < to.size(); ++b)
        scene.arm_motion[b]->setWorldTransform(
            At(world_from_object * ((1 - u) * from[b].head<3>() + u * to[b].head<3>())));
      scene.Step();
    }
  }

  Eigen::Vector3d ObjectPosition() const {
    return FromBt(scene.object->getWorldTransform() * scene.m.object.object_from_com.inverse()).translation();
  }

  void Lift(const Eigen::Isometry3d& object_from_hand, int steps, double distance) {
    const Eigen::Vector3d up = world_from_object.linear() * path.lift_direction.normalized();
    const Eigen::Isometry3d world_from_hand = world_from_object * object_from_hand;
    const std::vector<Eigen::Vector4d>& arm = path.arm_spheres.back();
    for (int s = 1; s <= steps; ++s) {
      // Minimum jerk: the original's position-controlled arm starts and stops smoothly too.
      const Eigen::Vector3d offset = distance * MinimumJerk(double(s) / steps) * up;
      scene.palm_motion.setWorldTransform(ToBt(Eigen::Translation3d(offset) * world_from_hand * scene.palm_start));
      // The arm rises with the hand (the original lifts by position-only IK).
      for (size_t b = 0; b < scene.arm.size() && b < arm.size(); ++b)
        scene.arm_motion[b]->setWorldTransform(At(world_from_object * arm[b].head<3>() + offset));
      scene.Step();
    }
  }
};

ExecutionPath ExecutionPathInObject(const Eigen::Isometry3d& object_from_base,
                                    const std::vector<Eigen::Isometry3d>& base_from_grasp,
                                    const std::vector<std::vector<Eigen::Vector4d>>& base_arm_spheres) {
  ExecutionPath path;
  path.lift_direction = object_from_base.linear() * Eigen::Vector3d::UnitZ();
  for (const Eigen::Isometry3d& pose : base_from_grasp) path.object_from_hand.push_back(object_from_base * pose);
  for (const std::vector<Eigen::Vector4d>& spheres : base_arm_spheres) {
    std::vector<Eigen::Vector4d> arm;
    for (const Eigen::Vector4d& sphere : spheres) {
      Eigen::Vector4d v;
      v << object_from_base * Eigen::Vector3d(sphere.head<3>()), sphere[3];
      arm.push_back(v);
    }
    path.arm_spheres.push_back(std::move(arm));
  }
  return path;
}

ExecutionResult ShakeTester::Execute(const ExecutionPath& path, const ExecutionOptions& options) {
  if (path.object_from_hand.empty() || path.arm_spheres.size() != path.object_from_hand.size())
    throw InputError("execution check: the path needs one hand pose and one sphere set per waypoint");
  Scene scene(*impl_, path.object_from_hand[0]);
  Execution run{scene, path, path.object_from_hand[0].inverse()};
  if (options.arm) run.AddArm();
  if (options.solver_iterations > 0) scene.world.getSolverInfo().m_numIterations = options.solver_iterations;
  if (options.coupled_fingers) {
    scene.coupling = std::make_unique<FingerCoupling>(*scene.palm, *scene.fingers[0], *scene.fingers[1],
                                                      scene.finger_middle_in_palm);
    scene.world.addConstraint(scene.coupling.get(), true);
  }
  // The fingers are held open on the way (a free slider would let them swing as the hand moves).
  for (auto& slider : scene.sliders) {
    slider->setPoweredLinMotor(true);
    slider->setTargetLinMotorVelocity(btScalar(impl_->options.closing_speed_mps));
  }
  const Eigen::Vector3d object_start = run.ObjectPosition();
  for (size_t w = 1; w < path.object_from_hand.size(); ++w) run.Move(w, options.steps_per_waypoint);
  ExecutionResult result;
  result.pushed_m = (run.ObjectPosition() - object_start).norm();
  const bool pushed = result.pushed_m > options.pushed_m || scene.OpenHandCollides();
  ShakeResult held;
  for (auto& slider : scene.sliders) slider->setTargetLinMotorVelocity(btScalar(-impl_->options.closing_speed_mps));
  if (!scene.Close(held)) {
    result.outcome = pushed ? ExecutionOutcome::kCollision : ExecutionOutcome::kClosing;
    result.opening_m = held.opening_m;
    return result;
  }
  const Eigen::Isometry3d& grasp = path.object_from_hand.back();
  for (int s = 0; s < options.hold_steps; ++s) scene.Step();
  run.Lift(grasp, options.lift_steps, options.lift_m);
  for (int s = 0; s < options.final_hold_steps; ++s) scene.Step();
  const bool kept = scene.Held(false, held);
  result.opening_m = held.opening_m;
  result.slip_m = (scene.HandFromObject().translation() - scene.hand_from_object_after_close.translation()).norm();
  result.finger_offset_m = scene.FingerOffset();
  result.outcome = kept ? ExecutionOutcome::kSuccess : pushed ? ExecutionOutcome::kCollision : ExecutionOutcome::kLift;
  return result;
}

ShakeResult ShakeTester::Test(const Eigen::Isometry3d& object_from_grasp) {
  if (impl_->options.hand == ShakeHand::kArm)
    return ArmShakeTest(RobotModel::Panda(), impl_->object, impl_->hand, impl_->options, object_from_grasp);
  Scene scene(*impl_, object_from_grasp);
  ShakeResult result;
  if (scene.OpenHandCollides()) {
    result.phase = ShakePhase::kCollision;
    result.opening_m = impl_->hand.max_opening;
    return result;
  }
  if (!scene.Close(result)) {
    result.phase = ShakePhase::kClosing;
    return result;
  }
  const ShakePath path = PlanShakePath(impl_->options);
  const ShakePhase phases[] = {ShakePhase::kLinear, ShakePhase::kRotational, ShakePhase::kLinear2};
  size_t next = 0;
  for (int p = 0; p < 3; ++p) {
    scene.Follow(path, next, path.phase_end[size_t(p)]);
    next = std::max(next, path.phase_end[size_t(p)]);
    if (!scene.Held(true, result)) {
      result.phase = phases[p];
      return result;
    }
  }
  result.phase = ShakePhase::kSuccess;
  return result;
}

}  // namespace ngdf
