#include "geometry/mesh.h"

#include <algorithm>
#include <map>
#include <sstream>
#include <tuple>
#include <unordered_map>
#include <vector>

namespace ngdf {

std::string WatertightReport::Describe() const {
  std::ostringstream out;
  if (watertight()) {
    out << "watertight";
  } else {
    out << "not watertight (" << boundary_edges << " boundary, " << nonmanifold_edges << " non-manifold, "
        << misoriented_edges << " misoriented edges)";
  }
  if (degenerate_faces > 0) out << ", " << degenerate_faces << " degenerate faces";
  return out.str();
}

WatertightReport CheckWatertight(const TriangleMesh& mesh) {
  WatertightReport report;
  // Undirected edge -> (uses in the a<b direction, uses in the other direction).
  std::vector<std::tuple<int32_t, int32_t, int8_t>> edges;
  edges.reserve(static_cast<size_t>(mesh.num_faces()) * 3);
  for (int64_t f = 0; f < mesh.num_faces(); ++f) {
    const auto face = mesh.faces.row(f);
    if (face(0) == face(1) || face(1) == face(2) || face(0) == face(2)) {
      ++report.degenerate_faces;
      continue;
    }
    const Eigen::Vector3d a = mesh.vertices.row(face(0)), b = mesh.vertices.row(face(1)),
                          c = mesh.vertices.row(face(2));
    if ((b - a).cross(c - a).squaredNorm() == 0.0) ++report.degenerate_faces;
    for (int k = 0; k < 3; ++k) {
      const int32_t u = face(k), v = face((k + 1) % 3);
      edges.emplace_back(std::min(u, v), std::max(u, v), u < v ? 1 : 0);
    }
  }
  std::sort(edges.begin(), edges.end());
  for (size_t i = 0; i < edges.size();) {
    size_t j = i;
    int forward = 0;
    while (j < edges.size() && std::get<0>(edges[j]) == std::get<0>(edges[i]) &&
           std::get<1>(edges[j]) == std::get<1>(edges[i])) {
      forward += std::get<2>(edges[j]);
      ++j;
    }
    const size_t uses = j - i;
    if (uses == 1)
      ++report.boundary_edges;
    else if (uses > 2)
      ++report.nonmanifold_edges;
    else if (forward != 1)
      ++report.misoriented_edges;
    i = j;
  }
  return report;
}

MeshProperties ComputeProperties(const TriangleMesh& mesh) {
  MeshProperties props;
  if (mesh.num_vertices() > 0) {
    props.bbox_min = mesh.vertices.colwise().minCoeff().transpose();
    props.bbox_max = mesh.vertices.colwise().maxCoeff().transpose();
  }
  Eigen::Vector3d weighted = Eigen::Vector3d::Zero();
  for (int64_t f = 0; f < mesh.num_faces(); ++f) {
    const Eigen::Vector3d a = mesh.vertices.row(mesh.faces(f, 0)), b = mesh.vertices.row(mesh.faces(f, 1)),
                          c = mesh.vertices.row(mesh.faces(f, 2));
    const double area = 0.5 * (b - a).cross(c - a).norm();
    props.area += area;
    weighted += area * (a + b + c) / 3.0;
    props.volume += a.dot(b.cross(c)) / 6.0;
  }
  if (props.area > 0) props.surface_centroid = weighted / props.area;
  props.topology = CheckWatertight(mesh);
  return props;
}

Vertices FaceNormals(const TriangleMesh& mesh) {
  Vertices normals(mesh.num_faces(), 3);
  for (int64_t f = 0; f < mesh.num_faces(); ++f) {
    const Eigen::Vector3d a = mesh.vertices.row(mesh.faces(f, 0)), b = mesh.vertices.row(mesh.faces(f, 1)),
                          c = mesh.vertices.row(mesh.faces(f, 2));
    const Eigen::Vector3d n = (b - a).cross(c - a);
    const double length = n.norm();
    normals.row(f) = length > 0 ? Eigen::RowVector3d((n / length).transpose()) : Eigen::RowVector3d::Zero();
  }
  return normals;
}

int64_t MergeDuplicateVertices(TriangleMesh& mesh) {
  const int64_t before = mesh.num_vertices();
  std::map<std::tuple<double, double, double>, int32_t> first_at;
  std::vector<int32_t> remap(static_cast<size_t>(before));
  for (int64_t v = 0; v < before; ++v) {
    const auto key = std::make_tuple(mesh.vertices(v, 0), mesh.vertices(v, 1), mesh.vertices(v, 2));
    const auto [it, inserted] = first_at.emplace(key, static_cast<int32_t>(v));
    remap[static_cast<size_t>(v)] = it->second;
  }
  std::vector<Eigen::Matrix<int32_t, 1, 3>> kept;
  kept.reserve(static_cast<size_t>(mesh.num_faces()));
  for (int64_t f = 0; f < mesh.num_faces(); ++f) {
    Eigen::Matrix<int32_t, 1, 3> face;
    for (int k = 0; k < 3; ++k) face(k) = remap[static_cast<size_t>(mesh.faces(f, k))];
    if (face(0) != face(1) && face(1) != face(2) && face(0) != face(2)) kept.push_back(face);
  }
  // Compact: keep used vertices in their original order.
  std::vector<int32_t> new_index(static_cast<size_t>(before), -1);
  for (const auto& face : kept)
    for (int k = 0; k < 3; ++k) new_index[static_cast<size_t>(face(k))] = 0;
  int32_t next = 0;
  for (auto& index : new_index)
    if (index == 0) index = next++;
  Vertices vertices(next, 3);
  for (int64_t v = 0; v < before; ++v)
    if (new_index[static_cast<size_t>(v)] >= 0) vertices.row(new_index[static_cast<size_t>(v)]) = mesh.vertices.row(v);
  Faces faces(static_cast<int64_t>(kept.size()), 3);
  for (size_t f = 0; f < kept.size(); ++f)
    for (int k = 0; k < 3; ++k) faces(static_cast<int64_t>(f), k) = new_index[static_cast<size_t>(kept[f](k))];
  mesh.vertices = std::move(vertices);
  mesh.faces = std::move(faces);
  return before - mesh.num_vertices();
}

bool OrientOutward(TriangleMesh& mesh) {
  const MeshProperties props = ComputeProperties(mesh);
  if (!props.topology.watertight() || props.volume >= 0) return false;
  mesh.faces.col(1).swap(mesh.faces.col(2));
  return true;
}

void TransformMesh(TriangleMesh& mesh, const Eigen::Isometry3d& new_from_old) {
  for (int64_t v = 0; v < mesh.num_vertices(); ++v)
    mesh.vertices.row(v) = (new_from_old * mesh.vertices.row(v).transpose()).transpose();
}

}  // namespace ngdf
