// `ngdf perceive` and `ngdf plan --capture`: a captured depth image or cloud in, the object's
// files out (perception/capture.h, the surface's SDF), and one reach-and-grasp planned for it.
#pragma once

#include <string>
#include <vector>

namespace ngdf {

struct CaptureArguments {
  std::string input;               // perceive: the depth image or cloud
  std::string intrinsics;          // --intrinsics CAMERA.json
  std::string out;                 // --out DIR (perceive); --capture DIR (plan)
  std::string reference_mesh;      // --reference-mesh MESH: the object's true mesh, registered by ICP
  bool registered_pose = false;    // plan --registered-pose: the field's object axes from that registration
  std::vector<std::string> model;  // plan --model FILE (repeatable: an ensemble)
  std::vector<std::string> set;    // KEY=VALUE of the perceive options or stages.plan.KEY=VALUE
};

int RunPerceive(const CaptureArguments& args);
int RunPlanCapture(const CaptureArguments& args);

}  // namespace ngdf
