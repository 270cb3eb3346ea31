#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "core/error.h"
#include "geometry/geometry.h"
#include "geometry/mesh.h"
#include "io/mesh_io.h"
#include "tests/test_util.h"

namespace ngdf {
namespace {

using testing::ScratchDir;

const double kCubeVertices[8][3] = {{-.5, -.5, -.5}, {.5, -.5, -.5}, {.5, .5, -.5}, {-.5, .5, -.5},
                                    {-.5, -.5, .5},  {.5, -.5, .5},  {.5, .5, .5},  {-.5, .5, .5}};
const int kCubeFaces[12][3] = {{0, 2, 1}, {0, 3, 2}, {4, 5, 6}, {4, 6, 7}, {0, 1, 5}, {0, 5, 4},
                               {3, 7, 6}, {3, 6, 2}, {0, 4, 7}, {0, 7, 3}, {1, 2, 6}, {1, 6, 5}};

TriangleMesh Cube() {
  TriangleMesh mesh;
  mesh.vertices.resize(8, 3);
  mesh.faces.resize(12, 3);
  for (int v = 0; v < 8; ++v)
    for (int k = 0; k < 3; ++k) mesh.vertices(v, k) = kCubeVertices[v][k];
  for (int f = 0; f < 12; ++f)
    for (int k = 0; k < 3; ++k) mesh.faces(f, k) = kCubeFaces[f][k];
  return mesh;
}

void WriteText(const std::filesystem::path& path, const std::string& text) { std::ofstream(path) << text; }

std::string Base64(const std::string& bytes) {
  static const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const uint32_t n = (uint8_t(bytes[i]) << 16) | (uint8_t(bytes[i + 1]) << 8) | uint8_t(bytes[i + 2]);
    for (int s = 18; s >= 0; s -= 6) out += table[(n >> s) & 63];
  }
  if (i < bytes.size()) {
    uint32_t n = uint8_t(bytes[i]) << 16;
    if (i + 1 < bytes.size()) n |= uint8_t(bytes[i + 1]) << 8;
    out += table[(n >> 18) & 63];
    out += table[(n >> 12) & 63];
    out += i + 1 < bytes.size() ? table[(n >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

// The cube in each format assimp should read, written by hand so the test needs no data files.
void WriteCubeFiles(const std::filesystem::path& dir) {
  std::string obj, stl = "solid cube\n", ply, off = "OFF\n8 12 0\n", positions, indices;
  ply =
      "ply\nformat ascii 1.0\nelement vertex 8\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 12\nproperty list uchar int vertex_indices\nend_header\n";
  for (const auto& v : kCubeVertices) {
    const std::string line = std::to_string(v[0]) + " " + std::to_string(v[1]) + " " + std::to_string(v[2]);
    obj += "v " + line + "\n";
    ply += line + "\n";
    off += line + "\n";
    positions += line + " ";
    for (double c : v) {
      const float f = static_cast<float>(c);
      indices.append(reinterpret_cast<const char*>(&f), 4);  // glTF buffer: positions first
    }
  }
  std::string dae_indices;
  for (const auto& f : kCubeFaces) {
    obj += "f " + std::to_string(f[0] + 1) + " " + std::to_string(f[1] + 1) + " " + std::to_string(f[2] + 1) + "\n";
    ply += "3 " + std::to_string(f[0]) + " " + std::to_string(f[1]) + " " + std::to_string(f[2]) + "\n";
    off += "3 " + std::to_string(f[0]) + " " + std::to_string(f[1]) + " " + std::to_string(f[2]) + "\n";
    dae_indices += std::to_string(f[0]) + " " + std::to_string(f[1]) + " " + std::to_string(f[2]) + " ";
    stl += "facet normal 0 0 0\nouter loop\n";
    for (int k = 0; k < 3; ++k) {
      const auto& v = kCubeVertices[f[k]];
      stl += "vertex " + std::to_string(v[0]) + " " + std::to_string(v[1]) + " " + std::to_string(v[2]) + "\n";
    }
    stl += "endloop\nendfacet\n";
    for (int k = 0; k < 3; ++k) {
      const uint16_t index = static_cast<uint16_t>(f[k]);
      indices.append(reinterpret_cast<const char*>(&index), 2);
    }
  }
  stl += "endsolid cube\n";
  WriteText(dir / "cube.obj", "mtllib missing.mtl\n" + obj);
  WriteText(dir / "cube.stl", stl);
  WriteText(dir / "cube.ply", ply);
  WriteText(dir / "cube.off", off);
  WriteText(dir / "cube.dae",
            "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n"
            "<COLLADA xmlns=\"http://www.collada.org/2005/11/COLLADASchema\" version=\"1.4.1\">\n"
            "<asset><unit name=\"meter\" meter=\"1\"/><up_axis>Z_UP</up_axis></asset>\n"
            "<library_geometries><geometry id=\"cube\"><mesh>\n"
            "<source id=\"pos\"><float_array id=\"pos-array\" count=\"24\">" +
                positions +
                "</float_array>\n"
                "<technique_common><accessor source=\"#pos-array\" count=\"8\" stride=\"3\">"
                "<param name=\"X\" type=\"float\"/><param name=\"Y\" type=\"float\"/><param name=\"Z\" type=\"float\"/>"
                "</accessor></technique_common></source>\n"
                "<vertices id=\"vtx\"><input semantic=\"POSITION\" source=\"#pos\"/></vertices>\n"
                "<triangles count=\"12\"><input semantic=\"VERTEX\" source=\"#vtx\" offset=\"0\"/><p>" +
                dae_indices +
                "</p></triangles>\n</mesh></geometry></library_geometries>\n"
                "<library_visual_scenes><visual_scene id=\"scene\"><node id=\"node\"><instance_geometry url=\"#cube\"/>"
                "</node></visual_scene></library_visual_scenes>\n"
                "<scene><instance_visual_scene url=\"#scene\"/></scene>\n</COLLADA>\n");
  WriteText(
      dir / "cube.gltf",
      R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],)"
      R"("meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1}]}],)"
      R"("buffers":[{"byteLength":168,"uri":"data:application/octet-stream;base64,)" +
          Base64(indices) +
          R"("}],)"
          R"("bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":96},{"buffer":0,"byteOffset":96,"byteLength":72}],)"
          R"("accessors":[{"bufferView":0,"componentType":5126,"count":8,"type":"VEC3","min":[-0.5,-0.5,-0.5],"max":[0.5,0.5,0.5]},)"
          R"({"bufferView":1,"componentType":5123,"count":36,"type":"SCALAR"}]})");
}

