// Stage "embed": the frozen, pretrained encoder's latent for every rendered cloud (cached, so
// training never runs the encoder). Each latent is 3-vectors in its cloud's network frame; since
// the encoder is rotation-equivariant, a rotated cloud's latent is the rotated latent, which is
// how the train stage augments without re-encoding.
#pragma once

#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "pipeline/stage.h"
#include "trainer/pretrain_checkpoint.h"

namespace ngdf {

struct EmbedOptions {
  template <class V>
  void Visit(V& v) {}
  std::string Check() const { return ""; }
};

class EmbedStage : public StageWithOptions<EmbedOptions> {
 public:
  EmbedStage()
      : StageWithOptions({"embed", {"render", "pretrain"}, 1, "latents of every cloud from the frozen encoder"}) {}
  bool parallel_items() const override { return false; }
  std::vector<StageItem> ListItems(const StageContext& context) override;
  nlohmann::json RunItem(const StageContext& context, const StageItem& item) override;

 private:
  std::mutex mutex_;
  std::unique_ptr<EncoderFile> encoder_;
};

std::unique_ptr<Stage> MakeEmbedStage();

}  // namespace ngdf
