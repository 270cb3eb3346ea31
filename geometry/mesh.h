// Triangle meshes in metres and their properties. No file formats here (see mesh_io.h).
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <string>

namespace ngdf {

using Vertices = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
using Faces = Eigen::Matrix<int32_t, Eigen::Dynamic, 3, Eigen::RowMajor>;

struct TriangleMesh {
  Vertices vertices;
  Faces faces;
  int64_t num_vertices() const { return vertices.rows(); }
  int64_t num_faces() const { return faces.rows(); }
};

// Edge topology of a mesh. Watertight = closed (no boundary edge), edge-manifold (no edge on
// more than two faces) and consistently oriented (each edge traversed once in each direction).
struct WatertightReport {
  int64_t boundary_edges = 0;     // used by one face
  int64_t nonmanifold_edges = 0;  // used by three or more faces
  int64_t misoriented_edges = 0;  // two faces traverse it in the same direction
  int64_t degenerate_faces = 0;   // zero area or repeated vertex
  bool watertight() const { return boundary_edges == 0 && nonmanifold_edges == 0 && misoriented_edges == 0; }
  std::string Describe() const;
};

struct MeshProperties {
  Eigen::Vector3d surface_centroid = Eigen::Vector3d::Zero();  // area-weighted
  Eigen::Vector3d bbox_min = Eigen::Vector3d::Zero();
  Eigen::Vector3d bbox_max = Eigen::Vector3d::Zero();
  double area = 0.0;
  double volume = 0.0;  // signed, by the divergence theorem; meaningful when watertight
  WatertightReport topology;
};

MeshProperties ComputeProperties(const TriangleMesh& mesh);
WatertightReport CheckWatertight(const TriangleMesh& mesh);

// Unit normals by the right-hand rule (zero rows for degenerate faces).
Vertices FaceNormals(const TriangleMesh& mesh);

// Merges vertices at identical positions, drops faces that became degenerate and vertices no face
// uses. Returns the number of vertices removed.
int64_t MergeDuplicateVertices(TriangleMesh& mesh);

// For a watertight mesh with negative volume, reverses every face so normals point outward.
// Returns true if it flipped. Leaves non-watertight meshes untouched (their inside is undefined).
bool OrientOutward(TriangleMesh& mesh);

void TransformMesh(TriangleMesh& mesh, const Eigen::Isometry3d& new_from_old);

}  // namespace ngdf
