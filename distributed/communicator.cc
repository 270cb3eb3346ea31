#include "distributed/communicator.h"

#include <climits>
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <map>
#include <mutex>
#include <tuple>

#include "core/error.h"

#ifdef NGDF_HAVE_MPI
#define OMPI_SKIP_MPICXX 1  // the C interface only: no deprecated C++ bindings to link
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>
#endif

namespace ngdf {

void Communicator::Broadcast(void* data, size_t bytes, int root) {
  if (rank() == root) {
    for (int r = 0; r < size(); ++r)
      if (r != root) Send(data, bytes, r, /*tag=*/-1);
  } else {
    Receive(data, bytes, root, -1);
  }
}

void Communicator::Abort(int code) { std::_Exit(code); }

namespace {

// The only process of its group.
class SingleProcess : public Communicator {
 public:
  int rank() const override { return 0; }
  int size() const override { return 1; }
  void Send(const void*, size_t, int to, int) override {
    throw Error("communicator: no rank " + std::to_string(to) + " in a group of one process");
  }
  void Receive(void*, size_t, int from, int) override {
    throw Error("communicator: no rank " + std::to_string(from) + " in a group of one process");
  }
  void Broadcast(void*, size_t, int) override {}
};

// The environment variables MPI launchers set: Open MPI's mpirun, PMIx (Open MPI 4+, srun
// --mpi=pmix) and PMI (MPICH, srun --mpi=pmi2).
int LaunchedRanks() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMIX_SIZE", "PMI_SIZE"}) {
    if (const char* value = std::getenv(name)) return std::atoi(value);
  }
  if (std::getenv("PMIX_RANK") || std::getenv("PMI_RANK")) return -1;  // a launch of unknown size
  return 0;
}

#ifdef NGDF_HAVE_MPI
class MpiWorld : public Communicator {
 public:
  MpiWorld() {
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
  }
  int rank() const override { return rank_; }
  int size() const override { return size_; }
  void Send(const void* data, size_t bytes, int to, int tag) override {
    ForEachPiece(bytes, [&](size_t offset, int count) {
      Check(MPI_Send(static_cast<const char*>(data) + offset, count, MPI_BYTE, to, Tag(tag), MPI_COMM_WORLD), "send");
    });
  }
  void Receive(void* data, size_t bytes, int from, int tag) override {
    ForEachPiece(bytes, [&](size_t offset, int count) {
      MPI_Status status;
      Check(MPI_Recv(static_cast<char*>(data) + offset, count, MPI_BYTE, from, Tag(tag), MPI_COMM_WORLD, &status),
            "receive");
      int received = 0;
      MPI_Get_count(&status, MPI_BYTE, &received);
      NGDF_CHECK(received == count,
                 "MPI receive from rank " << from << ": " << received << " bytes, expected " << count);
    });
  }
  void Broadcast(void* data, size_t bytes, int root) override {
    ForEachPiece(bytes, [&](size_t offset, int count) {
      Check(MPI_Bcast(static_cast<char*>(data) + offset, count, MPI_BYTE, root, MPI_COMM_WORLD), "broadcast");
    });
  }
  [[noreturn]] void Abort(int code) override {
    MPI_Abort(MPI_COMM_WORLD, code);
    std::_Exit(code);
  }

 private:
  static int Tag(int tag) { return tag + 1; }  // MPI tags are >= 0; ours start at -1
  // MPI counts are int: large messages go in pieces of at most 1 GiB.
  template <typename F>
  static void ForEachPiece(size_t bytes, F&& f) {
    constexpr size_t kPiece = size_t{1} << 30;
    size_t offset = 0;
    do {
      const size_t count = std::min(kPiece, bytes - offset);
      f(offset, static_cast<int>(count));
      offset += count;
    } while (offset < bytes);
  }
  void Check(int code, const char* what) const {
    if (code == MPI_SUCCESS) return;
    char text[MPI_MAX_ERROR_STRING];
    int length = 0;
    MPI_Error_string(code, text, &length);
    throw Error(std::string("MPI ") + what + " on rank " + std::to_string(rank_) + ": " + std::string(text, length));
  }
  int rank_ = 0, size_ = 1;
};
#endif

std::unique_ptr<Communicator>& WorldSlot() {
  static std::unique_ptr<Communicator> world = std::make_unique<SingleProcess>();
  return world;
}

