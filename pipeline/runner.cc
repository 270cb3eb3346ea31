#include "pipeline/runner.h"

#include <algorithm>
#include <chrono>
#include <mutex>
#include <set>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/hash.h"
#include "core/log.h"
#include "core/progress.h"
#include "core/strings.h"
#include "core/thread_pool.h"
#include "core/version.h"
#include "pipeline/workspace_lock.h"

namespace ngdf {
namespace fs = std::filesystem;

namespace {

// The resolved recipe's content less its comment lines (which name the recipe file): what shard
// runs of one workspace must agree on.
std::string ResolvedRecipeBody(const std::string& text) {
  std::string body;
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);)
    if (line.rfind("#", 0) != 0) body += line + "\n";
  return body;
}

// The items that shard K of N runs. Shards split items by a hash of the id, not by position: an
// object lands in the same shard in every stage, whatever the other shards have finished, so
// shard runs may go on at once.
std::vector<StageItem> ShardItems(const std::vector<StageItem>& all, const RunOptions& options) {
  std::vector<StageItem> items;
  for (const StageItem& item : all)
    if (static_cast<int>(HashBytes(item.id) % static_cast<uint64_t>(options.shards)) == options.shard)
      items.push_back(item);
  return items;
}

// The records a run writes: a shard manifest records only its own items, the main one everything.
Manifest OwnRecords(const Manifest& merged, const std::vector<StageItem>& items, bool sharded) {
  Manifest own = merged;
  if (!sharded) return own;
  own.items.clear();
  for (const auto& item : items) {
    const auto it = merged.items.find(item.id);
    if (it != merged.items.end()) own.items[item.id] = it->second;
  }
  return own;
}

// One item's run as a manifest record: a failure is recorded with its message, not thrown (one bad
// object does not stop the others); cancellation is thrown.
ItemRecord RunOneItem(const std::string& name, Stage& stage, const StageContext& context, const StageItem& item) {
  const auto item_start = std::chrono::steady_clock::now();
  ItemRecord record;
  record.input_hash = item.input_hash;
  try {
    record.summary = stage.RunItem(context, item);
    record.status = ItemStatus::kDone;
    for (const fs::path& output : stage.ItemOutputs(context, item))
      if (fs::is_regular_file(output))
        record.outputs[output.lexically_relative(context.stage_dir).generic_string()] = HashFile(output);
    FaultPoint("item_done");
  } catch (const Cancelled&) {
    throw;
  } catch (const std::bad_alloc&) {
    record.status = ItemStatus::kFailed;
    record.error = name + ": " + item.id + ": out of memory (a corrupt input or too large a count?)";
  } catch (const std::exception& e) {
    record.status = ItemStatus::kFailed;
    record.error = e.what();
  }
  record.seconds = SecondsSince(item_start);
  return record;
}

// Sets the summary's done and failed counts from the manifest's records of `items`.
void CountItems(const std::vector<StageItem>& items, const Manifest& manifest, StageRunSummary& result) {
  result.items_done = 0;
  result.items_failed = 0;
  for (const auto& item : items) {
    const auto it = manifest.items.find(item.id);
    if (it == manifest.items.end()) continue;
    (it->second.status == ItemStatus::kDone ? result.items_done : result.items_failed) += 1;
  }
}

// The main manifest after a run: records of items the stage no longer lists are dropped, and the
// shard manifests, already folded in, are removed.
void WriteFinalManifest(const fs::path& manifest_path, const fs::path& stage_dir, const Manifest& own,
                        const std::vector<StageItem>& items) {
  Manifest final_manifest = own;
  final_manifest.items.clear();
  for (const auto& item : items)
    if (own.items.count(item.id)) final_manifest.items[item.id] = own.items.at(item.id);
  WriteManifest(manifest_path, final_manifest);
  for (const auto& entry : fs::directory_iterator(stage_dir))
    if (entry.path().filename().string().rfind("manifest.shard-", 0) == 0) fs::remove(entry.path());
}

std::string FormatSummary(const nlohmann::json& summary) {
  if (!summary.is_object() || summary.empty()) return "";
  std::ostringstream out;
  bool first = true;
  for (const auto& [key, value] : summary.items()) {
    if (value.is_object() || value.is_array()) continue;
    out << (first ? "" : ", ") << key << " " << (value.is_string() ? value.get<std::string>() : value.dump());
    first = false;
  }
  return out.str();
}

