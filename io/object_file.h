// Schema "ngdf.object" (version 1): one ingested object, written by the ingest stage and read by
// every later stage. Documented in docs/formats.md.
#pragma once

#include <Eigen/Geometry>
#include <filesystem>
#include <string>
#include <vector>

#include "geometry/mesh.h"
#include "io/schema.h"

namespace ngdf {

inline constexpr const char* kObjectSchema = "ngdf.object";
inline constexpr int kObjectSchemaVersion = 1;

struct ObjectRecord {
  std::string object_id;      // e.g. the ACRONYM grasp-file stem
  std::string category;       // "Mug", "" when unknown
  std::string source;         // acronym | meshes | procedural
  std::string source_mesh;    // path of the original mesh ("" for procedural)
  std::string source_grasps;  // path of the original grasp file ("")
  double scale = 1.0;         // original mesh units -> metres
  double mass_kg = 0.0;       // from the source, 0 when unknown
  double friction = 1.0;
  TriangleMesh mesh;          // metres, object frame: origin at the area-weighted surface centroid
  MeshProperties properties;  // of `mesh`, in the object frame
  // The scaled original mesh frame from the object frame (a translation by the centroid).
  Eigen::Isometry3d mesh_from_object = Eigen::Isometry3d::Identity();
  std::vector<Eigen::Isometry3d> object_from_grasp;  // ACRONYM hand convention
  std::vector<int8_t> source_labels;                 // FleX object_in_gripper, or empty
};

void WriteObjectFile(const std::filesystem::path& path, const ObjectRecord& record);
// Checks the schema name and version; throws InputError naming the file otherwise.
ObjectRecord ReadObjectFile(const std::filesystem::path& path);

}  // namespace ngdf
