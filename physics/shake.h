// NGDF's shake test (ngdf-facts section 2) on a floating Franka hand in Bullet: place the open
// hand at the grasp, close, shake linearly along the approach axis, rotate about it, shake
// again at half speed; the grasp holds if the object stays between the pads and the fingers
// do not close completely. Gravity is off, as in the reference. Bullet stays inside the .cc.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/enum_names.h"
#include "geometry/gripper.h"
#include "geometry/mesh.h"

namespace ngdf {

// What holds the fingers during the shake test.
enum class ShakeHand {
  kFloating,  // a kinematic Franka hand moved along the shake path (below)
  kArm,       // the reference's fixed-base Panda, a Featherstone btMultiBody (physics/arm_shake.h)
};
template <>
struct EnumTable<ShakeHand> {
  static constexpr std::pair<ShakeHand, const char*> kNames[] = {{ShakeHand::kFloating, "floating"},
                                                                 {ShakeHand::kArm, "arm"}};
};

enum class ShakePhase : int8_t {
  kSuccess = 0,
  kCollision = 1,   // the open hand already penetrates the object
  kClosing = 2,     // fingers closed on nothing, or squeezed the object out
  kLinear = 3,      // lost in the first linear shake
  kRotational = 4,  // lost in the rotational shake
  kLinear2 = 5,     // lost in the half-speed linear shake
};
const char* ToString(ShakePhase phase);

struct ShakeTestOptions {
  double object_mass_kg = 0.5;   // reference: changeDynamics mass 0.5
  double object_friction = 0.9;  // reference lateral friction of the object
  double pad_friction = 1.0;     // reference finger lateral friction
  double restitution = 0.1;
  // Torsional friction of a pad contact, as the radius of its contact patch (m): Bullet's point
  // contacts otherwise let an off-centre object spin freely about the line between the pads.
  double torsional_friction_m = 0.0;
  // Rolling friction of the pads (Bullet adds torsional friction rows only where the combined
  // rolling friction is non-zero, so torsion needs a small value here).
  double pad_rolling_friction = 1e-6;
  // Rolling and spinning friction of the object. Bullet combines them per contact as
  // a.rolling * b.friction + b.rolling * a.friction, so 1.0 gives every contact (pads and palm)
  // rolling and torsional resistance with an effective lever of about 1 m: contacts behave like
  // sticky patches. Of the settings measured against FleX this discriminated best (docs/experiments/data.md).
  double object_rolling_friction = 1.0;
  double object_spinning_friction = 1.0;
  // Force, finger mass and iterations chosen by measurement against FleX (docs/experiments/data.md).
  double finger_force_n = 250.0;   // motor force limit per finger (the reference drives every joint with 250)
  double finger_mass_kg = 2.0;     // a heavy finger keeps the slider stiff against a 0.5 kg object
  double closing_speed_mps = 0.5;  // per finger
  double timestep_s = 0.001;       // reference: 1 ms
  int solver_iterations = 10;
  int close_steps = 130;              // reference: one env.step of 130 simulation steps
  double linear_shake_m = 0.15;       // along the approach axis, and back
  int linear_steps = 150;             // each way
  double rotational_shake_deg = 180;  // about the approach axis, and back
  int rotational_steps = 150;         // each way
  int linear2_steps = 300;            // each way: the half-speed repeat
  // How the hand follows the shake path. 0: exactly, along minimum-jerk paths. > 0: as the
  // reference's position-controlled arm does: the targets advance at constant speed and each step
  // the hand closes this fraction of its distance to the target (pybullet's POSITION_CONTROL with
  // positionGain 0.01 and velocityGain 1 makes the joint velocity gain * error / dt, a first-order
  // lag of dt / gain = 0.1 s at 1 ms steps); a half that turns back starts from where the hand is.
  double hand_position_gain = 0.0;
  double voxel_m = 0.003;             // edge of the shell voxels of the object's collision model
  double min_opening_m = 0.002;       // pads closer than this = closed on nothing
  double max_slip_m = 0.03;           // object moved farther than this relative to the hand = lost
  double max_angular_slip_rad = 1e9;  // object turned farther than this relative to the hand = lost
  // The arm (hand = kArm): robot/panda.urdf's masses and joint damping, every joint (fingers
  // included) under pybullet-style position control, the shake driven through IK and joint 7 as
  // the reference drives it. finger_force_n, finger_mass_kg, closing_speed_mps and
  // hand_position_gain are the floating hand's and unused here.
  ShakeHand hand = ShakeHand::kFloating;
  double arm_position_gain = 0.01;  // pybullet positionGain: joint velocity = gain * error / dt
  double arm_velocity_gain = 1.0;   // pybullet velocityGain
  double arm_force_n = 250.0;       // force (torque) limit of every joint motor
};

struct ShakeResult {
  ShakePhase phase = ShakePhase::kSuccess;
  double slip_m = 0.0;            // how far the object moved relative to the hand after closing
  double angular_slip_rad = 0.0;  // the largest turn relative to the hand after closing, over the checks
  double opening_m = 0.0;         // pad distance at the end
  bool success() const { return phase == ShakePhase::kSuccess; }
};

// The hand's offset along (depth, m) and about (angle, rad) its approach axis at each simulation
// step of the three shakes; phase_end[i] is one past the last step of the linear, rotational and
// second linear shake.
struct ShakePath {
  std::vector<double> depth, angle;
  std::array<size_t, 3> phase_end{};
};
ShakePath PlanShakePath(const ShakeTestOptions& options);

// The execution check of a planned reach-and-grasp (ngdf-facts 7.4): the hand and the arm's
// collision spheres follow the waypoints kinematically (the object floats, free to be pushed,
// gravity off as in the original), the fingers close, the hand holds, lifts and holds again.
// Success: the fingers did not close completely and the object is still between them.
struct ExecutionOptions {
  int steps_per_waypoint = 130;  // simulation steps per waypoint (one env.step of 130 ms at 1 ms)
  int hold_steps = 3 * 130;      // after closing (3 env steps)
  double lift_m = 0.30;          // along the world's up (10 steps of 0.03 m)
  int lift_steps = 10 * 130;
  int final_hold_steps = 10 * 130;
  double pushed_m = 0.02;  // the object moved this far on the way = a collision on the way
  bool arm = true;         // false: the hand alone (no arm spheres)
  // Solver iterations (0: the shake test's). The long static hold after the lift exposes the
  // drift of a 10-iteration solver: in one 10-trial run, 2 grasps that held through the lift
  // slid out while the hand stood still; with 50 none did (docs/experiments/table2.md).
  int solver_iterations = 50;
  // The fingers mirrored about the palm, as the Franka hand's one motor drives them (the shake
  // test's fingers, and the original's, move independently).
  bool coupled_fingers = false;
};

enum class ExecutionOutcome : int8_t {
  kSuccess = 0,
  kCollision = 1,  // the arm or hand pushed the object on the way (or ends inside it)
  kClosing = 2,    // the fingers closed on nothing or squeezed the object out
  kLift = 3,       // lost while holding or lifting
};
const char* ToString(ExecutionOutcome outcome);

// The execution check's keys of the plan stage and of ngdf plan --capture (stages.plan.KEY).
struct ExecutionCheckOptions {
  int64_t steps_per_waypoint = 130;
  int64_t solver_iterations = 50;
  bool coupled_fingers = false;

