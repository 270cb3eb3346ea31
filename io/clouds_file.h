// Schema "ngdf.clouds" (version 1): the rendered partial clouds of one object, written by the
// render stage, read by training and embedding. Documented in docs/formats.md.
#pragma once

#include <Eigen/Geometry>
#include <filesystem>
#include <string>
#include <vector>

#include "geometry/camera.h"
#include "geometry/farthest_point_sampling.h"

namespace ngdf {

inline constexpr const char* kCloudsSchema = "ngdf.clouds";
inline constexpr int kCloudsSchemaVersion = 1;

struct CloudSample {
  PointsF points;                    // (P, 3), network frame: origin at the cloud mean, world axes
  std::vector<int8_t> camera_index;  // which camera saw each point
  Eigen::Isometry3d world_from_object = Eigen::Isometry3d::Identity();
  Eigen::Vector3d cloud_mean = Eigen::Vector3d::Zero();  // in the world (= world_from_network)
  int attempts = 1;                                      // draws needed to see enough points
  int merged_points = 0;                                 // points of the 4 views before sampling
  PointsF full_cloud;                                    // merged cloud in the world; empty unless kept
  // Render augmentations for encoder pretraining (identity by default; stored only when set):
  // the mesh was scaled by diag(object_scale) in its own frame before placement, so the object
  // the cloud shows is world_from_object * diag(object_scale); the camera rig was turned by
  // world_from_rig about the object's position (camera c at world_from_rig * cameras[c]).
  Eigen::Vector3d object_scale = Eigen::Vector3d::Ones();
  Eigen::Matrix3d world_from_rig = Eigen::Matrix3d::Identity();
  bool Augmented() const { return object_scale != Eigen::Vector3d::Ones() || !world_from_rig.isIdentity(0); }
};

struct CloudsRecord {
  std::string object_id;
  std::string object_file;  // the ingest output rendered, relative to this file's folder
  std::string source;       // a captured cloud's input file ("" for a rendered one; attribute only when set)
  std::vector<CameraModel> cameras;
  std::vector<CloudSample> samples;
};

void WriteCloudsFile(const std::filesystem::path& path, const CloudsRecord& record);
CloudsRecord ReadCloudsFile(const std::filesystem::path& path);
// Throws InputError naming `path` when a sample was rendered with a scaled mesh: grasps and
// query labels are of the unscaled object, so fields must not train or plan on such clouds.
void CheckUnscaledClouds(const CloudsRecord& record, const std::filesystem::path& path);

}  // namespace ngdf
