// The encoder file (schema "ngdf.encoder" v1, docs/formats.md): the pretrained VN encoder and its
// occupancy decoder under NDF's state-dict names, Adam's moments, the step, the loss/IoU history,
// the object split and a stamp. The same schema serves as resumable checkpoint
// (pretrain/checkpoints/step_<n>.h5) and as the final output (pretrain/encoder.h5) that the
// embed stage reads.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "models/occupancy_decoder.h"
#include "models/vn_encoder.h"
#include "trainer/pretrain.h"

namespace ngdf {

inline constexpr const char* kEncoderSchema = "ngdf.encoder";
// Version 2 (2026-12-16) dropped the `threads` attribute: the bytes no longer depend on it.
// Version 1 files are still read.
inline constexpr int kEncoderSchemaVersion = 2;

struct EncoderFile {
  VnEncoderConfig encoder;
  OccupancyDecoderConfig decoder;
  PretrainState state;
  std::string stamp;
  uint64_t seed = 0;
  int64_t total_steps = 0;
  std::vector<std::string> train_objects, held_out_objects;
  // The frame head (trainer/pretrain.h), when the encoder was trained with one: its parameters
  // follow the decoder's in state.params (and the moments), datasets frame_head/weights.
  bool frame_head = false;
  std::vector<std::string> frame_turn_categories;
};

void WriteEncoderFile(const std::filesystem::path& path, const EncoderFile& file);
// With `with_optimizer` false the moments are not read (the embed stage needs weights only).
EncoderFile ReadEncoderFile(const std::filesystem::path& path, bool with_optimizer = true);

}  // namespace ngdf