void EmitYaml(YAML::Emitter& out, const nlohmann::json& json) {
  if (json.is_object()) {
    out << YAML::BeginMap;
    for (const auto& [key, value] : json.items()) {
      out << YAML::Key << key << YAML::Value;
      EmitYaml(out, value);
    }
    out << YAML::EndMap;
  } else if (json.is_array()) {
    out << YAML::Flow << YAML::BeginSeq;
    for (const auto& value : json) EmitYaml(out, value);
    out << YAML::EndSeq;
  } else if (json.is_string()) {
    out << YAML::DoubleQuoted << json.get<std::string>();
  } else if (json.is_null()) {
    out << YAML::Null;
  } else {
    out << json.dump();
  }
}

}  // namespace

const char* ToString(StageState state) {
  switch (state) {
    case StageState::kFresh:
      return "fresh";
    case StageState::kIncomplete:
      return "incomplete";
    case StageState::kStale:
      return "stale";
    default:
      return "missing";
  }
}

int RunSummary::failed_items() const {
  int failed = 0;
  for (const auto& s : stages) failed += s.items_failed;
  return failed;
}

Pipeline::Pipeline(const Recipe& recipe, const StageRegistry& registry) : recipe_(recipe) {
  std::vector<std::string> names = recipe.stage_order;
  for (const auto& name : names) {
    if (!registry.Has(name)) {
      throw InputError(recipe.file.string() + ": unknown stage 'stages." + name + "'; did you mean '" +
                       NearestWord(name, registry.Names()) + "'? (stages: " + Join(registry.Names(), ", ") + ")");
    }
  }
  std::sort(names.begin(), names.end(),
            [&](const std::string& a, const std::string& b) { return registry.Order(a) < registry.Order(b); });
  order_ = names;
  for (const auto& name : order_) {
    auto stage = registry.Create(name);
    StageConfig config{recipe.stage_sections.at(name), recipe.objects, &recipe_.paths};
    try {
      stage->Configure(config);
    } catch (const InputError& e) {
      throw InputError(recipe.file.string() + ": " + e.what());
    }
    // After Configure: a stage's options may choose its upstream.
    for (const auto& dep : stage->dependencies()) {
      if (!recipe.stage_sections.count(dep))
        throw InputError(recipe.file.string() + ": stage '" + name + "' needs stage '" + dep + "'; add a 'stages." +
                         dep + "' section (it may be empty: " + dep + ": {})");
      if (registry.Order(dep) >= registry.Order(name))
        throw Error("stage " + name + " depends on " + dep + ", which is registered after it");
    }
    // Fingerprint: what the stage is, how it is configured, and what it reads from.
    nlohmann::json inputs;
    inputs["stage"] = name;
    inputs["schema_version"] = stage->schema_version();
    inputs["options"] = stage->FingerprintOptions();
    if (!stage->ResolvedObjects().is_null()) inputs["objects"] = stage->ResolvedObjects();
    inputs["seed"] = recipe.seed;
    nlohmann::json upstream = nlohmann::json::object();
    for (const auto& dep : stage->dependencies()) upstream[dep] = fingerprints_.at(dep);
    inputs["upstream"] = upstream;
    fingerprints_[name] = HexDigest(HashBytes(inputs.dump()));
    std::set<std::string>& readable = readable_[name];
    for (const auto& dep : stage->dependencies()) {
      readable.insert(dep);
      readable.insert(readable_.at(dep).begin(), readable_.at(dep).end());
    }
    fingerprint_inputs_[name] = inputs;
    stages_[name] = std::move(stage);
  }
}

Pipeline::~Pipeline() = default;

const Stage& Pipeline::stage(const std::string& name) const {
  const auto it = stages_.find(name);
  if (it == stages_.end())
    throw InputError("stage '" + name + "' is not in recipe " + recipe_.file.string() +
                     " (stages: " + Join(order_, ", ") + ")");
  return *it->second;
}

std::string Pipeline::Fingerprint(const std::string& name) const { return fingerprints_.at(name); }

StageContext Pipeline::MakeContext(const std::string& name) const {
  StageContext context;
  context.recipe = &recipe_;
  context.workdir = recipe_.workdir;
  context.stage_dir = recipe_.workdir / name;
  context.fingerprint = fingerprints_.at(name);
  context.seed = recipe_.seed;
  context.threads = ResolveThreadCount(recipe_.threads);
  context.pool = pool_.get();
  context.cancel = &GlobalCancellation();
  context.readable = &readable_.at(name);
  context.fingerprints = &fingerprints_;
  return context;
}

