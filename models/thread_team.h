// A fixed team of threads that run one job together and meet at barriers inside it. The network
// splits every layer into fixed blocks of output rows and the members take whole blocks, so what
// is computed does not depend on the team size: results are the same bytes for any thread count.
#pragma once

#include <barrier>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

namespace ngdf {

class ThreadTeam {
 public:
  explicit ThreadTeam(int threads);
  ~ThreadTeam();
  ThreadTeam(const ThreadTeam&) = delete;
  ThreadTeam& operator=(const ThreadTeam&) = delete;

  int size() const { return size_; }
  // Runs job(member) for member = 0..size()-1 (member 0 on the calling thread); returns when all
  // are done. Rethrows the first exception a member threw. Not reentrant.
  void Run(const std::function<void(int member)>& job);
  // Inside a job: returns once every member has reached it. Every member must call it equally often.
  void Sync();

 private:
  void WorkerLoop(int member);

  int size_;
  std::barrier<> barrier_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::condition_variable done_;
  const std::function<void(int)>* job_ = nullptr;
  uint64_t generation_ = 0;
  int running_ = 0;
  bool stop_ = false;
  std::exception_ptr error_;
  std::vector<std::thread> workers_;
};

// [begin, end) of member `member` when n rows are split over `parts` members in blocks that are
// multiples of `align` rows (the last member takes the remainder).
inline std::pair<int64_t, int64_t> SplitRows(int64_t n, int member, int parts, int64_t align = 16) {
  const int64_t blocks = (n + align - 1) / align;
  const int64_t begin = std::min(n, blocks * member / parts * align);
  const int64_t end = member + 1 == parts ? n : std::min(n, blocks * (member + 1) / parts * align);
  return {begin, end};
}

}  // namespace ngdf
