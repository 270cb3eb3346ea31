// Runs a recipe's stages in dependency order: fresh stages are skipped, finished items are
// skipped, failed items are retried, one bad item never stops the others.
#pragma once

#include <filesystem>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "pipeline/manifest.h"
#include "pipeline/recipe.h"
#include "pipeline/stage.h"

namespace ngdf {

struct RunOptions {
  std::vector<std::string> only;  // run just these stages (upstream must be fresh)
  std::string from;               // run this stage and every later one
  bool force = false;             // redo every item of the selected stages
  bool verify = false;            // re-hash done items' outputs; a changed one is redone
  int shard = 0;                  // process items with index % shards == shard
  int shards = 1;
};

struct StageRunSummary {
  std::string stage;
  bool skipped_fresh = false;
  int items_total = 0;
  int items_run = 0;
  int items_done = 0;
  int items_failed = 0;
  double seconds = 0.0;
  std::vector<std::pair<std::string, std::string>> failures;  // id, error
};

struct RunSummary {
  std::vector<StageRunSummary> stages;
  int failed_items() const;
  bool ok() const { return failed_items() == 0; }
};

enum class StageState { kFresh, kIncomplete, kStale, kMissing };
const char* ToString(StageState state);

struct StageStatus {
  std::string stage;
  StageState state = StageState::kMissing;
  std::string fingerprint;
  int items_total = 0;  // items the stage would produce now
  int items_done = 0;   // done and valid
  int items_failed = 0;
  std::string reason;  // why not fresh
};

class Pipeline {
 public:
  // Creates and configures the recipe's stages; throws InputError for an unknown stage, a bad
  // option, or a stage whose dependency the recipe leaves out.
  Pipeline(const Recipe& recipe, const StageRegistry& registry);
  ~Pipeline();

  const std::vector<std::string>& stage_names() const { return order_; }
  const Stage& stage(const std::string& name) const;
  std::string Fingerprint(const std::string& name) const;
  const Recipe& recipe() const { return recipe_; }

  RunSummary Run(const RunOptions& options);
  // verify: re-hash every done item's outputs against the manifest (reads every output file).
  std::vector<StageStatus> Status(bool verify = false) const;
  // Removes the stage's folder and those of every stage that depends on it; returns them.
  std::vector<std::string> Clean(const std::string& stage);

  // Writes <workdir>/recipe.resolved.yaml.
  void WriteResolvedRecipe() const;
  // The resolved recipe's YAML (every option, defaults filled in), without the header comments.
  std::string ResolvedRecipeText() const;

  // `name` and every stage after it that reads it, directly or through others, in pipeline order.
  std::vector<std::string> Dependents(const std::string& name) const;

 private:
  StageContext MakeContext(const std::string& name) const;
  std::vector<std::string> Selected(const RunOptions& options) const;
  StageRunSummary RunStage(const std::string& name, const RunOptions& options);
  void RunPending(const std::string& name, Stage& stage, const StageContext& context,
                  const std::vector<StageItem>& pending, const std::filesystem::path& manifest_path, Manifest& own,
                  StageRunSummary& result);
  // `selected` less the stages a shard run leaves to the merging run (Stage::gathers_objects).
  std::vector<std::string> ShardableOf(const std::vector<std::string>& selected) const;
  RunSummary RunReadOnly(const std::vector<std::string>& selected, const RunOptions& options) const;
  enum class ItemCheck { kValid, kNotDone, kFailed, kInputsChanged, kOutputMissing, kOutputChanged };
  // Why an item is not done (kValid when it is); `verify` re-hashes its recorded outputs.
  ItemCheck CheckItem(const Stage& stage, const StageContext& context, const StageItem& item, const Manifest& manifest,
                      bool verify) const;
  void DescribeItems(Stage& stage, const StageContext& context, const Manifest& manifest, bool verify, bool upstream_ok,
                     StageStatus& status) const;
  Recipe recipe_;
  std::vector<std::string> order_;
  std::map<std::string, std::unique_ptr<Stage>> stages_;
  std::map<std::string, std::string> fingerprints_;
  std::map<std::string, std::set<std::string>> readable_;  // per stage: its dependencies, transitively
  std::map<std::string, nlohmann::json> fingerprint_inputs_;
  std::unique_ptr<class ThreadPool> pool_;
};

}  // namespace ngdf
