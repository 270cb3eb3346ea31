#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <fstream>
#include <set>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/hash.h"
#include "core/log.h"
#include "core/progress.h"
#include "core/random.h"
#include "core/strings.h"
#include "core/thread_pool.h"
#include "tests/test_util.h"

namespace ngdf {
namespace {

using testing::ScratchDir;

TEST(ThreadPool, RunsEveryIndexOnce) {
  for (int threads : {1, 2, 4}) {
    ThreadPool pool(threads);
    EXPECT_EQ(pool.size(), threads);
    std::vector<std::atomic<int>> hits(1000);
    for (int repeat = 0; repeat < 3; ++repeat)
      pool.ParallelFor(1000, [&](int64_t i, int worker) {
        ASSERT_LT(worker, threads);
        hits[static_cast<size_t>(i)]++;
      });
    for (auto& h : hits) EXPECT_EQ(h.load(), 3);
  }
}

TEST(ThreadPool, PropagatesTheFirstException) {
  ThreadPool pool(2);
  std::atomic<int> ran{0};
  EXPECT_THROW(pool.ParallelFor(100,
                                [&](int64_t i, int) {
                                  ++ran;
                                  if (i == 5) throw InputError("item 5");
                                }),
               InputError);
  EXPECT_LE(ran.load(), 100);
  // The pool stays usable.
  std::atomic<int> after{0};
  pool.ParallelFor(10, [&](int64_t, int) { ++after; });
  EXPECT_EQ(after.load(), 10);
}

TEST(ThreadPool, StopsOnCancellation) {
  ThreadPool pool(2);
  CancellationToken token;
  std::atomic<int> ran{0};
  EXPECT_THROW(pool.ParallelFor(
                   100000,
                   [&](int64_t i, int) {
                     if (++ran == 10) token.RequestCancel();
                   },
                   &token),
               Cancelled);
  EXPECT_LT(ran.load(), 100000);
}

TEST(AtomicFile, WritesCompletelyOrNotAtAll) {
  ScratchDir dir("atomic");
  WriteFileAtomic(dir / "a.txt", "first");
  EXPECT_EQ(ReadFileToString(dir / "a.txt"), "first");
  EXPECT_THROW(CommitFileAtomic(dir / "a.txt",
                                [](const std::filesystem::path& tmp) {
                                  std::ofstream(tmp) << "half";
                                  throw Error("writer died");
                                }),
               Error);
  EXPECT_EQ(ReadFileToString(dir / "a.txt"), "first");  // untouched
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) files += e.is_regular_file();
  EXPECT_EQ(files, 1);  // no temporary left behind
}

// A pid that no process has: a child that has exited and been reaped.
long DeadPid() {
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  ::waitpid(child, nullptr, 0);
  return long(child);
}

// Only entries named as TemporaryPathFor names them, and only those of writers that are gone:
// a user's *.tmp.* files stay, and so do a running process's (a parallel shard's) temporaries.
TEST(AtomicFile, RemovesOnlyStaleTemporariesOfDeadWriters) {
  ScratchDir dir("atomic_stale");
  const std::string dead = "x.h5.tmp." + std::to_string(DeadPid()) + ".0";
  const std::string live = "y.h5.tmp." + std::to_string(::getppid()) + ".3";
  std::ofstream(dir / dead) << "partial";
  std::ofstream(dir / live) << "in flight";
  std::ofstream(dir / "keep.h5") << "done";
  std::ofstream(dir / "scene.tmp.obj") << "the user's";
  std::filesystem::create_directories(dir / "my.tmp.backup");
  EXPECT_EQ(RemoveStaleTemporaries(dir.path()), 1);
  EXPECT_FALSE(std::filesystem::exists(dir / dead));
  for (const char* kept : {"keep.h5", "scene.tmp.obj", "my.tmp.backup"})
    EXPECT_TRUE(std::filesystem::exists(dir / kept)) << kept;
  EXPECT_TRUE(std::filesystem::exists(dir / live));
  long pid = 0;
  EXPECT_TRUE(IsTemporaryName("a.json.tmp.42.7", &pid));
  EXPECT_EQ(pid, 42);
  EXPECT_FALSE(IsTemporaryName("a.tmp.x.1"));
  EXPECT_FALSE(IsTemporaryName("a.tmp.12"));
}

TEST(Hash, StableAndSensitive) {
  EXPECT_EQ(HashBytes("abc"), HashBytes("abc"));
  EXPECT_NE(HashBytes("abc"), HashBytes("abd"));
  Hasher a, b;
  a.Add("ab").Add("c");
  b.Add("a").Add("bc");
  EXPECT_NE(a.Digest(), b.Digest());  // pieces are length-prefixed
  EXPECT_EQ(HexDigest(0x1234).size(), 16u);
  ScratchDir dir("hash");
  std::ofstream(dir / "f") << "abc";
  EXPECT_EQ(HashFile(dir / "f"), HashBytes("abc"));
  EXPECT_THROW(HashFile(dir / "missing"), InputError);
}

TEST(Random, DeterministicAndWellSpread) {
  Random a(42), b(42), c(42, 1);
  for (int i = 0; i < 100; ++i) EXPECT_EQ(a.NextU64(), b.NextU64());
  EXPECT_NE(Random(42).NextU64(), c.NextU64());
  Random r(1);
  double sum = 0, square = 0;
  const int n = 100000;
  for (int i = 0; i < n; ++i) {
    const double x = r.Normal();
    sum += x;
    square += x * x;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.02);
  EXPECT_NEAR(square / n, 1.0, 0.02);
  // The state round-trips, so a resumed run continues the same sequence.
  Random saved(9);
  saved.NextU64();
  Random restored(0);
  restored.set_state(saved.state());
  EXPECT_EQ(saved.NextU64(), restored.NextU64());
}

TEST(Strings, NearestWordAndGlobs) {
  EXPECT_EQ(EditDistance("kitten", "sitting"), 3);
  EXPECT_EQ(NearestWord("requre_watertight", {"max_grasps", "require_watertight"}), "require_watertight");
  EXPECT_TRUE(GlobMatch("Mug_*", "Mug_10f6_0.1"));
  EXPECT_FALSE(GlobMatch("Mug_*", "Bowl_1"));
  EXPECT_EQ(Split("a,b,,c", ','), (std::vector<std::string>{"a", "b", "", "c"}));
  EXPECT_EQ(Join({"a", "b"}, ", "), "a, b");
}

TEST(Progress, CountsTicksFromManyThreads) {
  SetLogLevel(LogLevel::kWarning);
  Progress progress("test", 1000);
  ThreadPool pool(2);
  pool.ParallelFor(1000, [&](int64_t, int) { progress.Tick(); });
  EXPECT_EQ(progress.count(), 1000);
  SetLogLevel(LogLevel::kInfo);
  EXPECT_EQ(ParseLogLevel("debug"), LogLevel::kDebug);
  EXPECT_THROW(ParseLogLevel("loud"), InputError);
}

}  // namespace
}  // namespace ngdf
