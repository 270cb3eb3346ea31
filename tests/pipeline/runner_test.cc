// The runner on three fake stages (source -> doubled -> summed): freshness, option changes,
// selection, failures and retries, shards, status and clean.
#include "pipeline/runner.h"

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
#include "pipeline/workspace_lock.h"
#include "tests/test_util.h"

namespace ngdf {
namespace {

using testing::ScratchDir;

std::mutex g_mutex;
std::map<std::string, int> g_runs;  // "stage/item" -> times run
std::set<std::string> g_failing;    // items the source stage fails on

void CountRun(const std::string& key) {
  std::lock_guard<std::mutex> lock(g_mutex);
  ++g_runs[key];
}

int Runs(const std::string& stage) {
  std::lock_guard<std::mutex> lock(g_mutex);
  int total = 0;
  for (const auto& [key, n] : g_runs)
    if (key.rfind(stage + "/", 0) == 0) total += n;
  return total;
}

struct SourceOptions {
  int count = 4;
  double value = 1.0;
  template <class V>
  void Visit(V& v) {
    v("count", count, "items");
    v("value", value, "what each item holds");
  }
  std::string Check() const { return count < 0 ? "'count' must be >= 0" : ""; }
};

class SourceStage : public StageWithOptions<SourceOptions> {
 public:
  std::string name() const override { return "source"; }
  std::vector<std::string> dependencies() const override { return {}; }
  int schema_version() const override { return 1; }
  std::string description() const override { return "fake source"; }
  std::vector<StageItem> ListItems(const StageContext&) override {
    std::vector<StageItem> items;
    for (int i = 0; i < options_.count; ++i) items.push_back({"item_" + std::to_string(i), 0});
    return items;
  }
  nlohmann::json RunItem(const StageContext& context, const StageItem& item) override {
    CountRun("source/" + item.id);
    {
      std::lock_guard<std::mutex> lock(g_mutex);
      if (g_failing.count(item.id)) throw InputError(item.id + ": broken input");
    }
    WriteFileAtomic(context.ItemPath(item.id), std::to_string(options_.value));
    return {{"value", options_.value}};
  }
};

struct FactorOptions {
  double factor = 2.0;
  template <class V>
  void Visit(V& v) {
    v("factor", factor, "multiplier");
  }
  std::string Check() const { return ""; }
};

template <const char* kName, const char* kDependency>
class ScaleStage : public StageWithOptions<FactorOptions> {
 public:
  std::string name() const override { return kName; }
  std::vector<std::string> dependencies() const override { return {kDependency}; }
  int schema_version() const override { return 1; }
  std::string description() const override { return "fake scaling"; }
  nlohmann::json RunItem(const StageContext& context, const StageItem& item) override {
    CountRun(std::string(kName) + "/" + item.id);
    const double in = std::stod(ReadFileToString(context.UpstreamItemPath(kDependency, item.id)));
    WriteFileAtomic(context.ItemPath(item.id), std::to_string(in * options_.factor));
    return nlohmann::json::object();
  }
};

constexpr char kSource[] = "source", kDoubled[] = "doubled", kSummed[] = "summed";
using DoubledStage = ScaleStage<kDoubled, kSource>;
using SummedStage = ScaleStage<kSummed, kDoubled>;

struct NoOptions {
  template <class V>
  void Visit(V&) {}
  std::string Check() const { return ""; }
};

// One item over every item of `summed`: the sum of their values.
class TotalStage : public StageWithOptions<NoOptions> {
 public:
  std::string name() const override { return "total"; }
  std::vector<std::string> dependencies() const override { return {"summed"}; }
  int schema_version() const override { return 1; }
  std::string description() const override { return "fake gathering"; }
  bool gathers_objects() const override { return true; }
  std::vector<StageItem> ListItems(const StageContext& context) override {
    uint64_t hash = 0;
    for (const auto& [id, record] : context.UpstreamManifest("summed").items) hash = hash * 31 + record.input_hash + 1;
    return {{"total", hash}};
  }
  nlohmann::json RunItem(const StageContext& context, const StageItem& item) override {
    CountRun("total/" + item.id);
    double total = 0;
    for (const auto& [id, record] : context.UpstreamManifest("summed").items)
      total += std::stod(ReadFileToString(context.UpstreamItemPath("summed", id)));
    WriteFileAtomic(context.ItemPath(item.id), std::to_string(total));
    return nlohmann::json::object();
  }
};

const StageRegistry& Registry() {
  static const StageRegistry registry = [] {
    StageRegistry r;
    r.Register([]() -> std::unique_ptr<Stage> { return std::make_unique<SourceStage>(); });
    r.Register([]() -> std::unique_ptr<Stage> { return std::make_unique<DoubledStage>(); });
    r.Register([]() -> std::unique_ptr<Stage> { return std::make_unique<SummedStage>(); });
    r.Register([]() -> std::unique_ptr<Stage> { return std::make_unique<TotalStage>(); });
    return r;
  }();
  return registry;
}

class RunnerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    SetLogLevel(LogLevel::kWarning);
    std::lock_guard<std::mutex> lock(g_mutex);
    g_runs.clear();
    g_failing.clear();
  }
  void TearDown() override { SetLogLevel(LogLevel::kInfo); }