  template <class V>
  void Visit(V& v) {
    v("steps_per_waypoint", steps_per_waypoint, "simulation steps per waypoint in the execution check");
    v("solver_iterations", solver_iterations,
      "Bullet solver iterations of the execution check (0 = the relabel stage's shake test's)");
    v("coupled_fingers", coupled_fingers,
      "the execution check's fingers mirrored about the palm, as the Franka hand's one motor drives them (false: "
      "two independent finger motors, as the shake test's and the original's)");
  }
  std::string Check(const std::string& prefix) const {
    if (steps_per_waypoint < 1 || steps_per_waypoint > 100000)
      return prefix + "steps_per_waypoint must be in [1, 100000]";
    if (solver_iterations < 0 || solver_iterations > 100000) return prefix + "solver_iterations must be in [0, 100000]";
    return "";
  }
  ExecutionOptions Execution() const {
    ExecutionOptions execution;
    execution.steps_per_waypoint = int(steps_per_waypoint);
    execution.solver_iterations = int(solver_iterations);
    execution.coupled_fingers = coupled_fingers;
    return execution;
  }
};

struct ExecutionPath {
  // Per waypoint (the start first): the hand base in the object frame (ACRONYM convention) and
  // the arm's spheres (centre in the object frame, radius) other than the hand's.
  std::vector<Eigen::Isometry3d> object_from_hand;
  std::vector<std::vector<Eigen::Vector4d>> arm_spheres;
  Eigen::Vector3d lift_direction = Eigen::Vector3d::UnitZ();  // the world's up, in the object frame
};

// The path in the object frame from the robot's motion in the base frame (the planner's
// SweepMotion: grasp-convention hand poses and arm spheres, the start first); the lift goes up
// the base frame's z.
ExecutionPath ExecutionPathInObject(const Eigen::Isometry3d& object_from_base,
                                    const std::vector<Eigen::Isometry3d>& base_from_grasp,
                                    const std::vector<std::vector<Eigen::Vector4d>>& base_arm_spheres);

struct ExecutionResult {
  ExecutionOutcome outcome = ExecutionOutcome::kSuccess;
  double pushed_m = 0;         // how far the object moved before the fingers closed
  double opening_m = 0;        // pad distance at the end
  double slip_m = 0;           // how far the object moved relative to the hand from closing to the end
  double finger_offset_m = 0;  // the fingers' midpoint from the palm's centre along the closing axis, at the end
  bool success() const { return outcome == ExecutionOutcome::kSuccess; }
};

// One per thread: it owns a Bullet world, rebuilt for every grasp so that a label never
// depends on which grasps ran before on the same thread.
class ShakeTester {
 public:
  ShakeTester(const TriangleMesh& object_mesh, const FrankaHand& hand, const ShakeTestOptions& options);
  ~ShakeTester();
  ShakeTester(const ShakeTester&) = delete;
  ShakeTester& operator=(const ShakeTester&) = delete;

  // object_from_grasp: the hand-base pose in the object frame (ACRONYM convention).
  ShakeResult Test(const Eigen::Isometry3d& object_from_grasp);
  // The execution check of a planned path (ExecutionPath needs at least one waypoint).
  ExecutionResult Execute(const ExecutionPath& path, const ExecutionOptions& options);
  int64_t shell_boxes() const;

 private:
  struct Impl;       // the object's shell and the hand's shapes, built once
  struct Scene;      // one grasp's Bullet world: the test's phases are its methods
  struct Execution;  // the execution check's steps on a Scene
  std::unique_ptr<Impl> impl_;
};

}  // namespace ngdf
