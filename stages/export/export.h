// Stage "export": turns the trained checkpoint into the one file the planner loads
// (export/ngdf_model.h5, schema "ngdf.model", docs/formats.md; one more file per ensemble member): weight normalisation
// folded into plain weights, the input encoding, frames, control points and the training summary. It reloads the
// written file with the planner's loader and re-evaluates the validation rows, so the manifest shows that the exported
// field reproduces the trainer's validation loss.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "field/model_file.h"
#include "pipeline/stage.h"

namespace ngdf {

struct ExportOptions {
  bool verify = true;  // re-evaluate the validation rows with the loaded file

  template <class V>
  void Visit(V& v) {
    v("verify", verify, "reload the exported file and recompute the validation L1 with the planner's loader");
  }
  std::string Check() const { return ""; }
};

// The exported file of one trained member: export/ngdf_model.h5 for the train stage's item
// "model", export/ngdf_model_<item>.h5 for an ensemble's item "member_<k>".
std::filesystem::path ExportedModelPath(const std::filesystem::path& export_dir, const std::string& item_id);

class ExportStage : public StageWithOptions<ExportOptions> {
 public:
  // The train stage's own dependencies reach embed and pretrain (the encoder, for latent: cached).
  ExportStage() : StageWithOptions({"export", {"train"}, 1, "planner checkpoint (weights folded, frames, summary)"}) {}
  bool parallel_items() const override { return false; }
  std::vector<std::filesystem::path> ItemOutputs(const StageContext& context, const StageItem& item) const override {
    return {ExportedModelPath(context.stage_dir, item.id)};
  }
  nlohmann::json RunItem(const StageContext& context, const StageItem& item) override;
};

std::unique_ptr<Stage> MakeExportStage();

// This workdir's exported fields in member order (the model first): the done items of the
// export stage's manifest; empty when there is none.
std::vector<std::filesystem::path> ExportedModels(const StageContext& context);

// The fields a stage descends or plans with, whose distances it averages: the recipe's `model`
// list when it names any, else this workdir's exported members (export/ngdf_model.h5 when the
// export stage has done none). The first gives the frame and the encoder.
std::vector<std::filesystem::path> FieldPaths(const StageContext& context, const std::vector<PathOption>& model);

// `model` as fingerprinted before it became a list (0.3.0: one path, "" for this workdir's
// export; the level set's further fields under `ensemble`), so that a workspace made then stays
// fresh: `options` is a stage's fingerprint options, rewritten in place.
void FingerprintModelAsOnePath(nlohmann::json& options, bool with_ensemble);

// The planner file's content for a training checkpoint (field/model_file.h writes it): the
// decoder's weight normalisation folded; with an encoder (latent: cached) its weights and sizes
// too, so the planner can embed a new cloud.
ModelRecord ModelFromCheckpoint(const struct TrainingCheckpoint& checkpoint,
                                const struct EncoderFile* encoder = nullptr);

}  // namespace ngdf
