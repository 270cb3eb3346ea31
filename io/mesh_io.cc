#include "io/mesh_io.h"

#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <fcntl.h>
#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <assimp/Importer.hpp>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <mutex>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/thread_pool.h"
#include "io/forked_child.h"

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

// A mesh header's element counts against the file's size. assimp's OFF and PLY readers reserve
// and walk every element a header declares, present or not: a 30-byte OFF file declaring 2e9
// vertices took 18 s and 3 GB in the importer (the mesh fuzz target's timeout). Every element
// needs at least one byte per value (binary) and more in ASCII, so a count the file cannot hold
// is refused before the import. Checked by content, as assimp falls back to content signatures.
void CheckDeclaredCounts(const fs::path& path) {
  std::error_code error;
  const auto bytes = fs::file_size(path, error);
  if (error) return;  // unreadable: assimp's own reader names it
  const auto file_size = static_cast<double>(bytes);
  std::ifstream in(path, std::ios::binary);
  std::string head(1 << 16, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<size_t>(in.gcount()));
  std::istringstream header(head);
  std::string first;
  header >> first;
  auto refuse = [&](const std::string& what, double count) {
    std::ostringstream message;
    message << path.string() << ": the header declares " << std::setprecision(15) << count << ' ' << what
            << ", more than the file's " << static_cast<uint64_t>(file_size) << " bytes can hold";
    throw InputError(message.str());
  };
  std::string extension = path.extension().string();
  for (auto& ch : extension) ch = static_cast<char>(std::tolower(ch));
  // assimp picks its reader by the extension first, then by content.
  if (first.compare(0, 3, "ply") == 0 || extension == ".ply") {
    // element NAME COUNT, then its property lines, up to end_header.
    std::string line, name;
    double count = 0, needed = 0;
    int properties = 0;
    bool ended = false;
    auto close_element = [&] {
      if (count > 0) needed += count * std::max(properties, 1);
      if (needed > file_size) refuse("'" + name + "' elements (with the elements before them)", count);
    };
    while (std::getline(header, line)) {
      std::istringstream words(line);
      std::string keyword;
      words >> keyword;
      if (keyword == "element") {
        close_element();
        count = 0;
        properties = 0;
        words >> name >> count;
        if (!words || !std::isfinite(count) || count < 0) count = 0;
      } else if (keyword == "property") {
        ++properties;
      } else if (keyword == "end_header") {
        ended = true;
        break;
      }
    }
    // assimp's PLY reader never returns on a header without end_header (found by the mesh fuzz
    // target's 10-minute run): refused here, within the first 64 KiB as every real header is.
    if (!ended) throw InputError(path.string() + ": the PLY header has no end_header line in its first 64 KiB");
    close_element();
  } else if (first.size() >= 3 && first.compare(first.size() - 3, 3, "OFF") == 0) {
    // [n]OFF, then (comments allowed) [dimension] vertices faces edges.
    std::vector<double> numbers;
    const size_t wanted = first.find('n') != std::string::npos ? 3 : 2;
    std::string word;
    while (numbers.size() < wanted && header >> word) {
      if (word[0] == '#') {
        std::string rest;
        std::getline(header, rest);
        continue;
      }
      char* end = nullptr;
      const double value = std::strtod(word.c_str(), &end);
      if (end == word.c_str() || !std::isfinite(value)) return;  // assimp's own reader names it
      numbers.push_back(value);
    }
    if (numbers.size() < wanted) return;
    const double vertices = numbers[wanted - 2], faces = numbers[wanted - 1];
    if (vertices > 0 && vertices * 3 > file_size) refuse("vertices", vertices);
    if (faces > 0 && vertices * 3 + faces * 2 > file_size) refuse("faces (with the vertices)", faces);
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

struct ImportedGeometry {
  std::vector<double> positions;  // x, y, z per vertex, node transforms applied
  std::vector<int32_t> indices;   // three per triangle
};

// assimp's import and the walk of its scene, in this process. Throws InputError.
ImportedGeometry ImportWithAssimp(const fs::path& path) {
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
  ImportedGeometry geometry;
  AppendNode(scene, scene->mRootNode, geometry.positions, geometry.indices);
  return geometry;
}

bool WriteAll(int fd, const void* data, size_t size) {
  const char* p = static_cast<const char*>(data);
  while (size > 0) {
    const ssize_t n = ::write(fd, p, size);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    p += n;
    size -= static_cast<size_t>(n);
  }
  return true;
}

// The child's side: the import, sent back as [ok byte][u64 n][n bytes]...: on success the
// positions' and the indices' bytes, on failure the message.
[[noreturn]] void ImportInChild(const fs::path& path, int fd) {
  // The parent's handlers (Ctrl-C cancellation, a sanitizer's or fuzzer's crash reports) are not
  // the child's: a crash or an interrupt ends the child, and the parent reports it.
  IsolateForkedChild([] { ::_exit(1); });  // a sanitizer's report: exit 1, as its default
  for (int signal : {SIGINT, SIGTERM}) std::signal(signal, SIG_DFL);
  FaultPoint("mesh_import");  // NGDF_FAULT_KILL_AT=mesh_import:1 (NGDF_FAULT_SIGNAL=STOP: assimp hangs)
  uint8_t ok = 0;
  std::string message;
  ImportedGeometry geometry;
  try {
    geometry = ImportWithAssimp(path);
    ok = 1;
  } catch (const std::exception& e) {
    message = e.what();
  } catch (...) {
    message = path.string() + ": assimp failed on this mesh";
  }
  auto send = [&](const void* data, uint64_t bytes) { return WriteAll(fd, &bytes, 8) && WriteAll(fd, data, bytes); };
  bool sent = WriteAll(fd, &ok, 1);
  if (ok)
    sent = sent && send(geometry.positions.data(), geometry.positions.size() * sizeof(double)) &&
           send(geometry.indices.data(), geometry.indices.size() * sizeof(int32_t));
  else
    sent = sent && send(message.data(), message.size());
  ::_exit(sent ? 0 : 1);
}

// Reads the child's answer until it closes the pipe. kTimedOut when the deadline passes first,
// kCancelled when SIGTERM/SIGINT asks the process to stop (checked every 100 ms, so a run stops
// within seconds even while assimp hangs on one file).
enum class ChildAnswer { kClosed, kTimedOut, kCancelled };

ChildAnswer ReadUntilClosed(int fd, std::string& bytes, int timeout_seconds) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(timeout_seconds);
  char buffer[1 << 16];
  for (;;) {
    if (GlobalCancellation().IsCancelled()) return ChildAnswer::kCancelled;
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) return ChildAnswer::kTimedOut;
    pollfd poll_fd{fd, POLLIN, 0};
    const int ready = ::poll(&poll_fd, 1, static_cast<int>(std::min<int64_t>(left.count(), 100)));
    if (ready < 0 && errno == EINTR) continue;
    if (ready == 0) continue;                    // the next slice (the deadline is checked above)
    if (ready < 0) return ChildAnswer::kClosed;  // poll failed: what came so far is parsed (and found short)
    const ssize_t n = ::read(fd, buffer, sizeof(buffer));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return ChildAnswer::kClosed;
    bytes.append(buffer, static_cast<size_t>(n));
  }
}

