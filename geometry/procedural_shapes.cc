#include "geometry/procedural_shapes.h"

#include <cmath>

#include "core/error.h"
#include "core/random.h"

namespace ngdf {

TriangleMesh RevolveProfile(const std::vector<Eigen::Vector2d>& profile, int segments) {
  const int m = static_cast<int>(profile.size());
  NGDF_CHECK(m >= 3 && segments >= 3, "profile needs 3 points and 3 segments");
  NGDF_CHECK(profile.front().x() == 0 && profile.back().x() == 0, "profile must start and end on the axis");
  const int rings = m - 2;
  TriangleMesh mesh;
  mesh.vertices.resize(2 + rings * segments, 3);
  mesh.vertices.row(0) = Eigen::RowVector3d(0, 0, profile.front().y());
  mesh.vertices.row(1) = Eigen::RowVector3d(0, 0, profile.back().y());
  auto ring_vertex = [&](int ring, int s) { return 2 + ring * segments + (s % segments); };
  for (int ring = 0; ring < rings; ++ring) {
    const Eigen::Vector2d p = profile[static_cast<size_t>(ring + 1)];
    NGDF_CHECK(p.x() > 0, "profile points between the ends must have radius > 0");
    for (int s = 0; s < segments; ++s) {
      const double angle = 2.0 * M_PI * s / segments;
      mesh.vertices.row(ring_vertex(ring, s)) =
          Eigen::RowVector3d(p.x() * std::cos(angle), p.x() * std::sin(angle), p.y());
    }
  }
  std::vector<Eigen::Vector3i> faces;
  for (int s = 0; s < segments; ++s) faces.emplace_back(0, ring_vertex(0, s + 1), ring_vertex(0, s));
  for (int ring = 0; ring + 1 < rings; ++ring) {
    for (int s = 0; s < segments; ++s) {
      const int a = ring_vertex(ring, s), b = ring_vertex(ring, s + 1);
      const int c = ring_vertex(ring + 1, s), d = ring_vertex(ring + 1, s + 1);
      faces.emplace_back(a, b, d);
      faces.emplace_back(a, d, c);
    }
  }
  for (int s = 0; s < segments; ++s) faces.emplace_back(1, ring_vertex(rings - 1, s), ring_vertex(rings - 1, s + 1));
  mesh.faces.resize(static_cast<int64_t>(faces.size()), 3);
  for (size_t f = 0; f < faces.size(); ++f) mesh.faces.row(static_cast<int64_t>(f)) = faces[f].transpose();
  return mesh;
}

TriangleMesh ArcTube(const Eigen::Vector3d& center, double arc_radius, double tube_radius, double angle_begin,
                     double angle_end, int arc_segments, int tube_segments) {
  TriangleMesh mesh;
  const int rings = arc_segments + 1;
  mesh.vertices.resize(rings * tube_segments + 2, 3);
  for (int i = 0; i < rings; ++i) {
    const double t = angle_begin + (angle_end - angle_begin) * i / arc_segments;
    const Eigen::Vector3d radial(std::cos(t), 0, std::sin(t));
    const Eigen::Vector3d axis_point = center + arc_radius * radial;
    for (int j = 0; j < tube_segments; ++j) {
      const double phi = 2.0 * M_PI * j / tube_segments;
      const Eigen::Vector3d offset = tube_radius * (std::cos(phi) * radial + std::sin(phi) * Eigen::Vector3d::UnitY());
      mesh.vertices.row(i * tube_segments + j) = (axis_point + offset).transpose();
    }
  }
  const int cap_begin = rings * tube_segments, cap_end = cap_begin + 1;
  mesh.vertices.row(cap_begin) =
      (center + arc_radius * Eigen::Vector3d(std::cos(angle_begin), 0, std::sin(angle_begin))).transpose();
  mesh.vertices.row(cap_end) =
      (center + arc_radius * Eigen::Vector3d(std::cos(angle_end), 0, std::sin(angle_end))).transpose();
  std::vector<Eigen::Vector3i> faces;
  auto v = [&](int i, int j) { return i * tube_segments + (j % tube_segments); };
  for (int i = 0; i < arc_segments; ++i) {
    for (int j = 0; j < tube_segments; ++j) {
      faces.emplace_back(v(i, j), v(i + 1, j), v(i + 1, j + 1));
      faces.emplace_back(v(i, j), v(i + 1, j + 1), v(i, j + 1));
    }
  }
  for (int j = 0; j < tube_segments; ++j) {
    faces.emplace_back(cap_begin, v(0, j), v(0, j + 1));
    faces.emplace_back(cap_end, v(arc_segments, j + 1), v(arc_segments, j));
  }
  mesh.faces.resize(static_cast<int64_t>(faces.size()), 3);
  for (size_t f = 0; f < faces.size(); ++f) mesh.faces.row(static_cast<int64_t>(f)) = faces[f].transpose();
  return mesh;
}

void AppendMesh(TriangleMesh& target, const TriangleMesh& part) {
  const int64_t base = target.num_vertices();
  Vertices vertices(base + part.num_vertices(), 3);
  vertices << target.vertices, part.vertices;
  Faces faces(target.num_faces() + part.num_faces(), 3);
  faces << target.faces, (part.faces.array() + static_cast<int32_t>(base)).matrix();
  target.vertices = std::move(vertices);
  target.faces = std::move(faces);
}

const std::vector<std::string>& ProceduralKinds() {
  static const std::vector<std::string> kinds{"mug", "bottle", "bowl"};
  return kinds;
}

namespace {

// A closed cup-like shell: outer wall from the base to the rim, inner wall back down.
std::vector<Eigen::Vector2d> ShellProfile(const std::vector<Eigen::Vector2d>& outer, double wall, double bottom) {
  std::vector<Eigen::Vector2d> profile{Eigen::Vector2d(0, 0)};
  for (const auto& p : outer) profile.push_back(p);
  // Inner wall: the outer wall moved inward by `wall`, walked from the rim down.
  for (auto it = outer.rbegin(); it != outer.rend(); ++it) {
    const double r = it->x() - wall;
    const double z = std::max(it->y(), bottom);
    if (r > 1e-3) profile.emplace_back(r, z);
  }
  profile.emplace_back(0, bottom);
  return profile;
}

}  // namespace

TriangleMesh MakeProceduralObject(const std::string& kind, uint64_t seed, int segments) {
  Random random(seed, 0x50524f43);  // "PROC"
  auto vary = [&](double value) { return value * random.Uniform(0.85, 1.15); };
  if (kind == "bottle") {
    const double radius = vary(0.034), height = vary(0.22), neck = vary(0.013);
    const double body = 0.62 * height, shoulder = 0.2 * height;
    std::vector<Eigen::Vector2d> profile{{0, 0}, {radius - 0.004, 0}, {radius, 0.004}, {radius, body}};
    for (int i = 1; i <= 8; ++i) {
      const double t = i / 8.0;
      profile.emplace_back(neck + (radius - neck) * std::cos(t * M_PI / 2), body + shoulder * std::sin(t * M_PI / 2));
    }
    profile.emplace_back(neck, height - 0.003);
    profile.emplace_back(neck - 0.003, height);
    profile.emplace_back(0, height);
    return RevolveProfile(profile, segments);
  }
  if (kind == "bowl") {
    const double radius = vary(0.08), height = vary(0.06), foot = 0.45 * radius, wall = 0.005;
    std::vector<Eigen::Vector2d> outer;
    for (int i = 0; i <= 12; ++i) {
      const double t = i / 12.0 * M_PI / 2;
      outer.emplace_back(foot + (radius - foot) * std::sin(t), height * (1 - std::cos(t)));
    }
    return RevolveProfile(ShellProfile(outer, wall, wall), segments);
  }
  if (kind == "mug") {
    const double radius = vary(0.041), height = vary(0.095), wall = 0.005;
    std::vector<Eigen::Vector2d> outer{{radius - 0.003, 0}, {radius, 0.003}, {radius, height}};
    TriangleMesh mesh = RevolveProfile(ShellProfile(outer, wall, 0.007), segments);
    // Handle: a half ring on +x whose ends sink into the wall.
    const double arc = 0.32 * height, tube = 0.006;
    const Eigen::Vector3d center(radius - 0.5 * wall, 0, 0.5 * height);
    AppendMesh(mesh, ArcTube(center, arc, tube, -M_PI / 2, M_PI / 2, 24, 12));
    return mesh;
  }
  throw InputError("procedural kind '" + kind + "' is not one of mug, bottle, bowl");
}

}  // namespace ngdf
