#include "pipeline/recipe.h"

#include <set>
#include <sstream>
#include <string>

#include "core/error.h"
#include "core/strings.h"
#include "core/thread_pool.h"

namespace ngdf {
namespace fs = std::filesystem;

namespace {

struct TopLevelOptions {
  std::string name;
  std::string description;
  PathOption workdir{"work"};
  uint64_t seed = 0;
  int threads = 0;
  template <class V>
  void Visit(V& v) {
    v("name", name, "a name for logs");
    v("description", description, "free text");
    v("workdir", workdir, "where stage outputs go, relative to the recipe");
    v("seed", seed, "seed of every random choice");
    v("threads", threads, "worker threads; 0 = all cores");
  }
  std::string Check() const {
    return threads < 0 || threads > kMaxThreads
               ? "'threads' must be in [0, " + std::to_string(kMaxThreads) + "] (0 = all cores)"
               : "";
  }
};

// Every leaf key of `node` under `prefix` ("stages.render.points"), mapped to `dir`.
void RecordKeyDirs(const YAML::Node& node, const std::string& prefix, const fs::path& dir,
                   std::map<std::string, fs::path>& key_dirs) {
  for (const auto& entry : node) {
    const std::string key =
        prefix.empty() ? entry.first.as<std::string>() : prefix + "." + entry.first.as<std::string>();
    if (entry.second.IsMap() && entry.second.size() > 0)
      RecordKeyDirs(entry.second, key, dir, key_dirs);
    else
      key_dirs[key] = dir;
  }
}

// `over` merged onto a copy of `under`: maps key by key, anything else replaced.
YAML::Node Merge(const YAML::Node& under, const YAML::Node& over) {
  if (!under.IsMap() || !over.IsMap()) return YAML::Clone(over);
  YAML::Node merged = YAML::Clone(under);
  for (const auto& entry : over) {
    const std::string key = entry.first.as<std::string>();
    merged[key] = merged[key] ? Merge(merged[key], entry.second) : YAML::Clone(entry.second);
  }
  return merged;
}

// yaml-cpp keeps every pair of a mapping, and lookups see the first: a key given twice (a stage
// listed twice) is refused with its dotted location, and so is a key that is not a plain name
// (a mapping or a list used as a key).
void RejectDuplicateKeys(const YAML::Node& node, const std::string& prefix, const fs::path& file) {
  if (!node.IsMap()) return;
  std::set<std::string> seen;
  for (const auto& entry : node) {
    if (!entry.first.IsScalar())
      throw InputError(file.string() + ": " +
                       (prefix.empty() ? std::string("a top-level key") : "a key under '" + prefix + "'") +
                       " is not a plain name (line " + std::to_string(entry.first.Mark().line + 1) + ")");
    const std::string key = entry.first.Scalar();
    const std::string dotted = prefix.empty() ? key : prefix + "." + key;
    if (!seen.insert(key).second)
      throw InputError(file.string() + ": key '" + dotted + "' appears twice (line " +
                       std::to_string(entry.first.Mark().line + 1) + ")");
    RejectDuplicateKeys(entry.second, dotted, file);
  }
}

YAML::Node ParseRecipeFile(const fs::path& file) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(file.string());
  } catch (const YAML::Exception& e) {
    throw InputError(file.string() + ": not valid YAML (line " + std::to_string(e.mark.line + 1) + ": " + e.msg + ")");
  }
  if (!root.IsMap()) throw InputError(file.string() + ": a recipe must be a YAML mapping");
  RejectDuplicateKeys(root, "", file);
  return root;
}

// The recipe at `file` with its bases merged under it; `chain` lists the files already open (a
// base that reaches one of them again is a cycle).
YAML::Node LoadComposed(const fs::path& file, std::vector<fs::path>& chain, std::vector<fs::path>& bases,
                        std::map<std::string, fs::path>& key_dirs) {
  const YAML::Node root = ParseRecipeFile(file);
  chain.push_back(file);
  if (!root["base"]) {
    RecordKeyDirs(root, "", file.parent_path(), key_dirs);
    return root;
  }
  if (!root["base"].IsScalar() || root["base"].Scalar().empty())
    throw InputError(file.string() + ": 'base' must be the path of another recipe file");
  const fs::path base = (file.parent_path() / root["base"].Scalar()).lexically_normal();
  if (!fs::exists(base)) throw InputError(file.string() + ": base recipe " + base.string() + " does not exist");
  for (const auto& open : chain)
    if (fs::equivalent(open, base)) throw InputError(file.string() + ": base recipe " + base.string() + " is a cycle");
  bases.push_back(base);
  const YAML::Node under = LoadComposed(base, chain, bases, key_dirs);
  YAML::Node own = YAML::Clone(root);
  own.remove("base");
  // Assigning to a yaml-cpp node writes through to the node it refers to: merge into a new one.
  RecordKeyDirs(own, "", file.parent_path(), key_dirs);
  return Merge(under, own);
}

}  // namespace

