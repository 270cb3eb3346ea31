// Which Bullet positives to keep: those whose two finger contacts have opposing surface normals
// (cosine <= -0.98), which raised NGDF's level-set success (paper, Table I).
// Optionally (robust_offsets > 0, off by default) it also keeps only positives that still pass
// the shake test (physics/shake.h) when moved by small random offsets: a planner lands near a
// grasp, not on it, and a positive that holds only at its exact pose teaches a level set that
// fails a few millimetres away.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "geometry/mesh.h"

namespace ngdf {

class CancellationToken;
class MeshQueries;
class ThreadPool;
struct ShakeTestOptions;

struct FilterOptions {
  double max_cosine = -0.98;                 // keep when cos(normal_+x, normal_-x) <= this
  int pad_rays = 3;                          // rays per pad: a pad_rays x pad_rays grid over the pad face
  double pad_half_y_m = 0.007;               // grid extent across the finger
  double pad_half_z_m = 0.02;                // grid extent along the finger
  int robust_offsets = 0;                    // shake tests of offset copies per positive; 0 = the paper's filter only
  double robust_position_sigma_m = 0.0025;   // Gaussian offset of the position, per axis
  double robust_rotation_sigma_rad = 0.025;  // Gaussian rotation vector, per axis
  double robust_min_held = 1.0;              // fraction of the offset copies that must pass to keep a positive

  template <class V>
  void Visit(V& v) {
    v("max_cosine", max_cosine, "keep a positive when the cosine between its contact normals is at most this");
    v("pad_rays", pad_rays, "rays per pad side: an N x N grid over the pad face (1 = the pad centre only)");
    v("pad_half_y_m", pad_half_y_m, "half extent of the ray grid across the finger (m)");
    v("pad_half_z_m", pad_half_z_m, "half extent of the ray grid along the finger (m)");
    v("robust_offsets", robust_offsets,
      "shake-test this many randomly offset copies of each kept positive (relabel's options) and keep it only if "
      "enough pass; 0 = off (the paper's filter)");
    v("robust_position_sigma_m", robust_position_sigma_m, "per-axis Gaussian sigma of an offset copy's position (m)");
    v("robust_rotation_sigma_rad", robust_rotation_sigma_rad,
      "per-axis Gaussian sigma of an offset copy's rotation vector (rad)");
    v("robust_min_held", robust_min_held,
      "fraction of the offset copies that must pass the shake test to keep a positive");
  }
  std::string Check() const;
};

struct ContactCheck {
  bool contact = false;                   // both pads reach the surface
  Eigen::Vector3d points[2], normals[2];  // +x pad, -x pad
  double cosine = 1.0;
};

// From the open pose, rays from each pad along the closing axis; the first hit of each side
// (the point the closing pad meets first) gives that side's contact and normal.
ContactCheck CheckContacts(const MeshQueries& mesh, const Eigen::Isometry3d& object_from_grasp,
                           const FilterOptions& options);

// The robustness test's offset copy `trial` of grasp `grasp_index`: its draws depend only on
// (seed, grasp_index, trial), so the kept set does not depend on threads or order.
Eigen::Isometry3d OffsetGrasp(const Eigen::Isometry3d& object_from_grasp, const FilterOptions& options, uint64_t seed,
                              int64_t grasp_index, int trial);
// For each grasp, how many of its robust_offsets offset copies pass the shake test. Throws
// Cancelled when `cancel` is set part way.
std::vector<int32_t> CountOffsetsHeld(const TriangleMesh& mesh, const std::vector<Eigen::Isometry3d>& object_from_grasp,
                                      const std::vector<int32_t>& grasp_index, const FilterOptions& options,
                                      const ShakeTestOptions& shake, uint64_t seed, ThreadPool& pool,
                                      const CancellationToken* cancel = nullptr);

}  // namespace ngdf
