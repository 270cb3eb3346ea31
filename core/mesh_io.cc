#include "core/mesh_io.h"

#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <assimp/Importer.hpp>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <mutex>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"

// Debian 12's assimp 5.2.5 is built with ASSIMP_BUILD_DEBUG: a malformed file can trip one of its
// internal asserts, whose handler calls abort() and so would end the whole run, not just fail
// that object (the mesh fuzz target found one in TriangulateProcess on a broken OFF file). This
// definition takes the place of the library's handler (ELF symbol interposition: the program's
// definition is found first) and turns the assert into an exception, which LoadMesh reports as
// that file's error.
namespace Assimp {
void aiAssertViolation(const char* expression, const char* file, int line);
void aiAssertViolation(const char* expression, const char* file, int line) {
  throw ngdf::InputError(std::string("assimp internal check failed: ") + expression + " (" + file + ":" +
                         std::to_string(line) + ")");
}
}  // namespace Assimp

namespace ngdf {
namespace fs = std::filesystem;

namespace {

// Assimp logs and carries on when an OBJ's material library is missing; we say so ourselves.
void CheckObjMaterials(const fs::path& path, std::vector<std::string>& warnings) {
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("mtllib", 0) != 0) continue;
    std::string name = line.substr(6);
    const size_t start = name.find_first_not_of(" \t");
    const size_t end = name.find_last_not_of(" \t\r");
    if (start == std::string::npos) continue;
    name = name.substr(start, end - start + 1);
    if (!fs::exists(path.parent_path() / name))
      warnings.push_back(path.string() + ": material file '" + name + "' not found (ignored)");
  }
}

void AppendNode(const aiScene* scene, const aiNode* node, std::vector<double>& positions,
                std::vector<int32_t>& indices) {
  for (unsigned m = 0; m < node->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[node->mMeshes[m]];
    const auto base = static_cast<int32_t>(positions.size() / 3);
    for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
      positions.push_back(mesh->mVertices[v].x);
      positions.push_back(mesh->mVertices[v].y);
      positions.push_back(mesh->mVertices[v].z);
    }
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines left after triangulation
      for (int k = 0; k < 3; ++k) indices.push_back(base + static_cast<int32_t>(face.mIndices[k]));
    }
  }
  for (unsigned c = 0; c < node->mNumChildren; ++c) AppendNode(scene, node->mChildren[c], positions, indices);
}

}  // namespace

MeshLoadResult LoadMesh(const fs::path& path, double scale) {
  if (!fs::exists(path)) throw InputError(path.string() + ": mesh file does not exist");
  if (!(scale > 0) || !std::isfinite(scale)) throw InputError(path.string() + ": mesh scale must be a positive number");
  MeshLoadResult result;
  std::string extension = path.extension().string();
  for (auto& ch : extension) ch = static_cast<char>(std::tolower(ch));
  if (extension == ".obj") CheckObjMaterials(path, result.warnings);

  // Assimp's default file system shares state between importers (a data race under the
  // thread sanitizer), so imports run one at a time; they are a small part of any stage.
  static std::mutex assimp_mutex;
  std::lock_guard<std::mutex> lock(assimp_mutex);
  Assimp::Importer importer;
  // Normals, UVs and colours are dropped so that JoinIdenticalVertices merges by position.
  importer.SetPropertyInteger(AI_CONFIG_PP_RVC_FLAGS, aiComponent_NORMALS | aiComponent_TEXCOORDS | aiComponent_COLORS |
                                                          aiComponent_TANGENTS_AND_BITANGENTS | aiComponent_MATERIALS);
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE, aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  const aiScene* scene = nullptr;
  try {
    scene = importer.ReadFile(path.string(), aiProcess_RemoveComponent | aiProcess_Triangulate |
                                                 aiProcess_JoinIdenticalVertices | aiProcess_PreTransformVertices |
                                                 aiProcess_SortByPType);
  } catch (const std::exception& e) {
    throw InputError(path.string() + ": assimp cannot read this mesh (" + e.what() + ")");
  }
  if (scene == nullptr || scene->mRootNode == nullptr)
    throw InputError(path.string() + ": assimp cannot read this mesh (" + importer.GetErrorString() + ")");

  std::vector<double> positions;
  std::vector<int32_t> indices;
  AppendNode(scene, scene->mRootNode, positions, indices);
  if (indices.empty()) throw InputError(path.string() + ": mesh has no triangles");

  TriangleMesh& mesh = result.mesh;
  mesh.vertices = Eigen::Map<Vertices>(positions.data(), static_cast<int64_t>(positions.size() / 3), 3) * scale;
  mesh.faces = Eigen::Map<Faces>(indices.data(), static_cast<int64_t>(indices.size() / 3), 3);
  if (!mesh.vertices.allFinite()) throw InputError(path.string() + ": mesh has non-finite vertex coordinates");
  result.merged_vertices = MergeDuplicateVertices(mesh);
  if (mesh.num_faces() == 0) throw InputError(path.string() + ": mesh has only degenerate triangles");
  return result;
}

void SaveMeshObj(const TriangleMesh& mesh, const fs::path& path) {
  std::ostringstream out;
  out << std::setprecision(17);
  for (int64_t v = 0; v < mesh.num_vertices(); ++v)
    out << "v " << mesh.vertices(v, 0) << ' ' << mesh.vertices(v, 1) << ' ' << mesh.vertices(v, 2) << '\n';
  for (int64_t f = 0; f < mesh.num_faces(); ++f)
    out << "f " << mesh.faces(f, 0) + 1 << ' ' << mesh.faces(f, 1) + 1 << ' ' << mesh.faces(f, 2) + 1 << '\n';
  WriteFileAtomic(path, out.str());
}

}  // namespace ngdf
