// The workspace lock: an advisory flock(2) on <workdir>/.ngdf.lock, held for as long as a
// command writes into the workspace. A plain run or a clean holds it exclusively; shard runs
// (--shard K/N) hold it shared, as co-owners that write disjoint items. A command that cannot
// get it fails at once, naming the holder. The kernel drops the lock when its holder exits, so a
// killed run never leaves the workspace locked.
#pragma once

#include <filesystem>
#include <string>

namespace ngdf {

// The first line of every lock file ngdf writes: a folder counts as a workspace by a lock file
// only when it begins so (or with an older ngdf's "pid N: ngdf ..." holder line), never by a
// stray file of that name.
inline constexpr const char* kWorkspaceLockHeader = "ngdf workspace lock";

// True when `path` is a lock file ngdf wrote (its header, or a holder line of an older ngdf).
bool IsNgdfLockFile(const std::filesystem::path& path);

// The first line of every recipe.resolved.yaml ngdf writes begins so.
inline constexpr const char* kResolvedRecipeHeader = "# written by ngdf ";
// A folder is a workspace when it holds a resolved recipe or a lock file that ngdf wrote (by
// their content: a user's file of that name does not make one); the lock file alone marks one
// whose first run was refused or killed before writing the recipe.
bool IsWorkspace(const std::filesystem::path& workdir);
// False for a folder on a read-only mount or without write permission for this user.
bool Writable(const std::filesystem::path& folder);

class WorkspaceLock {
 public:
  enum class Mode { kExclusive, kShared };
  // Creates the workdir if needed. Throws InputError naming the workspace and its holder (pid
  // and command line) when another process holds the lock in a conflicting mode.
  WorkspaceLock(const std::filesystem::path& workdir, Mode mode, const std::string& command);
  ~WorkspaceLock();
  WorkspaceLock(const WorkspaceLock&) = delete;
  WorkspaceLock& operator=(const WorkspaceLock&) = delete;

  // Shared mode: true when this process took the lock while no other process held it (it took
  // it exclusively first, then shared), so it is the first of the shard runs now in the
  // workspace and may write what they must agree on.
  bool first_holder() const { return first_holder_; }
  // Shared mode, first holder only: lets other shard runs in (converts the lock to shared).
  void Share();

 private:
  int fd_ = -1;
  bool first_holder_ = false;
};

}  // namespace ngdf
