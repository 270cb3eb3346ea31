// Watertight mug, bottle and bowl meshes of realistic size, generated from a seed, so the demo
// and the tests need no download.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "geometry/mesh.h"

namespace ngdf {

// Revolves a closed profile of (radius, z) points about z. The first and last points must lie
// on the axis (radius 0); the others must have radius > 0. The result is closed and manifold.
TriangleMesh RevolveProfile(const std::vector<Eigen::Vector2d>& profile, int segments);

// A tube of radius `tube_radius` along a circular arc in the xz-plane (centre, radius, angles
// in radians from +x toward +z), closed by flat caps.
TriangleMesh ArcTube(const Eigen::Vector3d& center, double arc_radius, double tube_radius, double angle_begin,
                     double angle_end, int arc_segments, int tube_segments);

void AppendMesh(TriangleMesh& target, const TriangleMesh& part);

// kind: "mug" (a cup with a handle: two closed, touching components), "bottle", "bowl".
// Dimensions vary by about +-15% with the seed; the base sits on z = 0, axis along z.
TriangleMesh MakeProceduralObject(const std::string& kind, uint64_t seed, int segments);
const std::vector<std::string>& ProceduralKinds();

}  // namespace ngdf
