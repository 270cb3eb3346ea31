// Progress of a counted task: a bar with count, rate and ETA on a terminal, a plain line
// every few seconds otherwise (logs, Slurm). Thread-safe; Tick() is cheap.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>

namespace ngdf {

// Seconds of the steady clock since `start`.
inline double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

class Progress {
 public:
  // total may be 0 when unknown. Writes nothing when the log level is above info.
  Progress(std::string label, int64_t total);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  void Tick(int64_t n = 1);
  // Prints the final line (count, elapsed, rate); called by the destructor if not before.
  void Finish();
  int64_t count() const { return count_.load(); }

 private:
  void Draw(bool final_line);

  std::string label_;
  int64_t total_;
  std::atomic<int64_t> count_{0};
  bool terminal_;
  bool enabled_;
  bool finished_ = false;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_draw_;
  std::mutex mutex_;
};

}  // namespace ngdf