  Recipe MakeRecipe(const std::string& stages, int threads = 2) {
    std::ofstream(dir_ / "r.yaml") << "workdir: work\nthreads: " << threads << "\nstages:\n" << stages;
    return LoadRecipe(dir_ / "r.yaml");
  }
  RunSummary Run(const std::string& stages, RunOptions options = {}) {
    Pipeline pipeline(MakeRecipe(stages), Registry());
    return pipeline.Run(options);
  }
  std::string Output(const std::string& stage, const std::string& id) {
    return ReadFileToString(dir_ / "work" / stage / (id + ".h5"));
  }

  ScratchDir dir_{"runner"};
  const std::string all_ = "  source: {count: 4}\n  doubled: {}\n  summed: {factor: 3}\n";
};

TEST_F(RunnerTest, SecondRunDoesNoWork) {
  RunSummary first = Run(all_);
  EXPECT_TRUE(first.ok());
  EXPECT_EQ(Runs("source"), 4);
  EXPECT_EQ(Runs("summed"), 4);
  EXPECT_EQ(std::stod(Output("summed", "item_2")), 6.0);
  RunSummary second = Run(all_);
  EXPECT_EQ(Runs("source"), 4);
  EXPECT_EQ(Runs("summed"), 4);
  for (const auto& stage : second.stages) EXPECT_TRUE(stage.skipped_fresh) << stage.stage;
  EXPECT_TRUE(std::filesystem::exists(dir_ / "work" / "recipe.resolved.yaml"));
}

TEST_F(RunnerTest, ChangedOptionRerunsThatStageAndDependentsOnly) {
  Run(all_);
  Run("  source: {count: 4}\n  doubled: {factor: 5}\n  summed: {factor: 3}\n");
  EXPECT_EQ(Runs("source"), 4);
  EXPECT_EQ(Runs("doubled"), 8);
  EXPECT_EQ(Runs("summed"), 8);
  EXPECT_EQ(std::stod(Output("summed", "item_0")), 15.0);
}

TEST_F(RunnerTest, DeletedOutputsAreRedoneAlone) {
  Run(all_);
  std::filesystem::remove(dir_ / "work" / "summed" / "item_1.h5");
  Run(all_);
  EXPECT_EQ(Runs("source"), 4);
  EXPECT_EQ(Runs("doubled"), 4);
  EXPECT_EQ(Runs("summed"), 5);
  EXPECT_EQ(g_runs["summed/item_1"], 2);
}

