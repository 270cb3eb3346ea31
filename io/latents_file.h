// Schema "ngdf.latents" (version 1): the frozen encoder's latent of every rendered cloud of one
// object, in the order of its ngdf.clouds samples. Written by the embed stage.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace ngdf {

inline constexpr const char* kLatentsSchema = "ngdf.latents";
inline constexpr int kLatentsSchemaVersion = 1;

struct LatentsRecord {
  std::string object_id;
  std::string encoder_stamp;   // the pretrain stamp of the encoder used
  int64_t latent_dim = 0;      // 3 x channels: (c0x, c0y, c0z, c1x, ...), each 3-vector in the cloud's network frame
  std::vector<float> latents;  // (S, latent_dim)
  int64_t samples() const { return latent_dim > 0 ? static_cast<int64_t>(latents.size()) / latent_dim : 0; }
};

void WriteLatentsFile(const std::filesystem::path& path, const LatentsRecord& record);
LatentsRecord ReadLatentsFile(const std::filesystem::path& path);

}  // namespace ngdf
