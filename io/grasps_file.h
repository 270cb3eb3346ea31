// Schemas of grasp sets written by stages:
//  "ngdf.grasps" (v1): the candidate grasps of an object (sample_grasps), with their contacts.
//  "ngdf.valid_grasps" (v1): the positives that pass the contact-normal filter (filter).
// Documented in docs/formats.md.
#pragma once

#include <Eigen/Geometry>
#include <filesystem>
#include <string>
#include <vector>

namespace ngdf {

inline constexpr const char* kGraspsSchema = "ngdf.grasps";
inline constexpr const char* kValidGraspsSchema = "ngdf.valid_grasps";

struct GraspsRecord {
  std::string object_id;
  std::string source;                                // "sampled" or "ingest"
  std::vector<Eigen::Isometry3d> object_from_grasp;  // ACRONYM convention, object frame
  std::vector<Eigen::Vector3d> contacts;             // 2 per grasp (sampled): the antipodal pair
};

struct ValidGraspsRecord {
  std::string object_id;
  std::vector<int32_t> grasp_index;  // into the relabelled grasps
  std::vector<Eigen::Isometry3d> object_from_grasp;
  std::vector<Eigen::Vector3d> contacts;  // 2 per grasp: +x pad, -x pad
  std::vector<Eigen::Vector3d> normals;   // 2 per grasp: outward surface normals there
  std::vector<double> cosine;             // between the two normals
  std::vector<int32_t> offsets_held;      // robustness test: offset copies that passed (empty when off)
  int64_t positives = 0, no_contact = 0, rejected = 0;
  int64_t not_robust = 0;  // passed the normal test, failed the robustness test
};

void WriteGraspsFile(const std::filesystem::path& path, const GraspsRecord& record);
GraspsRecord ReadGraspsFile(const std::filesystem::path& path);
void WriteValidGraspsFile(const std::filesystem::path& path, const ValidGraspsRecord& record);
ValidGraspsRecord ReadValidGraspsFile(const std::filesystem::path& path);

}  // namespace ngdf
