// Pipeline::Status (what `ngdf status` prints) and Pipeline::Clean (what `ngdf clean` deletes).
#include <fnmatch.h>

#include <algorithm>
#include <set>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/log.h"
#include "pipeline/runner.h"
#include "pipeline/workspace_lock.h"

namespace ngdf {
namespace fs = std::filesystem;

std::vector<StageStatus> Pipeline::Status(bool verify) const {
  std::vector<StageStatus> statuses;
  std::map<std::string, StageState> states;
  for (const auto& name : order_) {
    Stage& stage = *stages_.at(name);
    StageStatus status;
    status.stage = name;
    status.fingerprint = fingerprints_.at(name);
    StageContext context = MakeContext(name);
    const Manifest manifest = ReadMergedManifest(context.stage_dir, status.fingerprint);
    bool upstream_ok = true;
    for (const auto& dep : stage.dependencies()) upstream_ok = upstream_ok && states[dep] == StageState::kFresh;
    if (manifest.fingerprint.empty()) {
      status.state = StageState::kMissing;
      status.reason = "never run";
    } else if (manifest.fingerprint != status.fingerprint) {
      status.state = StageState::kStale;
      status.reason = "options or upstream changed since the last run";
    } else {
      DescribeItems(stage, context, manifest, verify, upstream_ok, status);
    }
    states[name] = status.state;
    statuses.push_back(status);
  }
  return statuses;
}

// Counts a stage's items by what keeps each from being done: changed inputs or outputs make the
// stage stale (its items will be redone), failures and items never run leave it incomplete.
void Pipeline::DescribeItems(Stage& stage, const StageContext& context, const Manifest& manifest, bool verify,
                             bool upstream_ok, StageStatus& status) const {
  std::map<ItemCheck, int> counts;
  const std::vector<StageItem> items = stage.ListItems(context);
  status.items_total = static_cast<int>(items.size());
  for (const auto& item : items) ++counts[CheckItem(stage, context, item, manifest, verify)];
  status.items_done = counts[ItemCheck::kValid];
  status.items_failed = counts[ItemCheck::kFailed];
  const int changed = counts[ItemCheck::kInputsChanged], missing = counts[ItemCheck::kOutputMissing],
            edited = counts[ItemCheck::kOutputChanged], pending = counts[ItemCheck::kNotDone];
  std::ostringstream reason;
  if (!upstream_ok) reason << "an upstream stage is not fresh; ";
  if (changed > 0) reason << changed << " with inputs changed since they were made; ";
  if (edited > 0) reason << edited << " with outputs that differ from what the manifest recorded; ";
  if (missing > 0) reason << missing << " with outputs missing; ";
  if (status.items_failed > 0) reason << status.items_failed << " failed (retried on the next run); ";
  if (pending > 0) reason << pending << " not yet done; ";
  status.reason = reason.str();
  if (status.reason.size() >= 2) status.reason.resize(status.reason.size() - 2);
  if (status.items_done == status.items_total && upstream_ok)
    status.state = StageState::kFresh;
  else if (changed > 0 || edited > 0 || missing > 0)
    status.state = StageState::kStale;
  else
    status.state = StageState::kIncomplete;
}

namespace {

// A manifest's output path that stays inside the stage folder.
bool InsideFolder(const std::string& relative) {
  const fs::path path = fs::path(relative).lexically_normal();
  if (path.empty() || path.is_absolute()) return false;
  for (const auto& part : path)
    if (part == "..") return false;
  return true;
}

// Deletes what ngdf wrote into one stage folder: the outputs its manifests record, the files
// matching the stage's OwnedPatterns, temporaries, the manifests, then empty folders. Anything
// else stays and is named in `kept`.
void CleanStageFolder(const fs::path& dir, const Stage& stage, std::vector<std::string>* kept) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return;
  std::vector<fs::path> manifests;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string file = entry.path().filename().string();
    if (file == "manifest.json" || (file.rfind("manifest.shard-", 0) == 0 && entry.path().extension() == ".json"))
      manifests.push_back(entry.path());
  }
  for (const fs::path& manifest : manifests) {
    try {
      for (const auto& [id, item] : ReadManifest(manifest).items)
        for (const auto& [output, hash] : item.outputs)
          if (InsideFolder(output)) fs::remove(dir / output, ec);
    } catch (const InputError& e) {
      LOG_WARNING("clean: " << e.what() << "; its outputs are not known");
    }
  }
  // One walk finds ngdf's files and the folders that may be empty once they are gone.
  const std::vector<std::string> patterns = stage.OwnedPatterns();
  std::vector<fs::path> owned, folders;
  for (auto it = fs::recursive_directory_iterator(dir, ec); it != fs::recursive_directory_iterator();
       it.increment(ec)) {
    if (ec) break;
    if (it->is_directory(ec) && !it->is_symlink(ec)) folders.push_back(it->path());
    const std::string relative = it->path().lexically_relative(dir).generic_string();
    bool mine = IsTemporaryName(it->path().filename().string());
    for (const std::string& pattern : patterns)
      mine = mine || (it->is_regular_file(ec) && ::fnmatch(pattern.c_str(), relative.c_str(), FNM_PATHNAME) == 0);
    if (mine) owned.push_back(it->path());
  }
  for (const fs::path& path : owned) fs::remove_all(path, ec);
  for (const fs::path& manifest : manifests) fs::remove(manifest, ec);
  // Empty folders, deepest first; the stage folder last.
  std::sort(folders.begin(), folders.end(),
            [](const fs::path& a, const fs::path& b) { return a.string() > b.string(); });
  folders.push_back(dir);
  for (const fs::path& folder : folders)
    if (fs::is_empty(folder, ec)) fs::remove(folder, ec);
  if (!fs::exists(dir, ec)) return;
  for (auto it = fs::recursive_directory_iterator(dir, ec); it != fs::recursive_directory_iterator();
       it.increment(ec)) {
    if (ec) break;
    if (!it->is_directory(ec)) kept->push_back(it->path().string());
  }
}

}  // namespace

std::vector<std::string> Pipeline::Clean(const std::string& name) {
  stage(name);
  if (!IsWorkspace(recipe_.workdir))
    throw InputError(recipe_.workdir.string() +
                     " is not an ngdf workspace (it has no recipe.resolved.yaml); clean removed nothing");
  const WorkspaceLock lock(recipe_.workdir, WorkspaceLock::Mode::kExclusive, "ngdf clean " + recipe_.file.string());
  const std::vector<std::string> affected = Dependents(name);
  std::vector<std::string> kept;
  for (const auto& stage_name : affected)
    CleanStageFolder(recipe_.workdir / stage_name, *stages_.at(stage_name), &kept);
  if (!kept.empty()) {
    std::string list;
    for (size_t i = 0; i < kept.size() && i < 5; ++i) list += (i ? ", " : "") + kept[i];
    LOG_WARNING("clean: kept " << kept.size() << " file(s) that ngdf did not write: " << list
                               << (kept.size() > 5 ? ", ..." : ""));
  }
  return affected;
}

}  // namespace ngdf
