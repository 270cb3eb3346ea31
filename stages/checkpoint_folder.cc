#include "stages/checkpoint_folder.h"

#include <algorithm>
#include <cstdio>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/hash.h"
#include "core/log.h"
#include "pipeline/manifest.h"

namespace ngdf {

namespace fs = std::filesystem;

namespace {

// The names Commit gives: step_<9 digits>.h5.
bool IsCheckpointName(const fs::path& path) {
  const std::string name = path.filename().string();
  return name.rfind("step_", 0) == 0 && path.extension() == ".h5";
}

}  // namespace

CheckpointFolder::CheckpointFolder(const fs::path& stage_dir, int keep)
    : folder_(stage_dir / "checkpoints"), keep_(keep) {
  fs::create_directories(folder_);
  RemoveStaleTemporaries(folder_);
  for (const auto& entry : fs::directory_iterator(folder_))
    if (IsCheckpointName(entry.path())) kept_.push_back(entry.path().filename().string());
  std::sort(kept_.begin(), kept_.end());
}

fs::path CheckpointFolder::Latest() const {
  const fs::path pointer = folder_ / "latest";
  if (!fs::exists(pointer)) return {};
  std::string name = ReadFileToString(pointer);
  while (!name.empty() && (name.back() == '\n' || name.back() == ' ')) name.pop_back();
  return name.empty() ? fs::path() : folder_ / name;
}

std::vector<fs::path> CheckpointFolder::NewestFirst() const {
  std::vector<fs::path> paths;
  const fs::path latest = Latest();
  if (!latest.empty() && fs::exists(latest)) paths.push_back(latest);
  for (auto it = kept_.rbegin(); it != kept_.rend(); ++it)
    if (folder_ / *it != latest) paths.push_back(folder_ / *it);
  return paths;
}

fs::path ResumeFromNewest(const CheckpointFolder& checkpoints, const std::string& stage, bool force,
                          const std::function<bool(const fs::path&)>& restore) {
  if (force) return {};
  for (const fs::path& path : checkpoints.NewestFirst()) {
    try {
      if (restore(path)) return path;
      LOG_INFO(stage << ": ignoring " << path << " (written by a different recipe or different inputs)");
    } catch (const Error& error) {
      LOG_WARNING(stage << ": ignoring unreadable checkpoint " << path << ": " << error.what());
    }
  }
  return {};
}

// Only the names Commit writes (and its temporaries): a user's files in the folder stay.
void CheckpointFolder::Clear() {
  for (const auto& entry : fs::directory_iterator(folder_)) {
    const std::string name = entry.path().filename().string();
    if (IsCheckpointName(entry.path()) || name == "latest" || IsTemporaryName(name)) fs::remove(entry.path());
  }
  kept_.clear();
}

void CheckpointFolder::Commit(int64_t step, const std::function<void(const fs::path&)>& write) {
  char name[64];
  std::snprintf(name, sizeof(name), "step_%09lld.h5", static_cast<long long>(step));
  CommitFileAtomic(folder_ / name, write);
  WriteFileAtomic(folder_ / "latest", std::string(name) + "\n");
  kept_.push_back(name);
  while (static_cast<int>(kept_.size()) > keep_) {
    fs::remove(folder_ / kept_.front());
    kept_.erase(kept_.begin());
  }
}

void PrepareFreshStart(CheckpointFolder& checkpoints, bool force, const std::function<bool(const fs::path&)>& ours) {
  bool keep = force;
  for (const fs::path& path : checkpoints.NewestFirst()) {
    if (!keep) break;
    try {
      keep = ours(path);
    } catch (const Error&) {
      keep = false;
    }
  }
  if (!keep) checkpoints.Clear();
}

std::vector<std::string> ObjectsDoneInStages(const StageContext& context, const std::vector<std::string>& stages,
                                             const std::vector<std::string>& requested, const std::string& option) {
  std::vector<Manifest> manifests;
  for (const auto& stage : stages) manifests.push_back(context.UpstreamManifest(stage));
  auto done_everywhere = [&](const std::string& id) {
    for (const auto& manifest : manifests) {
      const auto it = manifest.items.find(id);
      if (it == manifest.items.end() || it->second.status != ItemStatus::kDone) return false;
    }
    return true;
  };
  std::vector<std::string> ids;
  if (requested.empty()) {
    for (const auto& [id, record] : manifests.front().items)
      if (done_everywhere(id)) ids.push_back(id);
  } else {
    for (const auto& id : requested) {
      NGDF_CHECK_INPUT(manifests.front().items.count(id),
                       option << ": '" << id << "' is not an object of the " << stages.front() << " stage");
      if (done_everywhere(id)) ids.push_back(id);
    }
  }
  return ids;
}

std::vector<StageItem> SingleItemOver(const StageContext& context, const std::vector<std::string>& stages,
                                      const std::vector<std::string>& requested, const std::string& option,
                                      const std::string& item_id) {
  const std::vector<std::string> ids = ObjectsDoneInStages(context, stages, requested, option);
  if (ids.empty() || (!requested.empty() && ids.size() != requested.size())) return {};  // wait for all requested
  Hasher hasher;
  for (const std::string& stage : stages) {
    const Manifest manifest = context.UpstreamManifest(stage);
    hasher.Add(manifest.fingerprint);
    for (const auto& id : ids) hasher.Add(id).Add(manifest.items.at(id).input_hash);
  }
  return {StageItem{item_id, hasher.Digest()}};
}

}  // namespace ngdf
