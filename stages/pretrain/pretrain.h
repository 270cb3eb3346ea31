// Stage "pretrain": trains the VN encoder on occupancy (NDF's recipe) over the rendered clouds
// and occupancy points of the chosen objects, holding out a fraction of the objects for the
// validation IoU. Resumable from pretrain/checkpoints/ exactly as the train stage.
// Outputs: pretrain/encoder.h5 (schema ngdf.encoder), pretrain/log.csv, pretrain/loss.png.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "models/occupancy_decoder.h"
#include "models/vn_encoder.h"
#include "pipeline/stage.h"
#include "trainer/pretrain.h"

namespace ngdf {

struct PretrainStageOptions {
  std::vector<std::string> objects;  // empty = every object with occupancy and clouds
  int64_t neighbours = 20;
  int64_t hidden = 128;
  int64_t latent_channels = 256;
  int64_t encoder_blocks = 5;
  double conv_pos_slope = 0.0;
  bool held_out_by_category = false;
  int64_t decoder_width = 256;
  int64_t decoder_blocks = 5;
  PathOption initial_encoder;  // "" = a random start
  PretrainOptions training;

  template <class V>
  void Visit(V& v) {
    v("objects", objects, "object ids to pretrain on (a fraction is held out); empty = all");
    v("neighbours", neighbours, "k of the encoder's kNN edge features");
    v("hidden", hidden, "encoder hidden channels (NDF: 128)");
    v("latent_channels", latent_channels, "latent 3-vectors (NDF: 256, a 768-d latent)");
    v("encoder_blocks", encoder_blocks, "VN-ResNet blocks of the encoder (NDF: 5)");
    v("conv_pos_slope", conv_pos_slope, "leaky slope of the encoder's first layer (NDF: 0.2)");
    v("held_out_by_category", held_out_by_category,
      "hold out held_out_fraction of each category (the id up to its first '_') rather than of all objects, so "
      "every category has held-out objects");
    v("decoder_width", decoder_width, "occupancy decoder width (NDF: 256)");
    v("decoder_blocks", decoder_blocks, "occupancy decoder ResNet blocks (NDF: 5)");
    v("initial_encoder", initial_encoder,
      "an encoder file (ngdf.encoder) of these sizes to start from instead of a random start: its weights, with "
      "Adam's moments and the step at zero (fine-tuning, e.g. models/pretrained/vn_encoder.h5 on other clouds); "
      "empty = random");
    training.Visit(v);
  }
  std::string Check() const;
  VnEncoderConfig Encoder() const;
  OccupancyDecoderConfig Decoder() const;
};

class PretrainStage : public StageWithOptions<PretrainStageOptions> {
 public:
  // schema 2: thread-count-independent bytes, files v2
  PretrainStage()
      : StageWithOptions(
            {"pretrain", {"occupancy", "render"}, 2, "occupancy pretraining of the VN encoder (resumable)"}) {}
  bool gathers_objects() const override { return true; }
  bool parallel_items() const override { return false; }
  std::vector<StageItem> ListItems(const StageContext& context) override;
  std::vector<std::filesystem::path> ItemOutputs(const StageContext& context, const StageItem& item) const override;
  nlohmann::json RunItem(const StageContext& context, const StageItem& item) override;
  std::vector<std::string> OwnedPatterns() const override {
    return {"loss.png", "checkpoints/step_*.h5", "checkpoints/latest"};
  }
  // 0.2.0: the split by category and the encoder's health measures; initial_encoder after 0.3.0,
  // 2026-12-25.
  std::vector<std::string> LateOptions() const override {
    return {"held_out_by_category", "validation_points", "train_iou_objects",     "collapse_check_step",
            "collapse_floor",       "frame_loss_weight", "frame_turn_categories", "initial_encoder"};
  }
};

std::unique_ptr<Stage> MakePretrainStage();

// The held-out objects: the `fraction` (at least one when fraction > 0 and there are two or
// more objects) with the smallest hash of (seed, id); the split does not depend on the order.
std::vector<std::string> HeldOutObjects(const std::vector<std::string>& ids, double fraction, uint64_t seed);
// The same rule applied within each category (the id up to its first '_'); sorted.
std::vector<std::string> HeldOutObjectsByCategory(const std::vector<std::string>& ids, double fraction, uint64_t seed);

}  // namespace ngdf
