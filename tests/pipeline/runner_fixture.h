// The runner's test fixture: three fake stages (source -> doubled -> summed) and one over every
// object (total), with counters of how often each item ran, and a recipe written per test.
#pragma once

#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/log.h"
#include "pipeline/recipe.h"
#include "pipeline/runner.h"
#include "pipeline/stage.h"
#include "tests/test_util.h"

namespace ngdf::runner_testing {

inline std::mutex g_mutex;
inline std::map<std::string, int> g_runs;  // "stage/item" -> times run
inline std::set<std::string> g_failing;    // items the source stage fails on

inline void CountRun(const std::string& key) {
  std::lock_guard<std::mutex> lock(g_mutex);
  ++g_runs[key];
}

inline int Runs(const std::string& stage) {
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
  SourceStage() : StageWithOptions({"source", {}, 1, "fake source"}) {}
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
  ScaleStage() : StageWithOptions({kName, {kDependency}, 1, "fake scaling"}) {}
  nlohmann::json RunItem(const StageContext& context, const StageItem& item) override {
    CountRun(std::string(kName) + "/" + item.id);
    const double in = std::stod(ReadFileToString(context.UpstreamItemPath(kDependency, item.id)));
    WriteFileAtomic(context.ItemPath(item.id), std::to_string(in * options_.factor));
    return nlohmann::json::object();
  }
};

inline constexpr char kSource[] = "source", kDoubled[] = "doubled", kSummed[] = "summed";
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
  TotalStage() : StageWithOptions({"total", {"summed"}, 1, "fake gathering"}) {}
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

inline const StageRegistry& Registry() {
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

  testing::ScratchDir dir_{"runner"};
  const std::string all_ = "  source: {count: 4}\n  doubled: {}\n  summed: {factor: 3}\n";
};

}  // namespace ngdf::runner_testing
