// The ACRONYM grasp file (its own schema, read only): grasps/transforms (N, 4, 4) in the mesh
// frame, optional grasps/qualities/flex/object_in_gripper (N,), object/file (the mesh path,
// relative to the dataset root), object/scale, optional object/mass and object/friction.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace ngdf {

struct AcronymGrasps {
  int64_t grasps_in_file = 0;                      // N, before max_grasps
  std::vector<Eigen::Isometry3d> mesh_from_grasp;  // the first min(N, max_grasps), rotations projected to SO(3)
  std::vector<int8_t> flex_labels;                 // (same count) 1 = FleX success; empty when absent
  std::string mesh_file;                           // object/file as written
  double scale = 1;
  std::optional<double> mass_kg, friction;
};

// Reads the file; InputError naming the file and dataset for a wrong shape, a non-rigid transform
// (beyond rigid_tolerance), a label count that differs from N, a scale that is not a positive
// number, or a mass / friction that is not finite and >= 0. max_grasps <= 0 reads all.
AcronymGrasps ReadAcronymGrasps(const std::filesystem::path& path, int64_t max_grasps, double rigid_tolerance);

// object/file alone (for input hashes), without reading the grasps.
std::string ReadAcronymMeshFile(const std::filesystem::path& path);

// object/file resolved under root; InputError if it leaves the root (absolute or "..").
std::filesystem::path AcronymMeshPath(const std::filesystem::path& grasp_file, const std::filesystem::path& root,
                                      const std::string& mesh_file);

}  // namespace ngdf
