// Schema "ngdf.manifest" (version 1): <workdir>/<stage>/manifest.json, the record of what a
// stage produced: its fingerprint and, per item, status, input hash, timing and summary.
#pragma once

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace ngdf {

enum class ItemStatus { kDone, kFailed };

struct ItemRecord {
  ItemStatus status = ItemStatus::kDone;
  uint64_t input_hash = 0;
  double seconds = 0.0;
  std::string error;       // for failed items
  nlohmann::json summary;  // stage-specific counts
  int attempts = 1;
  // Done items: the files written (relative to the stage folder) and the XXH3-64 of their bytes.
  std::map<std::string, uint64_t> outputs;
};

struct Manifest {
  std::string stage;
  std::string fingerprint;
  nlohmann::json fingerprint_inputs;  // what went into the fingerprint, for humans
  std::map<std::string, ItemRecord> items;
  std::string ngdf_version;

  nlohmann::json ToJson() const;
  static Manifest FromJson(const nlohmann::json& json, const std::filesystem::path& source);
};

// Reads <dir>/manifest.json (or an empty manifest when absent); throws InputError when corrupt.
Manifest ReadManifest(const std::filesystem::path& file);
void WriteManifest(const std::filesystem::path& file, const Manifest& manifest);
std::filesystem::path ManifestPath(const std::filesystem::path& stage_dir);
std::filesystem::path ShardManifestPath(const std::filesystem::path& stage_dir, int shard, int shards);

// The stage's manifest merged with the shard manifests that share its fingerprint (when the main
// one is absent or differs, the first shard's fingerprint wins). Done beats failed.
Manifest ReadMergedManifest(const std::filesystem::path& stage_dir, const std::string& expected_fingerprint);

}  // namespace ngdf
