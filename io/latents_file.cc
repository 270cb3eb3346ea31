#include "io/latents_file.h"

#include "core/error.h"
#include "io/hdf5_file.h"
#include "io/schema.h"

namespace ngdf {

void WriteLatentsFile(const std::filesystem::path& path, const LatentsRecord& r) {
  H5File file = CreateSchemaFile(path, kLatentsSchema, kLatentsSchemaVersion);
  file.SetAttribute("", "object_id", r.object_id);
  file.SetAttribute("", "encoder_stamp", r.encoder_stamp);
  file.Write<float>("latents", r.latents, {static_cast<uint64_t>(r.samples()), static_cast<uint64_t>(r.latent_dim)});
}

LatentsRecord ReadLatentsFile(const std::filesystem::path& path) {
  NGDF_CHECK_INPUT(std::filesystem::exists(path), path.string() << ": no such latents file (run the embed stage)");
  const H5File file = OpenSchemaFile(path, kLatentsSchema, kLatentsSchemaVersion);
  LatentsRecord r;
  r.object_id = file.GetStringAttribute("", "object_id");
  r.encoder_stamp = file.GetStringAttribute("", "encoder_stamp");
  Shape shape;
  r.latents = file.Read<float>("latents", &shape);
  NGDF_CHECK_INPUT(shape.size() == 2, path.string() << ": latents must be (S, D)");
  r.latent_dim = static_cast<int64_t>(shape[1]);
  return r;
}

}  // namespace ngdf
