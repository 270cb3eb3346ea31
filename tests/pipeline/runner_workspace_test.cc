// The runner and the workspace: a lock that refuses a second run, concurrent shard runs, only
// ngdf's own files touched, read-only mounts, verified hashes and corrupt manifests.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/log.h"
#include "pipeline/manifest.h"
#include "pipeline/runner.h"
#include "pipeline/workspace_lock.h"
#include "tests/pipeline/runner_fixture.h"
#include "tests/test_util.h"

namespace ngdf {
namespace {

using namespace runner_testing;  // NOLINT(google-build-using-namespace): the fixture's stages
using testing::ScratchDir;

// A second run on a workspace in use is refused, naming the holder; shard runs
// share it, a plain run does not share with a shard.
TEST_F(RunnerTest, ASecondRunOnAWorkspaceInUseIsRefusedNamingTheHolder) {
  Run(all_);
  {
    const WorkspaceLock held(dir_ / "work", WorkspaceLock::Mode::kExclusive, "ngdf run other.yaml");
    try {
      Run(all_);
      FAIL() << "expected an InputError";
    } catch (const InputError& e) {
      const std::string message = e.what();
      EXPECT_NE(message.find("is in use by pid " + std::to_string(::getpid()) + ": ngdf run other.yaml"),
                std::string::npos)
          << message;
    }
  }
  {
    WorkspaceLock shard(dir_ / "work", WorkspaceLock::Mode::kShared, "ngdf run r.yaml --shard 0/2");
    shard.Share();  // the first shard run lets the others in once the resolved recipe is written
    RunOptions other_shard;
    other_shard.shard = 1;
    other_shard.shards = 2;
    EXPECT_TRUE(Run(all_, other_shard).ok());  // co-owners
    EXPECT_THROW(Run(all_), InputError);       // a plain run waits for the shards
  }
  EXPECT_TRUE(Run(all_).ok());  // released
}

// Two shard runs of the whole pipeline at once, from a fresh workdir: each stage
// of each shard sees the items its shard finished upstream, and together they do every item
// once; a plain run afterwards only folds the manifests.
TEST_F(RunnerTest, ConcurrentShardRunsOfThePipelineDoEveryItemOnce) {
  const Recipe recipe = MakeRecipe(all_);
  std::vector<std::thread> shards;
  std::vector<int> ok(2, 0);  // not vector<bool>: its elements share bytes, and each thread writes one
  for (int shard = 0; shard < 2; ++shard)
    shards.emplace_back([&, shard] {
      RunOptions options;
      options.shard = shard;
      options.shards = 2;
      Pipeline pipeline(recipe, Registry());
      ok[size_t(shard)] = pipeline.Run(options).ok();
    });
  for (auto& t : shards) t.join();
  EXPECT_TRUE(ok[0] && ok[1]);
  EXPECT_EQ(Runs("source"), 4);
  EXPECT_EQ(Runs("doubled"), 4);
  EXPECT_EQ(Runs("summed"), 4);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(std::stod(Output("summed", "item_" + std::to_string(i))), 6.0);
  const RunSummary merged = Run(all_);
  for (const auto& stage : merged.stages) EXPECT_TRUE(stage.skipped_fresh) << stage.stage;
  EXPECT_EQ(Runs("summed"), 4);
}

// A folder with someone else's files is not a workspace: run refuses to write into
// it and clean to delete from it; clean of a workspace deletes only what ngdf wrote.
TEST_F(RunnerTest, RunAndCleanTouchOnlyNgdfsOwnFiles) {
  std::filesystem::create_directories(dir_ / "work");
  std::ofstream(dir_ / "work" / "notes.txt") << "the user's";
  EXPECT_THROW(Run(all_), InputError);
  {
    Pipeline pipeline(MakeRecipe(all_), Registry());
    EXPECT_THROW(pipeline.Clean("source"), InputError);
  }
  EXPECT_TRUE(std::filesystem::exists(dir_ / "work" / "notes.txt"));
  std::filesystem::remove(dir_ / "work" / "notes.txt");
  Run(all_);
  // The user's files among ngdf's, with names like ngdf's temporaries.
  const auto doubled = dir_ / "work" / "doubled";
  std::ofstream(doubled / "scene.tmp.obj") << "mine";
  std::filesystem::create_directories(doubled / "my.tmp.backup");
  std::ofstream(doubled / "my.tmp.backup" / "a") << "mine";
  Run("  source: {count: 4, value: 3}\n  doubled: {}\n  summed: {factor: 3}\n");  // reruns doubled
  EXPECT_TRUE(std::filesystem::exists(doubled / "scene.tmp.obj"));
  EXPECT_TRUE(std::filesystem::exists(doubled / "my.tmp.backup" / "a"));
  Pipeline pipeline(MakeRecipe(all_), Registry());
  pipeline.Clean("doubled");
  EXPECT_FALSE(std::filesystem::exists(doubled / "item_0.h5"));
  EXPECT_FALSE(std::filesystem::exists(doubled / "manifest.json"));
  EXPECT_TRUE(std::filesystem::exists(doubled / "scene.tmp.obj"));
  EXPECT_TRUE(std::filesystem::exists(doubled / "my.tmp.backup" / "a"));
  EXPECT_FALSE(std::filesystem::exists(dir_ / "work" / "summed"));  // nothing of the user's there
  EXPECT_TRUE(std::filesystem::exists(dir_ / "work" / "source" / "item_0.h5"));
}

// Makes `folder` read-only for this process: a read-only bind mount over it when running as root
// (root ignores permission bits), else its permission bits. Undone on destruction.
class ReadOnlyFolder {
 public:
  explicit ReadOnlyFolder(const std::filesystem::path& folder) : folder_(folder) {
    if (::geteuid() == 0) {
      const std::string f = folder.string();
      mounted_ = std::system(("mount --bind '" + f + "' '" + f + "' 2>/dev/null && mount -o remount,ro,bind '" + f +
                              "' '" + f + "' 2>/dev/null")
                                 .c_str()) == 0;
      if (!mounted_) (void)std::system(("umount '" + f + "' 2>/dev/null").c_str());
    } else {
      for (const auto& entry : std::filesystem::recursive_directory_iterator(folder))
        if (entry.is_directory())
          std::filesystem::permissions(entry.path(), std::filesystem::perms::owner_write,
                                       std::filesystem::perm_options::remove);
      std::filesystem::permissions(folder, std::filesystem::perms::owner_write, std::filesystem::perm_options::remove);
      chmodded_ = true;
    }
  }
  ~ReadOnlyFolder() {
    if (mounted_) (void)std::system(("umount '" + folder_.string() + "'").c_str());
    if (chmodded_) {
      std::filesystem::permissions(folder_, std::filesystem::perms::owner_write, std::filesystem::perm_options::add);
      for (const auto& entry : std::filesystem::recursive_directory_iterator(folder_))
        if (entry.is_directory())
          std::filesystem::permissions(entry.path(), std::filesystem::perms::owner_write,
                                       std::filesystem::perm_options::add);
    }
  }
  bool ok() const { return mounted_ || chmodded_; }