TEST_F(RunnerTest, ChangedSourceOptionRerunsEverythingDownstream) {
  Run(all_);
  Run("  source: {count: 5}\n  doubled: {}\n  summed: {factor: 3}\n");
  EXPECT_EQ(Runs("source"), 9);
  EXPECT_EQ(Runs("summed"), 9);
}

TEST_F(RunnerTest, OnlyAndFromSelectStages) {
  RunOptions only;
  only.only = {"source"};
  Run(all_, only);
  EXPECT_EQ(Runs("source"), 4);
  EXPECT_EQ(Runs("doubled"), 0);
  RunOptions from;
  from.from = "doubled";
  Run(all_, from);
  EXPECT_EQ(Runs("source"), 4);
  EXPECT_EQ(Runs("summed"), 4);
  RunOptions force;
  force.only = {"doubled"};
  force.force = true;
  Run(all_, force);
  EXPECT_EQ(Runs("doubled"), 8);
  EXPECT_EQ(Runs("summed"), 4);  // same outputs upstream: still fresh
}

TEST_F(RunnerTest, OnlyRefusesWhenUpstreamIsMissing) {
  RunOptions only;
  only.only = {"doubled"};
  try {
    Run(all_, only);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("needs stage 'source', which is missing"), std::string::npos) << e.what();
  }
}

TEST_F(RunnerTest, OneFailedItemDoesNotStopTheOthersAndIsRetried) {
  g_failing = {"item_2"};
  RunSummary first = Run(all_);
  EXPECT_FALSE(first.ok());
  EXPECT_EQ(first.failed_items(), 1);
  ASSERT_EQ(first.stages[0].failures.size(), 1u);
  EXPECT_EQ(first.stages[0].failures[0].first, "item_2");
  EXPECT_NE(first.stages[0].failures[0].second.find("broken input"), std::string::npos);
  EXPECT_EQ(Runs("summed"), 3);
  {
    Pipeline pipeline(MakeRecipe(all_), Registry());
    const auto status = pipeline.Status();
    EXPECT_EQ(status[0].state, StageState::kIncomplete);
    EXPECT_EQ(status[0].items_failed, 1);
  }
  g_failing.clear();
  RunSummary second = Run(all_);
  EXPECT_TRUE(second.ok());
  EXPECT_EQ(Runs("source"), 5);  // only item_2 again
  EXPECT_EQ(g_runs["source/item_2"], 2);
  EXPECT_EQ(Runs("summed"), 4);
  const Manifest manifest = ReadManifest(dir_ / "work" / "source" / "manifest.json");
  EXPECT_EQ(manifest.items.at("item_2").attempts, 2);
}

TEST_F(RunnerTest, ShardsShareAStageAndTheirManifestsMerge) {
  const std::string source_only = "  source: {count: 5}\n";
  int listed = 0;
  for (int shard = 0; shard < 2; ++shard) {
    RunOptions options;
    options.shard = shard;
    options.shards = 2;
    RunSummary summary = Run(source_only, options);
    listed += summary.stages[0].items_total;
    EXPECT_LT(summary.stages[0].items_total, 5) << "shard " << shard << " took every item";
  }
  EXPECT_EQ(listed, 5);
  EXPECT_EQ(Runs("source"), 5);
  EXPECT_TRUE(std::filesystem::exists(dir_ / "work" / "source" / "manifest.shard-0-of-2.json"));
  {
    Pipeline pipeline(MakeRecipe(source_only), Registry());
    EXPECT_EQ(pipeline.Status()[0].state, StageState::kFresh);
  }
  RunSummary merged = Run(source_only);
  EXPECT_TRUE(merged.stages[0].skipped_fresh);
  EXPECT_EQ(Runs("source"), 5);
  const Manifest manifest = ReadManifest(dir_ / "work" / "source" / "manifest.json");
  EXPECT_EQ(manifest.items.size(), 5u);
}

