// A collision model with volume that keeps cavities: the voxels a mesh's surface passes
// through, merged along x into boxes. Unlike convex hulls it does not fill a mug's inside, and
// unlike a triangle mesh its walls have thickness, so fingers cannot tunnel through them.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "geometry/mesh.h"

namespace ngdf {

struct ShellBox {
  Eigen::Vector3d center;
  Eigen::Vector3d half_extents;
};

// Boxes covering every voxel (edge `voxel_m`) that the surface touches, in the mesh frame.
std::vector<ShellBox> VoxelShell(const TriangleMesh& mesh, double voxel_m);

}  // namespace ngdf
