#include "stages/train/train.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/hash.h"
#include "core/log.h"
#include "core/random.h"
#include "core/thread_pool.h"
#include "distributed/communicator.h"
#include "io/latents_file.h"
#include "io/queries_file.h"
#include "pipeline/manifest.h"
#include "stages/checkpoint_folder.h"
#include "stages/embed/embed.h"
#include "trainer/checkpoint.h"
#include "trainer/pretrain_checkpoint.h"
#include "viz/plot.h"

namespace ngdf {
namespace {

namespace fs = std::filesystem;

std::string FormatCsv(const std::vector<HistoryRow>& rows) {
  std::ostringstream csv;
  csv << "step,epoch,train_l1,validation_l1\n";
  for (const auto& row : rows) {
    csv << row.step << ',' << row.epoch << ',' << row.train_loss << ',';
    if (row.validation_loss >= 0) csv << row.validation_loss;
    csv << '\n';
  }
  return csv.str();
}

void WriteLossPlot(const fs::path& path, const std::vector<HistoryRow>& history) {
  PlotSeries train{"train L1 (m)", {}, {}}, validation{"validation L1 (m)", {}, {}};
  for (const auto& row : history) {
    if (row.train_loss > 0) train.x.push_back(double(row.step)), train.y.push_back(row.train_loss);
    if (row.validation_loss > 0) validation.x.push_back(double(row.step)), validation.y.push_back(row.validation_loss);
  }
  WriteLogPlotPng(path, "NGDF training loss", "step", {train, validation});
}

}  // namespace

std::string TrainStageOptions::Check() const {
  if (hidden_width < 1 || hidden_width > 65536)
    return "hidden_width must be in 1..65536, got " + std::to_string(hidden_width);
  if (hidden_layers < 0 || hidden_layers > 64)
    return "hidden_layers must be in 0..64, got " + std::to_string(hidden_layers);
  for (double layer : weight_norm_layers)
    if (layer != std::floor(layer) || layer < 0 || layer > double(hidden_layers))
      return "weight_norm_layers: " + std::to_string(layer) + " is not a layer index in 0.." +
             std::to_string(hidden_layers);
  if (run_seed < 0) return "run_seed must be >= 0, got " + std::to_string(run_seed);
  if (ensemble < 1 || ensemble > 64) return "ensemble must be in 1..64, got " + std::to_string(ensemble);
  std::string problem = sampler.Check();
  if (!problem.empty()) return problem;
  // The model must fit in memory with Adam's two moments and a gradient per thread.
  if (const std::string model = Model().Check(); !model.empty()) return model;
  return training.Check();
}

MlpConfig TrainStageOptions::Model() const {
  MlpConfig config;
  config.input_dim = sampler.InputDim();
  config.hidden_width = hidden_width;
  config.hidden_layers = static_cast<int>(hidden_layers);
  config.output_dim = 6;
  config.weight_norm_layers.clear();
  for (double layer : weight_norm_layers) config.weight_norm_layers.push_back(static_cast<int>(layer));
  return config;
}

uint64_t TrainStageOptions::TrainingSeed(uint64_t recipe_seed, int64_t member) const {
  const int64_t seed = run_seed + member;
  return seed == 0 ? recipe_seed : MixSeed(recipe_seed, 0x72756e0000000000ULL + static_cast<uint64_t>(seed));
}

namespace {

// Where a member's log, plot and checkpoints go.
fs::path MemberDir(const fs::path& stage_dir, const std::string& item_id) {
  return item_id == "model" ? stage_dir : stage_dir / item_id;
}

}  // namespace

TrainingSet LoadTrainingSet(const StageContext& context, const std::vector<std::string>& object_ids,
                            const SamplerOptions& sampler, uint64_t seed) {
  // Rows in memory take kRowBytes plus the row list and the epoch's permutation (16 + 8 bytes).
  int64_t rows = 0;
  for (const auto& id : object_ids) rows += QueriesFileRows(context.UpstreamItemPath("queries", id));
  const double needed_mb = double(rows) * double(QueriesRecord::kRowBytes + 24) / 1048576.0;
  const bool stream = needed_mb > sampler.memory_budget_mb;
  if (stream)
    LOG_INFO("train: " << rows << " query rows need " << std::llround(needed_mb) << " MiB, more than memory_budget_mb "
                       << sampler.memory_budget_mb << ": streaming them in chunks of " << sampler.stream_chunk_rows
                       << " rows");
  std::vector<TrainingObject> objects;
  for (const auto& id : object_ids) {
    TrainingObject object;
    const fs::path queries = context.UpstreamItemPath("queries", id);
    if (stream) {
      object.queries = ReadQueriesHeader(queries);
      object.queries_path = queries;
    } else {
      object.queries = ReadQueriesFile(queries);
    }
    if (sampler.frame == PoseFrame::kCloud) {
      const fs::path clouds_path = context.UpstreamItemPath("render", id);
      CloudsRecord clouds = ReadCloudsFile(clouds_path);
      CheckUnscaledClouds(clouds, clouds_path);
      object.clouds = std::move(clouds.samples);
    }
    if (sampler.latent == LatentSource::kCached) {
      LatentsRecord latents = ReadLatentsFile(context.UpstreamItemPath("embed", id));
      NGDF_CHECK_INPUT(latents.latent_dim == sampler.latent_dim,
                       "stages.train.latent_dim is " << sampler.latent_dim << " but the embed stage wrote latents of "
                                                     << latents.latent_dim << " for " << id);
      object.latents = std::move(latents.latents);
    }
    objects.push_back(std::move(object));
  }
  std::vector<double> frame_readout;
  if (sampler.cloud_axes == CloudAxes::kFrameHead) {
    const fs::path path = EmbedEncoderPath(context);
    const EncoderFile encoder = ReadEncoderFile(path, false);
    NGDF_CHECK_INPUT(encoder.frame_head, path.string() << " has no frame head, which cloud_axes: frame_head reads: "
                                                          "pretrain with stages.pretrain.frame_loss_weight > 0");
    const int64_t start =
        VnEncoderLayout(encoder.encoder).parameter_count() + OccupancyDecoderLayout(encoder.decoder).parameter_count();
    frame_readout.assign(encoder.state.params.begin() + start, encoder.state.params.end());
  }
  return TrainingSet(std::move(objects), sampler, seed, std::move(frame_readout));
}

int64_t EnsembleMemberIndex(const std::string& item_id) {
  if (item_id == "model") return 0;
  NGDF_CHECK(item_id.rfind("member_", 0) == 0, "train: unknown item " << item_id);
  return std::stoll(item_id.substr(7));
}

std::vector<StageItem> TrainStage::ListItems(const StageContext& context) {
  std::vector<StageItem> items =
      SingleItemOver(context, dependencies(), options_.objects, "stages.train.objects", "model");
  if (items.empty()) return items;
  const uint64_t inputs = items[0].input_hash;
  for (int64_t member = 1; member < options_.ensemble; ++member) {
    Hasher hasher;
    hasher.Add(inputs).Add(static_cast<uint64_t>(member));
    items.push_back(StageItem{"member_" + std::to_string(member), hasher.Digest()});
  }
  return items;
}

std::vector<fs::path> TrainStage::ItemOutputs(const StageContext& context, const StageItem& item) const {
  return {context.ItemPath(item.id), MemberDir(context.stage_dir, item.id) / "log.csv"};
}

nlohmann::json TrainStage::RunItem(const StageContext& context, const StageItem& item) {
  const std::vector<std::string> ids =
      ObjectsDoneInStages(context, dependencies(), options_.objects, "stages.train.objects");
  const int64_t member = EnsembleMemberIndex(item.id);
  const fs::path member_dir = MemberDir(context.stage_dir, item.id);
  fs::create_directories(member_dir);
  const uint64_t seed = options_.TrainingSeed(context.seed, member);
  TrainingSet data = LoadTrainingSet(context, ids, options_.sampler, seed);
  const MlpConfig model = options_.Model();
  Trainer trainer(model, data, options_.training, seed, context.threads);
  const std::string stamp = context.fingerprint + "/" + HexDigest(item.input_hash);
  CheckpointFolder checkpoints(member_dir, options_.training.keep_checkpoints);

  std::vector<HistoryRow> log;
  const fs::path resumed_from = ResumeFromNewest(checkpoints, "train", context.force, [&](const fs::path& path) {
    TrainingCheckpoint checkpoint = ReadCheckpoint(path);
    if (checkpoint.stamp != stamp) return false;
    trainer.Restore(checkpoint);
    log = checkpoint.history;
    LOG_INFO("train: resuming from " << path.filename().string() << " at step " << checkpoint.step << " of "
                                     << trainer.total_steps());
    return true;
  });
  const bool resumed = !resumed_from.empty();
  if (!resumed)
    PrepareFreshStart(checkpoints, context.force,
                      [&](const fs::path& path) { return ReadCheckpoint(path).stamp == stamp; });
  if (World().size() > 1)
    LOG_INFO("train: data-parallel over " << World().size() << " MPI ranks, " << options_.training.micro_batches
                                          << " micro-batches per step");
  LOG_INFO("train: " << ids.size() << " object(s), " << data.training_rows() << " training rows, "
                     << data.validation_rows() << " validation rows, " << trainer.layout().parameter_count()
                     << " parameters, " << trainer.total_steps() << " steps of " << options_.training.batch_size);

  TrainCallbacks callbacks;
  callbacks.log = [&](const HistoryRow& row, double samples_per_second) {
    log.push_back(row);
    if (row.validation_loss >= 0)
      LOG_INFO("train: step " << row.step << "/" << trainer.total_steps() << " epoch " << row.epoch << " train L1 "
                              << row.train_loss << " validation L1 " << row.validation_loss << " ("
                              << std::llround(samples_per_second) << " samples/s)");
    else
      LOG_DEBUG("train: step " << row.step << " train L1 " << row.train_loss);
  };
  callbacks.checkpoint = [&](const TrainingCheckpoint& snapshot_without_stamp) {
    TrainingCheckpoint snapshot = snapshot_without_stamp;
    snapshot.stamp = stamp;
    snapshot.objects = ids;
    checkpoints.Commit(snapshot.step, [&](const fs::path& temporary) { WriteCheckpoint(temporary, snapshot); });
    WriteFileAtomic(member_dir / "log.csv", FormatCsv(log));
    FaultPoint("checkpoint");
  };
  const CancellationToken* cancel = context.cancel;
  callbacks.should_stop = [cancel] { return cancel && cancel->IsCancelled(); };

  const TrainSummary summary = trainer.Run(callbacks);
  if (!summary.finished) throw Cancelled();

  TrainingCheckpoint final_state = trainer.Snapshot(stamp);
  final_state.objects = ids;
  CommitFileAtomic(context.ItemPath(item.id),
                   [&](const fs::path& temporary) { WriteCheckpoint(temporary, final_state); });
  WriteFileAtomic(member_dir / "log.csv", FormatCsv(log));
  WriteLossPlot(member_dir / "loss.png", trainer.history());
  double last_validation = -1, last_train = -1;
  for (const auto& row : trainer.history()) {
    if (row.validation_loss >= 0) last_validation = row.validation_loss;
    if (row.train_loss >= 0) last_train = row.train_loss;
  }
  return {{"objects", ids},
          {"member", member},
          {"steps", trainer.step()},
          {"resumed", resumed},
          {"resumed_from", resumed_from.filename().string()},
          {"ranks", World().size()},
          {"training_rows", data.training_rows()},
          {"validation_rows", data.validation_rows()},
          {"parameters", trainer.layout().parameter_count()},
          {"train_l1", last_train},
          {"validation_l1", last_validation},
          {"samples_per_second", std::round(summary.samples_per_second)}};
}

std::unique_ptr<Stage> MakeTrainStage() { return std::make_unique<TrainStage>(); }

}  // namespace ngdf
