#include "stages/embed/embed.h"

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/hash.h"
#include "core/thread_pool.h"
#include "io/clouds_file.h"
#include "io/latents_file.h"
#include "models/vn_encoder.h"
#include "pipeline/manifest.h"
#include "pipeline/recipe.h"

namespace ngdf {

std::filesystem::path EmbedEncoderPath(const StageContext& context) {
  const EmbedOptions options = ReadStageSection<EmbedOptions>(*context.recipe, "embed");
  return options.encoder.empty() ? context.StageDir("pretrain") / "encoder.h5" : std::filesystem::path(options.encoder);
}

std::vector<StageItem> EmbedStage::ListItems(const StageContext& context) {
  const Manifest render = context.UpstreamManifest("render");
  // What the latents depend on besides the cloud: the pretrain stage's encoder item, or the given
  // encoder file's bytes.
  std::string pretrain_fingerprint;
  uint64_t encoder_input = 0;
  if (options_.encoder.empty()) {
    const Manifest pretrain = context.UpstreamManifest("pretrain");
    const auto encoder = pretrain.items.find("encoder");
    if (encoder == pretrain.items.end() || encoder->second.status != ItemStatus::kDone) return {};
    pretrain_fingerprint = pretrain.fingerprint;
    encoder_input = encoder->second.input_hash;
  } else {
    NGDF_CHECK_INPUT(std::filesystem::exists(options_.encoder.path),
                     "stages.embed.encoder: " << options_.encoder.path << " does not exist");
    encoder_input = HashFile(options_.encoder.path);
  }
  std::vector<StageItem> items;
  for (const auto& [id, record] : render.items) {
    if (record.status != ItemStatus::kDone) continue;
    Hasher hasher;
    hasher.Add(render.fingerprint).Add(record.input_hash);
    if (options_.encoder.empty()) hasher.Add(pretrain_fingerprint);
    hasher.Add(encoder_input);
    items.push_back(StageItem{id, hasher.Digest()});
  }
  return items;
}

nlohmann::json EmbedStage::RunItem(const StageContext& context, const StageItem& item) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!encoder_) encoder_ = std::make_unique<EncoderFile>(ReadEncoderFile(EmbedEncoderPath(context), false));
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
