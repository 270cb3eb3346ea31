// Depth images of a triangle mesh by z-buffer rasterisation, and back-projection to points.
#pragma once

#include <Eigen/Geometry>
#include <vector>

#include "core/clouds_file.h"
#include "core/mesh.h"
#include "core/random.h"

namespace ngdf {

// A camera at `distance` from `target`, placed as PyBullet's computeViewMatrixFromYawPitchRoll
// does (eye = target + Rz(yaw) Rx(pitch) (0, -distance, 0), up = z), in the OpenCV convention.
Eigen::Isometry3d LookAtCamera(const Eigen::Vector3d& target, double distance, double yaw_rad, double pitch_rad);

// A depth image stored only over the window the object projects into (the rest is empty), so a
// small object in a large image costs little.
struct DepthImage {
  int width = 0, height = 0;                       // the full image
  int u0 = 0, v0 = 0, window_w = 0, window_h = 0;  // the stored window
  std::vector<float> depth;                        // window, row-major: z in the camera frame (m); 0 = nothing hit
  std::vector<int32_t> face;                       // window: the face seen at each pixel, -1 where none
  size_t Index(int u, int v) const { return size_t(v - v0) * size_t(window_w) + size_t(u - u0); }
  bool InWindow(int u, int v) const { return u >= u0 && v >= v0 && u < u0 + window_w && v < v0 + window_h; }
  float at(int u, int v) const { return InWindow(u, v) ? depth[Index(u, v)] : 0.0f; }
  int32_t face_at(int u, int v) const { return InWindow(u, v) ? face[Index(u, v)] : -1; }
};

// Renders `mesh` (world frame). A pixel (u, v) samples the ray through image point (u, v),
// matching the back-projection X = (u - cx) z / fx used by BackProject. Triangles that reach
// behind the near plane are skipped; depths beyond the far plane are dropped.
DepthImage RenderDepth(const TriangleMesh& mesh, const CameraModel& camera);

struct SensorEffects {
  double depth_noise_m = 0.0;   // Gaussian sigma added to depth
  double dropout = 0.0;         // probability a valid pixel is lost
  double flying_pixel_m = 0.0;  // drop pixels whose 4-neighbour depth differs by more; 0 = off
};
void ApplySensorEffects(DepthImage& image, const SensorEffects& effects, Random& random);

// World-frame points of the valid pixels.
PointsF BackProject(const DepthImage& image, const CameraModel& camera);

}  // namespace ngdf