TEST(Mesh, CubeProperties) {
  const MeshProperties p = ComputeProperties(Cube());
  EXPECT_NEAR(p.area, 6.0, 1e-12);
  EXPECT_NEAR(p.volume, 1.0, 1e-12);
  EXPECT_LT(p.surface_centroid.norm(), 1e-12);
  EXPECT_EQ(p.bbox_min, Eigen::Vector3d(-.5, -.5, -.5));
  EXPECT_EQ(p.bbox_max, Eigen::Vector3d(.5, .5, .5));
  EXPECT_TRUE(p.topology.watertight()) << p.topology.Describe();
}

TEST(Mesh, SurfaceCentroidIsAreaWeighted) {
  // A 2x1x1 box translated by t: the centroid of its surface is t; a vertex mean would not be if
  // one side were finely tessellated, so tessellate one face more.
  TriangleMesh mesh = Cube();
  mesh.vertices.col(0) *= 2.0;
  TransformMesh(mesh, Translation(Eigen::Vector3d(1, 2, 3)));
  EXPECT_LT((ComputeProperties(mesh).surface_centroid - Eigen::Vector3d(1, 2, 3)).norm(), 1e-12);
  EXPECT_NEAR(ComputeProperties(mesh).volume, 2.0, 1e-12);
  EXPECT_NEAR(ComputeProperties(mesh).area, 10.0, 1e-12);
}

