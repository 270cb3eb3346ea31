#include "pipeline/manifest.h"

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/hash.h"

namespace ngdf {
namespace fs = std::filesystem;

nlohmann::json Manifest::ToJson() const {
  nlohmann::json json;
  json["schema"] = "ngdf.manifest";
  json["schema_version"] = 1;
  json["stage"] = stage;
  json["fingerprint"] = fingerprint;
  json["fingerprint_inputs"] = fingerprint_inputs;
  json["ngdf_version"] = ngdf_version;
  nlohmann::json items_json = nlohmann::json::object();
  int done = 0, failed = 0;
  for (const auto& [id, item] : items) {
    nlohmann::json entry;
    entry["status"] = item.status == ItemStatus::kDone ? "done" : "failed";
    entry["input_hash"] = HexDigest(item.input_hash);
    entry["seconds"] = item.seconds;
    entry["attempts"] = item.attempts;
    if (!item.error.empty()) entry["error"] = item.error;
    if (!item.summary.is_null()) entry["summary"] = item.summary;
    if (!item.outputs.empty()) {
      nlohmann::json outputs = nlohmann::json::object();
      for (const auto& [file, hash] : item.outputs) outputs[file] = HexDigest(hash);
      entry["outputs"] = outputs;
    }
    items_json[id] = entry;
    (item.status == ItemStatus::kDone ? done : failed) += 1;
  }
  json["counts"] = {{"done", done}, {"failed", failed}};
  json["items"] = items_json;
  return json;
}

namespace {

// Up to 16 hexadecimal digits, or an InputError naming the file and what held the text.
uint64_t ParseHash(const std::string& text, const fs::path& source, const std::string& what) {
  size_t used = 0;
  uint64_t value = 0;
  try {
    value = std::stoull(text, &used, 16);
  } catch (const std::exception&) {
    used = 0;
  }
  if (text.empty() || text.size() > 16 || used != text.size())
    throw InputError(source.string() + ": " + what + " '" + text + "', expected up to 16 hexadecimal digits");
  return value;
}

}  // namespace

Manifest Manifest::FromJson(const nlohmann::json& json, const fs::path& source) {
  Manifest m;
  try {
    if (json.value("schema", "") != "ngdf.manifest") throw InputError(source.string() + ": not an ngdf manifest");
    m.stage = json.at("stage").get<std::string>();
    m.fingerprint = json.at("fingerprint").get<std::string>();
    m.fingerprint_inputs = json.value("fingerprint_inputs", nlohmann::json());
    m.ngdf_version = json.value("ngdf_version", "");
    for (const auto& [id, entry] : json.at("items").items()) {
      ItemRecord item;
      item.status = entry.at("status").get<std::string>() == "done" ? ItemStatus::kDone : ItemStatus::kFailed;
      item.input_hash =
          ParseHash(entry.at("input_hash").get<std::string>(), source, "item '" + id + "' has input_hash");
      item.seconds = entry.value("seconds", 0.0);
      item.attempts = entry.value("attempts", 1);
      item.error = entry.value("error", "");
      if (entry.contains("summary")) item.summary = entry["summary"];
      if (entry.contains("outputs"))
        for (const auto& [file, hash] : entry["outputs"].items())
          item.outputs[file] =
              ParseHash(hash.get<std::string>(), source, "item '" + id + "' output '" + file + "' has hash");
      m.items[id] = item;
    }
  } catch (const nlohmann::json::exception& e) {
    throw InputError(source.string() + ": corrupt manifest (" + e.what() + ")");
  }
  return m;
}

fs::path ManifestPath(const fs::path& stage_dir) { return stage_dir / "manifest.json"; }

fs::path ShardManifestPath(const fs::path& stage_dir, int shard, int shards) {
  return stage_dir / ("manifest.shard-" + std::to_string(shard) + "-of-" + std::to_string(shards) + ".json");
}

Manifest ReadManifest(const fs::path& file) {
  if (!fs::exists(file)) return Manifest{};
  nlohmann::json json;
  try {
    json = nlohmann::json::parse(ReadFileToString(file));
  } catch (const nlohmann::json::exception& e) {
    throw InputError(file.string() + ": corrupt manifest (" + e.what() + ")");
  }
  return Manifest::FromJson(json, file);
}

void WriteManifest(const fs::path& file, const Manifest& manifest) {
  WriteFileAtomic(file, manifest.ToJson().dump(1) + "\n");
}

Manifest ReadMergedManifest(const fs::path& stage_dir, const std::string& expected_fingerprint) {
  Manifest merged = ReadManifest(ManifestPath(stage_dir));
  std::error_code ec;
  if (!fs::is_directory(stage_dir, ec)) return merged;
  for (const auto& entry : fs::directory_iterator(stage_dir)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("manifest.shard-", 0) != 0 || entry.path().extension() != ".json") continue;
    Manifest shard = ReadManifest(entry.path());
    if (shard.fingerprint != expected_fingerprint) continue;
    if (merged.fingerprint != expected_fingerprint) {
      merged.stage = shard.stage;
      merged.fingerprint = shard.fingerprint;
      merged.fingerprint_inputs = shard.fingerprint_inputs;
      merged.ngdf_version = shard.ngdf_version;
      merged.items.clear();
    }
    for (auto& [id, item] : shard.items) {
      auto it = merged.items.find(id);
      if (it == merged.items.end() || it->second.status != ItemStatus::kDone) merged.items[id] = item;
    }
  }
  return merged;
}

}  // namespace ngdf