namespace {

// The YAML documents of a --set value, counted by their markers: a '---' line starts one, a '...'
// line ends one, and content outside an open document starts one. (yaml-cpp 0.7's LoadAll never
// returns on a value that begins with ',': the recipe fuzz target's timeout.)
int CountYamlDocuments(const std::string& text) {
  int documents = 0;
  bool open = false;
  std::istringstream lines(text);
  std::string line;
  auto marker = [&](const char* m) {
    return line.compare(0, 3, m) == 0 && (line.size() == 3 || line[3] == ' ' || line[3] == '\t' || line[3] == '\r');
  };
  while (std::getline(lines, line)) {
    if (marker("---")) {
      ++documents;
      open = true;
    } else if (marker("...")) {
      open = false;
    } else {
      const size_t first = line.find_first_not_of(" \t\r");
      if (first != std::string::npos && line[first] != '#' && !open) {
        ++documents;
        open = true;
      }
    }
  }
  return documents;
}

}  // namespace

YAML::Node ParseSetValue(const std::string& assignment, const std::string& text) {
  if (const int documents = CountYamlDocuments(text); documents > 1)
    throw InputError("--set '" + assignment + "': the value holds " + std::to_string(documents) +
                     " YAML documents (a '---' or '...' line); give one value");
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError("--set '" + assignment + "': the value is not valid YAML (" + e.msg + ")");
  }
}

void ApplyOverride(YAML::Node& root, const std::string& assignment, std::string* key_out) {
  const size_t equals = assignment.find('=');
  if (equals == std::string::npos || equals == 0)
    throw InputError("--set '" + assignment + "': expected section.key=value");
  const std::string key = assignment.substr(0, equals);
  const std::string text = assignment.substr(equals + 1);
  const YAML::Node value = ParseSetValue(assignment, text);
  const std::vector<std::string> parts = Split(key, '.');
  // yaml-cpp nodes are handles: walk by reassigning copies to nested children.
  std::vector<YAML::Node> chain{root};
  for (size_t i = 0; i + 1 < parts.size(); ++i) {
    YAML::Node child = chain.back()[parts[i]];
    if (child && !child.IsMap() && !child.IsNull())
      throw InputError("--set '" + assignment + "': '" + parts[i] + "' is not a section");
    if (!child || child.IsNull()) {
      chain.back()[parts[i]] = YAML::Node(YAML::NodeType::Map);
      child = chain.back()[parts[i]];
    }
    chain.push_back(child);
  }
  chain.back()[parts.back()] = value;
  if (key_out) *key_out = key;
}

