// A pinhole depth camera: its image, intrinsics, depth range and pose in the world.
#pragma once

#include <Eigen/Geometry>

namespace ngdf {

struct CameraModel {
  int width = 640;
  int height = 480;
  double fx = 450, fy = 450, cx = 320, cy = 240;
  double near_m = 0.5, far_m = 6.0;
  // OpenCV convention: x right, y down, z forward (the viewing direction).
  Eigen::Isometry3d world_from_camera = Eigen::Isometry3d::Identity();
};

}  // namespace ngdf
