// A recipe file: workdir, seed, threads, where objects come from, and one section per stage.
#pragma once

#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "pipeline/options.h"

namespace ngdf {

struct Recipe {
  std::filesystem::path file;     // absolute path of the recipe
  std::filesystem::path workdir;  // absolute
  uint64_t seed = 0;
  int threads = 0;  // 0 = all cores
  std::string name;
  YAML::Node objects;                                // the `objects:` section, read by source stages
  std::vector<std::string> stage_order;              // as written in the file
  std::map<std::string, YAML::Node> stage_sections;  // `stages:` entries
  std::vector<std::filesystem::path> bases;          // `base:` recipes merged under this one, nearest first
  std::filesystem::path upstream;                    // the `upstream:` recipe (absolute), or empty
  PathContext paths;
};

struct RecipeOverrides {
  std::vector<std::string> set;  // "section.key=value", value parsed as YAML
  std::string workdir;           // --workdir, relative to the current directory
  std::string workdir_root;      // --workdir-root: every workdir (the upstream's too) keeps its folder name under it
  int threads = -1;              // --threads; -1 = keep the recipe's
};

// Another stage's options as the recipe sets them (its section under `stages:`, defaults where
// the recipe has none): what a stage reads of a stage that need not be upstream of it.
template <typename Options>
Options ReadStageSection(const Recipe& recipe, const std::string& stage) {
  Options options;
  const auto section = recipe.stage_sections.find(stage);
  if (section != recipe.stage_sections.end()) ReadOptions(section->second, "stages." + stage, recipe.paths, options);
  return options;
}

// Parses and validates the top level (unknown keys name the nearest valid one). Stage sections
// are validated later by the stages themselves. Throws InputError.
// Composition: `base: FILE` (relative to the recipe) loads that recipe first (itself possibly
// with a base), then merges this file's keys over it: maps merge key by key, any other value
// (a scalar, a list) replaces the base's. Paths keep resolving relative to the file that wrote them.
// A stage written `name: false` is left out (a base's stage this recipe does not run).
// Upstream: `upstream: FILE` names the recipe whose workdir this one reads (loaded with the same
// --workdir-root); a path option written `{upstream}/export/ngdf_model.h5` resolves inside that
// workdir, and `objects: upstream` takes the upstream's objects section, so an object id is typed
// once per experiment and no recipe types a path into another recipe's workdir.
Recipe LoadRecipe(const std::filesystem::path& file, const RecipeOverrides& overrides = {});

// The YAML value of a --set KEY=VALUE (`assignment` names it in errors): InputError when the
// text is not YAML or holds more than one document. An empty text is a null value.
YAML::Node ParseSetValue(const std::string& assignment, const std::string& text);

// Applies "a.b.c=value" to a YAML tree (creating maps on the way). Throws InputError on syntax.
void ApplyOverride(YAML::Node& root, const std::string& assignment, std::string* key_out = nullptr);

}  // namespace ngdf
