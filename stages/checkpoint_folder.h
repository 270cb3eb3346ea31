// The checkpoints/ folder of a stage that trains one model: step_<n>.h5 files, each complete or
// absent, and a `latest` file naming the newest one. Shared by the train and pretrain stages.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "pipeline/stage.h"

namespace ngdf {

class CheckpointFolder {
 public:
  // Creates the folder, removes leftovers of killed writers and keeps at most `keep` step files.
  CheckpointFolder(const std::filesystem::path& stage_dir, int keep);
  // The checkpoint `latest` names; empty when there is none.
  std::filesystem::path Latest() const;
  // Every checkpoint on disk, newest first (the one `latest` names leads).
  std::vector<std::filesystem::path> NewestFirst() const;
  // Removes every checkpoint (a fresh start).
  void Clear();
  // Writes step_<step>.h5 atomically through `write`, points `latest` at it, prunes old ones.
  void Commit(int64_t step, const std::function<void(const std::filesystem::path& temporary)>& write);

 private:
  std::filesystem::path folder_;
  int keep_;
  std::vector<std::string> kept_;  // step files on disk, oldest first
};

// Resumes from the newest checkpoint that `restore` takes: tried newest first, `restore` returns
// false for another run's checkpoint and throws Error for an unreadable one (a truncated newest
// file), which is reported and the next older one tried. Returns the path taken, or empty (then
// the caller starts afresh); with `force` (--force) none is tried.
std::filesystem::path ResumeFromNewest(const CheckpointFolder& checkpoints, const std::string& stage, bool force,
                                       const std::function<bool(const std::filesystem::path&)>& restore);

// Before a start from step 0. Without `force` the folder is cleared. With it (--force), the
// checkpoints stay when `ours` accepts every one (this very run's stamp): the rerun writes the
// same bytes over them step by step, so a forced rerun that is killed loses none of them and the
// next run resumes where it stopped; any other checkpoint there clears the folder.
void PrepareFreshStart(CheckpointFolder& checkpoints, bool force,
                       const std::function<bool(const std::filesystem::path&)>& ours);

// The requested object ids (every id of stages.front() when empty) that all `stages` have done;
// a requested id stages.front() does not know is an InputError naming `option`.
std::vector<std::string> ObjectsDoneInStages(const StageContext& context, const std::vector<std::string>& stages,
                                             const std::vector<std::string>& requested, const std::string& option);

// The single item of a stage that fits one model over `ids` ("model", "encoder"), hashed over
// the stages' fingerprints and the ids' input hashes; none while a requested id is not done.
std::vector<StageItem> SingleItemOver(const StageContext& context, const std::vector<std::string>& stages,
                                      const std::vector<std::string>& requested, const std::string& option,
                                      const std::string& item_id);

}  // namespace ngdf
