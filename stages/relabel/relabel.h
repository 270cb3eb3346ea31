// Stage "relabel": every grasp of every object through the Bullet shake test (ngdf-facts
// section 2), on all cores, resumable inside an object.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "io/labels_file.h"
#include "physics/shake.h"
#include "pipeline/stage.h"
#include "stages/sample_grasps/sample_grasps.h"

namespace ngdf {

struct RelabelOptions {
  ShakeTestOptions shake;
  int checkpoint_every = 400;           // grasps between partial saves inside an object
  GraspSet grasps = GraspSet::kIngest;  // whose grasps to test (sample_grasps for bare meshes)

  template <class V>
  void Visit(V& v) {
    v("object_mass_kg", shake.object_mass_kg, "object mass during the test (reference 0.5)");
    v("object_friction", shake.object_friction, "object lateral friction (reference 0.9)");
    v("pad_friction", shake.pad_friction, "finger pad lateral friction (reference 1.0)");
    v("restitution", shake.restitution, "object restitution (reference 0.1)");
    v("torsional_friction_m", shake.torsional_friction_m,
      "pad contact patch radius for torsional friction (m); 0 = off");
    v("pad_rolling_friction", shake.pad_rolling_friction,
      "pad rolling friction; any non-zero value switches on Bullet's torsional rows");
    v("object_rolling_friction", shake.object_rolling_friction,
      "object rolling friction (Bullet mixes it with the other body's friction)");
    v("object_spinning_friction", shake.object_spinning_friction,
      "object spinning friction (Bullet mixes it with the other body's friction)");
    v("finger_force_n", shake.finger_force_n, "motor force limit of each finger (N)");
    v("finger_mass_kg", shake.finger_mass_kg, "mass of each finger (kg)");
    v("closing_speed_mps", shake.closing_speed_mps, "finger closing speed (m/s)");
    v("timestep_s", shake.timestep_s, "simulation step (s); the step counts below are in these steps");
    v("solver_iterations", shake.solver_iterations, "constraint solver iterations per step");
    v("close_steps", shake.close_steps, "steps of closing");
    v("linear_shake_m", shake.linear_shake_m, "linear shake distance along the approach axis (m)");
    v("linear_steps", shake.linear_steps, "steps of each half of the linear shake");
    v("rotational_shake_deg", shake.rotational_shake_deg, "rotational shake angle about the approach axis (deg)");
    v("rotational_steps", shake.rotational_steps, "steps of each half of the rotational shake");
    v("linear2_steps", shake.linear2_steps, "steps of each half of the second, half-speed linear shake");
    v("hand_position_gain", shake.hand_position_gain,
      "0: the hand follows minimum-jerk shake paths exactly; > 0: constant-speed targets followed with this position "
      "gain per step (reference arm 0.01)");
    v("voxel_m", shake.voxel_m, "voxel edge of the object's collision shell (m)");
    v("min_opening_m", shake.min_opening_m, "pads closer than this count as closed on nothing (m)");
    v("max_slip_m", shake.max_slip_m, "object moved farther than this relative to the hand counts as lost (m)");
    v("max_angular_slip_rad", shake.max_angular_slip_rad,
      "object turned farther than this relative to the hand counts as lost (rad); 1e9 = off");
    v("hand", shake.hand,
      "what holds the fingers: floating (a kinematic hand on the shake path) or arm (the reference's Featherstone "
      "Panda under position control)");
    v("arm_position_gain", shake.arm_position_gain, "arm: pybullet positionGain of every joint motor (reference 0.01)");
    v("arm_velocity_gain", shake.arm_velocity_gain, "arm: pybullet velocityGain of every joint motor (reference 1.0)");
    v("arm_force_n", shake.arm_force_n, "arm: force (torque) limit of every joint motor (reference 250)");
    v("checkpoint_every", checkpoint_every, "grasps between partial saves inside an object");
    v("grasps", grasps, "whose grasps to test: ingest (the source's) or sample_grasps (sampled candidates)");
  }
  std::string Check() const;
};

LabelsRecord RelabelObject(const ObjectRecord& object, const ShakeTestOptions& options, class ThreadPool& pool,
                           LabelsRecord partial, int checkpoint_every,
                           const std::function<void(const LabelsRecord&)>& checkpoint,
                           const class CancellationToken* cancel);

// The recipe's relabel options (defaults where it has no relabel section), for stages that run
// the same shake test on other poses.
RelabelOptions RecipeRelabelOptions(const StageContext& context);

class RelabelStage : public StageWithOptions<RelabelOptions> {
 public:
  RelabelStage() : StageWithOptions({"relabel", {}, 1, "Bullet shake test of every grasp"}) {}
  std::vector<std::string> dependencies() const override {
    return options_.grasps == GraspSet::kSampleGrasps ? std::vector<std::string>{"sample_grasps", "ingest"}
                                                      : std::vector<std::string>{"ingest"};
  }
  bool parallel_items() const override { return false; }
  nlohmann::json RunItem(const StageContext& context, const StageItem& item) override;
  std::vector<std::string> OwnedPatterns() const override { return {"*.partial.h5"}; }
};

std::unique_ptr<Stage> MakeRelabelStage();

// Counts for the manifest and `ngdf inspect`: per phase, and the 2x2 table against FleX.
nlohmann::json SummarizeLabels(const LabelsRecord& labels);

}  // namespace ngdf