namespace {

Recipe LoadRecipeUnguarded(const fs::path& file, const RecipeOverrides& overrides, std::vector<fs::path>& upstreams);

// `upstream: FILE`: loads that recipe (with this run's --workdir-root), so `{upstream}/...` paths
// resolve in its workdir, and substitutes its objects section for `objects: upstream`.
// `upstreams` lists the recipes already loading (one reached again is a cycle).
void ResolveUpstream(const fs::path& file, YAML::Node& root, const RecipeOverrides& overrides,
                     std::vector<fs::path>& upstreams, Recipe& recipe) {
  const YAML::Node node = root["upstream"];
  if (!node.IsScalar() || node.Scalar().empty())
    throw InputError(file.string() + ": 'upstream' must be the path of the recipe whose workdir this one reads");
  const auto origin = recipe.paths.key_dirs.find("upstream");
  const fs::path dir = origin != recipe.paths.key_dirs.end() ? origin->second : recipe.paths.recipe_dir;
  const fs::path upstream = fs::absolute(dir / node.Scalar()).lexically_normal();
  if (!fs::exists(upstream))
    throw InputError(file.string() + ": upstream recipe " + upstream.string() + " does not exist");
  upstreams.push_back(recipe.file);
  for (const auto& open : upstreams)
    if (fs::equivalent(open, upstream))
      throw InputError(file.string() + ": upstream recipe " + upstream.string() + " is a cycle");
  RecipeOverrides upstream_overrides;
  upstream_overrides.workdir_root = overrides.workdir_root;
  const Recipe source = LoadRecipeUnguarded(upstream, upstream_overrides, upstreams);
  upstreams.pop_back();
  recipe.upstream = source.file;
  recipe.paths.upstream_workdir = source.workdir;
  root.remove("upstream");
  if (!root["objects"] || !root["objects"].IsScalar() || root["objects"].Scalar() != "upstream") return;
  // The upstream's objects, each key still resolving where the upstream's file put it.
  root["objects"] = YAML::Clone(source.objects);
  for (auto it = recipe.paths.key_dirs.begin(); it != recipe.paths.key_dirs.end();)
    it =
        it->first == "objects" || it->first.rfind("objects.", 0) == 0 ? recipe.paths.key_dirs.erase(it) : std::next(it);
  std::map<std::string, fs::path> object_dirs;
  RecordKeyDirs(source.objects, "objects", source.paths.recipe_dir, object_dirs);
  for (const auto& [key, key_dir] : object_dirs) {
    const auto written = source.paths.key_dirs.find(key);
    recipe.paths.key_dirs[key] = written != source.paths.key_dirs.end() ? written->second : key_dir;
  }
}

Recipe LoadRecipeUnguarded(const fs::path& file, const RecipeOverrides& overrides, std::vector<fs::path>& upstreams) {
  if (!fs::exists(file)) throw InputError(file.string() + ": recipe file does not exist");
  Recipe recipe;
  recipe.file = fs::absolute(file).lexically_normal();
  recipe.paths.recipe_dir = recipe.file.parent_path();
  std::vector<fs::path> chain;
  YAML::Node root = LoadComposed(recipe.file, chain, recipe.bases, recipe.paths.key_dirs);
  root.remove("base");
  if (root["upstream"]) ResolveUpstream(file, root, overrides, upstreams, recipe);
  for (const auto& assignment : overrides.set) {
    std::string key;
    ApplyOverride(root, assignment, &key);
    recipe.paths.command_line_keys.insert(key);
  }

  const std::vector<std::string> top_keys{"name",    "description", "workdir", "seed",
                                          "threads", "objects",     "stages",  "upstream"};
  for (const auto& entry : root) {
    const std::string key = entry.first.as<std::string>();
    bool known = false;
    for (const auto& k : top_keys) known = known || k == key;
    if (!known)
      throw InputError(file.string() + ": unknown key '" + key + "'; did you mean '" + NearestWord(key, top_keys) +
                       "'?");
  }

  TopLevelOptions top;
  top.workdir.path = (recipe.paths.recipe_dir / "work").string();
  YAML::Node scalars(YAML::NodeType::Map);
  for (const auto& key : {"name", "description", "workdir", "seed", "threads"})
    if (root[key]) scalars[key] = root[key];
  try {
    ReadOptions(scalars, "", recipe.paths, top);
  } catch (const InputError& e) {
    throw InputError(file.string() + ": " + e.what());
  }
  recipe.name = top.name.empty() ? recipe.file.stem().string() : top.name;
  recipe.workdir = top.workdir.path;
  recipe.seed = top.seed;
  recipe.threads = top.threads;
  if (!overrides.workdir_root.empty()) {
    const fs::path own = recipe.workdir.filename().empty() ? recipe.workdir.parent_path() : recipe.workdir;
    recipe.workdir = (fs::absolute(overrides.workdir_root) / own.filename()).lexically_normal();
  }
  if (!overrides.workdir.empty()) recipe.workdir = fs::absolute(overrides.workdir).lexically_normal();
  if (overrides.threads > kMaxThreads)
    throw InputError("--threads " + std::to_string(overrides.threads) + ": must be in [0, " +
                     std::to_string(kMaxThreads) + "] (0 = all cores)");
  if (overrides.threads >= 0) recipe.threads = overrides.threads;

  recipe.objects = root["objects"] ? root["objects"] : YAML::Node(YAML::NodeType::Map);
  const YAML::Node stages = root["stages"];
  if (!stages || !stages.IsMap())
    throw InputError(file.string() + ": 'stages' must be a mapping with one section per stage");
  for (const auto& entry : stages) {
    const std::string stage = entry.first.as<std::string>();
    // `stage: false` leaves a base recipe's stage out.
    if (entry.second.IsScalar() && entry.second.Scalar() == "false") continue;
    recipe.stage_order.push_back(stage);
    recipe.stage_sections[stage] = entry.second;
  }
  return recipe;
}

}  // namespace

// Every YAML problem is the file's input error, whatever check it slipped past.
Recipe LoadRecipe(const fs::path& file, const RecipeOverrides& overrides) {
  try {
    std::vector<fs::path> upstreams;
    return LoadRecipeUnguarded(file, overrides, upstreams);
  } catch (const YAML::Exception& e) {
    throw InputError(file.string() + ": " + e.what());
  }
}

}  // namespace ngdf