// A stage over every object (a model, a table) runs in the merging run only: a shard run sees
// only its share of the objects and would build it from part of them.
TEST_F(RunnerTest, ShardRunsLeaveStagesOverEveryObjectToTheMergingRun) {
  const std::string stages = all_ + "  total: {}\n";
  for (int shard : {0, 1}) {
    RunOptions options;
    options.shard = shard;
    options.shards = 2;
    const RunSummary summary = Run(stages, options);
    ASSERT_EQ(summary.stages.size(), 3u);
    for (const auto& stage : summary.stages) EXPECT_NE(stage.stage, "total");
  }
  EXPECT_EQ(Runs("summed"), 4);
  EXPECT_EQ(Runs("total"), 0);
  EXPECT_FALSE(std::filesystem::exists(dir_ / "work" / "total"));
  Run(stages);  // the merge
  EXPECT_EQ(Runs("summed"), 4);
  EXPECT_EQ(Runs("total"), 1);
  EXPECT_EQ(std::stod(Output("total", "total")), 4 * 2.0 * 3.0);
}

TEST_F(RunnerTest, StatusReportsMissingFreshAndStale) {
  {
    Pipeline pipeline(MakeRecipe(all_), Registry());
    for (const auto& s : pipeline.Status()) EXPECT_EQ(s.state, StageState::kMissing);
  }
  Run(all_);
  {
    Pipeline pipeline(MakeRecipe(all_), Registry());
    for (const auto& s : pipeline.Status()) {
      EXPECT_EQ(s.state, StageState::kFresh) << s.stage;
      EXPECT_EQ(s.items_done, 4);
    }
  }
  Pipeline changed(MakeRecipe("  source: {count: 4, value: 2}\n  doubled: {}\n  summed: {factor: 3}\n"), Registry());
  for (const auto& s : changed.Status()) EXPECT_EQ(s.state, StageState::kStale) << s.stage;
}

TEST_F(RunnerTest, CleanRemovesTheStageAndItsDependents) {
  Run(all_);
  Pipeline pipeline(MakeRecipe(all_), Registry());
  EXPECT_EQ(pipeline.Clean("doubled"), (std::vector<std::string>{"doubled", "summed"}));
  EXPECT_TRUE(std::filesystem::exists(dir_ / "work" / "source"));
  EXPECT_FALSE(std::filesystem::exists(dir_ / "work" / "summed"));
}

// Issue 24, 1: a second run on a workspace in use is refused, naming the holder; shard runs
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

// Issue 24, 2: two shard runs of the whole pipeline at once, from a fresh workdir: each stage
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

// Issue 24, 3: a folder with someone else's files is not a workspace: run refuses to write into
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

// Issue 24, 12: a finished workspace on a read-only mount runs (everything fresh, nothing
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

// Issue 24, 12: a corrupted output is fresh to a plain status (it checks names and hashes of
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

// Issue 24, 12: a manifest with a bad hash names the file and the item.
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

TEST_F(RunnerTest, RecipeErrorsNameTheCulprit) {
  try {
    Run("  sourse: {}\n");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("did you mean 'source'"), std::string::npos) << e.what();
  }
  try {
    Run("  doubled: {}\n");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("needs stage 'source'"), std::string::npos) << e.what();
  }
  try {
    Run("  source: {cont: 3}\n");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown key 'stages.source.cont'; did you mean 'stages.source.count'?"),
              std::string::npos)
        << e.what();
  }
}

TEST_F(RunnerTest, OutputsDoNotDependOnThreadCount) {
  Pipeline one(MakeRecipe(all_, 1), Registry());
  one.Run({});
  const std::string single = Output("summed", "item_3");
  std::filesystem::remove_all(dir_ / "work");
  Pipeline two(MakeRecipe(all_, 2), Registry());
  two.Run({});
  EXPECT_EQ(Output("summed", "item_3"), single);
}

}  // namespace
}  // namespace ngdf