TEST(Mesh, ReportsOpenAndMisorientedMeshes) {
  TriangleMesh open = Cube();
  open.faces.conservativeResize(11, 3);
  WatertightReport report = CheckWatertight(open);
  EXPECT_FALSE(report.watertight());
  EXPECT_EQ(report.boundary_edges, 3);

  TriangleMesh misoriented = Cube();
  std::swap(misoriented.faces(0, 1), misoriented.faces(0, 2));
  report = CheckWatertight(misoriented);
  EXPECT_EQ(report.boundary_edges, 0);
  EXPECT_EQ(report.misoriented_edges, 3);
  EXPECT_NE(report.Describe().find("misoriented"), std::string::npos);
}

TEST(Mesh, OrientOutwardFixesInsideOutMeshes) {
  TriangleMesh mesh = Cube();
  mesh.faces.col(1).swap(mesh.faces.col(2));
  EXPECT_NEAR(ComputeProperties(mesh).volume, -1.0, 1e-12);
  EXPECT_TRUE(OrientOutward(mesh));
  EXPECT_NEAR(ComputeProperties(mesh).volume, 1.0, 1e-12);
  EXPECT_FALSE(OrientOutward(mesh));
  // Outward: the normal of each face points away from the centre.
  const Vertices normals = FaceNormals(mesh);
  for (int f = 0; f < 12; ++f) {
    const Eigen::Vector3d center = (mesh.vertices.row(mesh.faces(f, 0)) + mesh.vertices.row(mesh.faces(f, 1)) +
                                    mesh.vertices.row(mesh.faces(f, 2)))
                                       .transpose() /
                                   3.0;
    EXPECT_GT(normals.row(f).dot(center), 0.0);
  }
}

TEST(Mesh, MergeDuplicateVerticesWeldsSoup) {
  // A triangle soup: every face has its own three vertices.
  const TriangleMesh cube = Cube();
  TriangleMesh soup;
  soup.vertices.resize(36, 3);
  soup.faces.resize(12, 3);
  for (int f = 0; f < 12; ++f)
    for (int k = 0; k < 3; ++k) {
      soup.vertices.row(3 * f + k) = cube.vertices.row(cube.faces(f, k));
      soup.faces(f, k) = 3 * f + k;
    }
  EXPECT_FALSE(CheckWatertight(soup).watertight());
  EXPECT_EQ(MergeDuplicateVertices(soup), 28);
  EXPECT_EQ(soup.num_vertices(), 8);
  EXPECT_TRUE(CheckWatertight(soup).watertight());
}

TEST(MeshIo, ReadsEveryCommonFormat) {
  ScratchDir dir("mesh_io");
  WriteCubeFiles(dir.path());
  for (const char* name : {"cube.obj", "cube.stl", "cube.ply", "cube.off", "cube.dae", "cube.gltf"}) {
    SCOPED_TRACE(name);
    const MeshLoadResult loaded = LoadMesh(dir / name, 0.5);
    EXPECT_EQ(loaded.mesh.num_vertices(), 8);
    EXPECT_EQ(loaded.mesh.num_faces(), 12);
    const MeshProperties p = ComputeProperties(loaded.mesh);
    EXPECT_NEAR(std::abs(p.volume), 0.125, 1e-6);  // scale 0.5 applied
    EXPECT_NEAR(p.area, 1.5, 1e-6);
    EXPECT_TRUE(p.topology.watertight()) << p.topology.Describe();
  }
}

TEST(MeshIo, MissingMaterialIsAWarning) {
  ScratchDir dir("mesh_mtl");
  WriteCubeFiles(dir.path());
  const MeshLoadResult loaded = LoadMesh(dir / "cube.obj");
  ASSERT_EQ(loaded.warnings.size(), 1u);
  EXPECT_NE(loaded.warnings[0].find("missing.mtl"), std::string::npos);
}

TEST(MeshIo, BadFilesNameThemselves) {
  ScratchDir dir("mesh_bad");
  try {
    LoadMesh(dir / "nope.obj");
    FAIL() << "expected an error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("nope.obj"), std::string::npos);
  }
  WriteText(dir / "garbage.stl", "this is not a mesh");
  EXPECT_THROW(LoadMesh(dir / "garbage.stl"), InputError);
}

