// Stage "train": fits the grasp distance field to the labelled queries (one model over the chosen
// objects). Checkpoints every `checkpoint_every` steps under train/checkpoints/ with a pointer
// file `latest`; a rerun resumes from the newest checkpoint whose stamp (stage fingerprint + input
// hash) matches and reproduces the uninterrupted run byte for byte (same thread count).
// Outputs: train/model.h5 (the final checkpoint), train/log.csv, train/loss.png.
// An ensemble (`ensemble: N`) trains N independent members of the same data, one item each:
// member 0 is the item "model" above; member k >= 1 is the item "member_<k>" with run seed
// run_seed + k, its final checkpoint train/member_<k>.h5 and its log, plot and checkpoints under
// train/member_<k>/. The export stage exports every member; the level-set stage averages them.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "models/mlp.h"
#include "pipeline/stage.h"
#include "trainer/trainer.h"
#include "trainer/training_set.h"

namespace ngdf {

struct TrainStageOptions {
  std::vector<std::string> objects;  // object ids to train on; empty = every object the queries stage finished
  int64_t hidden_width = 512;
  int64_t hidden_layers = 8;
  std::vector<double> weight_norm_layers = {1, 2, 3, 4, 5, 6, 7, 8};
  int64_t run_seed = 0;  // another training of the same data: 0 = the recipe seed, else mixed with it
  int64_t ensemble = 1;  // independent members trained (run seeds run_seed, run_seed + 1, ...)
  SamplerOptions sampler;
  TrainOptions training;

  template <class V>
  void Visit(V& v) {
    v("objects", objects, "object ids to train on; empty = all objects with queries");
    v("hidden_width", hidden_width, "units per hidden layer");
    v("hidden_layers", hidden_layers, "hidden layers (ReLU); one more linear layer maps to the 6 outputs");
    v("weight_norm_layers", weight_norm_layers, "linear layers (0 = first) with weight normalisation");
    v("run_seed", run_seed,
      "0 = initialise and order batches from the recipe seed; another value mixes it in, for an independent training "
      "run of the same data");
    v("ensemble", ensemble,
      "independent trainings of the same data (member k with run_seed + k), exported together; the level-set stage "
      "descends their mean");
    sampler.Visit(v);
    training.Visit(v);
  }
  std::string Check() const;
  MlpConfig Model() const;
  // The seed of member `member` (0 for a single field).
  uint64_t TrainingSeed(uint64_t recipe_seed, int64_t member = 0) const;
};

class TrainStage : public StageWithOptions<TrainStageOptions> {
 public:
  // schema 2: thread-count-independent bytes, files v2
  TrainStage() : StageWithOptions({"train", {}, 2, "train the grasp distance field (resumable)"}) {}
  std::vector<std::string> dependencies() const override {
    if (options_.sampler.latent == LatentSource::kCached) return {"queries", "render", "embed"};
    if (options_.sampler.frame == PoseFrame::kCloud) return {"queries", "render"};
    return {"queries"};
  }
  bool gathers_objects() const override { return true; }
  bool parallel_items() const override { return false; }
  std::vector<StageItem> ListItems(const StageContext& context) override;
  std::vector<std::filesystem::path> ItemOutputs(const StageContext& context, const StageItem& item) const override;
  nlohmann::json RunItem(const StageContext& context, const StageItem& item) override;
  std::vector<std::string> OwnedPatterns() const override {
    return {"*/loss.png", "*/checkpoints/step_*.h5", "*/checkpoints/latest",
            "loss.png",   "checkpoints/step_*.h5",   "checkpoints/latest"};
  }

 protected:
  std::vector<std::string> LateOptions() const override { return {"augmentation_axes"}; }  // 0.1.0, 2026-12-24
};

std::unique_ptr<Stage> MakeTrainStage();

// The ensemble member an item of the train stage trains: 0 for "model", k for "member_<k>".
int64_t EnsembleMemberIndex(const std::string& item_id);

// Reads the training set a train stage sees (also used by export to re-check validation loss,
// which does not depend on the seed).
TrainingSet LoadTrainingSet(const StageContext& context, const std::vector<std::string>& object_ids,
                            const SamplerOptions& sampler, uint64_t seed);

}  // namespace ngdf
