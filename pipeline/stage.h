// The Stage interface. A stage turns upstream files into its own files, one item (object) at a
// time; the runner decides which items need work, runs them, and records them in the manifest.
#pragma once

#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "pipeline/manifest.h"
#include "pipeline/options.h"

namespace ngdf {

class ThreadPool;
class CancellationToken;
struct Recipe;

struct StageItem {
  std::string id;           // object id; also the output file stem
  uint64_t input_hash = 0;  // changes when the item's inputs change (file contents, upstream outputs)
};

// What a stage sees while it runs. Paths are absolute.
struct StageContext {
  const Recipe* recipe = nullptr;
  std::filesystem::path workdir;
  std::filesystem::path stage_dir;
  std::string fingerprint;  // of this stage: partial outputs carry it so a resume can trust them
  uint64_t seed = 0;
  int threads = 1;
  ThreadPool* pool = nullptr;  // for stages that parallelise inside an item
  const CancellationToken* cancel = nullptr;
  bool force = false;  // --force: redo items from scratch, never from a partial save or checkpoint
  // The stages this one may read: its declared dependencies and theirs, transitively (so every
  // folder read is covered by the fingerprint's upstream chain). Set by the runner; null leaves
  // reads unchecked (unit tests that build a context by hand).
  const std::set<std::string>* readable = nullptr;

  // Stage name -> fingerprint of every stage of the run (set by the runner; null in hand-built
  // contexts).
  const std::map<std::string, std::string>* fingerprints = nullptr;

  // Another stage's folder; refuses (Error naming both stages) a stage this one did not declare.
  std::filesystem::path StageDir(const std::string& stage) const;
  // Another stage's manifest merged with its shard manifests (ReadMergedManifest), so that items
  // that shard runs finished count before an unsharded run folds them in.
  Manifest UpstreamManifest(const std::string& stage) const;
  std::filesystem::path ItemPath(const std::string& id) const { return stage_dir / (id + ".h5"); }
  std::filesystem::path UpstreamItemPath(const std::string& stage, const std::string& id) const {
    return StageDir(stage) / (id + ".h5");
  }
};

// The recipe sections a stage reads.
struct StageConfig {
  YAML::Node section;  // stages.<name>
  YAML::Node objects;  // objects (for source stages)
  const PathContext* paths = nullptr;
};

class Stage {
 public:
  virtual ~Stage() = default;
  virtual std::string name() const = 0;
  // Every stage whose outputs this one reads (directly, or through a declared stage's own
  // dependencies): the runner orders, fingerprints and refuses reads by this list.
  virtual std::vector<std::string> dependencies() const = 0;
  // Bump when the output format or meaning changes: it invalidates old outputs.
  virtual int schema_version() const = 0;
  virtual std::string description() const = 0;

  // Reads the stage's recipe sections strictly; throws InputError naming the bad key.
  virtual void Configure(const StageConfig& config) = 0;
  // Every option with defaults filled in (goes into the fingerprint and recipe.resolved.yaml).
  virtual nlohmann::json ResolvedOptions() const = 0;
  // The options that go into the fingerprint: ResolvedOptions(), less the options added after the
  // stage's first release while they hold the default that keeps the old behaviour
  // (StageWithOptions::LateOptions), so that adding them leaves existing workspaces fresh.
  virtual nlohmann::json FingerprintOptions() const { return ResolvedOptions(); }
  // The resolved `objects:` section for source stages, null otherwise.
  virtual nlohmann::json ResolvedObjects() const { return nullptr; }
  // Option docs for --help.
  virtual std::vector<std::pair<std::string, std::string>> OptionDocs() const = 0;

  // The items to produce, in a stable order. Default: the done items of the first dependency.
  virtual std::vector<StageItem> ListItems(const StageContext& context);
  // Produces one item's output files (each written atomically). Returns a small summary that
  // the manifest keeps (counts; numbers a person wants to see in `ngdf status`).
  virtual nlohmann::json RunItem(const StageContext& context, const StageItem& item) = 0;
  // The files that must exist for a finished item to count as done.
  virtual std::vector<std::filesystem::path> ItemOutputs(const StageContext& context, const StageItem& item) const {
    return {context.ItemPath(item.id)};
  }
  // Glob patterns (fnmatch, relative to the stage folder, '/' separated) of the files the stage
  // writes besides its items' outputs (pictures, logs, checkpoints, partial saves): with the
  // outputs the manifest records, all that `ngdf clean` deletes.
  virtual std::vector<std::string> OwnedPatterns() const { return {}; }
  // True: the runner runs items in parallel, one per thread. False: items run one after the
  // other and the stage uses context.pool inside an item.
  virtual bool parallel_items() const { return true; }
  // True: the stage's items are built over every object upstream (one model, one table), so a
  // shard run, which sees only its share of the objects, leaves the stage and everything after it
  // to the merging (unsharded) run.
  virtual bool gathers_objects() const { return false; }
};

// What names a stage: its name, the stages it reads, its schema version (raised when its files
// change meaning) and the line `ngdf stages` shows.
struct StageInfo {
  std::string name;
  std::vector<std::string> dependencies;
  int schema_version = 1;
  std::string description;
};

// Shared implementation of option handling for a stage with an Options struct.
template <typename Options>
class StageWithOptions : public Stage {
 public:
  explicit StageWithOptions(StageInfo info) : info_(std::move(info)) {}
  std::string name() const override { return info_.name; }
  // A stage whose inputs depend on its options overrides this.
  std::vector<std::string> dependencies() const override { return info_.dependencies; }
  int schema_version() const override { return info_.schema_version; }
  std::string description() const override { return info_.description; }
  void Configure(const StageConfig& config) override {
    ReadOptions(config.section, "stages." + name(), *config.paths, options_);
  }
  nlohmann::json ResolvedOptions() const override { return OptionsToJson(const_cast<Options&>(options_)); }
  // ResolvedOptions() less each of LateOptions() that holds its default value.
  nlohmann::json FingerprintOptions() const override {
    nlohmann::json options = ResolvedOptions();
    const std::vector<std::string> late = LateOptions();
    if (late.empty()) return options;
    Options defaults;
    const nlohmann::json fresh = OptionsToJson(defaults);
    for (const std::string& key : late)
      if (options.contains(key) && fresh.contains(key) && options[key] == fresh[key]) options.erase(key);
    return options;
  }
  std::vector<std::pair<std::string, std::string>> OptionDocs() const override {
    OptionDocCollector docs;
    const_cast<Options&>(options_).Visit(docs);
    return docs.docs();
  }
  const Options& options() const { return options_; }

 protected:
  // Options added after the stage's first release whose default keeps the behaviour from before
  // they existed: they stay out of the fingerprint at that default, so existing workspaces stay
  // fresh.
  virtual std::vector<std::string> LateOptions() const { return {}; }

  Options options_;

 private:
  StageInfo info_;
};

using StageFactory = std::unique_ptr<Stage> (*)();

// Stages in pipeline order. `pipeline` knows no concrete stage; apps/ registers them.
class StageRegistry {
 public:
  void Register(StageFactory factory);
  std::vector<std::string> Names() const;
  bool Has(const std::string& name) const;
  std::unique_ptr<Stage> Create(const std::string& name) const;
  // Position in pipeline order.
  int Order(const std::string& name) const;

 private:
  std::vector<std::pair<std::string, StageFactory>> factories_;
};

}  // namespace ngdf