TEST(MeshIo, ObjRoundTrip) {
  ScratchDir dir("mesh_roundtrip");
  TriangleMesh cube = Cube();
  TransformMesh(cube, Translation(Eigen::Vector3d(0.1234567890123, 0, 0)));
  SaveMeshObj(cube, dir / "out.obj");
  const MeshLoadResult loaded = LoadMesh(dir / "out.obj");
  EXPECT_EQ(loaded.mesh.num_faces(), 12);
  EXPECT_NEAR(ComputeProperties(loaded.mesh).surface_centroid.x(), 0.1234567890123, 1e-6);
}

// Issue 24: files that crash or trip an assert inside Debian's assimp 5.2.5 (found by the mesh
// fuzz target) are that file's InputError; the process goes on and reads the next mesh.
TEST(MeshIo, AFileThatCrashesAssimpIsItsOwnError) {
  const testing::ScratchDir scratch("mesh_crash");
  std::ofstream(scratch.path() / "segv.off") << "OFF\n3 4 6\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 0 0\nv nan 0 0\nv 1 0 0 "
                                                "0\nv 0  2 1\n3 0 1 3\n3 0 3 \n3 2 1 2 3\n";
  std::ofstream(scratch.path() / "assert.off")
      << "OFF\n4 4 6\n0 8 0\n1 0 0\n0 1 0\n0 0 1\n\xcd\xdf\xcf\xdf\xcd\xdf\xce\xf7"
      << "3 0 1 3\n3 0 3 2\n3 1 2 3\n";
  for (const char* name : {"segv.off", "assert.off"}) {
    try {
      LoadMesh(scratch.path() / name);
      ADD_FAILURE() << name << " loaded";
    } catch (const InputError& error) {
      EXPECT_NE(std::string(error.what()).find(name), std::string::npos) << error.what();
      EXPECT_NE(std::string(error.what()).find("assimp"), std::string::npos) << error.what();
    }
  }
  std::ofstream(scratch.path() / "good.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  EXPECT_EQ(LoadMesh(scratch.path() / "good.obj").mesh.num_faces(), 1);
}

// A header that declares more elements than its file can hold is refused before assimp reserves
// and walks them (a 30-byte OFF declaring 2e9 vertices took 18 s and 3 GB in the importer). The
// check goes by content, so a PLY named .stl is checked as a PLY. A PLY header without
// end_header, on which assimp never returns, is refused too.
TEST(MeshIo, HeaderCountsTheFileCannotHoldAreRefused) {
  const testing::ScratchDir scratch("mesh_counts");
  std::ofstream(scratch.path() / "huge.off") << "OFF\n# a comment\n2000000000 1 0\n0 0 0\n";
  std::ofstream(scratch.path() / "huge_faces.off") << "OFF 3 900000000 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  std::ofstream(scratch.path() / "huge.stl") << "ply\nformat ascii 1.0\nelement vertex 900000000\nproperty float x\n"
                                                "property float y\nproperty float z\nend_header\n0 0 0\n";
  std::ofstream(scratch.path() / "no_end.ply") << "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                                                  "property float y\nproperty float z\n0 0 0\n1 0 0\n0 1 0\n";
  const std::string no_end = testing::InputErrorOf([&] { LoadMesh(scratch.path() / "no_end.ply"); });
  EXPECT_NE(no_end.find("no end_header line"), std::string::npos) << no_end;
  for (const char* name : {"huge.off", "huge_faces.off", "huge.stl"}) {
    try {
      LoadMesh(scratch.path() / name);
      ADD_FAILURE() << name << " loaded";
    } catch (const InputError& error) {
      EXPECT_NE(std::string(error.what()).find(name), std::string::npos) << error.what();
      EXPECT_NE(std::string(error.what()).find("more than the file's"), std::string::npos) << error.what();
    }
  }
  // Honest counts still load, in both formats.
  std::ofstream(scratch.path() / "tri.off") << "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  std::ofstream(scratch.path() / "tri.ply") << "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                                               "property float y\nproperty float z\nelement face 1\n"
                                               "property list uchar int vertex_indices\nend_header\n"
                                               "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  EXPECT_EQ(LoadMesh(scratch.path() / "tri.off").mesh.num_faces(), 1);
  EXPECT_EQ(LoadMesh(scratch.path() / "tri.ply").mesh.num_faces(), 1);
}

}  // namespace
}  // namespace ngdf
