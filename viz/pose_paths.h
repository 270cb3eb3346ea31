// Pictures of gripper-pose paths over an object: two orthographic views (front x-z, top x-y)
// of the mesh, each path's positions as a polyline, and hand outlines at its start and end.
#pragma once

#include <Eigen/Geometry>
#include <filesystem>
#include <string>
#include <vector>

#include "geometry/mesh.h"

namespace ngdf {

struct PosePath {
  std::vector<Eigen::Isometry3d> object_from_wrist;  // ACRONYM hand convention
  bool success = false;                              // end outline green when true, red otherwise
};

void WritePosePathsPng(const std::filesystem::path& path, const std::string& title, const TriangleMesh& mesh,
                       const std::vector<PosePath>& paths);

}  // namespace ngdf
