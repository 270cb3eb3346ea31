// The runner on three fake stages (source -> doubled -> summed): freshness, option changes,
// selection, failures and retries, shards, status and clean.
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
  PeekStage() : StageWithOptions({"peek", {"doubled"}, 1, "fake reader"}) {}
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
