// One harness every registered stage passes (in the manner of OMPL's planner tests), on a tiny
// procedural recipe that runs every stage: a second run does no work; a SIGKILL inside one of the
// stage's items resumes to the bytes of an uninterrupted run; a changed option reruns that stage
// and its dependents only; a broken input file fails the item with one line naming the file.
// Everything is checked through files and manifests, never log wording.
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <set>

#include "core/atomic_file.h"
#include "core/strings.h"
#include "pipeline/manifest.h"
#include "pipeline/recipe.h"
#include "pipeline/runner.h"
#include "pipeline/stage.h"
#include "stages/register.h"
#include "tests/test_util.h"

namespace ngdf::testing {
namespace {

namespace fs = std::filesystem;

constexpr const char* kRecipe = R"(workdir: work
seed: 0
threads: 2
objects: {source: procedural, kinds: [mug, bowl], count: 1, segments: 24}
stages:
  ingest: {require_watertight: true}
  sample_grasps: {candidates: 30}
  relabel: {grasps: sample_grasps}
  filter: {}
  render: {clouds_per_object: 3, points: 300}
  queries: {count: 2000, positives: relabel}
  occupancy: {points: 500}
  pretrain: {hidden: 8, latent_channels: 4, encoder_blocks: 1, decoder_width: 8, decoder_blocks: 1, points_per_sample: 200, batch_size: 2, epochs: 1, held_out_fraction: 0}
  embed: {}
  train: {frame: cloud, latent: cached, latent_dim: 12, hidden_width: 16, hidden_layers: 2, weight_norm_layers: [1, 2], batch_size: 32, steps: 40, checkpoint_every: 20, log_every: 10}
  export: {}
  levelset: {samples: 2, steps: 30}
  plan: {trials: 1, iterations: 20, steps_per_waypoint: 5, pictures: 1}
  perceive: {root: captures, sample_points: 300, surface_max_points: 2000, surface_poisson_depth: 5}
)";

// One option per stage whose change must rerun it (embed's: its own workdir's encoder, given as
// a file, which stands in for the pretrain stage; {clean} is the clean workdir).
const std::map<std::string, std::string> kChangedOption = {
    {"ingest", "objects.segments=20"},
    {"sample_grasps", "stages.sample_grasps.candidates=25"},
    {"relabel", "stages.relabel.object_mass_kg=0.4"},
    {"filter", "stages.filter.max_cosine=-0.95"},
    {"render", "stages.render.points=250"},
    {"queries", "stages.queries.count=2500"},
    {"occupancy", "stages.occupancy.points=600"},
    {"pretrain", "stages.pretrain.learning_rate=0.002"},
    {"embed", "stages.embed.encoder={clean}/pretrain/encoder.h5"},
    {"train", "stages.train.learning_rate=0.002"},
    {"export", "stages.export.verify=false"},
    {"levelset", "stages.levelset.steps=40"},
    {"plan", "stages.plan.iterations=25"},
    {"perceive", "stages.perceive.plane_distance_m=0.01"},
};

const StageRegistry& Registry() { return BuiltinStages(); }

// Every output file of a workdir that a rerun must reproduce byte for byte: the stages' .h5
// files (checkpoints aside: a resumed run keeps other step files; levelset.h5 and plan.h5 aside:
// they name the model by its absolute path), the level-set and plan tables and the plan's pictures.
std::map<std::string, std::string> Outputs(const fs::path& workdir) {
  std::map<std::string, std::string> files;
  for (const auto& entry : fs::recursive_directory_iterator(workdir)) {
    const fs::path relative = fs::relative(entry.path(), workdir);
    if (!entry.is_regular_file() || relative.string().find("checkpoints") != std::string::npos) continue;
    if (relative == "levelset/levelset.h5" || relative == "plan/plan.h5") continue;
    if (entry.path().extension() == ".h5" || relative == "levelset/table.md" || relative == "levelset/table.csv" ||
        relative == "plan/table.md" || relative == "plan/table.csv" || relative.string().rfind("plan/reach_", 0) == 0)
      files[relative.string()] = FileBytes(entry.path());
  }
  return files;
}

std::map<std::string, std::string> Manifests(const fs::path& workdir) {
  std::map<std::string, std::string> manifests;
  for (const auto& name : Registry().Names())
    if (fs::exists(ManifestPath(workdir / name))) manifests[name] = FileBytes(ManifestPath(workdir / name));
  return manifests;
}

class StageHarness : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    std::ofstream(dir_ / "r.yaml") << kRecipe;
    fs::create_directories(dir_ / "captures");
    WriteTableCapture(dir_ / "captures", "table", RenderTableScene());
    ASSERT_EQ(Ngdf("run", "clean"), 0) << log_;
    clean_ = Outputs(dir_ / "clean");
  }
  int Ngdf(const std::string& command, const std::string& workdir, const std::string& extra = "",
           const std::string& env = "") {
    return RunCommand(env + " " + NgdfBinary().string() + " " + command + " " + (dir_ / "r.yaml").string() +
                          " --log-level error --workdir " + (dir_ / workdir).string() + " " + extra,
                      &log_);
  }
  // The stage's first item file in its first dependency (what a broken input looks like).
  fs::path FirstInput(const std::string& stage, const std::string& workdir) {
    Pipeline pipeline(LoadRecipe(dir_ / "r.yaml"), Registry());
    const std::string upstream = pipeline.stage(stage).dependencies().front();
    const Manifest manifest = ReadManifest(ManifestPath(dir_ / workdir / upstream));
    fs::path any;  // an item whose file is not named by its id (export/ngdf_model.h5 of item "model")
    for (const auto& entry : fs::directory_iterator(dir_ / workdir / upstream)) {
      if (entry.path().extension() != ".h5") continue;
      if (manifest.items.count(entry.path().stem().string())) return entry.path();
      if (any.empty()) any = entry.path();
    }
    return any;
  }

  ScratchDir dir_{"harness"};
  std::string log_;
  std::map<std::string, std::string> clean_;
};