std::vector<std::string> Pipeline::Dependents(const std::string& name) const {
  std::set<std::string> affected{name};
  for (const auto& candidate : order_) {
    for (const auto& dep : stages_.at(candidate)->dependencies())
      if (affected.count(dep)) affected.insert(candidate);
  }
  std::vector<std::string> ordered;
  for (const auto& candidate : order_)
    if (affected.count(candidate)) ordered.push_back(candidate);
  return ordered;
}

std::vector<std::string> Pipeline::ShardableOf(const std::vector<std::string>& selected) const {
  std::set<std::string> left_out;
  for (const auto& name : order_)
    if (stages_.at(name)->gathers_objects())
      for (const auto& dependent : Dependents(name)) left_out.insert(dependent);
  std::vector<std::string> kept;
  for (const auto& name : selected) {
    if (!left_out.count(name)) {
      kept.push_back(name);
      continue;
    }
    LOG_INFO("== " << name << ": "
                   << (stages_.at(name)->gathers_objects() ? "gathers every object" : "comes after a stage that does")
                   << "; it runs in the merging run without --shard (skipped here)");
  }
  return kept;
}

std::vector<std::string> Pipeline::Selected(const RunOptions& options) const {
  if (!options.only.empty() && !options.from.empty()) throw InputError("use --only or --from, not both");
  std::vector<std::string> selected;
  if (!options.only.empty()) {
    for (const auto& name : order_) {
      if (std::find(options.only.begin(), options.only.end(), name) != options.only.end()) selected.push_back(name);
    }
    for (const auto& name : options.only) stage(name);  // names an unknown stage
    return selected;
  }
  if (!options.from.empty()) {
    stage(options.from);
    bool on = false;
    for (const auto& name : order_) {
      on = on || name == options.from;
      if (on) selected.push_back(name);
    }
    return selected;
  }
  return order_;
}

Pipeline::ItemCheck Pipeline::CheckItem(const Stage& stage, const StageContext& context, const StageItem& item,
                                        const Manifest& manifest, bool verify) const {
  const auto it = manifest.items.find(item.id);
  if (it == manifest.items.end()) return ItemCheck::kNotDone;
  if (it->second.status != ItemStatus::kDone) return ItemCheck::kFailed;
  if (it->second.input_hash != item.input_hash) return ItemCheck::kInputsChanged;
  for (const auto& output : stage.ItemOutputs(context, item))
    if (!fs::exists(output)) return ItemCheck::kOutputMissing;
  if (verify)
    for (const auto& [file, hash] : it->second.outputs) {
      const fs::path path = context.stage_dir / file;
      std::error_code ec;
      if (!fs::is_regular_file(path, ec)) return ItemCheck::kOutputMissing;
      if (HashFile(path) != hash) return ItemCheck::kOutputChanged;
    }
  return ItemCheck::kValid;
}

void Pipeline::WriteResolvedRecipe() const {
  fs::create_directories(recipe_.workdir);
  std::string header = kResolvedRecipeHeader + std::string(VersionString()) + " from " + recipe_.file.string() + "\n";
  for (const auto& base : recipe_.bases) header += "# merged over base recipe " + base.string() + "\n";
  WriteFileAtomic(recipe_.workdir / "recipe.resolved.yaml", header + ResolvedRecipeText());
}

std::string Pipeline::ResolvedRecipeText() const {
  nlohmann::json resolved;
  resolved["name"] = recipe_.name;
  resolved["workdir"] = recipe_.workdir.string();
  resolved["seed"] = recipe_.seed;
  resolved["threads"] = recipe_.threads;
  for (const auto& name : order_)
    if (!stages_.at(name)->ResolvedObjects().is_null()) resolved["objects"] = stages_.at(name)->ResolvedObjects();
  nlohmann::json stage_sections = nlohmann::json::object();
  for (const auto& name : order_) stage_sections[name] = stages_.at(name)->ResolvedOptions();
  resolved["stages"] = stage_sections;
  YAML::Emitter out;
  EmitYaml(out, resolved);
  return std::string(out.c_str()) + "\n";
}

