#include "trainer/checkpoint.h"

#include <cstring>
#include <sstream>
#include <type_traits>

#include "core/error.h"
#include "field/tensor_io.h"
#include "io/hdf5_file.h"
#include "io/schema.h"

namespace ngdf {

void WriteCheckpoint(const std::filesystem::path& path, const TrainingCheckpoint& c) {
  H5File file = CreateSchemaFile(path, kCheckpointSchema, kCheckpointSchemaVersion);
  file.SetAttribute("", "stamp", c.stamp);
  file.SetAttribute("", "step", c.step);
  file.SetAttribute("", "total_steps", c.total_steps);
  file.SetAttribute("", "batch_size", c.batch_size);
  file.SetAttribute("", "seed", static_cast<int64_t>(c.seed));
  std::string objects;
  for (const auto& id : c.objects) objects += id + "\n";
  file.WriteString("config/objects", objects);
  WriteMlpConfig(file, "config/model", c.model);
  file.WriteString("config/sampler/frame", EnumName(c.sampler.frame));
  file.WriteString("config/sampler/latent", EnumName(c.sampler.latent));
  file.WriteScalar<int64_t>("config/sampler/latent_dim", c.sampler.latent_dim);
  file.WriteScalar<double>("config/sampler/rotation_augmentation", c.sampler.rotation_augmentation);
  if (c.sampler.augmentation_axes != AugmentationAxes::kAll)  // added 2026-12-24; absent: all
    file.WriteString("config/sampler/augmentation_axes", EnumName(c.sampler.augmentation_axes));
  file.WriteString("config/sampler/rotation_encoding", EnumName(c.sampler.rotation_encoding));
  file.WriteScalar<int64_t>("config/sampler/max_validation_rows", c.sampler.max_validation_rows);
  file.WriteString("config/sampler/cloud_axes", EnumName(c.sampler.cloud_axes));
  file.WriteScalar<double>("config/sampler/held_out_clouds", c.sampler.held_out_clouds);
  file.WriteScalar<double>("config/sampler/latent_fit_ridge", c.sampler.latent_fit_ridge);
  if (!c.axis_readout.empty()) file.Write<double>("sampler/axis_readout", c.axis_readout, {c.axis_readout.size()});
  const MlpLayout layout(c.model);
  WriteTensors(file, "model", layout.tensors(), c.params.data());
  WriteTensors(file, "optimizer/exp_avg", layout.tensors(), c.first_moment.data());
  WriteTensors(file, "optimizer/exp_avg_sq", layout.tensors(), c.second_moment.data());
  file.WriteScalar<double>("optimizer/pending_loss_sum", c.pending_loss_sum);
  file.WriteScalar<int64_t>("optimizer/pending_loss_count", c.pending_loss_count);
  const uint64_t n = c.history.size();
  std::vector<int64_t> steps;
  std::vector<double> epochs, train, validation;
  for (const auto& row : c.history) {
    steps.push_back(row.step);
    epochs.push_back(row.epoch);
    train.push_back(row.train_loss);
    validation.push_back(row.validation_loss);
  }
  const DatasetOptions raw = UncompressedDataset();
  file.Write<int64_t>("history/step", steps, {n}, raw);
  file.Write<double>("history/epoch", epochs, {n}, raw);
  file.Write<double>("history/train_loss", train, {n}, raw);
  file.Write<double>("history/validation_loss", validation, {n}, raw);
}

TrainingCheckpoint ReadCheckpoint(const std::filesystem::path& path) {
  const H5File file(path, H5File::Mode::kRead);
  NGDF_CHECK_INPUT(file.HasAttribute("", "schema") && file.GetStringAttribute("", "schema") == kCheckpointSchema,
                   path.string() << ": not an ngdf checkpoint (attribute schema != " << kCheckpointSchema << ")");
  const int64_t version = file.GetIntAttribute("", "schema_version");
  NGDF_CHECK_INPUT(version == 1 || version == kCheckpointSchemaVersion,
                   path.string() << ": checkpoint schema version " << version << ", this build reads 1 to "
                                 << kCheckpointSchemaVersion);
  TrainingCheckpoint c;
  c.stamp = file.GetStringAttribute("", "stamp");
  c.step = file.GetIntAttribute("", "step");
  c.total_steps = file.GetIntAttribute("", "total_steps");
  c.batch_size = file.GetIntAttribute("", "batch_size");
  c.seed = static_cast<uint64_t>(file.GetIntAttribute("", "seed"));
  c.model = ReadMlpConfig(file, "config/model");
  std::istringstream objects(file.ReadString("config/objects"));
  for (std::string id; std::getline(objects, id);)
    if (!id.empty()) c.objects.push_back(id);
  const auto read_enum = [&](const std::string& name, auto& value) {
    value = ParseEnum<std::decay_t<decltype(value)>>(file.ReadString(name), path.string() + ": " + name);
  };
  read_enum("config/sampler/frame", c.sampler.frame);
  read_enum("config/sampler/latent", c.sampler.latent);
  c.sampler.latent_dim = file.ReadScalar<int64_t>("config/sampler/latent_dim");
  c.sampler.rotation_augmentation = file.ReadScalar<double>("config/sampler/rotation_augmentation");
  if (file.Exists("config/sampler/augmentation_axes"))
    read_enum("config/sampler/augmentation_axes", c.sampler.augmentation_axes);
  read_enum("config/sampler/rotation_encoding", c.sampler.rotation_encoding);
  c.sampler.max_validation_rows = file.ReadScalar<int64_t>("config/sampler/max_validation_rows");
  // Checkpoints older than these keys used world axes and every cloud for training.
  if (file.Exists("config/sampler/cloud_axes")) read_enum("config/sampler/cloud_axes", c.sampler.cloud_axes);
  c.sampler.held_out_clouds =
      file.Exists("config/sampler/held_out_clouds") ? file.ReadScalar<double>("config/sampler/held_out_clouds") : 0.0;
  if (file.Exists("config/sampler/latent_fit_ridge"))
    c.sampler.latent_fit_ridge = file.ReadScalar<double>("config/sampler/latent_fit_ridge");
  if (file.Exists("sampler/axis_readout")) c.axis_readout = file.Read<double>("sampler/axis_readout");
  NGDF_CHECK_INPUT(
      static_cast<int64_t>(c.axis_readout.size()) == AxisReadoutSize(c.sampler.cloud_axes, c.sampler.latent_dim),
      path.string() << ": cloud_axes: " << EnumName(c.sampler.cloud_axes) << " needs sampler/axis_readout of "
                    << AxisReadoutSize(c.sampler.cloud_axes, c.sampler.latent_dim) << " weights");
  const MlpLayout layout(c.model);
  c.params = ReadTensors(file, "model", layout.tensors());
  c.first_moment = ReadTensors(file, "optimizer/exp_avg", layout.tensors());
  c.second_moment = ReadTensors(file, "optimizer/exp_avg_sq", layout.tensors());
  c.pending_loss_sum = file.ReadScalar<double>("optimizer/pending_loss_sum");
  c.pending_loss_count = file.ReadScalar<int64_t>("optimizer/pending_loss_count");
  if (file.CheckedShape("history/step", 1)[0] > 0) {
    const auto steps = file.Read<int64_t>("history/step");
    const auto epochs = file.Read<double>("history/epoch");
    const auto train = file.Read<double>("history/train_loss");
    const auto validation = file.Read<double>("history/validation_loss");
    for (size_t i = 0; i < steps.size(); ++i)
      c.history.push_back(HistoryRow{steps[i], epochs[i], train[i], validation[i]});
  }
  return c;
}

}  // namespace ngdf
