// Files that are either complete or absent: write to a temporary name beside the target, fsync,
// rename over the target, fsync the directory. A killed process leaves only a *.tmp.* file,
// which no reader trusts and RemoveStaleTemporaries deletes.
#pragma once

#include <filesystem>
#include <functional>
#include <string>

namespace ngdf {

// A unique temporary path next to `target` ("<target>.tmp.<pid>.<n>").
std::filesystem::path TemporaryPathFor(const std::filesystem::path& target);

// Writes `contents` to `target` atomically.
void WriteFileAtomic(const std::filesystem::path& target, const std::string& contents);

// Lets `write` create the file at the temporary path it is given (for libraries such as HDF5
// that open files themselves), then fsyncs and renames it onto `target`. On an exception the
// temporary is removed and the exception propagates; `target` is untouched.
void CommitFileAtomic(const std::filesystem::path& target,
                      const std::function<void(const std::filesystem::path& temporary)>& write);

// True for names TemporaryPathFor makes: "<name>.tmp.<pid>.<counter>" (digits only), and then
// *writer_pid is that pid. A user's "scene.tmp.obj" or "my.tmp.backup" is not one.
bool IsTemporaryName(const std::string& filename, long* writer_pid = nullptr);

// Deletes leftovers of killed writers in `directory`: entries with a temporary name whose writer
// is no longer running (a live process, such as a parallel shard, keeps its own); returns how many.
int RemoveStaleTemporaries(const std::filesystem::path& directory);

std::string ReadFileToString(const std::filesystem::path& path);
// Throws InputError naming `path` when it exists but is not a regular file (a FIFO, a device, a
// socket or a folder), before anything opens it: opening a FIFO blocks until a writer comes.
void CheckNotSpecialFile(const std::filesystem::path& path, const std::string& expected);

// Test hook: NGDF_FAULT_KILL_AT="<site>:<n>" makes the process SIGKILL itself the n-th time
// (1-based) the named site is reached. Sites: "before_rename" (a complete temporary exists,
// not yet renamed), "item_done" (an item was committed, before the manifest records it),
// "hdf5_probe" and "mesh_import" (inside the child that reads an outside HDF5 file or imports
// a mesh). NGDF_FAULT_SIGNAL=INT makes it SIGINT instead (the run cancels as on Ctrl-C), =STOP
// SIGSTOP (the process hangs there).
void FaultPoint(const char* site);
// The stage now running, for a spec "SITE:N@STAGE" that counts only that stage's hits.
void SetFaultScope(const std::string& stage);

}  // namespace ngdf
