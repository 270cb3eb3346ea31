#include "core/thread_pool.h"

#include <cstdlib>
#include <filesystem>
#include <string>
#include <system_error>

#include "core/error.h"

namespace ngdf {

void CancellationToken::ThrowIfCancelled() const {
  if (IsCancelled()) throw Cancelled();
}

CancellationToken& GlobalCancellation() {
  static CancellationToken token;
  return token;
}

int ResolveThreadCount(int requested) {
  if (requested > 0) return requested;
  const unsigned hw = std::thread::hardware_concurrency();
  return hw == 0 ? 1 : static_cast<int>(hw);
}

ThreadPool::ThreadPool(int threads) {
  const int n = ResolveThreadCount(threads);
  try {
    for (int w = 1; w < n; ++w) workers_.emplace_back([this, w] { WorkerLoop(w); });
  } catch (const std::system_error& e) {
    const size_t started = workers_.size() + 1;
    Stop();
    throw Error("cannot start " + std::to_string(n) + " threads (the system stopped at " + std::to_string(started) +
                ": " + e.what() + "); ask for fewer with --threads or the recipe's threads");
  }
}

void ThreadPool::Stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  for (auto& t : workers_) t.join();
  workers_.clear();
}

ThreadPool::~ThreadPool() { Stop(); }

void ThreadPool::RunShare(int worker) {
  while (!failed_.load(std::memory_order_relaxed)) {
    if (cancel_ && cancel_->IsCancelled()) return;
    const int64_t index = next_.fetch_add(1);
    if (index >= count_) return;
    try {
      (*body_)(index, worker);
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!error_) error_ = std::current_exception();
      failed_ = true;
    }
  }
}

void ThreadPool::WorkerLoop(int worker) {
  uint64_t seen = 0;
  for (;;) {
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [&] { return stopping_ || generation_ != seen; });
      if (stopping_) return;
      seen = generation_;
    }
    RunShare(worker);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      --busy_;
    }
    done_.notify_all();
  }
}

void ThreadPool::ParallelFor(int64_t count, const std::function<void(int64_t, int)>& body,
                             const CancellationToken* cancel) {
  if (count <= 0) return;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    body_ = &body;
    cancel_ = cancel;
    count_ = count;
    next_ = 0;
    failed_ = false;
    error_ = nullptr;
    busy_ = static_cast<int>(workers_.size());
    ++generation_;
  }
  wake_.notify_all();
  RunShare(0);
  std::exception_ptr error;
  {
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, [&] { return busy_ == 0; });
    body_ = nullptr;
    error = error_;
    error_ = nullptr;
  }
  if (error) std::rethrow_exception(error);
  if (cancel && cancel->IsCancelled()) throw Cancelled();
}

namespace {

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
constexpr bool kSanitized = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
constexpr bool kSanitized = true;
#else
constexpr bool kSanitized = false;
#endif
#else
constexpr bool kSanitized = false;
#endif

int ThreadsOfThisProcess() {
  std::error_code error;
  int threads = 0;
  for (std::filesystem::directory_iterator it("/proc/self/task", error), end; !error && it != end; it.increment(error))
    ++threads;
  return threads;
}

}  // namespace

bool ForkedChildrenAreSafe(const char* override_variable) {
  const char* choice = std::getenv(override_variable);
  if (choice != nullptr && (std::string(choice) == "0" || std::string(choice) == "1"))
    return std::string(choice) == "1";
  return !kSanitized || ThreadsOfThisProcess() <= 1;
}

}  // namespace ngdf
