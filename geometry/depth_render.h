// Depth images of a triangle mesh by z-buffer rasterisation, and back-projection to points.
#pragma once

#include <Eigen/Geometry>
#include <vector>

#include "core/random.h"
#include "geometry/camera.h"
#include "geometry/farthest_point_sampling.h"
#include "geometry/mesh.h"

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

// A depth camera's errors (structured light and time of flight alike, in the simple forms of
// Nguyen et al. 2012 for the Kinect and of the RealSense depth-quality notes):
struct SensorEffects {
  double depth_noise_m = 0.0;              // Gaussian sigma added to depth, at any depth
  double dropout = 0.0;                    // probability a valid pixel is lost
  double flying_pixel_m = 0.0;             // drop pixels whose 4-neighbour depth differs by more; 0 = off
  double depth_noise_per_m2 = 0.0;         // more sigma growing with depth squared: sigma += this * z^2
  double grazing_dropout = 0.0;            // loss probability at 90 deg incidence, rising linearly from...
  double grazing_start_deg = 60.0;         // ...this angle between the view ray and the surface normal
  double depth_quantization_per_m2 = 0.0;  // 1/z rounded to multiples of this: depth steps of about this * z^2
                                           // (a disparity's steps: subpixel / (fx * baseline))
  bool any() const;
};
// `incidence`: per stored pixel, |cos| of the angle between the view ray and the seen face's
// normal (IncidenceCosines); needed only for grazing_dropout. Each valid pixel draws the same
// numbers whatever the other effects are (two, and a third with grazing_dropout).
void ApplySensorEffects(DepthImage& image, const SensorEffects& effects, Random& random,
                        const std::vector<float>* incidence = nullptr);
// Per stored pixel of `image` (rendered from `mesh` placed by `camera_from_mesh`), the |cos| of
// the angle between its view ray and the normal of the face it sees (0 where nothing was hit).
std::vector<float> IncidenceCosines(const DepthImage& image, const TriangleMesh& mesh,
                                    const Eigen::Isometry3d& camera_from_mesh, const CameraModel& camera);

// World-frame points of the valid pixels.
PointsF BackProject(const DepthImage& image, const CameraModel& camera);

}  // namespace ngdf
