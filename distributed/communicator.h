// Point-to-point messages between the processes of one job: the seam data-parallel training
// stands on. `World()` is the process group ngdf was started in: one process, or every rank of an
// MPI launch (mpirun, srun) when ngdf was built with MPI. No MPI header appears here; only
// communicator.cc includes one.
//
// `InProcessGroup` connects several Communicators inside one process (one per thread), so the
// protocols above it are tested without MPI.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace ngdf {

class Communicator {
 public:
  virtual ~Communicator() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  // Blocking: Send returns when `data` may be reused; Receive when `bytes` bytes from `from`
  // with `tag` have arrived (a message of another length is an error). Messages between two
  // ranks with one tag arrive in the order they were sent.
  virtual void Send(const void* data, size_t bytes, int to, int tag) = 0;
  virtual void Receive(void* data, size_t bytes, int from, int tag) = 0;
  // Every rank calls it with the same `bytes`; afterwards every rank holds root's bytes.
  virtual void Broadcast(void* data, size_t bytes, int root);
  // Ends every process of the group (a protocol cannot continue after a failure mid-message).
  [[noreturn]] virtual void Abort(int code);
};

// The group this process belongs to: size 1 unless StartWorld found an MPI launch.
Communicator& World();
// Joins the MPI job when the process was started by an MPI launcher (its environment says so)
// and ngdf was built with MPI. A launch of more than one rank without MPI support is an
// InputError naming what to install. Call once, first thing in main.
void StartWorld(int* argc, char*** argv);
// Leaves the MPI job (no-op without one). Call once, last thing in main.
void StopWorld();
// Whether this binary can join an MPI job, and which MPI library (for --version).
bool BuiltWithMpi();
std::string MpiLibraryVersion();

// `size` connected Communicators for threads of one process; Communicator(r) is rank r.
class InProcessGroup {
 public:
  explicit InProcessGroup(int size);
  ~InProcessGroup();
  InProcessGroup(const InProcessGroup&) = delete;
  InProcessGroup& operator=(const InProcessGroup&) = delete;
  Communicator& Rank(int rank);
  struct Shared;  // the mailboxes (communicator.cc)

 private:
  std::unique_ptr<Shared> shared_;
  std::vector<std::unique_ptr<Communicator>> ranks_;
};

}  // namespace ngdf
