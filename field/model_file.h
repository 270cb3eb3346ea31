// The exported grasp distance field, schema "ngdf.model" v1 (docs/formats.md): the one file the
// trainer hands to the planner. This header owns the schema: ModelRecord is its content,
// WriteModelFile its only writer and ReadModelFile its only reader. The export stage fills a
// record from a training checkpoint; the planner's GraspField loads one.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "field/network_frame.h"
#include "geometry/geometry.h"
#include "models/mlp.h"
#include "models/vn_encoder.h"

namespace ngdf {

inline constexpr const char* kModelSchema = "ngdf.model";
inline constexpr int kModelSchemaVersion = 1;

// What a field's inputs mean and where it came from (the file's root attributes).
struct ModelInfo {
  PoseFrame frame = PoseFrame::kObject;      // the frame the poses are expressed in
  CloudAxes cloud_axes = CloudAxes::kWorld;  // frame: cloud: the axes of the cloud frame
  std::vector<double> axis_readout;          // latent_fit: the trainer's fitted readout (ReadAxis)
  double held_out_clouds = 0;                // fraction of each object's clouds (the last ones) training never saw
  LatentSource latent = LatentSource::kNone;
  int64_t latent_dim = 0;  // 0 for none
  RotationEncoding rotation_encoding = RotationEncoding::kQuaternion;
  double tip_offset_m = 0;  // the input pose is wrist * Translation(0, 0, tip_offset_m)
  int64_t trained_steps = 0;
  int64_t batch_size = 0;
  double validation_l1 = -1;  // the trainer's last validation loss (-1: none)
  double train_l1 = -1;       // the trainer's last training loss (-1: none)
  std::string train_stamp;
  std::string encoder_stamp;          // with an encoder: the pretrain stage's stamp
  std::vector<std::string> objects;   // the object ids trained on
  std::vector<int64_t> history_step;  // training/history: one row per logged step
  std::vector<double> history_train_l1, history_validation_l1;

  int64_t pose_features() const { return 3 + EncodingSize(rotation_encoding); }
  int64_t input_dim() const { return pose_features() + latent_dim; }
};

struct ModelRecord {
  ModelInfo info;
  MlpConfig decoder;  // folded: no weight-norm layers
  ParameterVector<float> decoder_params;
  std::optional<VnEncoderConfig> encoder;  // the frozen encoder (latent: cached)
  std::vector<float> encoder_params;
};

// Writes every dataset and attribute of the schema, the hand's control points included. Checks
// the record's consistency first (sizes, folded decoder, finite weights) and names the problem.
void WriteModelFile(const std::filesystem::path& path, const ModelRecord& record);
// Reads and checks a model file; a problem names the file and what was expected.
ModelRecord ReadModelFile(const std::filesystem::path& path);
// The root attributes and training summary alone (no weights).
ModelInfo ReadModelInfo(const std::filesystem::path& path);

}  // namespace ngdf
