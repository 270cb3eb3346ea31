// Captured depth in: a depth image (.npy float32/float64 metres or uint16 with a scale, 16-bit
// PNG in millimetres with a scale), the camera's intrinsics in the JSON layout of the shared
// captures, and the back-projection of the valid pixels into the camera frame (OpenCV axes: x
// right, y down, z forward; metres).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "geometry/farthest_point_sampling.h"

namespace ngdf {

// {"intrinsics_matrix": [[fx, 0, cx], [0, fy, cy], [0, 0, 1]], "depth_shape": [rows, cols],
//  "depth_units": "metres" | "millimetres", optional "depth_scale" (metres per stored unit,
//  overriding depth_units), optional "frame"}.
struct CameraIntrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  int rows = 0, cols = 0;
  double depth_scale = 1.0;  // metres per stored unit of an integer depth image
  std::string frame;
};
CameraIntrinsics ReadCameraFile(const std::filesystem::path& path);

struct CapturedDepth {
  int rows = 0, cols = 0;
  std::vector<float> metres;  // row-major; 0 or not finite: no reading
  float at(int row, int col) const { return metres[size_t(row) * size_t(cols) + size_t(col)]; }
  int64_t ValidPixels() const;
};

// .npy (C or Fortran order; float32, float64 as metres, uint16 times `integer_scale`) or .png
// (16-bit single channel times `integer_scale`). Errors name the file and what was expected.
CapturedDepth LoadDepthImage(const std::filesystem::path& path, double integer_scale = 1e-3);
// The same, checked against the camera (its shape, and its depth_scale for integer images).
CapturedDepth LoadDepthImage(const std::filesystem::path& path, const CameraIntrinsics& camera);

// Every valid pixel (finite, > 0) back-projected, in image order; `pixels` gets each point's
// row-major pixel index when not null.
PointsF BackProject(const CapturedDepth& depth, const CameraIntrinsics& camera, std::vector<int64_t>* pixels = nullptr);

}  // namespace ngdf
