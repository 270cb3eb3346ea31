#include "core/atomic_file.h"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>

#include "core/error.h"

namespace ngdf {
namespace fs = std::filesystem;

namespace {

void FsyncPath(const fs::path& path, bool directory) {
  const int fd = ::open(path.c_str(), directory ? (O_RDONLY | O_DIRECTORY) : O_RDONLY);
  if (fd < 0) throw Error("cannot open " + path.string() + " to sync it: " + std::strerror(errno));
  const int rc = ::fsync(fd);
  ::close(fd);
  if (rc != 0 && !directory) throw Error("fsync of " + path.string() + " failed: " + std::strerror(errno));
}

}  // namespace

fs::path TemporaryPathFor(const fs::path& target) {
  static std::atomic<int> counter{0};
  return fs::path(target.string() + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter.fetch_add(1)));
}

void CommitFileAtomic(const fs::path& target, const std::function<void(const fs::path&)>& write) {
  if (target.has_parent_path()) fs::create_directories(target.parent_path());
  const fs::path temporary = TemporaryPathFor(target);
  try {
    write(temporary);
    FsyncPath(temporary, false);
    FaultPoint("before_rename");
    fs::rename(temporary, target);
  } catch (...) {
    std::error_code ignored;
    fs::remove(temporary, ignored);
    throw;
  }
  FsyncPath(target.has_parent_path() ? target.parent_path() : fs::path("."), true);
}

void WriteFileAtomic(const fs::path& target, const std::string& contents) {
  CommitFileAtomic(target, [&](const fs::path& temporary) {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    if (!out) throw Error("cannot create " + temporary.string() + ": " + std::strerror(errno));
    out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
    out.close();
    if (!out) throw Error("cannot write " + temporary.string());
  });
}

bool IsTemporaryName(const std::string& filename, long* writer_pid) {
  const size_t tag = filename.rfind(".tmp.");
  if (tag == std::string::npos || tag == 0) return false;
  const std::string tail = filename.substr(tag + 5);  // "<pid>.<counter>"
  const size_t dot = tail.find('.');
  if (dot == std::string::npos || dot == 0 || dot + 1 == tail.size()) return false;
  for (size_t i = 0; i < tail.size(); ++i)
    if (i != dot && !std::isdigit(static_cast<unsigned char>(tail[i]))) return false;
  if (dot > 9) return false;  // not a pid
  if (writer_pid) *writer_pid = std::stol(tail.substr(0, dot));
  return true;
}

int RemoveStaleTemporaries(const fs::path& directory) {
  int removed = 0;
  std::error_code ec;
  if (!fs::is_directory(directory, ec)) return 0;
  for (const auto& entry : fs::directory_iterator(directory, ec)) {
    long pid = 0;
    if (!IsTemporaryName(entry.path().filename().string(), &pid)) continue;
    // kill(pid, 0) fails with ESRCH only when no such process exists.
    const bool writer_alive = pid == ::getpid() || ::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM;
    if (writer_alive) continue;
    fs::remove_all(entry.path(), ec);
    ++removed;
  }
  return removed;
}

void CheckNotSpecialFile(const fs::path& path, const std::string& expected) {
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (ec || !fs::exists(status) || fs::is_regular_file(status)) return;
  const char* kind = fs::is_directory(status)                                     ? "a folder"
                     : fs::is_fifo(status)                                        ? "a FIFO"
                     : fs::is_socket(status)                                      ? "a socket"
                     : fs::is_block_file(status) || fs::is_character_file(status) ? "a device"
                                                                                  : "not a regular file";
  throw InputError(path.string() + ": is " + kind + ", expected " + expected + " (a regular file)");
}

std::string ReadFileToString(const fs::path& path) {
  CheckNotSpecialFile(path, "a file to read");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string() + ": cannot open for reading");
  std::ostringstream contents;
  contents << in.rdbuf();
  return contents.str();
}

namespace {

std::mutex g_fault_mutex;
std::string g_fault_scope;

}  // namespace

void SetFaultScope(const std::string& stage) {
  std::lock_guard<std::mutex> lock(g_fault_mutex);
  g_fault_scope = stage;
}

void FaultPoint(const char* site) {
  static const char* spec = std::getenv("NGDF_FAULT_KILL_AT");
  if (spec == nullptr) return;
  static std::map<std::string, int> hits;
  std::string wanted(spec), scope;
  if (const size_t at_sign = wanted.find('@'); at_sign != std::string::npos) {
    scope = wanted.substr(at_sign + 1);
    wanted.resize(at_sign);
  }
  const size_t colon = wanted.find(':');
  if (colon == std::string::npos || wanted.substr(0, colon) != site) return;
  const int at = std::atoi(wanted.c_str() + colon + 1);
  std::lock_guard<std::mutex> lock(g_fault_mutex);
  if (!scope.empty() && scope != g_fault_scope) return;
  // NGDF_FAULT_SIGNAL=INT sends SIGINT (a Ctrl-C: the run cancels and exits 130) instead;
  // =STOP stops the process there (a hang: a child process that never answers).
  static const int signal = [] {
    const char* name = std::getenv("NGDF_FAULT_SIGNAL");
    const std::string chosen = name != nullptr ? name : "";
    return chosen == "INT" ? SIGINT : chosen == "STOP" ? SIGSTOP : SIGKILL;
  }();
  if (++hits[site] == at) ::kill(::getpid(), signal);
}

}  // namespace ngdf
