// A fixed pool of worker threads with cooperative cancellation. ParallelFor hands out indices
// dynamically; results must not depend on which worker ran an index (give each index its own
// seed and output slot), so outputs are the same for any thread count.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace ngdf {

// Shared flag that long loops poll. RequestCancel is async-signal-safe.
class CancellationToken {
 public:
  void RequestCancel() { cancelled_.store(true, std::memory_order_relaxed); }
  bool IsCancelled() const { return cancelled_.load(std::memory_order_relaxed); }
  // Throws ngdf::Cancelled when cancellation was requested.
  void ThrowIfCancelled() const;
  void Reset() { cancelled_.store(false); }

 private:
  std::atomic<bool> cancelled_{false};
};

// The process-wide token that SIGINT/SIGTERM set (see apps/).
CancellationToken& GlobalCancellation();

// The most worker threads a recipe or --threads may ask for.
inline constexpr int kMaxThreads = 1024;

// 0 means all hardware threads.
int ResolveThreadCount(int requested);

// Whether a fork(2)ed child may allocate and run library code: glibc's malloc stays usable in
// the child of a multithreaded parent, but the sanitizers' allocators in GCC 12 do not (a child
// deadlocked under ASan), so sanitizer builds say no while other threads run. The environment
// variable `override_variable` set to 1 or 0 decides instead (fuzz runs, debugging in place).
bool ForkedChildrenAreSafe(const char* override_variable);

class ThreadPool {
 public:
  // Throws Error naming the count when the system cannot start that many threads (after
  // stopping those it started).
  explicit ThreadPool(int threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int size() const { return static_cast<int>(workers_.size()) + 1; }

  // Calls body(index, worker) for every index in [0, count) on all threads (the caller joins
  // in as worker 0) and returns when all are done. The first exception stops the handing out
  // of new indices and is rethrown here. Stops early when `cancel` is set.
  void ParallelFor(int64_t count, const std::function<void(int64_t index, int worker)>& body,
                   const CancellationToken* cancel = nullptr);

 private:
  void Stop();  // wakes and joins every worker
  void WorkerLoop(int worker);
  void RunShare(int worker);

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::condition_variable done_;
  bool stopping_ = false;
  uint64_t generation_ = 0;
  int busy_ = 0;
  // The job in flight.
  const std::function<void(int64_t, int)>* body_ = nullptr;
  const CancellationToken* cancel_ = nullptr;
  int64_t count_ = 0;
  std::atomic<int64_t> next_{0};
  std::atomic<bool> failed_{false};
  std::exception_ptr error_;
};

}  // namespace ngdf
