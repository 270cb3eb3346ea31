// Mesh files through assimp (OBJ, STL, PLY, OFF, DAE, glTF and whatever else assimp reads).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "geometry/mesh.h"

namespace ngdf {

struct MeshLoadResult {
  TriangleMesh mesh;                  // vertices x scale, duplicates merged, node transforms applied
  std::vector<std::string> warnings;  // e.g. a missing material file
  int64_t merged_vertices = 0;
};

// Throws InputError naming the file when it is missing, unreadable or has no triangles.
MeshLoadResult LoadMesh(const std::filesystem::path& path, double scale = 1.0);

// Plain OBJ (v/f lines), for exports and tests.
void SaveMeshObj(const TriangleMesh& mesh, const std::filesystem::path& path);

}  // namespace ngdf
