// Fuzz target: the mesh loader (io/mesh_io.h: assimp, then ngdf's checks and repairs) on a file
// of any of the formats the ingest stage meets. The first byte chooses the extension; the rest is
// the file. The loaded mesh must be finite, with in-range triangle indices.
#include "io/mesh_io.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const char* kExtensions[] = {".obj", ".stl", ".ply", ".off"};
  ngdf::fuzz::ByteReader in(data, size);
  const char* extension = kExtensions[in.Byte() % 4];
  const std::string bytes = in.Rest();
  const auto path = ngdf::fuzz::WriteScratch(std::string("mesh") + extension,
                                             reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
  ngdf::fuzz::ExpectOnlyNgdfErrors("mesh", [&] {
    const ngdf::MeshLoadResult loaded = ngdf::LoadMesh(path);
    const auto& mesh = loaded.mesh;
    if (!mesh.vertices.allFinite()) {
      std::fprintf(stderr, "mesh: non-finite vertices were returned\n");
      std::abort();
    }
    if (mesh.faces.size() > 0 && (mesh.faces.minCoeff() < 0 || mesh.faces.maxCoeff() >= mesh.vertices.rows())) {
      std::fprintf(stderr, "mesh: a face index is out of range\n");
      std::abort();
    }
  });
  return 0;
}
