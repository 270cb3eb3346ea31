#include "core/workspace_lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "core/error.h"

namespace ngdf {

namespace fs = std::filesystem;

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

WorkspaceLock::WorkspaceLock(const fs::path& workdir, Mode mode, const std::string& command) {
  std::error_code ec;
  fs::create_directories(workdir, ec);
  const fs::path path = workdir / ".ngdf.lock";
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw InputError(path.string() + ": cannot open the workspace lock: " + std::strerror(errno));
  const int operation = (mode == Mode::kExclusive ? LOCK_EX : LOCK_SH) | LOCK_NB;
  if (::flock(fd_, operation) != 0) {
    const int error = errno;
    const std::string holder = Holder(fd_);
    ::close(fd_);
    fd_ = -1;
    if (error == EWOULDBLOCK)
      throw InputError("workspace " + workdir.string() + " is in use by " + holder +
                       "; wait for it to finish (shard runs of one recipe may share a workspace, other runs may not)");
    throw InputError(path.string() + ": cannot lock the workspace: " + std::strerror(error));
  }
  // Record the holder for whoever is refused next; shared holders append their lines.
  const std::string line = "pid " + std::to_string(::getpid()) + ": " + command + "\n";
  if (mode == Mode::kExclusive) {
    if (::ftruncate(fd_, 0) == 0) (void)::pwrite(fd_, line.data(), line.size(), 0);
  } else {
    const off_t end = ::lseek(fd_, 0, SEEK_END);
    if (end >= 0) (void)::pwrite(fd_, line.data(), line.size(), end);
  }
}

WorkspaceLock::~WorkspaceLock() {
  if (fd_ >= 0) ::close(fd_);
}

}  // namespace ngdf
