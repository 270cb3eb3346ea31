// A capture in, the object out: a depth image (with its camera file) or a camera-frame cloud
// (.pcd, .ply) is segmented (perception/segmentation.h), farthest-point sampled for the encoder,
// placed in the robot's base frame, and given a surface (perception/surface.h). For a capture
// the "object frame" of the stage files is the camera frame: the object's own pose is unknown.
#pragma once

#include <Eigen/Geometry>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "geometry/mesh.h"
#include "io/clouds_file.h"
#include "perception/depth_image.h"
#include "perception/segmentation.h"
#include "perception/surface.h"

namespace ngdf {

struct PerceiveOptions {
  SegmentOptions segment;
  SurfaceOptions surface;
  // The camera in the robot's base frame, 16 numbers of a row-major 4 x 4 (OpenCV camera axes).
  // Empty: the base frame's z is the table's normal, the camera looks across the table along the
  // horizontal direction of the render stage's first camera (yaw camera_yaw_deg), and the
  // object's cloud mean sits at object_position, as the Table II objects do.
  std::vector<double> base_from_camera;
  std::vector<double> object_position{0.5, 0.0, 0.5};
  double camera_yaw_deg = 45;
  int64_t seed = 0;  // the first point of the farthest point sampling is drawn from it

  template <class V>
  void Visit(V& v) {
    segment.Visit(v);
    surface.Visit(v);
    v("base_from_camera", base_from_camera,
      "the camera in the robot's base frame, a row-major 4 x 4 (16 numbers); [] = placed from the table plane and "
      "object_position");
    v("object_position", object_position, "where the cloud mean goes in the base frame when base_from_camera is []");
    v("camera_yaw_deg", camera_yaw_deg,
      "when base_from_camera is []: the camera looks along the horizontal direction of a render camera of this yaw");
    v("seed", seed, "seed of the farthest point sampling's first point");
  }
  std::string Check(const std::string& prefix = "") const;
};

struct Capture {
  std::string source;           // the input file
  PointsF camera_points;        // camera frame (of the first view), metres
  bool has_image = false;       // the first view is a depth image: the pixels below are set
  CameraIntrinsics camera;      // the first view's camera file (or zeros for a cloud file)
  std::vector<int64_t> pixels;  // per point: its row-major pixel in the first view, -1 for other views
  PointsF viewpoints;           // several views: per point, its camera's centre in the first camera's frame
  int views = 1;
};

// A depth image (.npy, .png) with `camera_file`, or a cloud (.pcd, .ply) in the camera frame.
// For a depth image without a camera file, <stem without _depth>_camera.json beside it is used.
// A .json file merges several views in the first one's camera frame:
//   {"views": [{"depth": "a_depth.npy", "camera": "a_camera.json"},
//              {"depth": "b_depth.npy", "camera": "b_camera.json", "first_from_camera": [16 numbers]},
//              {"cloud": "c.pcd", "first_from_camera": [...]}]}
// (paths relative to the file; first_from_camera row-major, identity when absent).
Capture LoadCapture(const std::filesystem::path& input, const std::filesystem::path& camera_file = {});

// A capture's name: its file's stem without "_depth" (NAME_depth.npy -> NAME).
std::string CaptureName(const std::filesystem::path& input);
// The camera file a depth image takes by default: NAME_camera.json beside it ("" for a cloud or
// a views file, which need none).
std::filesystem::path CameraFileBeside(const std::filesystem::path& input);

struct Perception {
  Segmentation segmentation;
  Eigen::Isometry3d base_from_camera = Eigen::Isometry3d::Identity();
  CloudSample sample;    // world = the base frame; world_from_object = base_from_camera
  TriangleMesh surface;  // camera frame
  SurfaceSummary surface_summary;
  double seconds_segment = 0, seconds_sample = 0, seconds_surface = 0;
};

// Throws InputError (naming the capture) when a step finds nothing usable.
Perception Perceive(const Capture& capture, const PerceiveOptions& options);

// DIR/object.pcd (the kept points, camera frame, binary PCD), DIR/cloud.h5 (schema ngdf.clouds,
// one sample, the capture as its source), DIR/surface.obj (camera frame) and DIR/perceive.png
// (for depth images: the depth, each point's fate, the sampled cloud).
void WritePerception(const std::filesystem::path& dir, const Capture& capture, const Perception& perception);

// Perceives one capture into `dir`: WritePerception's files, DIR/sdf.h5 (the surface's signed
// distance grid) and DIR/perceive.json (the options as `options_json` records them, the
// segmentation's and surface's counts), whose content it returns. The file holds the
// steps' seconds only when `timings_in_file` (the stage keeps its files reproducible to the byte
// and puts the seconds in its manifest).
nlohmann::json PerceiveInto(const std::filesystem::path& dir, const Capture& capture, const PerceiveOptions& options,
                            const nlohmann::json& options_json, bool timings_in_file, Perception* perception = nullptr);

}  // namespace ngdf