// Splits the child's answer; an InputError carries the child's own message.
ImportedGeometry ParseAnswer(const std::string& bytes, const fs::path& path) {
  size_t pos = 1;
  auto next = [&](std::string& out) {
    uint64_t size = 0;
    if (bytes.size() < pos + 8) return false;
    std::memcpy(&size, bytes.data() + pos, 8);
    pos += 8;
    if (bytes.size() - pos < size) return false;
    out = bytes.substr(pos, size);
    pos += size;
    return true;
  };
  std::string first, second;
  if (bytes.empty() || !next(first)) throw Error(path.string() + ": the mesh import sent back a truncated answer");
  if (bytes[0] != 1) throw InputError(first);
  if (!next(second)) throw Error(path.string() + ": the mesh import sent back a truncated answer");
  ImportedGeometry geometry;
  geometry.positions.resize(first.size() / sizeof(double));
  if (!geometry.positions.empty())
    std::memcpy(geometry.positions.data(), first.data(), geometry.positions.size() * sizeof(double));
  geometry.indices.resize(second.size() / sizeof(int32_t));
  if (!geometry.indices.empty())
    std::memcpy(geometry.indices.data(), second.data(), geometry.indices.size() * sizeof(int32_t));
  return geometry;
}

// assimp can crash or hang on a malformed file (the mesh fuzz target found a SEGV in Debian's
// 5.2.5 on an OFF file whose faces name missing vertices), which would end the whole run, not
// just that object. So the import runs in a forked child that sends the geometry back through a
// pipe; a child that dies or takes longer than the timeout is that file's InputError. glibc keeps
// malloc usable in the child of a multithreaded parent, and the child touches nothing else.
ImportedGeometry ImportIsolated(const fs::path& path, int timeout_seconds) {
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) throw Error(path.string() + ": cannot make a pipe for the mesh import");
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    throw Error(path.string() + ": cannot fork for the mesh import: " + std::strerror(errno));
  }
  if (pid == 0) {
    ::close(fds[0]);
    ImportInChild(path, fds[1]);
  }
  ::close(fds[1]);
  std::string bytes;
  const ChildAnswer answer = ReadUntilClosed(fds[0], bytes, timeout_seconds);
  ::close(fds[0]);
  if (answer != ChildAnswer::kClosed) ::kill(pid, SIGKILL);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {}
  if (answer == ChildAnswer::kCancelled) GlobalCancellation().ThrowIfCancelled();
  if (answer == ChildAnswer::kTimedOut)
    throw InputError(path.string() + ": assimp did not finish reading this mesh in " + std::to_string(timeout_seconds) +
                     " s (killed)");
  if (WIFSIGNALED(status))
    throw InputError(path.string() + ": assimp crashed reading this mesh (" + strsignal(WTERMSIG(status)) +
                     "); the file is malformed");
  return ParseAnswer(bytes, path);
}