RunSummary Pipeline::Run(const RunOptions& options) {
  if (options.shards < 1 || options.shard < 0 || options.shard >= options.shards)
    throw InputError("--shard K/N needs 0 <= K < N");
  const bool sharded = options.shards > 1;
  const std::vector<std::string> selected = sharded ? ShardableOf(Selected(options)) : Selected(options);
  std::error_code ec;
  if (fs::exists(recipe_.workdir, ec) && !fs::is_empty(recipe_.workdir, ec) && !IsWorkspace(recipe_.workdir))
    throw InputError("workdir " + recipe_.workdir.string() +
                     " holds files and is not an ngdf workspace (no recipe.resolved.yaml); give a new or empty folder");
  if (IsWorkspace(recipe_.workdir) && !Writable(recipe_.workdir)) return RunReadOnly(selected, options);
  WorkspaceLock lock(recipe_.workdir, sharded ? WorkspaceLock::Mode::kShared : WorkspaceLock::Mode::kExclusive,
                     "ngdf run " + recipe_.file.string() +
                         (sharded ? " --shard " + std::to_string(options.shard) + "/" + std::to_string(options.shards)
                                  : std::string()));
  if (sharded && !lock.first_holder()) {
    // Other shard runs are in the workspace: join them only with the same resolved recipe.
    const fs::path resolved = recipe_.workdir / "recipe.resolved.yaml";
    const std::string theirs = fs::exists(resolved) ? ResolvedRecipeBody(ReadFileToString(resolved)) : "";
    const std::string ours = ResolvedRecipeBody(ResolvedRecipeText());
    if (theirs != ours)
      throw InputError("workspace " + recipe_.workdir.string() +
                       " is in use by shard runs of another resolved recipe (fingerprint " +
                       HexDigest(HashBytes(theirs)) + ", this run's " + HexDigest(HashBytes(ours)) +
                       "); shard runs may share a workspace only when their resolved recipes agree: compare " +
                       resolved.string() + " with this run's options");
  } else {
    // A kill between writing and renaming recipe.resolved.yaml leaves its temporary here.
    RemoveStaleTemporaries(recipe_.workdir);
    WriteResolvedRecipe();
  }
  lock.Share();  // the first shard run lets the others in once the recipe they must agree on is written
  pool_ = std::make_unique<ThreadPool>(recipe_.threads);
  RunSummary summary;
  for (const auto& name : selected) {
    // Every dependency must be fresh, whether it ran just now or earlier.
    for (const auto& dep : stages_.at(name)->dependencies()) {
      const Manifest upstream = ReadMergedManifest(recipe_.workdir / dep, fingerprints_.at(dep));
      if (upstream.fingerprint != fingerprints_.at(dep)) {
        throw InputError("stage '" + name + "' needs stage '" + dep + "', which is " +
                         (upstream.fingerprint.empty() ? "missing" : "stale") + ": run `ngdf run " +
                         recipe_.file.string() + " --only " + dep + "` first");
      }
    }
    GlobalCancellation().ThrowIfCancelled();
    summary.stages.push_back(RunStage(name, options));
  }
  pool_.reset();
  return summary;
}

// A workspace on a read-only mount (or without write permission) can still be run: when every
// selected stage is fresh there is nothing to write, so the run succeeds without taking the lock
// (no one can write there to race it); otherwise it names the first stage that would write.
RunSummary Pipeline::RunReadOnly(const std::vector<std::string>& selected, const RunOptions& options) const {
  const std::string where = "workdir " + recipe_.workdir.string() + " is read-only";
  if (options.force) throw InputError(where + ", so --force cannot redo anything there");
  const std::vector<StageStatus> statuses = Status(options.verify);
  RunSummary summary;
  for (const auto& name : selected) {
    const auto status =
        std::find_if(statuses.begin(), statuses.end(), [&](const StageStatus& s) { return s.stage == name; });
    NGDF_CHECK(status != statuses.end(), "no status for stage " << name);
    if (status->state != StageState::kFresh)
      throw InputError(where + " and stage '" + name + "' is " + ToString(status->state) + " (" + status->reason +
                       "); run it in a writable copy of the workspace");
    StageRunSummary result;
    result.stage = name;
    result.skipped_fresh = true;
    result.items_total = status->items_total;
    result.items_done = status->items_done;
    LOG_INFO("== " << name << ": fresh, " << status->items_total << " items, skipped (read-only workspace)");
    summary.stages.push_back(result);
  }
  return summary;
}

