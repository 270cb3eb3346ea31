#include "trainer/pretrain_checkpoint.h"

#include "trainer/checkpoint.h"

#include <sstream>

#include "core/error.h"
#include "io/hdf5_file.h"
#include "io/schema.h"

namespace ngdf {
namespace {

std::string JoinLines(const std::vector<std::string>& lines) {
  std::string joined;
  for (const auto& line : lines) joined += line + "\n";
  return joined;
}
std::vector<std::string> SplitLines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream stream(text);
  for (std::string line; std::getline(stream, line);)
    if (!line.empty()) lines.push_back(line);
  return lines;
}

// The health columns of the history (PretrainHistoryRow), by dataset name.
const std::vector<std::pair<const char*, double PretrainHistoryRow::*>>& HealthColumns() {
  static const std::vector<std::pair<const char*, double PretrainHistoryRow::*>> columns = {
      {"validation_iou_best", &PretrainHistoryRow::validation_iou_best},
      {"best_threshold", &PretrainHistoryRow::best_threshold},
      {"train_iou", &PretrainHistoryRow::train_iou},
      {"latent_second_fraction", &PretrainHistoryRow::latent_second_fraction},
      {"latent_rank2_fraction", &PretrainHistoryRow::latent_rank2_fraction},
      {"latent_up_cos", &PretrainHistoryRow::latent_up_cos},
      {"train_frame_loss", &PretrainHistoryRow::train_frame_loss},
      {"frame_z_error_deg", &PretrainHistoryRow::frame_z_error_deg},
      {"frame_x_error_deg", &PretrainHistoryRow::frame_x_error_deg}};
  return columns;
}

}  // namespace

void WriteEncoderFile(const std::filesystem::path& path, const EncoderFile& e) {
  H5File file = CreateSchemaFile(path, kEncoderSchema, kEncoderSchemaVersion);
  file.SetAttribute("", "stamp", e.stamp);
  file.SetAttribute("", "step", e.state.step);
  file.SetAttribute("", "total_steps", e.total_steps);
  file.SetAttribute("", "seed", static_cast<int64_t>(e.seed));
  WriteVnEncoderConfig(file, "config/encoder", e.encoder);
  file.WriteScalar<int64_t>("config/decoder/width", e.decoder.width);
  file.WriteScalar<int64_t>("config/decoder/blocks", e.decoder.blocks);
  file.WriteString("split/train_objects", JoinLines(e.train_objects));
  file.WriteString("split/held_out_objects", JoinLines(e.held_out_objects));
  const VnEncoderLayout encoder(e.encoder);
  const OccupancyDecoderLayout decoder(e.decoder);
  const int64_t offset = encoder.parameter_count();
  WriteTensors(file, "encoder", encoder.tensors(), e.state.params.data());
  WriteTensors(file, "decoder", decoder.tensors(), e.state.params.data() + offset);
  WriteTensors(file, "optimizer/exp_avg/encoder", encoder.tensors(), e.state.first_moment.data());
  WriteTensors(file, "optimizer/exp_avg/decoder", decoder.tensors(), e.state.first_moment.data() + offset);
  WriteTensors(file, "optimizer/exp_avg_sq/encoder", encoder.tensors(), e.state.second_moment.data());
  WriteTensors(file, "optimizer/exp_avg_sq/decoder", decoder.tensors(), e.state.second_moment.data() + offset);
  if (e.frame_head) {
    const int64_t frame = offset + decoder.parameter_count(), n = FrameHeadParameterCount(e.encoder);
    NGDF_CHECK(int64_t(e.state.params.size()) == frame + n, "encoder file: the frame head's parameters are missing");
    file.WriteString("config/frame_head/turn_categories", JoinLines(e.frame_turn_categories));
    file.Write<float>("frame_head/weights", e.state.params.data() + frame, {2, uint64_t(n / 2)});
    if (e.state.first_moment.size() == e.state.params.size()) {
      file.Write<float>("optimizer/exp_avg/frame_head", e.state.first_moment.data() + frame, {2, uint64_t(n / 2)});
      file.Write<float>("optimizer/exp_avg_sq/frame_head", e.state.second_moment.data() + frame, {2, uint64_t(n / 2)});
    }
    file.WriteScalar<double>("optimizer/pending_frame_loss_sum", e.state.pending_frame_loss_sum);
  }
  file.WriteScalar<double>("optimizer/pending_loss_sum", e.state.pending_loss_sum);
  file.WriteScalar<int64_t>("optimizer/pending_loss_count", e.state.pending_loss_count);
  std::vector<int64_t> steps;
  std::vector<double> epochs, train, validation, iou;
  for (const auto& row : e.state.history) {
    steps.push_back(row.step);
    epochs.push_back(row.epoch);
    train.push_back(row.train_bce);
    validation.push_back(row.validation_bce);
    iou.push_back(row.validation_iou);
  }
  const uint64_t n = steps.size();
  file.Write<int64_t>("history/step", steps, {n}, UncompressedDataset());
  file.Write<double>("history/epoch", epochs, {n}, UncompressedDataset());
  file.Write<double>("history/train_bce", train, {n}, UncompressedDataset());
  file.Write<double>("history/validation_bce", validation, {n}, UncompressedDataset());
  file.Write<double>("history/validation_iou", iou, {n}, UncompressedDataset());
  for (const auto& [name, member] : HealthColumns()) {
    std::vector<double> column;
    for (const auto& row : e.state.history) column.push_back(row.*member);
    file.Write<double>("history/" + std::string(name), column, {n}, UncompressedDataset());
  }
}