constexpr int kMeshImportTimeoutSeconds = 600;

// NGDF_MESH_IMPORT_FORK=1 always forks (the fuzz runs: their only other thread is libFuzzer's
// memory monitor), =0 never does (to debug assimp in place); otherwise as ForkedChildrenAreSafe.
bool ImportInAChild() { return ForkedChildrenAreSafe("NGDF_MESH_IMPORT_FORK"); }

}  // namespace

MeshLoadResult LoadMesh(const fs::path& path, double scale) {
  if (!fs::exists(path)) throw InputError(path.string() + ": mesh file does not exist");
  CheckNotSpecialFile(path, "a mesh file");
  if (!(scale > 0) || !std::isfinite(scale)) throw InputError(path.string() + ": mesh scale must be a positive number");
  MeshLoadResult result;
  std::string extension = path.extension().string();
  for (auto& ch : extension) ch = static_cast<char>(std::tolower(ch));
  if (extension == ".obj") CheckObjMaterials(path, result.warnings);
  CheckDeclaredCounts(path);

  ImportedGeometry geometry;
  if (ImportInAChild()) {
    // Each child costs about 60 ms on a small OBJ: assimp's OBJ reader zero-fills a 16 MiB
    // buffer, which in a fresh child is 4,096 page faults (1.5 ms in-process). Children share
    // nothing, so imports run in parallel.
    geometry = ImportIsolated(path, kMeshImportTimeoutSeconds);
  } else {
    // assimp's default file system shares state between importers (a data race under the thread
    // sanitizer), so in-process imports run one at a time.
    static std::mutex assimp_mutex;
    std::lock_guard<std::mutex> lock(assimp_mutex);
    geometry = ImportWithAssimp(path);
  }
  std::vector<double>& positions = geometry.positions;
  std::vector<int32_t>& indices = geometry.indices;
  if (indices.empty()) throw InputError(path.string() + ": mesh has no triangles");
  const auto vertex_count = static_cast<int64_t>(positions.size() / 3);
  for (int32_t index : indices)
    if (index < 0 || index >= vertex_count)
      throw InputError(path.string() + ": a face names vertex " + std::to_string(index) + " of " +
                       std::to_string(vertex_count));

  TriangleMesh& mesh = result.mesh;
  mesh.vertices = Eigen::Map<Vertices>(positions.data(), vertex_count, 3) * scale;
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
