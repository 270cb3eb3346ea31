// Options structs map one-to-one to recipe keys. Each struct lists its fields once, in
//   template <class V> void Visit(V& v) { v("key", field, "what it means"); ... }
// and that list drives strict YAML reading (unknown key -> error naming the nearest valid key,
// wrong type -> error naming the key and the expected type), the resolved recipe and the
// fingerprint. Check() on the struct returns "" or a message naming the bad key.
#pragma once

#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "core/enum_names.h"

namespace ngdf {

// A path option: written relative to the recipe file, held resolved (absolute, normalised).
struct PathOption {
  std::string path;
  bool empty() const { return path.empty(); }
  operator std::filesystem::path() const { return path; }
};

inline std::vector<std::string> PathStrings(const std::vector<PathOption>& paths) {
  std::vector<std::string> strings;
  for (const PathOption& path : paths) strings.push_back(path.path);
  return strings;
}

// Where relative paths resolve: the recipe's folder, or the working directory for keys set on
// the command line with --set.
struct PathContext {
  std::filesystem::path recipe_dir;
  std::set<std::string> command_line_keys;  // full dotted keys
  // Full dotted key -> the folder of the recipe file that set it (a key from a `base:` recipe
  // resolves relative to that file); keys absent here resolve relative to recipe_dir.
  std::map<std::string, std::filesystem::path> key_dirs;
  // The `upstream:` recipe's workdir, which a path written `{upstream}/...` names; empty when
  // the recipe has no upstream (such a path is then an error naming the key).
  std::filesystem::path upstream_workdir;
};

inline constexpr const char* kUpstreamPlaceholder = "{upstream}";

class YamlOptionReader {
 public:
  // `section` is the dotted location of `node` in the recipe ("stages.ingest"), for messages.
  YamlOptionReader(const YAML::Node& node, std::string section, const PathContext& paths);

  void operator()(const char* key, bool& value, const char* doc);
  void operator()(const char* key, int& value, const char* doc);
  void operator()(const char* key, int64_t& value, const char* doc);
  void operator()(const char* key, uint64_t& value, const char* doc);
  void operator()(const char* key, double& value, const char* doc);
  void operator()(const char* key, std::string& value, const char* doc);
  void operator()(const char* key, PathOption& value, const char* doc);
  void operator()(const char* key, std::vector<std::string>& value, const char* doc);
  void operator()(const char* key, std::vector<PathOption>& value, const char* doc);
  void operator()(const char* key, std::vector<double>& value, const char* doc);
  // A mode: one of the enum's names (core/enum_names.h); any other lists the valid ones.
  template <NamedEnum E>
  void operator()(const char* key, E& value, const char* doc) {
    std::string name = EnumName(value);
    (*this)(key, name, doc);
    const std::optional<E> parsed = FindEnum<E>(name);
    if (!parsed) throw InputError("'" + FullKey(key) + "' must be " + EnumChoices<E>() + ", got '" + name + "'");
    value = *parsed;
  }

  // Throws InputError for any key of the node that no field read.
  void Finish() const;

 private:
  template <typename T>
  void ReadScalar(const char* key, T& value, const char* type_name);
  std::string FullKey(const char* key) const;
  // `text` (non-empty) resolved as the option `key` says: see PathContext.
  std::string ResolvePath(const char* key, const std::string& text) const;

  YAML::Node node_;
  std::string section_;
  const PathContext& paths_;
  std::vector<std::string> known_;
};

class JsonOptionWriter {
 public:
  template <typename T>
  void operator()(const char* key, const T& value, const char* doc) {
    json_[key] = value;
  }
  void operator()(const char* key, const PathOption& value, const char* doc) { json_[key] = value.path; }
  void operator()(const char* key, const std::vector<PathOption>& value, const char* doc) {
    json_[key] = PathStrings(value);
  }
  template <NamedEnum E>
  void operator()(const char* key, const E& value, const char* doc) {
    json_[key] = EnumName(value);
  }
  const nlohmann::json& json() const { return json_; }

 private:
  nlohmann::json json_ = nlohmann::json::object();
};

// Key -> doc, for `ngdf run --help-options`.
class OptionDocCollector {
 public:
  template <typename T>
  void operator()(const char* key, const T& value, const char* doc) {
    if constexpr (NamedEnum<T>)
      docs_.emplace_back(key, std::string(doc) + " (" + EnumChoices<T>() + ")");
    else
      docs_.emplace_back(key, doc);
  }
  const std::vector<std::pair<std::string, std::string>>& docs() const { return docs_; }

 private:
  std::vector<std::pair<std::string, std::string>> docs_;
};

// Reads `node` into `options` strictly and runs options.Check().
template <typename Options>
void ReadOptions(const YAML::Node& node, const std::string& section, const PathContext& paths, Options& options);

template <typename Options>
nlohmann::json OptionsToJson(Options& options) {
  JsonOptionWriter writer;
  options.Visit(writer);
  return writer.json();
}

void ThrowOptionError(const std::string& section, const std::string& message);

template <typename Options>
void ReadOptions(const YAML::Node& node, const std::string& section, const PathContext& paths, Options& options) {
  YamlOptionReader reader(node, section, paths);
  options.Visit(reader);
  reader.Finish();
  const std::string problem = options.Check();
  if (!problem.empty()) ThrowOptionError(section, problem);
}

}  // namespace ngdf