bool mpi_started = false;

}  // namespace

Communicator& World() { return *WorldSlot(); }

bool BuiltWithMpi() {
#ifdef NGDF_HAVE_MPI
  return true;
#else
  return false;
#endif
}

std::string MpiLibraryVersion() {
#ifdef NGDF_HAVE_MPI
  char text[MPI_MAX_LIBRARY_VERSION_STRING];
  int length = 0;
  MPI_Get_library_version(text, &length);
  std::string version(text, length);
  const size_t end = version.find_first_of(",\n");
  return end == std::string::npos ? version : version.substr(0, end);
#else
  return "none (built without MPI)";
#endif
}

void StartWorld(int* argc, char*** argv) {
  const int launched = LaunchedRanks();
  if (launched == 0 || launched == 1) return;  // one process: no MPI needed
#ifdef NGDF_HAVE_MPI
  MPI_Init(argc, argv);
  mpi_started = true;
  WorldSlot() = std::make_unique<MpiWorld>();
#else
  (void)argc, (void)argv;
  throw InputError("this ngdf was started as one of " + (launched > 0 ? std::to_string(launched) : "several") +
                   " MPI ranks but was built without MPI; install libopenmpi-dev (scripts/install_deps.sh does) and "
                   "rebuild, or run it as one process");
#endif
}

void StopWorld() {
#ifdef NGDF_HAVE_MPI
  if (!mpi_started) return;
  WorldSlot() = std::make_unique<SingleProcess>();
  MPI_Finalize();
  mpi_started = false;
#endif
}

// ---- InProcessGroup ----

struct InProcessGroup::Shared {
  std::mutex mutex;
  std::condition_variable arrived;
  std::map<std::tuple<int, int, int>, std::deque<std::vector<char>>> mailboxes;  // (from, to, tag)
};

namespace {

class InProcessRank : public Communicator {
 public:
  InProcessRank(InProcessGroup::Shared* shared, int rank, int size) : shared_(shared), rank_(rank), size_(size) {}
  int rank() const override { return rank_; }
  int size() const override { return size_; }
  void Send(const void* data, size_t bytes, int to, int tag) override;
  void Receive(void* data, size_t bytes, int from, int tag) override;
  [[noreturn]] void Abort(int code) override { std::abort(); }

 private:
  InProcessGroup::Shared* shared_;
  int rank_, size_;
};

}  // namespace

InProcessGroup::InProcessGroup(int size) : shared_(std::make_unique<Shared>()) {
  NGDF_CHECK(size >= 1, "InProcessGroup: size " << size);
  for (int r = 0; r < size; ++r) ranks_.push_back(std::make_unique<InProcessRank>(shared_.get(), r, size));
}

InProcessGroup::~InProcessGroup() = default;

Communicator& InProcessGroup::Rank(int rank) { return *ranks_.at(rank); }

namespace {

void InProcessRank::Send(const void* data, size_t bytes, int to, int tag) {
  NGDF_CHECK(to >= 0 && to < size_ && to != rank_, "in-process send from " << rank_ << " to " << to);
  auto& shared = *shared_;
  std::vector<char> message(static_cast<const char*>(data), static_cast<const char*>(data) + bytes);
  {
    std::lock_guard<std::mutex> lock(shared.mutex);
    shared.mailboxes[{rank_, to, tag}].push_back(std::move(message));
  }
  shared.arrived.notify_all();
}

void InProcessRank::Receive(void* data, size_t bytes, int from, int tag) {
  NGDF_CHECK(from >= 0 && from < size_ && from != rank_, "in-process receive on " << rank_ << " from " << from);
  auto& shared = *shared_;
  std::unique_lock<std::mutex> lock(shared.mutex);
  auto& box = shared.mailboxes[{from, rank_, tag}];
  shared.arrived.wait(lock, [&] { return !box.empty(); });
  std::vector<char> message = std::move(box.front());
  box.pop_front();
  lock.unlock();
  NGDF_CHECK(message.size() == bytes, "in-process receive on rank " << rank_ << " from " << from << ": "
                                                                    << message.size() << " bytes, expected " << bytes);
  if (bytes > 0) std::memcpy(data, message.data(), bytes);
}

}  // namespace

}  // namespace ngdf
