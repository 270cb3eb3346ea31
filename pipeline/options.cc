#include "pipeline/options.h"

#include <cmath>

#include "core/error.h"
#include "core/strings.h"

namespace ngdf {
namespace fs = std::filesystem;

void ThrowOptionError(const std::string& section, const std::string& message) {
  throw InputError((section.empty() ? std::string() : section + ": ") + message);
}

YamlOptionReader::YamlOptionReader(const YAML::Node& node, std::string section, const PathContext& paths)
    : node_(node), section_(std::move(section)), paths_(paths) {
  if (node_ && !node_.IsNull() && !node_.IsMap())
    throw InputError("'" + section_ + "' must be a mapping of keys to values");
}

std::string YamlOptionReader::FullKey(const char* key) const { return section_.empty() ? key : section_ + "." + key; }

template <typename T>
void YamlOptionReader::ReadScalar(const char* key, T& value, const char* type_name) {
  known_.emplace_back(key);
  if (!node_ || node_.IsNull() || !node_[key]) return;
  const YAML::Node item = node_[key];
  if (!item.IsScalar()) throw InputError("'" + FullKey(key) + "' must be " + type_name);
  if (!IsValidUtf8(item.Scalar()))
    throw InputError("'" + FullKey(key) + "' is not valid UTF-8: '" + EscapeBytes(item.Scalar()) + "'");
  try {
    value = item.as<T>();
  } catch (const YAML::Exception&) {
    throw InputError("'" + FullKey(key) + "' must be " + type_name + ", got '" + item.Scalar() + "'");
  }
}

void YamlOptionReader::operator()(const char* key, bool& value, const char* doc) {
  ReadScalar(key, value, "true or false");
}
void YamlOptionReader::operator()(const char* key, int& value, const char* doc) {
  ReadScalar(key, value, "an integer");
}
void YamlOptionReader::operator()(const char* key, int64_t& value, const char* doc) {
  ReadScalar(key, value, "an integer");
}
void YamlOptionReader::operator()(const char* key, uint64_t& value, const char* doc) {
  ReadScalar(key, value, "a non-negative integer");
}
// Every floating option of every stage is finite: .nan or .inf never reaches a Check() (whose
// comparisons a NaN passes) nor a loop bound.
void YamlOptionReader::operator()(const char* key, double& value, const char* doc) {
  ReadScalar(key, value, "a number");
  if (!std::isfinite(value))
    throw InputError("'" + FullKey(key) + "' must be a finite number, got " + std::to_string(value));
}
void YamlOptionReader::operator()(const char* key, std::string& value, const char* doc) {
  ReadScalar(key, value, "a string");
}

std::string YamlOptionReader::ResolvePath(const char* key, const std::string& text) const {
  const std::string placeholder = kUpstreamPlaceholder;
  if (text.rfind(placeholder, 0) == 0) {
    if (paths_.upstream_workdir.empty())
      throw InputError("'" + FullKey(key) + "' names " + placeholder + " but the recipe has no 'upstream:' recipe");
    const std::string rest = text.substr(placeholder.size());
    if (!rest.empty() && rest[0] != '/')
      throw InputError("'" + FullKey(key) + "': expected " + placeholder + "/PATH, got '" + text + "'");
    return (paths_.upstream_workdir / fs::path(rest).relative_path()).lexically_normal().string();
  }
  fs::path path(text);
  if (path.is_relative()) {
    const std::string full = FullKey(key);
    const auto origin = paths_.key_dirs.find(full);
    if (paths_.command_line_keys.count(full) > 0)
      path = fs::current_path() / path;
    else if (origin != paths_.key_dirs.end())
      path = origin->second / path;
    else
      path = paths_.recipe_dir / path;
  }
  return path.lexically_normal().string();
}

void YamlOptionReader::operator()(const char* key, PathOption& value, const char* doc) {
  std::string text = value.path;
  ReadScalar(key, text, "a path");
  value.path = text.empty() ? std::string() : ResolvePath(key, text);
}

// A list of paths, each resolved as a path option is; a single path stands for a one-element list.
void YamlOptionReader::operator()(const char* key, std::vector<PathOption>& value, const char* doc) {
  std::vector<std::string> texts = PathStrings(value);
  (*this)(key, texts, doc);
  value.clear();
  for (const std::string& text : texts) {
    if (text.empty()) throw InputError("'" + FullKey(key) + "' holds an empty path");
    value.push_back(PathOption{ResolvePath(key, text)});
  }
}

void YamlOptionReader::operator()(const char* key, std::vector<std::string>& value, const char* doc) {
  known_.emplace_back(key);
  if (!node_ || node_.IsNull() || !node_[key]) return;
  const YAML::Node item = node_[key];
  auto text = [&](const YAML::Node& element) {
    if (!IsValidUtf8(element.Scalar()))
      throw InputError("'" + FullKey(key) + "' is not valid UTF-8: '" + EscapeBytes(element.Scalar()) + "'");
    return element.as<std::string>();
  };
  if (item.IsScalar()) {  // a single value stands for a one-element list
    value = {text(item)};
    return;
  }
  if (!item.IsSequence()) throw InputError("'" + FullKey(key) + "' must be a list of strings");
  value.clear();
  for (const auto& element : item) {
    if (!element.IsScalar()) throw InputError("'" + FullKey(key) + "' must be a list of strings");
    value.push_back(text(element));
  }
}

void YamlOptionReader::operator()(const char* key, std::vector<double>& value, const char* doc) {
  known_.emplace_back(key);
  if (!node_ || node_.IsNull() || !node_[key]) return;
  const YAML::Node item = node_[key];
  if (!item.IsSequence()) throw InputError("'" + FullKey(key) + "' must be a list of numbers");
  value.clear();
  for (const auto& element : item) {
    try {
      value.push_back(element.as<double>());
    } catch (const YAML::Exception&) {
      throw InputError("'" + FullKey(key) + "' must be a list of numbers");
    }
    if (!std::isfinite(value.back()))
      throw InputError("'" + FullKey(key) + "' must be a list of finite numbers, got " + std::to_string(value.back()));
  }
}

void YamlOptionReader::Finish() const {
  if (!node_ || node_.IsNull()) return;
  for (const auto& entry : node_) {
    const std::string key = entry.first.as<std::string>();
    bool found = false;
    for (const auto& k : known_) found = found || k == key;
    if (found) continue;
    std::string message = "unknown key '" + FullKey(key.c_str()) + "'";
    const std::string nearest = NearestWord(key, known_);
    if (!nearest.empty()) message += "; did you mean '" + FullKey(nearest.c_str()) + "'?";
    throw InputError(message);
  }
}

}  // namespace ngdf