namespace ngdf {
namespace {

// Reads `source` through its declared dependency `doubled` (allowed: the fingerprint chain covers
// it) and, with reach_summed, the folder of a stage it never declared.
struct PeekOptions {
  bool reach_summed = false;
  template <class V>
  void Visit(V& v) {
    v("reach_summed", reach_summed, "read an undeclared stage");
  }
  std::string Check() const { return ""; }
};

class PeekStage : public StageWithOptions<PeekOptions> {
 public:
  std::string name() const override { return "peek"; }
  std::vector<std::string> dependencies() const override { return {"doubled"}; }
  int schema_version() const override { return 1; }
  std::string description() const override { return "fake reader"; }
  nlohmann::json RunItem(const StageContext& context, const StageItem& item) override {
    const std::string source = ReadFileToString(context.UpstreamItemPath("source", item.id));
    if (options_.reach_summed) (void)context.StageDir("summed");
    WriteFileAtomic(context.ItemPath(item.id), source);
    return nlohmann::json::object();
  }
};

TEST(DeclaredInputsTest, AStageReadsItsDependenciesTransitivelyAndNothingElse) {
  SetLogLevel(LogLevel::kError);
  StageRegistry registry;
  registry.Register([]() -> std::unique_ptr<Stage> { return std::make_unique<SourceStage>(); });
  registry.Register([]() -> std::unique_ptr<Stage> { return std::make_unique<DoubledStage>(); });
  registry.Register([]() -> std::unique_ptr<Stage> { return std::make_unique<SummedStage>(); });
  registry.Register([]() -> std::unique_ptr<Stage> { return std::make_unique<PeekStage>(); });
  testing::ScratchDir dir("declared");
  auto run = [&](const std::string& peek) {
    std::ofstream(dir.path() / "r.yaml") << "workdir: work\nthreads: 1\nstages:\n  source: {count: 2}\n"
                                         << "  doubled: {}\n  summed: {}\n  peek: " << peek << "\n";
    Pipeline pipeline(LoadRecipe(dir.path() / "r.yaml"), registry);
    return pipeline.Run(RunOptions{});
  };
  EXPECT_TRUE(run("{}").ok());
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "work" / "peek" / "item_1.h5"));
  const RunSummary undeclared = run("{reach_summed: true}");
  EXPECT_EQ(undeclared.failed_items(), 2);
  const Manifest manifest = ReadManifest(ManifestPath(dir.path() / "work" / "peek"));
  ASSERT_EQ(manifest.items.count("item_0"), 1u);
  EXPECT_EQ(manifest.items.at("item_0").status, ItemStatus::kFailed);
  EXPECT_NE(manifest.items.at("item_0").error.find("reads the outputs of stage 'summed' without declaring it"),
            std::string::npos)
      << manifest.items.at("item_0").error;
  SetLogLevel(LogLevel::kInfo);
}

// --set values: one YAML document each, counted without yaml-cpp's LoadAll (which never returns
// on a value that begins with ','; the recipe fuzz target's timeout).
TEST(SetValues, OneDocumentEachAndNoHangOnAStrayComma) {
  EXPECT_EQ(ParseSetValue("a=3", "3").as<int>(), 3);
  EXPECT_EQ(ParseSetValue("a=--- 3", "--- 3").as<int>(), 3);
  EXPECT_EQ(ParseSetValue("a=3", "3\n...\n").as<int>(), 3);
  for (const std::string two : {"3\n---\n4", "3\n...\n4", "--- 3\n--- 4"}) {
    const std::string message = testing::InputErrorOf([&] { ParseSetValue("a=" + two, two); });
    EXPECT_NE(message.find("holds 2 YAML documents"), std::string::npos) << message;
  }
  for (const std::string odd : {",nan", ",", ", 3"})
    (void)testing::InputErrorOf([&] { ParseSetValue("a=" + odd, odd); });
}

}  // namespace
}  // namespace ngdf
