// Training checkpoints (schema "ngdf.checkpoint" v1, docs/formats.md): the decoder's parameters
// under the original's state-dict names, Adam's moments, the step (which fixes the sampler's
// position: batches are a function of the step), the loss history and a stamp (stage fingerprint
// + input hash) so a resume only trusts checkpoints of the same run.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "field/tensor_io.h"
#include "models/mlp.h"
#include "trainer/training_set.h"

namespace ngdf {

inline constexpr const char* kCheckpointSchema = "ngdf.checkpoint";
// Version 2 (2026-12-16) dropped the `threads` attribute: the bytes no longer depend on it.
// Version 1 files are still read.
inline constexpr int kCheckpointSchemaVersion = 2;

struct HistoryRow {
  int64_t step = 0;             // steps done when the row was logged
  double epoch = 0;             // fractional epochs done
  double train_loss = 0;        // mean training L1 since the previous row
  double validation_loss = -1;  // mean validation L1 at this step; -1 when not evaluated
};

struct TrainingCheckpoint {
  MlpConfig model;
  SamplerOptions sampler;
  int64_t step = 0;
  int64_t total_steps = 0;
  int64_t batch_size = 0;
  uint64_t seed = 0;
  std::string stamp;
  std::vector<std::string> objects;  // the object ids trained on (set by the train stage)
  std::vector<double> axis_readout;  // cloud_axes: latent_fit: the sampler's fitted readout
  ParameterVector<float> params, first_moment, second_moment;
  double pending_loss_sum = 0;  // training loss since the last history row
  int64_t pending_loss_count = 0;
  std::vector<HistoryRow> history;
};

void WriteCheckpoint(const std::filesystem::path& path, const TrainingCheckpoint& checkpoint);
TrainingCheckpoint ReadCheckpoint(const std::filesystem::path& path);

}  // namespace ngdf
