// ProbeUntrustedHdf5 (io/hdf5_file.h): a file from outside the workspace is read first in a
// forked child, so that libhdf5's crashes and hangs on a crafted file become that file's error.
#include <H5Cpp.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <mutex>
#include <new>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/thread_pool.h"
#include "io/forked_child.h"
#include "io/hdf5_file.h"
#include "io/hdf5_lock.h"

namespace ngdf {

namespace fs = std::filesystem;

namespace {

// Exit statuses of the probing child besides 0: the reader threw an ngdf error (reported by the
// caller's own read), or a sanitizer caught a memory error.
constexpr int kProbeReaderError = 3;
constexpr int kProbeCrashed = 86;

// The child's walk: every dataset read whole (up to a bound) in its native type, every
// attribute read; variable-length data reclaimed. Exit status 0 when all of it reads.
herr_t ReadAttribute(hid_t object, const char* name, const H5A_info_t*, void*) {
  const hid_t attribute = H5Aopen(object, name, H5P_DEFAULT);
  if (attribute < 0) return 0;
  const hid_t type = H5Aget_type(attribute), space = H5Aget_space(attribute);
  const hid_t native = H5Tget_native_type(type, H5T_DIR_DEFAULT);
  const hssize_t points = H5Sget_simple_extent_npoints(space);
  const size_t size = native >= 0 ? H5Tget_size(native) : 0;
  if (native >= 0 && points >= 0 && size > 0 && double(points) * double(size) < 1e8) {
    std::vector<char> buffer(size_t(points) * size + 16);
    if (H5Aread(attribute, native, buffer.data()) >= 0 &&
        (H5Tdetect_class(native, H5T_VLEN) > 0 || H5Tis_variable_str(native) > 0))
      H5Dvlen_reclaim(native, space, H5P_DEFAULT, buffer.data());
  }
  if (native >= 0) H5Tclose(native);
  H5Sclose(space);
  H5Tclose(type);
  H5Aclose(attribute);
  return 0;
}

herr_t ReadObject(hid_t root, const char* name, const H5L_info_t* info, void*) {
  if (info->type != H5L_TYPE_HARD) return 0;
  const hid_t object = H5Oopen(root, name, H5P_DEFAULT);
  if (object < 0) return 0;
  hsize_t index = 0;
  H5Aiterate2(object, H5_INDEX_NAME, H5_ITER_NATIVE, &index, ReadAttribute, nullptr);
  if (H5Iget_type(object) == H5I_DATASET) {
    const hid_t type = H5Dget_type(object), space = H5Dget_space(object);
    const hid_t native = H5Tget_native_type(type, H5T_DIR_DEFAULT);
    const hssize_t points = H5Sget_simple_extent_npoints(space);
    const size_t size = native >= 0 ? H5Tget_size(native) : 0;
    if (native >= 0 && points > 0 && size > 0 && double(points) * double(size) < 1e9) {
      std::vector<char> buffer(size_t(points) * size);
      if (H5Dread(object, native, H5S_ALL, H5S_ALL, H5P_DEFAULT, buffer.data()) >= 0 &&
          (H5Tdetect_class(native, H5T_VLEN) > 0 || H5Tis_variable_str(native) > 0))
        H5Dvlen_reclaim(native, space, H5P_DEFAULT, buffer.data());
    }
    if (native >= 0) H5Tclose(native);
    H5Sclose(space);
    H5Tclose(type);
  }
  H5Oclose(object);
  return 0;
}

// True in the probing child: a reader that probes its own file (ReadAcronymGrasps) does not
// fork again from inside the probe.
bool g_in_probe_child = false;

void ChildDies() { ::_exit(kProbeCrashed); }

[[noreturn]] void ProbeInChild(const fs::path& path, const std::function<void()>& read_in_child) {
  g_in_probe_child = true;
  // The parent forked holding the HDF5 lock, which records the owner's kernel thread id; this
  // child's only thread has another id and cannot unlock it, so the lock is made anew (the
  // pthread_atfork child-handler pattern: one thread, no waiter).
  new (&Hdf5LibraryMutex()) std::recursive_mutex();
  IsolateForkedChild(ChildDies);
  FaultPoint("hdf5_probe");  // NGDF_FAULT_KILL_AT=hdf5_probe:1: the child dies as on a libhdf5 crash
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  if (read_in_child) {
    // The caller's reader is what the caller runs next; the parts of the file it does not read
    // cannot crash the caller, so no generic walk is needed.
    try {
      read_in_child();
    } catch (...) {
      ::_exit(kProbeReaderError);  // the caller's own read reports it
    }
    ::_exit(0);
  }
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (file < 0) ::_exit(kProbeReaderError);
  hsize_t index = 0;
  H5Aiterate2(file, H5_INDEX_NAME, H5_ITER_NATIVE, &index, ReadAttribute, nullptr);
  H5Lvisit(file, H5_INDEX_NAME, H5_ITER_NATIVE, ReadObject, nullptr);
  H5Fclose(file);
  ::_exit(0);
}

}  // namespace

void ProbeUntrustedHdf5(const fs::path& path, const std::function<void()>& read_in_child, int timeout_seconds) {
  if (g_in_probe_child || !ForkedChildrenAreSafe("NGDF_HDF5_PROBE_FORK")) return;
  CheckNotSpecialFile(path, "an HDF5 file");
  // The generic walk once per process while the file is unchanged (ingest lists every grasp
  // file's mesh name and then reads it again); a reader's run is never skipped.
  static std::mutex probed_mutex;
  static std::set<std::tuple<std::string, uintmax_t, int64_t>> probed;
  std::error_code ec;
  const auto key = std::make_tuple(fs::absolute(path, ec).string(), fs::file_size(path, ec),
                                   int64_t(fs::last_write_time(path, ec).time_since_epoch().count()));
  if (!read_in_child) {
    const std::lock_guard<std::mutex> lock(probed_mutex);
    if (!ec && probed.count(key)) return;
  }
  pid_t pid = -1;
  {
    // No thread of this process is inside libhdf5 while it forks.
    const std::lock_guard<std::recursive_mutex> lock(Hdf5LibraryMutex());
    pid = ::fork();
  }
  if (pid < 0) throw Error(path.string() + ": cannot fork to read the file apart: " + std::strerror(errno));
  if (pid == 0) ProbeInChild(path, read_in_child);
  int status = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(timeout_seconds);
  for (;;) {
    const pid_t done = ::waitpid(pid, &status, WNOHANG);
    if (done == pid) break;
    if (done < 0 && errno != EINTR) throw Error(path.string() + ": lost the child reading the file");
    if (GlobalCancellation().IsCancelled()) {  // SIGTERM/SIGINT: the child goes, the run stops
      ::kill(pid, SIGKILL);
      while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {}
      GlobalCancellation().ThrowIfCancelled();
    }
    if (std::chrono::steady_clock::now() > deadline) {
      ::kill(pid, SIGKILL);
      while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {}
      throw InputError(path.string() + ": libhdf5 did not finish reading this file in " +
                       std::to_string(timeout_seconds) + " s (killed); it is corrupt or crafted");
    }
    ::usleep(2000);
  }
  if (WIFSIGNALED(status))
    throw InputError(path.string() + ": libhdf5 crashed reading this file (" + strsignal(WTERMSIG(status)) +
                     "); it is corrupt or crafted");
  if (WIFEXITED(status) && WEXITSTATUS(status) == kProbeCrashed)
    throw InputError(path.string() +
                     ": libhdf5 crashed reading this file (a memory error caught in the reading "
                     "process); it is corrupt or crafted");
  if (WIFEXITED(status) && WEXITSTATUS(status) != 0 && WEXITSTATUS(status) != kProbeReaderError)
    throw InputError(path.string() + ": libhdf5 failed reading this file (exit " + std::to_string(WEXITSTATUS(status)) +
                     " of the reading process); it is corrupt or crafted");
  if (!ec) {
    const std::lock_guard<std::mutex> lock(probed_mutex);
    probed.insert(key);
  }
}

}  // namespace ngdf