TEST_P(StageHarness, SecondRunDoesNoWork) {
  const auto before = Manifests(dir_ / "clean");
  ASSERT_EQ(before.size(), Registry().Names().size()) << "the recipe must run every registered stage";
  ASSERT_EQ(Ngdf("run", "clean"), 0) << log_;
  EXPECT_EQ(Manifests(dir_ / "clean").at(GetParam()), before.at(GetParam())) << GetParam() << " did work again";
  EXPECT_EQ(Ngdf("status", "clean"), 0) << log_;  // every stage fresh
}

TEST_P(StageHarness, KillInsideAnItemResumesToIdenticalBytes) {
  const std::string stage = GetParam();
  EXPECT_EQ(Ngdf("run", "killed", "", "NGDF_FAULT_KILL_AT=before_rename:1@" + stage), 128 + 9) << log_;
  EXPECT_NE(Ngdf("status", "killed"), 0) << "a killed run must not look finished";
  ASSERT_EQ(Ngdf("run", "killed"), 0) << log_;
  const auto resumed = Outputs(dir_ / "killed");
  ASSERT_EQ(resumed.size(), clean_.size());
  for (const auto& [name, bytes] : clean_) EXPECT_TRUE(resumed.at(name) == bytes) << name << " differs after the kill";
}

TEST_P(StageHarness, ChangedOptionRerunsItAndItsDependentsOnly) {
  const std::string stage = GetParam();
  if (!kChangedOption.count(stage)) GTEST_SKIP() << stage << " has no option";
  const auto before = Manifests(dir_ / "clean");
  std::string assignment = kChangedOption.at(stage);
  if (const size_t at = assignment.find("{clean}"); at != std::string::npos)
    assignment.replace(at, 7, (dir_ / "clean").string());
  ASSERT_EQ(Ngdf("run", "clean", "--set " + assignment), 0) << log_;
  const auto after = Manifests(dir_ / "clean");
  Pipeline pipeline(LoadRecipe(dir_ / "r.yaml"), Registry());
  const std::vector<std::string> dependents = pipeline.Dependents(stage);
  const std::set<std::string> affected(dependents.begin(), dependents.end());
  ASSERT_TRUE(affected.count(stage));
  for (const auto& name : Registry().Names()) {
    if (affected.count(name))
      EXPECT_NE(after.at(name), before.at(name)) << name << " should have rerun after " << stage << " changed";
    else
      EXPECT_EQ(after.at(name), before.at(name)) << name << " reran although " << stage << " is not upstream of it";
  }
}

TEST_P(StageHarness, BrokenInputFailsTheItemWithOneLineNamingTheFile) {
  const std::string stage = GetParam();
  if (stage == "ingest") {
    // The source stage's input is the recipe: a misspelt key names the file and the key.
    std::ofstream(dir_ / "r.yaml", std::ios::app) << "  bogus_stage_key: 1\n";
    std::ofstream(dir_ / "r.yaml") << std::string(kRecipe).replace(std::string(kRecipe).find("require_watertight"), 18,
                                                                   "require_watertigt");
    EXPECT_EQ(Ngdf("run", "clean"), 2) << log_;
    EXPECT_NE(log_.find("r.yaml"), std::string::npos) << log_;
    EXPECT_NE(log_.find("require_watertigt"), std::string::npos) << log_;
    return;
  }
  // The capture stage's inputs are its capture files.
  const fs::path input = stage == "perceive" ? dir_ / "captures" / "table_depth.npy" : FirstInput(stage, "clean");
  ASSERT_FALSE(input.empty()) << stage;
  const std::string bytes = FileBytes(input);
  WriteFileAtomic(input, bytes.substr(0, bytes.size() / 3));  // a truncated HDF5 file
  EXPECT_NE(Ngdf("run", "clean", "--only " + stage + " --force"), 0) << log_;
  const Manifest manifest = ReadManifest(ManifestPath(dir_ / "clean" / stage));
  bool named = false;
  for (const auto& [id, item] : manifest.items) {
    if (item.status != ItemStatus::kFailed) continue;
    EXPECT_EQ(item.error.find('\n'), std::string::npos) << item.error;
    named = named || item.error.find(input.string()) != std::string::npos;
  }
  // A stage whose single input is broken fails while listing its items: then the run's one
  // error line names the file.
  size_t lines_naming_it = 0;
  for (const std::string& line : Split(log_, '\n')) lines_naming_it += line.find(input.string()) != std::string::npos;
  EXPECT_TRUE(named || lines_naming_it == 1) << stage << ": nothing names " << input << "\n" << log_;
}

INSTANTIATE_TEST_SUITE_P(EveryStage, StageHarness, ::testing::ValuesIn(Registry().Names()),
                         [](const ::testing::TestParamInfo<std::string>& info) { return info.param; });

}  // namespace
}  // namespace ngdf::testing
