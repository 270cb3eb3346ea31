// A picture of one planned reach-and-grasp: front (x-z) and top (x-y) orthographic views in the
// robot's base frame of the object's mesh, the cloud the planner saw, and the arm's collision
// spheres at several waypoints (lighter early, darker late; the last one green or red).
#pragma once

#include <Eigen/Geometry>
#include <filesystem>
#include <string>
#include <vector>

#include "geometry/mesh.h"
#include "io/clouds_file.h"

namespace ngdf {

struct ReachPicture {
  std::string title;
  TriangleMesh mesh;                                  // in the base frame
  std::vector<Eigen::Vector3d> cloud;                 // base frame
  std::vector<std::vector<Eigen::Vector4d>> spheres;  // per drawn waypoint: centre (base), radius
  bool success = false;
};

// The picture of a plan for `cloud` (its world the base frame): the object's mesh moved by the
// cloud's world_from_object, the cloud's points, and the robot's spheres at the drawn waypoints.
ReachPicture ReachPictureOf(const std::string& title, const TriangleMesh& object_mesh, const CloudSample& cloud,
                            std::vector<std::vector<Eigen::Vector4d>> spheres, bool success);

void WriteReachPicturePng(const std::filesystem::path& path, const ReachPicture& picture);

}  // namespace ngdf
