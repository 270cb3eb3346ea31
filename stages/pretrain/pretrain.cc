#include "stages/pretrain/pretrain.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iomanip>
#include <map>
#include <set>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/hash.h"
#include "core/log.h"
#include "core/thread_pool.h"
#include "distributed/communicator.h"
#include "pipeline/manifest.h"
#include "stages/checkpoint_folder.h"
#include "trainer/pretrain_checkpoint.h"
#include "viz/plot.h"

namespace ngdf {
namespace {

namespace fs = std::filesystem;

constexpr const char* kLogHeader =
    "step,epoch,train_bce,validation_bce,validation_iou,validation_iou_best,best_threshold,train_iou,"
    "latent_second_fraction,latent_rank2_fraction,latent_up_cos,train_frame_loss,frame_z_error_deg,frame_x_error_deg\n";

std::string CsvLine(const PretrainHistoryRow& row) {
  std::ostringstream line;
  line << row.step << ',' << row.epoch << ',' << row.train_bce;
  // -1 marks a column not measured; best_threshold is measured with validation_iou_best.
  const std::pair<double, bool> columns[] = {{row.validation_bce, row.validation_bce >= 0},
                                             {row.validation_iou, row.validation_iou >= 0},
                                             {row.validation_iou_best, row.validation_iou_best >= 0},
                                             {row.best_threshold, row.validation_iou_best >= 0},
                                             {row.train_iou, row.train_iou >= 0},
                                             {row.latent_second_fraction, row.latent_second_fraction >= 0},
                                             {row.latent_rank2_fraction, row.latent_rank2_fraction >= 0},
                                             {row.latent_up_cos, row.latent_up_cos >= 0},
                                             {row.train_frame_loss, row.train_frame_loss >= 0},
                                             {row.frame_z_error_deg, row.frame_z_error_deg >= 0},
                                             {row.frame_x_error_deg, row.frame_x_error_deg >= 0}};
  for (const auto& [value, measured] : columns) {
    line << ',';
    if (measured) line << value;
  }
  return line.str();
}

// The evaluation part of a log line: empty for a row without one.
std::string HealthText(const PretrainHistoryRow& row) {
  if (row.validation_iou < 0) return "";
  std::ostringstream text;
  text << std::setprecision(3) << " | held-out IoU " << row.validation_iou;
  if (row.validation_iou_best >= 0)
    text << " (best " << row.validation_iou_best << " at logit " << row.best_threshold << ")";
  if (row.train_iou >= 0) text << ", training IoU " << row.train_iou;
  if (row.latent_second_fraction >= 0)
    text << ", latent: second fraction " << row.latent_second_fraction << ", rank>=2 " << row.latent_rank2_fraction
         << ", |cos(z)| " << row.latent_up_cos;
  if (row.frame_z_error_deg >= 0) text << ", frame z error " << row.frame_z_error_deg << " deg";
  if (row.frame_x_error_deg >= 0) text << ", x error " << row.frame_x_error_deg << " deg";
  return text.str();
}

}  // namespace

std::string PretrainStageOptions::Check() const {
  if (neighbours < 1 || hidden < 1 || latent_channels < 1 || encoder_blocks < 1 || decoder_width < 1 ||
      decoder_blocks < 0)
    return "neighbours, hidden, latent_channels, encoder_blocks and decoder_width must be >= 1";
  return training.Check();
}

VnEncoderConfig PretrainStageOptions::Encoder() const {
  VnEncoderConfig config;
  config.neighbours = neighbours;
  config.hidden = hidden;
  config.latent_channels = latent_channels;
  config.blocks = static_cast<int>(encoder_blocks);
  config.conv_pos_slope = conv_pos_slope;
  return config;
}

OccupancyDecoderConfig PretrainStageOptions::Decoder() const {
  OccupancyDecoderConfig config;
  config.latent_channels = latent_channels;
  config.width = decoder_width;
  config.blocks = static_cast<int>(decoder_blocks);
  return config;
}

std::vector<std::string> HeldOutObjects(const std::vector<std::string>& ids, double fraction, uint64_t seed) {
  if (fraction <= 0 || ids.size() < 2) return {};
  std::vector<std::pair<uint64_t, std::string>> ranked;
  for (const auto& id : ids) ranked.emplace_back(Hasher().Add(seed).Add(id).Digest(), id);
  std::sort(ranked.begin(), ranked.end());
  const size_t count = std::clamp<size_t>(size_t(std::llround(fraction * double(ids.size()))), 1, ids.size() - 1);
  std::vector<std::string> held_out;
  for (size_t i = 0; i < count; ++i) held_out.push_back(ranked[i].second);
  std::sort(held_out.begin(), held_out.end());
  return held_out;
}

std::vector<std::string> HeldOutObjectsByCategory(const std::vector<std::string>& ids, double fraction, uint64_t seed) {
  std::map<std::string, std::vector<std::string>> categories;
  for (const auto& id : ids) categories[id.substr(0, id.find('_'))].push_back(id);
  std::vector<std::string> held_out;
  for (const auto& [category, members] : categories)
    for (auto& id : HeldOutObjects(members, fraction, seed)) held_out.push_back(std::move(id));
  std::sort(held_out.begin(), held_out.end());
  return held_out;
}

namespace {

// Reads the occupancy and clouds of each object in `ids` into `train` or, for those in
// `held_out_ids`, `held_out`; returns the training objects' ids.
std::vector<std::string> ReadPretrainObjects(const StageContext& context, const std::vector<std::string>& ids,
                                             const std::vector<std::string>& held_out_ids,
                                             std::vector<PretrainObject>& train,
                                             std::vector<PretrainObject>& held_out) {
  const std::set<std::string> held_out_set(held_out_ids.begin(), held_out_ids.end());
  std::vector<std::string> train_ids;
  for (const auto& id : ids) {
    PretrainObject object;
    object.id = id;
    object.occupancy = ReadOccupancyFile(context.UpstreamItemPath("occupancy", id));
    object.clouds = ReadCloudsFile(context.UpstreamItemPath("render", id)).samples;
    if (held_out_set.count(id)) {
      held_out.push_back(std::move(object));
    } else {
      train_ids.push_back(id);
      train.push_back(std::move(object));
    }
  }
  return train_ids;
}

// loss.png from the run's history; `last_iou` and `last_bce` get the last held-out evaluation's
// (-1 when none ran).
void PlotPretrainCurves(const fs::path& png, const std::vector<PretrainHistoryRow>& history, double& last_iou,
                        double& last_bce) {
  PlotSeries train_bce{"train BCE", {}, {}}, validation_bce{"held-out BCE", {}, {}}, iou{"held-out IoU", {}, {}};
  for (const auto& row : history) {
    train_bce.x.push_back(double(row.step)), train_bce.y.push_back(row.train_bce);
    if (row.validation_iou >= 0) {
      validation_bce.x.push_back(double(row.step)), validation_bce.y.push_back(row.validation_bce);
      iou.x.push_back(double(row.step)), iou.y.push_back(row.validation_iou);
      last_iou = row.validation_iou;
      last_bce = row.validation_bce;
    }
  }
  WriteLogPlotPng(png, "VN encoder occupancy pretraining", "step", {train_bce, validation_bce, iou});
}

// The initial encoder's weights, checked against the stage's sizes.
ParameterVector<float> InitialEncoderParams(const PretrainStageOptions& options) {
  const std::string& path = options.initial_encoder.path;
  const EncoderFile start = ReadEncoderFile(path, false);
  const VnEncoderConfig encoder = options.Encoder();
  const OccupancyDecoderConfig decoder = options.Decoder();
  NGDF_CHECK_INPUT(start.encoder.neighbours == encoder.neighbours && start.encoder.hidden == encoder.hidden &&
                       start.encoder.latent_channels == encoder.latent_channels &&
                       start.encoder.blocks == encoder.blocks &&
                       start.encoder.conv_pos_slope == encoder.conv_pos_slope &&
                       start.encoder.input_scale == encoder.input_scale && start.encoder.slope == encoder.slope,
                   "stages.pretrain.initial_encoder "
                       << path << ": its encoder (k " << start.encoder.neighbours << ", hidden " << start.encoder.hidden
                       << ", latent_channels " << start.encoder.latent_channels << ", blocks " << start.encoder.blocks
                       << ", conv_pos_slope " << start.encoder.conv_pos_slope
                       << ") is not the one the stage's options give");
  NGDF_CHECK_INPUT(start.decoder.width == decoder.width && start.decoder.blocks == decoder.blocks,
                   "stages.pretrain.initial_encoder " << path << ": its decoder (width " << start.decoder.width
                                                      << ", blocks " << start.decoder.blocks
                                                      << ") is not the one decoder_width and decoder_blocks give");
  return start.state.params;
}

}  // namespace

std::vector<StageItem> PretrainStage::ListItems(const StageContext& context) {
  std::vector<StageItem> items =
      SingleItemOver(context, dependencies(), options_.objects, "stages.pretrain.objects", "encoder");
  if (!options_.initial_encoder.empty()) {
    NGDF_CHECK_INPUT(fs::exists(options_.initial_encoder.path),
                     "stages.pretrain.initial_encoder: " << options_.initial_encoder.path << " does not exist");
    InitialEncoderParams(options_);  // a start of other sizes is the recipe's error, found before any work
    // The start's bytes are an input: another initial encoder is another run.
    const uint64_t start = HashFile(options_.initial_encoder.path);
    for (StageItem& item : items) item.input_hash = Hasher().Add(item.input_hash).Add(start).Digest();
  }
  return items;
}

std::vector<fs::path> PretrainStage::ItemOutputs(const StageContext& context, const StageItem& item) const {
  return {context.stage_dir / "encoder.h5", context.stage_dir / "log.csv"};
}

nlohmann::json PretrainStage::RunItem(const StageContext& context, const StageItem& item) {
  const std::vector<std::string> ids =
      ObjectsDoneInStages(context, dependencies(), options_.objects, "stages.pretrain.objects");
  const std::vector<std::string> held_out_ids =
      options_.held_out_by_category ? HeldOutObjectsByCategory(ids, options_.training.held_out_fraction, context.seed)
                                    : HeldOutObjects(ids, options_.training.held_out_fraction, context.seed);
  std::vector<PretrainObject> train, held_out;
  const std::vector<std::string> train_ids = ReadPretrainObjects(context, ids, held_out_ids, train, held_out);
  Pretrainer trainer(options_.Encoder(), options_.Decoder(), std::move(train), std::move(held_out), options_.training,
                     context.seed, context.threads);
  if (World().size() > 1) LOG_INFO("pretrain: data-parallel over " << World().size() << " MPI ranks");
  const std::string stamp = context.fingerprint + "/" + HexDigest(item.input_hash);
  EncoderFile file;
  file.encoder = options_.Encoder();
  file.decoder = options_.Decoder();
  file.stamp = stamp;
  file.seed = context.seed;
  file.total_steps = trainer.total_steps();
  file.train_objects = train_ids;
  file.held_out_objects = held_out_ids;
  file.frame_head = options_.training.frame_loss_weight > 0;
  if (file.frame_head) file.frame_turn_categories = options_.training.frame_turn_categories;

  CheckpointFolder checkpoints(context.stage_dir, 2);
  std::vector<std::string> log;
  const fs::path resumed_from = ResumeFromNewest(checkpoints, "pretrain", context.force, [&](const fs::path& path) {
    const EncoderFile checkpoint = ReadEncoderFile(path);
    if (checkpoint.stamp != stamp) return false;
    trainer.Restore(checkpoint.state);
    for (const auto& row : checkpoint.state.history) log.push_back(CsvLine(row));
    LOG_INFO("pretrain: resuming from " << path.filename().string() << " at step " << checkpoint.state.step << " of "
                                        << trainer.total_steps());
    return true;
  });
  const bool resumed = !resumed_from.empty();
  if (!resumed) {
    PrepareFreshStart(checkpoints, context.force,
                      [&](const fs::path& path) { return ReadEncoderFile(path, false).stamp == stamp; });
    if (!options_.initial_encoder.empty()) {
      trainer.StartFrom(InitialEncoderParams(options_));
      LOG_INFO("pretrain: starting from the weights of " << options_.initial_encoder.path);
    }
  }
  LOG_INFO("pretrain: " << train_ids.size() << " training object(s) (" << trainer.training_samples() << " clouds), "
                        << held_out_ids.size() << " held out, " << trainer.total_steps() << " steps of "
                        << options_.training.batch_size);
  auto write_log = [&] {
    std::string csv = kLogHeader;
    for (const auto& line : log) csv += line + "\n";
    WriteFileAtomic(context.stage_dir / "log.csv", csv);
  };
  Pretrainer::Callbacks callbacks;
  callbacks.log = [&](const PretrainHistoryRow& row, double samples_per_second) {
    log.push_back(CsvLine(row));
    LOG_INFO("pretrain: step " << row.step << "/" << trainer.total_steps() << " train BCE " << row.train_bce
                               << (row.train_frame_loss >= 0 ? ", frame loss " + std::to_string(row.train_frame_loss)
                                                             : std::string())
                               << HealthText(row) << " (" << std::llround(samples_per_second * 10) / 10.0
                               << " clouds/s)");
  };
  callbacks.checkpoint = [&](const PretrainState& state) {
    file.state = state;
    checkpoints.Commit(state.step, [&](const fs::path& temporary) { WriteEncoderFile(temporary, file); });
    write_log();
    FaultPoint("checkpoint");
  };
  const CancellationToken* cancel = context.cancel;
  callbacks.should_stop = [cancel] { return cancel && cancel->IsCancelled(); };
  if (!trainer.Run(callbacks)) throw Cancelled();

  file.state = trainer.Snapshot();
  CommitFileAtomic(context.stage_dir / "encoder.h5",
                   [&](const fs::path& temporary) { WriteEncoderFile(temporary, file); });
  write_log();
  double last_iou = -1, last_bce = -1;
  PlotPretrainCurves(context.stage_dir / "loss.png", trainer.history(), last_iou, last_bce);
  nlohmann::json summary = {{"train_objects", train_ids.size()},
                            {"held_out_objects", held_out_ids},
                            {"steps", trainer.step()},
                            {"resumed", resumed},
                            {"resumed_from", resumed_from.filename().string()},
                            {"ranks", World().size()},
                            {"held_out_iou", last_iou},
                            {"held_out_bce", last_bce}};
  for (auto it = trainer.history().rbegin(); it != trainer.history().rend(); ++it) {
    if (it->validation_iou_best < 0) continue;
    summary["held_out_iou_best"] = it->validation_iou_best;
    summary["best_threshold"] = it->best_threshold;
    summary["train_iou"] = it->train_iou;
    summary["latent_second_fraction"] = it->latent_second_fraction;
    summary["latent_rank2_fraction"] = it->latent_rank2_fraction;
    summary["latent_up_cos"] = it->latent_up_cos;
    if (it->frame_z_error_deg >= 0) summary["frame_z_error_deg"] = it->frame_z_error_deg;
    if (it->frame_x_error_deg >= 0) summary["frame_x_error_deg"] = it->frame_x_error_deg;
    break;
  }
  return summary;
}

std::unique_ptr<Stage> MakePretrainStage() { return std::make_unique<PretrainStage>(); }

}  // namespace ngdf