StageRunSummary Pipeline::RunStage(const std::string& name, const RunOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  Stage& stage = *stages_.at(name);
  StageContext context = MakeContext(name);
  context.force = options.force;
  SetFaultScope(name);
  StageRunSummary result;
  result.stage = name;
  const std::string fingerprint = fingerprints_.at(name);
  const bool sharded = options.shards > 1;
  const std::vector<StageItem> listed = stage.ListItems(context);
  for (const StageItem& item : listed)
    NGDF_CHECK_INPUT(IsPlainFileName(item.id), "stage '" << name << "': the item id '" << item.id
                                                         << "' cannot name a file in " << context.stage_dir.string()
                                                         << " (empty, '.', '..' or a path); rename its input");
  const std::vector<StageItem> items = ShardItems(listed, options);
  result.items_total = static_cast<int>(items.size());

  Manifest merged = ReadMergedManifest(context.stage_dir, fingerprint);
  if (merged.fingerprint != fingerprint || options.force) {
    if (!merged.fingerprint.empty() && merged.fingerprint != fingerprint)
      LOG_INFO("== " << name << ": options or upstream changed, redoing every item");
    merged.items.clear();
  }
  merged.stage = name;
  merged.fingerprint = fingerprint;
  merged.fingerprint_inputs = fingerprint_inputs_.at(name);
  merged.ngdf_version = VersionString();

  std::vector<StageItem> pending;
  for (const auto& item : items)
    if (CheckItem(stage, context, item, merged, options.verify) != ItemCheck::kValid) pending.push_back(item);
  const fs::path manifest_path =
      sharded ? ShardManifestPath(context.stage_dir, options.shard, options.shards) : ManifestPath(context.stage_dir);
  Manifest own = OwnRecords(merged, items, sharded);

  if (pending.empty()) {
    result.skipped_fresh = true;
    CountItems(items, own, result);
    if (!sharded && !fs::exists(manifest_path) && !items.empty()) {
      fs::create_directories(context.stage_dir);
      WriteManifest(manifest_path, own);
    }
    LOG_INFO("== " << name << ": fresh, " << items.size() << " items, skipped");
    result.seconds = SecondsSince(start);
    return result;
  }

  fs::create_directories(context.stage_dir);
  const int stale_temporaries = RemoveStaleTemporaries(context.stage_dir);
  if (stale_temporaries > 0)
    LOG_INFO(name << ": removed " << stale_temporaries << " half-written files of an earlier run");
  LOG_INFO("== " << name << ": " << pending.size() << " of " << items.size() << " items to do (" << stage.description()
                 << ")");
  // A forced run drops the old records before any item runs: if it is killed, the next run
  // finishes the redo instead of trusting the results it was told to redo.
  if (options.force) WriteManifest(manifest_path, own);
  RunPending(name, stage, context, pending, manifest_path, own, result);
  // Items that were already done count as done.
  CountItems(items, own, result);
  if (!sharded) WriteFinalManifest(manifest_path, context.stage_dir, own, items);
  result.seconds = SecondsSince(start);
  LOG_INFO("== " << name << ": " << result.items_done << " done, " << result.items_failed << " failed, "
                 << result.seconds << " s");
  return result;
}

// Runs the pending items (in parallel where the stage allows), writing the manifest after each.
void Pipeline::RunPending(const std::string& name, Stage& stage, const StageContext& context,
                          const std::vector<StageItem>& pending, const fs::path& manifest_path, Manifest& own,
                          StageRunSummary& result) {
  std::mutex manifest_mutex;
  Progress progress(name, static_cast<int64_t>(pending.size()));
  auto run_item = [&](int64_t index, int /*worker*/) {
    const StageItem& item = pending[static_cast<size_t>(index)];
    ItemRecord record = RunOneItem(name, stage, context, item);
    std::lock_guard<std::mutex> lock(manifest_mutex);
    const auto previous = own.items.find(item.id);
    if (previous != own.items.end()) record.attempts = previous->second.attempts + 1;
    own.items[item.id] = record;
    WriteManifest(manifest_path, own);
    if (record.status == ItemStatus::kDone) {
      const std::string details = FormatSummary(record.summary);
      LOG_INFO(name << ": " << item.id << " done in " << record.seconds << " s"
                    << (details.empty() ? "" : " (" + details + ")"));
    } else {
      result.failures.emplace_back(item.id, record.error);
      LOG_ERROR(name << ": " << item.id << " failed: " << record.error);
    }
    ++result.items_run;
    progress.Tick();
  };
  if (stage.parallel_items()) {
    pool_->ParallelFor(static_cast<int64_t>(pending.size()), run_item, &GlobalCancellation());
  } else {
    for (size_t i = 0; i < pending.size(); ++i) {
      GlobalCancellation().ThrowIfCancelled();
      run_item(static_cast<int64_t>(i), 0);
    }
  }
  progress.Finish();
}

}  // namespace ngdf
