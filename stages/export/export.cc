#include "stages/export/export.h"

#include <algorithm>
#include <cmath>
#include <memory>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/log.h"
#include "field/model_file.h"
#include "geometry/gripper.h"
#include "pipeline/manifest.h"
#include "planner/grasp_field.h"
#include "stages/embed/embed.h"
#include "stages/train/train.h"
#include "trainer/checkpoint.h"
#include "trainer/pretrain_checkpoint.h"

namespace ngdf {

ModelRecord ModelFromCheckpoint(const TrainingCheckpoint& c, const EncoderFile* encoder) {
  ModelRecord record;
  ModelInfo& info = record.info;
  info.frame = c.sampler.frame;
  info.latent = c.sampler.latent;
  info.cloud_axes = c.sampler.cloud_axes;
  info.held_out_clouds = c.sampler.held_out_clouds;
  info.axis_readout = c.axis_readout;
  info.latent_dim = c.sampler.latent == LatentSource::kNone ? 0 : c.sampler.latent_dim;
  info.rotation_encoding = c.sampler.rotation_encoding;
  info.tip_offset_m = kTipOffset;
  info.trained_steps = c.step;
  info.batch_size = c.batch_size;
  info.train_stamp = c.stamp;
  info.objects = c.objects;
  for (const auto& row : c.history) {
    if (row.validation_loss >= 0) info.validation_l1 = row.validation_loss;
    if (row.train_loss >= 0) info.train_l1 = row.train_loss;
    info.history_step.push_back(row.step);
    info.history_train_l1.push_back(row.train_loss);
    info.history_validation_l1.push_back(row.validation_loss);
  }
  record.decoder = FoldedConfig(c.model);
  record.decoder_params = FoldWeightNorm(MlpLayout(c.model), c.params.data());
  if (encoder) {
    info.encoder_stamp = encoder->stamp;
    record.encoder = encoder->encoder;
    const int64_t count = VnEncoderLayout(encoder->encoder).parameter_count();
    record.encoder_params.assign(encoder->state.params.begin(), encoder->state.params.begin() + count);
  }
  return record;
}

std::filesystem::path ExportedModelPath(const std::filesystem::path& export_dir, const std::string& item_id) {
  return export_dir / (item_id == "model" ? std::string("ngdf_model.h5") : "ngdf_model_" + item_id + ".h5");
}

std::vector<std::filesystem::path> ExportedModels(const StageContext& context) {
  const std::filesystem::path dir = context.StageDir("export");
  const Manifest manifest = context.UpstreamManifest("export");
  std::vector<std::pair<int64_t, std::filesystem::path>> members;
  for (const auto& [id, record] : manifest.items) {
    if (record.status != ItemStatus::kDone) continue;
    members.emplace_back(EnsembleMemberIndex(id), ExportedModelPath(dir, id));
  }
  std::sort(members.begin(), members.end());
  std::vector<std::filesystem::path> paths;
  for (const auto& [index, path] : members) paths.push_back(path);
  return paths;
}

std::vector<std::filesystem::path> FieldPaths(const StageContext& context, const std::vector<PathOption>& model) {
  std::vector<std::filesystem::path> paths(model.begin(), model.end());
  if (!paths.empty()) return paths;
  paths = ExportedModels(context);
  if (paths.empty()) paths.push_back(context.StageDir("export") / "ngdf_model.h5");
  return paths;
}

void FingerprintModelAsOnePath(nlohmann::json& options, bool with_ensemble) {
  const nlohmann::json list = options.value("model", nlohmann::json::array());
  if (with_ensemble) {
    options["model"] = list.empty() ? nlohmann::json("") : list[0];
    nlohmann::json rest = nlohmann::json::array();
    for (size_t i = 1; i < list.size(); ++i) rest.push_back(list[i]);
    options["ensemble"] = rest;
  } else if (list.size() <= 1) {
    options["model"] = list.empty() ? nlohmann::json("") : list[0];
  }
}

nlohmann::json ExportStage::RunItem(const StageContext& context, const StageItem& item) {
  const std::filesystem::path source = context.UpstreamItemPath("train", item.id);
  const TrainingCheckpoint checkpoint = ReadCheckpoint(source);
  const std::filesystem::path target = ExportedModelPath(context.stage_dir, item.id);
  std::unique_ptr<EncoderFile> encoder;
  if (checkpoint.sampler.latent == LatentSource::kCached)
    encoder = std::make_unique<EncoderFile>(ReadEncoderFile(EmbedEncoderPath(context), false));
  CommitFileAtomic(target, [&](const std::filesystem::path& temporary) {
    WriteModelFile(temporary, ModelFromCheckpoint(checkpoint, encoder.get()));
  });
  const GraspField field = GraspField::Load(target);
  nlohmann::json summary = {{"steps", checkpoint.step},
                            {"objects", checkpoint.objects.size()},
                            {"train_validation_l1", field.info().validation_l1}};
  if (options_.verify) {
    const TrainingSet data = LoadTrainingSet(context, checkpoint.objects, checkpoint.sampler, checkpoint.seed);
    GraspFieldEvaluator evaluator(field, 256);
    const int64_t rows = data.validation_rows();
    std::vector<float> inputs(size_t(256 * data.input_dim())), targets(256 * 6), outputs(256 * 6);
    double sum = 0;
    for (int64_t begin = 0; begin < rows; begin += 256) {
      const int64_t count = std::min<int64_t>(256, rows - begin);
      data.FillValidation(begin, begin + count, inputs.data(), targets.data());
      evaluator.Evaluate(inputs.data(), count, outputs.data());
      for (int64_t i = 0; i < count * 6; ++i) sum += std::abs(double(outputs[size_t(i)]) - double(targets[size_t(i)]));
    }
    const double loaded = rows > 0 ? sum / double(rows * 6) : -1;
    summary["loader_validation_l1"] = loaded;
    summary["validation_rows"] = rows;
    LOG_INFO("export: " << target.filename().string() << " validation L1 " << loaded << " with the planner's loader, "
                        << field.info().validation_l1 << " at the end of training");
  }
  return summary;
}

std::unique_ptr<Stage> MakeExportStage() { return std::make_unique<ExportStage>(); }

}  // namespace ngdf
