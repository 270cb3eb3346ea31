// PNG previews for people: depth images, point clouds. OpenCV stays inside previews.cc.
#pragma once

#include <filesystem>
#include <vector>

#include "geometry/depth_render.h"
#include "geometry/gripper.h"
#include "geometry/mesh.h"
#include "io/clouds_file.h"

namespace ngdf {

// The views side by side, depth colour-mapped over each view's range, black where empty.
void WriteDepthPreview(const std::vector<DepthImage>& views, const std::filesystem::path& png);

// Three orthographic projections (top x-y, front x-z, side y-z) of a cloud, coloured by camera.
void WriteCloudPreview(const PointsF& points, const std::vector<int8_t>& camera_index,
                       const std::filesystem::path& png);

// The mesh from three sides (orthographic, object frame) with the hand's palm and finger boxes
// drawn at each grasp: green where `success` is 1, red where 0, grey where it is empty.
void WriteGraspPreview(const TriangleMesh& mesh, const std::vector<Eigen::Isometry3d>& object_from_grasp,
                       const std::vector<int8_t>& success, const std::filesystem::path& png);

}  // namespace ngdf