EncoderFile ReadEncoderFile(const std::filesystem::path& path, bool with_optimizer) {
  NGDF_CHECK_INPUT(std::filesystem::exists(path), path.string() << ": no such encoder file (run the pretrain stage)");
  const H5File file(path, H5File::Mode::kRead);
  NGDF_CHECK_INPUT(file.HasAttribute("", "schema") && file.GetStringAttribute("", "schema") == kEncoderSchema,
                   path.string() << ": not an ngdf encoder file (attribute schema != " << kEncoderSchema << ")");
  const int64_t version = file.GetIntAttribute("", "schema_version");
  NGDF_CHECK_INPUT(
      version == 1 || version == kEncoderSchemaVersion,
      path.string() << ": encoder schema version " << version << ", this build reads 1 to " << kEncoderSchemaVersion);
  EncoderFile e;
  e.stamp = file.GetStringAttribute("", "stamp");
  e.state.step = file.GetIntAttribute("", "step");
  e.total_steps = file.GetIntAttribute("", "total_steps");
  e.seed = static_cast<uint64_t>(file.GetIntAttribute("", "seed"));
  e.encoder = ReadVnEncoderConfig(file, "config/encoder");
  e.decoder.latent_channels = e.encoder.latent_channels;
  e.decoder.input_scale = e.encoder.input_scale;
  e.decoder.width = file.ReadScalar<int64_t>("config/decoder/width");
  const int64_t decoder_blocks = file.ReadScalar<int64_t>("config/decoder/blocks");
  NGDF_CHECK_INPUT(decoder_blocks >= 0 && decoder_blocks <= 256,
                   path.string() << ": config/decoder/blocks is " << decoder_blocks << ", expected 0..256");
  e.decoder.blocks = static_cast<int>(decoder_blocks);
  const std::string decoder_problem = e.decoder.Check();
  NGDF_CHECK_INPUT(decoder_problem.empty(), path.string() << ": config/decoder: " << decoder_problem);
  e.train_objects = SplitLines(file.ReadString("split/train_objects"));
  e.held_out_objects = SplitLines(file.ReadString("split/held_out_objects"));
  const VnEncoderLayout encoder(e.encoder);
  const OccupancyDecoderLayout decoder(e.decoder);
  e.frame_head = file.Exists("frame_head/weights");
  const int64_t frame_parameters = e.frame_head ? FrameHeadParameterCount(e.encoder) : 0;
  const int64_t offset = encoder.parameter_count(), frame = offset + decoder.parameter_count(),
                total = frame + frame_parameters;
  e.state.params.assign(size_t(total), 0.0f);
  if (e.frame_head) {
    const Shape shape = file.CheckedShape("frame_head/weights", 2);
    NGDF_CHECK_INPUT(shape[0] == 2 && int64_t(shape[1]) == e.encoder.latent_channels,
                     path.string() << ": frame_head/weights must be (2, " << e.encoder.latent_channels << ")");
    const auto weights = file.Read<float>("frame_head/weights");
    std::copy(weights.begin(), weights.end(), e.state.params.begin() + frame);
    e.frame_turn_categories = SplitLines(file.ReadString("config/frame_head/turn_categories"));
  }
  ReadTensorsInto(file, "encoder", encoder.tensors(), e.state.params.data());
  ReadTensorsInto(file, "decoder", decoder.tensors(), e.state.params.data() + offset);
  if (with_optimizer) {
    e.state.first_moment.assign(size_t(total), 0.0f);
    e.state.second_moment.assign(size_t(total), 0.0f);
    ReadTensorsInto(file, "optimizer/exp_avg/encoder", encoder.tensors(), e.state.first_moment.data());
    ReadTensorsInto(file, "optimizer/exp_avg/decoder", decoder.tensors(), e.state.first_moment.data() + offset);
    ReadTensorsInto(file, "optimizer/exp_avg_sq/encoder", encoder.tensors(), e.state.second_moment.data());
    ReadTensorsInto(file, "optimizer/exp_avg_sq/decoder", decoder.tensors(), e.state.second_moment.data() + offset);
    e.state.pending_loss_sum = file.ReadScalar<double>("optimizer/pending_loss_sum");
    e.state.pending_loss_count = file.ReadScalar<int64_t>("optimizer/pending_loss_count");
    if (e.frame_head) {
      for (const char* moment : {"optimizer/exp_avg/frame_head", "optimizer/exp_avg_sq/frame_head"}) {
        const Shape shape = file.CheckedShape(moment, 2);
        NGDF_CHECK_INPUT(shape[0] == 2 && int64_t(shape[1]) == e.encoder.latent_channels,
                         path.string() << ": " << moment << " must be (2, " << e.encoder.latent_channels << ")");
        const auto values = file.Read<float>(moment);
        auto& target =
            std::string(moment).find("_sq") != std::string::npos ? e.state.second_moment : e.state.first_moment;
        std::copy(values.begin(), values.end(), target.begin() + frame);
      }
      e.state.pending_frame_loss_sum = file.ReadScalar<double>("optimizer/pending_frame_loss_sum");
    }
  }
  if (file.CheckedShape("history/step", 1)[0] > 0) {
    const auto steps = file.Read<int64_t>("history/step");
    const auto epochs = file.Read<double>("history/epoch");
    const auto train = file.Read<double>("history/train_bce");
    const auto validation = file.Read<double>("history/validation_bce");
    const auto iou = file.Read<double>("history/validation_iou");
    for (size_t i = 0; i < steps.size(); ++i)
      e.state.history.push_back(PretrainHistoryRow{steps[i], epochs[i], train[i], validation[i], iou[i]});
    for (const auto& [name, member] : HealthColumns()) {  // absent in files of before 0.2.0: -1
      const std::string dataset = "history/" + std::string(name);
      if (!file.Exists(dataset)) continue;
      const auto column = file.Read<double>(dataset);
      NGDF_CHECK_INPUT(column.size() == steps.size(), path.string() << ": " << dataset << " has " << column.size()
                                                                    << " rows, history/step " << steps.size());
      for (size_t i = 0; i < steps.size(); ++i) e.state.history[i].*member = column[i];
    }
  }
  return e;
}

}  // namespace ngdf
