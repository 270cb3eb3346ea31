#include "stages/export/export.h"

#include <cmath>
#include <memory>

#include "core/atomic_file.h"
#include "core/control_points.h"
#include "core/error.h"
#include "core/gripper.h"
#include "core/hdf5_file.h"
#include "core/log.h"
#include "planner/grasp_field.h"
#include "stages/train/train.h"
#include "trainer/checkpoint.h"
#include "trainer/pretrain_checkpoint.h"

namespace ngdf {

void WriteModelFile(const std::filesystem::path& path, const TrainingCheckpoint& c, const EncoderFile* encoder) {
  const MlpLayout layout(c.model);
  const ParameterVector<float> folded = FoldWeightNorm(layout, c.params.data());
  const MlpConfig folded_config = FoldedConfig(c.model);
  double validation = -1, train = -1;
  for (const auto& row : c.history) {
    if (row.validation_loss >= 0) validation = row.validation_loss;
    if (row.train_loss >= 0) train = row.train_loss;
  }
  H5File file(path, H5File::Mode::kCreate);
  file.SetAttribute("", "schema", std::string(kModelSchema));
  file.SetAttribute("", "schema_version", int64_t{kModelSchemaVersion});
  file.SetAttribute("", "frame", c.sampler.frame);
  file.SetAttribute("", "latent", c.sampler.latent);
  file.SetAttribute("", "cloud_axes", c.sampler.cloud_axes);
  file.SetAttribute("", "held_out_clouds", c.sampler.held_out_clouds);
  if (!c.axis_readout.empty()) file.Write<double>("axis_readout", c.axis_readout, {c.axis_readout.size()});
  file.SetAttribute("", "latent_dim", c.sampler.latent == "none" ? int64_t{0} : c.sampler.latent_dim);
  file.SetAttribute("", "rotation_encoding", c.sampler.rotation_encoding);
  file.SetAttribute("", "tip_offset_m", kTipOffset);
  file.SetAttribute("", "input",
                    std::string("tip pose (wrist * Translation(0, 0, tip_offset_m)) in the frame named by `frame`: "
                                "x, y, z (m), then the rotation (quaternion w, x, y, z with w >= 0, or the first two "
                                "columns of R), then the latent"));
  file.SetAttribute("", "output", std::string("6 per-control-point L1 distances (m) to the nearest positive grasp; "
                                              "control points in `control_points`, ACRONYM hand frame"));
  file.SetAttribute("", "trained_steps", c.step);
  file.SetAttribute("", "batch_size", c.batch_size);
  file.SetAttribute("", "validation_l1", validation);
  file.SetAttribute("", "train_l1", train);
  file.SetAttribute("", "train_stamp", c.stamp);
  std::string objects;
  for (const auto& id : c.objects) objects += id + "\n";
  file.WriteString("training/objects", objects);
  std::vector<int64_t> steps;
  std::vector<double> train_loss, validation_loss;
  for (const auto& row : c.history) {
    steps.push_back(row.step);
    train_loss.push_back(row.train_loss);
    validation_loss.push_back(row.validation_loss);
  }
  DatasetOptions raw;
  raw.gzip_level = 0;
  file.Write<int64_t>("training/history/step", steps, {steps.size()}, raw);
  file.Write<double>("training/history/train_l1", train_loss, {steps.size()}, raw);
  file.Write<double>("training/history/validation_l1", validation_loss, {steps.size()}, raw);
  const ControlPoints& points = HandControlPoints();
  std::vector<double> rows(18);
  for (int i = 0; i < 6; ++i)
    for (int k = 0; k < 3; ++k) rows[size_t(3 * i + k)] = points(i, k);
  file.Write<double>("control_points", rows, {6, 3}, raw);
  WriteMlpConfig(file, "decoder/config", folded_config);
  WriteTensors(file, "decoder", MlpLayout(folded_config).tensors(), folded.data());
  if (encoder) {
    file.SetAttribute("", "encoder_stamp", encoder->stamp);
    file.WriteScalar<int64_t>("encoder/config/neighbours", encoder->encoder.neighbours);
    file.WriteScalar<double>("encoder/config/input_scale", encoder->encoder.input_scale);
    file.WriteScalar<int64_t>("encoder/config/hidden", encoder->encoder.hidden);
    file.WriteScalar<int64_t>("encoder/config/latent_channels", encoder->encoder.latent_channels);
    file.WriteScalar<int64_t>("encoder/config/blocks", encoder->encoder.blocks);
    file.WriteScalar<double>("encoder/config/conv_pos_slope", encoder->encoder.conv_pos_slope);
    file.WriteScalar<double>("encoder/config/slope", encoder->encoder.slope);
    WriteTensors(file, "encoder", VnEncoderLayout(encoder->encoder).tensors(), encoder->state.params.data());
  }
}

nlohmann::json ExportStage::RunItem(const StageContext& context, const StageItem& item) {
  const std::filesystem::path source = context.UpstreamItemPath("train", item.id);
  const TrainingCheckpoint checkpoint = ReadCheckpoint(source);
  const std::filesystem::path target = context.stage_dir / "ngdf_model.h5";
  std::unique_ptr<EncoderFile> encoder;
  if (checkpoint.sampler.latent == "cached")
    encoder = std::make_unique<EncoderFile>(ReadEncoderFile(context.StageDir("pretrain") / "encoder.h5", false));
  CommitFileAtomic(target, [&](const std::filesystem::path& temporary) {
    WriteModelFile(temporary, checkpoint, encoder.get());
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