 private:
  std::filesystem::path folder_;
  bool mounted_ = false, chmodded_ = false;
};

// A finished workspace on a read-only mount runs (everything fresh, nothing
// written); one with work left is refused naming the stage, and nothing is half-done.
TEST_F(RunnerTest, AFreshReadOnlyWorkspaceRunsAndAStaleOneNamesTheStage) {
  Run(all_);
  const auto work = dir_ / "work";
  const std::string manifest = ReadFileToString(work / "summed" / "manifest.json");
  ReadOnlyFolder read_only(work);
  if (!read_only.ok()) GTEST_SKIP() << "cannot make " << work << " read-only here";
  const int before = Runs("source") + Runs("doubled") + Runs("summed");
  const RunSummary summary = Run(all_);
  EXPECT_TRUE(summary.ok());
  ASSERT_EQ(summary.stages.size(), 3u);
  for (const auto& stage : summary.stages) {
    EXPECT_TRUE(stage.skipped_fresh) << stage.stage;
    EXPECT_EQ(stage.items_done, 4) << stage.stage;
  }
  EXPECT_EQ(Runs("source") + Runs("doubled") + Runs("summed"), before);
  try {
    Run("  source: {count: 4}\n  doubled: {}\n  summed: {factor: 7}\n");
    FAIL() << "a stale stage in a read-only workspace must be refused";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("is read-only and stage 'summed' is stale"), std::string::npos)
        << error.what();
  }
  EXPECT_EQ(ReadFileToString(work / "summed" / "manifest.json"), manifest);
  RunOptions force;
  force.force = true;
  EXPECT_THROW(Run(all_, force), InputError);
}

// A corrupted output is fresh to a plain status (it checks names and hashes of
// inputs), stale to `status --verify`, and `run --verify` redoes that item alone.
TEST_F(RunnerTest, VerifyFindsAndRedoesACorruptedOutput) {
  Run(all_);
  const auto output = dir_ / "work" / "doubled" / "item_2.h5";
  const std::string good = ReadFileToString(output);
  std::ofstream(output, std::ios::trunc) << std::string(good.size(), 'x');
  Pipeline pipeline(MakeRecipe(all_), Registry());
  EXPECT_EQ(pipeline.Status(false)[1].state, StageState::kFresh);
  const StageStatus verified = pipeline.Status(true)[1];
  EXPECT_EQ(verified.state, StageState::kStale);
  EXPECT_EQ(verified.items_done, 3);
  EXPECT_NE(verified.reason.find("1 with outputs that differ from what the manifest recorded"), std::string::npos)
      << verified.reason;
  RunOptions verify;
  verify.verify = true;
  const int before = Runs("doubled");
  EXPECT_TRUE(Run(all_, verify).ok());
  EXPECT_EQ(Runs("doubled"), before + 1);
  EXPECT_EQ(ReadFileToString(output), good);
  Pipeline after(MakeRecipe(all_), Registry());
  for (const auto& status : after.Status(true)) EXPECT_EQ(status.state, StageState::kFresh) << status.stage;
}

// A manifest with a bad hash names the file and the item.
TEST_F(RunnerTest, ACorruptManifestHashNamesTheFile) {
  Run(all_);
  const auto path = dir_ / "work" / "source" / "manifest.json";
  nlohmann::json json = nlohmann::json::parse(ReadFileToString(path));
  json["items"]["item_1"]["input_hash"] = "zz-not-hex";
  std::ofstream(path) << json.dump();
  try {
    ReadManifest(path);
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(path.string()), std::string::npos) << message;
    EXPECT_NE(message.find("item 'item_1'"), std::string::npos) << message;
  }
}

}  // namespace
}  // namespace ngdf
