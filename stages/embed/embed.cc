#include "stages/embed/embed.h"

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/hash.h"
#include "core/thread_pool.h"
#include "io/clouds_file.h"
#include "io/latents_file.h"
#include "models/vn_encoder.h"
#include "pipeline/manifest.h"

namespace ngdf {

std::vector<StageItem> EmbedStage::ListItems(const StageContext& context) {
  const Manifest render = context.UpstreamManifest("render");
  const Manifest pretrain = context.UpstreamManifest("pretrain");
  const auto encoder = pretrain.items.find("encoder");
  if (encoder == pretrain.items.end() || encoder->second.status != ItemStatus::kDone) return {};
  std::vector<StageItem> items;
  for (const auto& [id, record] : render.items) {
    if (record.status != ItemStatus::kDone) continue;
    items.push_back(StageItem{id, Hasher()
                                      .Add(render.fingerprint)
                                      .Add(record.input_hash)
                                      .Add(pretrain.fingerprint)
                                      .Add(encoder->second.input_hash)
                                      .Digest()});
  }
  return items;
}

nlohmann::json EmbedStage::RunItem(const StageContext& context, const StageItem& item) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!encoder_)
      encoder_ = std::make_unique<EncoderFile>(ReadEncoderFile(context.StageDir("pretrain") / "encoder.h5", false));
  }
  const VnEncoderLayout layout(encoder_->encoder);
  const CloudsRecord clouds = ReadCloudsFile(context.UpstreamItemPath("render", item.id));
  LatentsRecord record;
  record.object_id = item.id;
  record.encoder_stamp = encoder_->stamp;
  record.latent_dim = layout.config().latent_dim();
  record.latents.assign(clouds.samples.size() * size_t(record.latent_dim), 0.0f);
  const int workers = context.pool ? context.pool->size() : 1;
  std::vector<VnEncoderWorkspace<float>> workspaces(static_cast<size_t>(std::max(1, workers)));
  auto encode = [&](int64_t s, int worker) {
    const CloudSample& sample = clouds.samples[size_t(s)];
    VnEncodeInference(layout, encoder_->state.params.data(), sample.points.data(), int64_t(sample.points.size() / 3),
                      workspaces[size_t(worker)], record.latents.data() + s * record.latent_dim);
  };
  if (context.pool)
    context.pool->ParallelFor(int64_t(clouds.samples.size()), encode, context.cancel);
  else
    for (int64_t s = 0; s < int64_t(clouds.samples.size()); ++s) encode(s, 0);
  CommitFileAtomic(context.ItemPath(item.id),
                   [&](const std::filesystem::path& temporary) { WriteLatentsFile(temporary, record); });
  return {{"clouds", clouds.samples.size()}, {"latent_dim", record.latent_dim}};
}

std::unique_ptr<Stage> MakeEmbedStage() { return std::make_unique<EmbedStage>(); }

}  // namespace ngdf
