#include "field/model_file.h"

#include <cmath>
#include <sstream>

#include "core/error.h"
#include "field/tensor_io.h"
#include "geometry/control_points.h"
#include "io/hdf5_file.h"

namespace ngdf {

namespace {

constexpr const char* kInputDoc =
    "tip pose (wrist * Translation(0, 0, tip_offset_m)) in the frame named by `frame`: x, y, z (m), then the "
    "rotation (quaternion w, x, y, z with w >= 0, or the first two columns of R), then the latent";
constexpr const char* kOutputDoc =
    "6 per-control-point L1 distances (m) to the nearest positive grasp; control points in `control_points`, "
    "ACRONYM hand frame";

template <class Values>
bool AllFinite(const Values& values) {
  for (const float value : values)
    if (!std::isfinite(value)) return false;
  return true;
}

void CheckRecord(const std::filesystem::path& path, const ModelRecord& r) {
  NGDF_CHECK_INPUT(r.decoder.weight_norm_layers.empty(), path.string() << ": decoder weights must be folded");
  NGDF_CHECK_INPUT(r.decoder.input_dim == r.info.input_dim(),
                   path.string() << ": decoder/config/input_dim is " << r.decoder.input_dim
                                 << ", the pose encoding and latent need " << r.info.input_dim());
  NGDF_CHECK_INPUT(static_cast<int64_t>(r.decoder_params.size()) == MlpLayout(r.decoder).parameter_count(),
                   path.string() << ": the decoder has " << r.decoder_params.size() << " parameters, its layout "
                                 << MlpLayout(r.decoder).parameter_count());
  NGDF_CHECK_INPUT(AllFinite(r.decoder_params), path.string() << ": the decoder has non-finite weights");
  NGDF_CHECK_INPUT(
      static_cast<int64_t>(r.info.axis_readout.size()) == AxisReadoutSize(r.info.cloud_axes, r.info.latent_dim),
      path.string() << ": cloud_axes: " << EnumName(r.info.cloud_axes) << " needs an axis_readout dataset of "
                    << AxisReadoutSize(r.info.cloud_axes, r.info.latent_dim) << " weights, found "
                    << r.info.axis_readout.size());
  if (!r.encoder) return;
  NGDF_CHECK_INPUT(r.encoder->latent_dim() == r.info.latent_dim,
                   path.string() << ": the encoder makes latents of " << r.encoder->latent_dim()
                                 << ", the decoder takes " << r.info.latent_dim);
  NGDF_CHECK_INPUT(static_cast<int64_t>(r.encoder_params.size()) == VnEncoderLayout(*r.encoder).parameter_count(),
                   path.string() << ": the encoder has " << r.encoder_params.size() << " parameters, its layout "
                                 << VnEncoderLayout(*r.encoder).parameter_count());
  NGDF_CHECK_INPUT(AllFinite(r.encoder_params), path.string() << ": the encoder has non-finite weights");
}

void WriteAttributes(H5File& file, const ModelInfo& info) {
  file.SetAttribute("", "schema", std::string(kModelSchema));
  file.SetAttribute("", "schema_version", int64_t{kModelSchemaVersion});
  file.SetAttribute("", "frame", std::string(EnumName(info.frame)));
  file.SetAttribute("", "latent", std::string(EnumName(info.latent)));
  file.SetAttribute("", "cloud_axes", std::string(EnumName(info.cloud_axes)));
  file.SetAttribute("", "held_out_clouds", info.held_out_clouds);
  if (!info.axis_readout.empty()) file.Write<double>("axis_readout", info.axis_readout, {info.axis_readout.size()});
  file.SetAttribute("", "latent_dim", info.latent_dim);
  file.SetAttribute("", "rotation_encoding", std::string(EnumName(info.rotation_encoding)));
  file.SetAttribute("", "tip_offset_m", info.tip_offset_m);
  file.SetAttribute("", "input", std::string(kInputDoc));
  file.SetAttribute("", "output", std::string(kOutputDoc));
  file.SetAttribute("", "trained_steps", info.trained_steps);
  file.SetAttribute("", "batch_size", info.batch_size);
  file.SetAttribute("", "validation_l1", info.validation_l1);
  file.SetAttribute("", "train_l1", info.train_l1);
  file.SetAttribute("", "train_stamp", info.train_stamp);
}

void WriteTraining(H5File& file, const ModelInfo& info) {
  std::string objects;
  for (const auto& id : info.objects) objects += id + "\n";
  file.WriteString("training/objects", objects);
  const uint64_t rows = info.history_step.size();
  NGDF_CHECK(info.history_train_l1.size() == rows && info.history_validation_l1.size() == rows,
             "the history's columns differ in length");
  file.Write<int64_t>("training/history/step", info.history_step, {rows}, UncompressedDataset());
  file.Write<double>("training/history/train_l1", info.history_train_l1, {rows}, UncompressedDataset());
  file.Write<double>("training/history/validation_l1", info.history_validation_l1, {rows}, UncompressedDataset());
  const ControlPoints& points = HandControlPoints();
  std::vector<double> control(18);
  for (int i = 0; i < 6; ++i)
    for (int k = 0; k < 3; ++k) control[size_t(3 * i + k)] = points(i, k);
  file.Write<double>("control_points", control, {6, 3}, UncompressedDataset());
}

std::string StringAttribute(const H5File& file, const std::string& name) {
  NGDF_CHECK_INPUT(file.HasAttribute("", name), file.path().string() << ": missing attribute " << name);
  return file.GetStringAttribute("", name);
}

template <NamedEnum E>
E EnumAttribute(const H5File& file, const std::string& name, E fallback) {
  if (!file.HasAttribute("", name)) return fallback;
  return ParseEnum<E>(file.GetStringAttribute("", name), file.path().string() + ": attribute " + name);
}

ModelInfo ReadInfo(const H5File& file) {
  ModelInfo info;
  info.frame = ParseEnum<PoseFrame>(StringAttribute(file, "frame"), file.path().string() + ": attribute frame");
  info.latent = ParseEnum<LatentSource>(StringAttribute(file, "latent"), file.path().string() + ": attribute latent");
  // Files older than these attributes used world axes and every cloud for training.
  info.cloud_axes = EnumAttribute(file, "cloud_axes", CloudAxes::kWorld);
  if (file.Exists("axis_readout")) info.axis_readout = file.Read<double>("axis_readout");
  if (file.HasAttribute("", "held_out_clouds")) info.held_out_clouds = file.GetDoubleAttribute("", "held_out_clouds");
  info.latent_dim = file.GetIntAttribute("", "latent_dim");
  info.rotation_encoding = ParseEnum<RotationEncoding>(StringAttribute(file, "rotation_encoding"),
                                                       file.path().string() + ": attribute rotation_encoding");
  info.tip_offset_m = file.GetDoubleAttribute("", "tip_offset_m");
  NGDF_CHECK_INPUT(std::isfinite(info.tip_offset_m) && std::abs(info.tip_offset_m) <= 10,
                   file.path().string() << ": attribute tip_offset_m is " << info.tip_offset_m
                                        << ", expected a finite offset within 10 m");
  info.trained_steps = file.GetIntAttribute("", "trained_steps");
  if (file.HasAttribute("", "batch_size")) info.batch_size = file.GetIntAttribute("", "batch_size");
  info.validation_l1 = file.GetDoubleAttribute("", "validation_l1");
  if (file.HasAttribute("", "train_l1")) info.train_l1 = file.GetDoubleAttribute("", "train_l1");
  info.train_stamp = file.GetStringAttribute("", "train_stamp");
  if (file.HasAttribute("", "encoder_stamp")) info.encoder_stamp = file.GetStringAttribute("", "encoder_stamp");
  if (file.Exists("training/objects")) {
    std::istringstream objects(file.ReadString("training/objects"));
    for (std::string id; std::getline(objects, id);)
      if (!id.empty()) info.objects.push_back(id);
  }
  if (file.Exists("training/history/step") && file.CheckedShape("training/history/step", 1)[0] > 0) {
    info.history_step = file.Read<int64_t>("training/history/step");
    info.history_train_l1 = file.Read<double>("training/history/train_l1");
    info.history_validation_l1 = file.Read<double>("training/history/validation_l1");
  }
  return info;
}

}  // namespace

void WriteModelFile(const std::filesystem::path& path, const ModelRecord& record) {
  CheckRecord(path, record);
  H5File file(path, H5File::Mode::kCreate);
  WriteAttributes(file, record.info);
  WriteTraining(file, record.info);
  WriteMlpConfig(file, "decoder/config", record.decoder);
  WriteTensors(file, "decoder", MlpLayout(record.decoder).tensors(), record.decoder_params.data());
  if (!record.encoder) return;
  file.SetAttribute("", "encoder_stamp", record.info.encoder_stamp);
  WriteVnEncoderConfig(file, "encoder/config", *record.encoder);
  WriteTensors(file, "encoder", VnEncoderLayout(*record.encoder).tensors(), record.encoder_params.data());
}

namespace {

H5File OpenModelFile(const std::filesystem::path& path) {
  NGDF_CHECK_INPUT(std::filesystem::exists(path), path.string() << ": no such model file (run the export stage)");
  H5File file(path, H5File::Mode::kRead);
  NGDF_CHECK_INPUT(file.HasAttribute("", "schema") && file.GetStringAttribute("", "schema") == kModelSchema,
                   path.string() << ": not an ngdf model (attribute schema != " << kModelSchema << ")");
  NGDF_CHECK_INPUT(file.GetIntAttribute("", "schema_version") == kModelSchemaVersion,
                   path.string() << ": model schema version " << file.GetIntAttribute("", "schema_version")
                                 << ", this build reads " << kModelSchemaVersion);
  return file;
}

}  // namespace

ModelInfo ReadModelInfo(const std::filesystem::path& path) { return ReadInfo(OpenModelFile(path)); }

ModelRecord ReadModelFile(const std::filesystem::path& path) {
  const H5File file = OpenModelFile(path);
  ModelRecord record;
  record.info = ReadInfo(file);
  record.decoder = ReadMlpConfig(file, "decoder/config");
  record.decoder_params = ReadTensors(file, "decoder", MlpLayout(record.decoder).tensors());
  if (file.Exists("encoder/config/hidden")) {
    record.encoder = ReadVnEncoderConfig(file, "encoder/config");
    const VnEncoderLayout layout(*record.encoder);
    record.encoder_params.assign(size_t(layout.parameter_count()), 0.0f);
    ReadTensorsInto(file, "encoder", layout.tensors(), record.encoder_params.data());
  }
  CheckRecord(path, record);
  return record;
}

}  // namespace ngdf
