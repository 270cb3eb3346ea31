// Stage "embed": the frozen, pretrained encoder's latent for every rendered cloud (cached, so
// training never runs the encoder). Each latent is 3-vectors in its cloud's network frame; since
// the encoder is rotation-equivariant, a rotated cloud's latent is the rotated latent, which is
// how the train stage augments without re-encoding.
#pragma once

#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "pipeline/stage.h"
#include "trainer/pretrain_checkpoint.h"

namespace ngdf {

struct EmbedOptions {
  PathOption encoder;  // "" = this workdir's pretrain stage

  template <class V>
  void Visit(V& v) {
    v("encoder", encoder,
      "a pretrained encoder file (ngdf.encoder) to embed with, such as the shipped models/pretrained/vn_encoder.h5 "
      "or another workdir's pretrain/encoder.h5 named through upstream:; empty = this workdir's pretrain stage. The "
      "train stage's frame head and the export's encoder come from the same file");
  }
  std::string Check() const { return ""; }
};

// The encoder file the embed stage uses, and with it the train stage (cloud_axes: frame_head) and
// the export (latent: cached): the recipe's stages.embed.encoder, else this workdir's
// pretrain/encoder.h5.
std::filesystem::path EmbedEncoderPath(const StageContext& context);

class EmbedStage : public StageWithOptions<EmbedOptions> {
 public:
  EmbedStage()
      : StageWithOptions({"embed", {"render", "pretrain"}, 1, "latents of every cloud from the frozen encoder"}) {}
  // A given encoder stands in for the pretrain stage.
  std::vector<std::string> dependencies() const override {
    if (options_.encoder.empty()) return {"render", "pretrain"};
    return {"render"};
  }
  bool parallel_items() const override { return false; }
  std::vector<StageItem> ListItems(const StageContext& context) override;
  nlohmann::json RunItem(const StageContext& context, const StageItem& item) override;

 private:
  std::mutex mutex_;
  std::unique_ptr<EncoderFile> encoder_;

  std::vector<std::string> LateOptions() const override { return {"encoder"}; }  // after 0.3.0, 2026-12-25
};

std::unique_ptr<Stage> MakeEmbedStage();

}  // namespace ngdf
