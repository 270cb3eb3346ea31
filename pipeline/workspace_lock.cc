#include "pipeline/workspace_lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "core/atomic_file.h"
#include "core/error.h"

namespace ngdf {

namespace fs = std::filesystem;

bool Writable(const fs::path& folder) {
  return ::access(folder.c_str(), W_OK) == 0 || (errno != EROFS && errno != EACCES && errno != EPERM);
}

bool IsWorkspace(const fs::path& workdir) {
  std::error_code ec;
  const fs::path resolved = workdir / "recipe.resolved.yaml";
  if (fs::is_regular_file(resolved, ec) && ReadFileToString(resolved).rfind(kResolvedRecipeHeader, 0) == 0) return true;
  return IsNgdfLockFile(workdir / ".ngdf.lock");
}

namespace {

// The holder's line ("pid P: COMMAND"), or what is known of it.
std::string Holder(int fd) {
  char buffer[512] = {};
  const ssize_t n = ::pread(fd, buffer, sizeof(buffer) - 1, 0);
  std::string text = n > 0 ? std::string(buffer, size_t(n)) : std::string();
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
  const size_t last = text.rfind('\n');
  if (last != std::string::npos) text = text.substr(last + 1);
  return text.empty() ? "another ngdf process" : text;
}

}  // namespace

bool IsNgdfLockFile(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return false;
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) return false;
  char buffer[256] = {};
  const ssize_t n = ::pread(fd, buffer, sizeof(buffer) - 1, 0);
  ::close(fd);
  const std::string text = n > 0 ? std::string(buffer, size_t(n)) : std::string();
  return text.rfind(kWorkspaceLockHeader, 0) == 0 ||
         (text.rfind("pid ", 0) == 0 && text.find(": ngdf ") != std::string::npos);
}

WorkspaceLock::WorkspaceLock(const fs::path& workdir, Mode mode, const std::string& command) {
  std::error_code ec;
  fs::create_directories(workdir, ec);
  const fs::path path = workdir / ".ngdf.lock";
  if (fs::exists(fs::symlink_status(path, ec)) && !fs::is_regular_file(fs::symlink_status(path, ec)))
    throw InputError(path.string() + ": the workspace lock is not a regular file; remove it");
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644);
  if (fd_ < 0) throw InputError(path.string() + ": cannot open the workspace lock: " + std::strerror(errno));
  // Shard runs first try to hold it alone: the first of them writes what they share, then lets
  // the others in (Share). One that finds it held by a shard run waits briefly for that.
  const auto fail = [&](int error) {
    const std::string holder = Holder(fd_);
    ::close(fd_);
    fd_ = -1;
    if (error == EWOULDBLOCK)
      throw InputError("workspace " + workdir.string() + " is in use by " + holder +
                       "; wait for it to finish (shard runs of one recipe may share a workspace, other runs may not)");
    throw InputError(path.string() + ": cannot lock the workspace: " + std::strerror(error));
  };
  const bool alone = ::flock(fd_, LOCK_EX | LOCK_NB) == 0;
  if (!alone && mode == Mode::kExclusive) fail(errno);
  if (!alone) {
    int error = 0;
    // Up to 20 s: the first shard run holds it alone only while it writes the resolved recipe,
    // but a loaded machine may stretch that. (Which process holds it cannot be told reliably
    // here: the holder writes its line only after taking the lock, so a plain run is waited for
    // too, and then named.)
    for (int attempt = 0; attempt < 400; ++attempt) {
      if (::flock(fd_, LOCK_SH | LOCK_NB) == 0) {
        error = 0;
        break;
      }
      error = errno;
      if (error != EWOULDBLOCK) break;
      ::usleep(50'000);
    }
    if (error != 0) fail(error);
  }
  first_holder_ = alone;
  // Record the holder for whoever is refused next; shared holders append their lines.
  const std::string line = "pid " + std::to_string(::getpid()) + ": " + command + "\n";
  if (alone) {
    const std::string text = std::string(kWorkspaceLockHeader) + "\n" + line;
    if (::ftruncate(fd_, 0) == 0) (void)::pwrite(fd_, text.data(), text.size(), 0);
  } else {
    const off_t end = ::lseek(fd_, 0, SEEK_END);
    if (end >= 0) (void)::pwrite(fd_, line.data(), line.size(), end);
  }
}

void WorkspaceLock::Share() {
  if (fd_ >= 0 && first_holder_) (void)::flock(fd_, LOCK_SH);
}

WorkspaceLock::~WorkspaceLock() {
  if (fd_ >= 0) ::close(fd_);
}

}  // namespace ngdf
