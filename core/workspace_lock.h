// The workspace lock: an advisory flock(2) on <workdir>/.ngdf.lock, held for as long as a
// command writes into the workspace. A plain run or a clean holds it exclusively; shard runs
// (--shard K/N) hold it shared, as co-owners that write disjoint items. A command that cannot
// get it fails at once, naming the holder. The kernel drops the lock when its holder exits, so a
// killed run never leaves the workspace locked.
#pragma once

#include <filesystem>
#include <string>

namespace ngdf {

class WorkspaceLock {
 public:
  enum class Mode { kExclusive, kShared };
  // Creates the workdir if needed. Throws InputError naming the workspace and its holder (pid
  // and command line) when another process holds the lock in a conflicting mode.
  WorkspaceLock(const std::filesystem::path& workdir, Mode mode, const std::string& command);
  ~WorkspaceLock();
  WorkspaceLock(const WorkspaceLock&) = delete;
  WorkspaceLock& operator=(const WorkspaceLock&) = delete;

 private:
  int fd_ = -1;
};

}  // namespace ngdf
