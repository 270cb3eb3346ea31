// Stage "levelset" (and `ngdf levelset MODEL RECIPE`): the paper's Table I. For each object,
// start from held-out query poses with a held-out cloud, descend the exported field to its zero
// level set (planner/levelset.h), then report the predicted distance, the train-set error (the
// control-point distance to the nearest training positive) and whether the relabel stage's shake
// test holds the object. Writes levelset/levelset.h5 (every sample), table.md, table.csv and
// paths_<object>.png.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "pipeline/stage.h"
#include "planner/levelset.h"

namespace ngdf {

struct LevelSetStageOptions {
  std::vector<PathOption> model;     // empty = this workdir's exported members
  std::vector<std::string> objects;  // empty = the model's training objects
  int64_t samples = 50;              // start poses per object (the original: 50)
  int64_t seed = 0;                  // mixed with the recipe seed
  LevelSetOptions descent;
  bool physics = true;        // run the shake test on the final poses
  int64_t plotted_paths = 4;  // optimisation paths drawn per object

  template <class V>
  void Visit(V& v) {
    v("model", model,
      "exported fields to evaluate, their distances averaged (one path, or a list: an ensemble's members, the first "
      "giving the frame and the encoder); empty = this workdir's export, every member");
    v("objects", objects, "object ids to evaluate; empty = the model's training objects");
    v("samples", samples, "start poses per object (held-out queries, each with a held-out cloud)");
    v("seed", seed, "seed of the start poses and clouds (mixed with the recipe seed)");
    v("steps", descent.steps, "Adam steps per start pose");
    v("tolerance_m", descent.tolerance_m,
      "stop a descent once its predicted distance is at most this (m); 0 = run every step (the paper's protocol)");
    v("learning_rate", descent.learning_rate, "Adam learning rate of the pose descent");
    v("path_points", descent.path_points, "poses recorded along each path");
    v("clearance_weight", descent.clearance_weight,
      "weight of the clearance term (1/m^2 per cloud point inside the open hand's boxes; 0 = the field alone, the "
      "paper's protocol; needs a cloud-frame model)");
    v("clearance_margin_m", descent.clearance_margin_m, "growth of the hand's boxes in the clearance term (m)");
    v("clearance_steps", descent.clearance_steps,
      "the clearance term acts in the last clearance_steps steps (0 = all steps)");
    v("physics", physics, "shake-test the final poses with the relabel stage's options");
    v("plotted_paths", plotted_paths, "paths drawn per object in paths_<object>.png");
  }
  std::string Check() const;
};

class LevelSetStage : public StageWithOptions<LevelSetStageOptions> {
 public:
  LevelSetStage()
      : StageWithOptions({"levelset", {}, 1, "level-set descent on the field and shake test of the result (Table I)"}) {
  }
  // This workdir's export (which reaches train, render and ingest), or a given model: then the
  // queries (and ingest), and the render stage's clouds when the model works in the cloud frame.
  std::vector<std::string> dependencies() const override;
  // Reads a given model's frame, which decides whether the render stage is read.
  void Configure(const StageConfig& config) override;
  bool gathers_objects() const override { return true; }
  bool parallel_items() const override { return false; }
  nlohmann::json FingerprintOptions() const override;
  std::vector<StageItem> ListItems(const StageContext& context) override;
  std::vector<std::filesystem::path> ItemOutputs(const StageContext& context, const StageItem& item) const override;
  nlohmann::json RunItem(const StageContext& context, const StageItem& item) override;
  std::vector<std::string> OwnedPatterns() const override { return {"paths_*.png"}; }

 private:
  bool given_model_in_cloud_frame_ = false;
};

std::unique_ptr<Stage> MakeLevelSetStage();

}  // namespace ngdf
