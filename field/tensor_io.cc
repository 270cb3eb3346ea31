#include "field/tensor_io.h"

#include <cstring>

#include "core/error.h"
#include "io/hdf5_file.h"

namespace ngdf {

namespace {}  // namespace

void WriteTensors(H5File& file, const std::string& group, const std::vector<ParameterTensor>& tensors,
                  const float* values) {
  for (const auto& tensor : tensors) {
    Shape shape(tensor.shape.begin(), tensor.shape.end());
    file.Write<float>(group + "/" + tensor.name, values + tensor.offset, shape, UncompressedDataset());
  }
}

void ReadTensorsInto(const H5File& file, const std::string& group, const std::vector<ParameterTensor>& tensors,
                     float* values) {
  for (const auto& tensor : tensors) {
    const std::string name = group + "/" + tensor.name;
    NGDF_CHECK_INPUT(file.Exists(name), file.path().string() << ": missing dataset " << name);
    Shape shape;
    const auto data = file.Read<float>(name, &shape);
    const Shape expected(tensor.shape.begin(), tensor.shape.end());
    NGDF_CHECK_INPUT(shape == expected, file.path().string()
                                            << ": dataset " << name << " has shape " << ShapeToString(shape)
                                            << ", expected " << ShapeToString(expected));
    std::memcpy(values + tensor.offset, data.data(), data.size() * sizeof(float));
  }
}

ParameterVector<float> ReadTensors(const H5File& file, const std::string& group,
                                   const std::vector<ParameterTensor>& tensors) {
  ParameterVector<float> values(LayoutLength(tensors), 0.0f);
  ReadTensorsInto(file, group, tensors, values.data());
  return values;
}

void WriteMlpConfig(H5File& file, const std::string& group, const MlpConfig& config) {
  file.WriteScalar<int64_t>(group + "/input_dim", config.input_dim);
  file.WriteScalar<int64_t>(group + "/hidden_width", config.hidden_width);
  file.WriteScalar<int64_t>(group + "/hidden_layers", config.hidden_layers);
  file.WriteScalar<int64_t>(group + "/output_dim", config.output_dim);
  std::vector<int64_t> layers(config.weight_norm_layers.begin(), config.weight_norm_layers.end());
  file.Write<int64_t>(group + "/weight_norm_layers", layers, {layers.size()}, UncompressedDataset());
  file.WriteString(group + "/output_activation", EnumName(config.output_activation));
}

MlpConfig ReadMlpConfig(const H5File& file, const std::string& group) {
  NGDF_CHECK_INPUT(file.Exists(group + "/input_dim"), file.path().string()
                                                          << ": missing group " << group << " (the network's sizes)");
  MlpConfig config;
  config.input_dim = file.ReadScalar<int64_t>(group + "/input_dim");
  config.hidden_width = file.ReadScalar<int64_t>(group + "/hidden_width");
  const int64_t hidden_layers = file.ReadScalar<int64_t>(group + "/hidden_layers");
  NGDF_CHECK_INPUT(hidden_layers >= 0 && hidden_layers <= 1024, file.path().string()
                                                                    << ": " << group << "/hidden_layers is "
                                                                    << hidden_layers << ", expected 0..1024");
  config.hidden_layers = static_cast<int>(hidden_layers);
  config.output_dim = file.ReadScalar<int64_t>(group + "/output_dim");
  config.weight_norm_layers.clear();
  if (file.CheckedShape(group + "/weight_norm_layers", 1)[0] > 0)
    for (int64_t layer : file.Read<int64_t>(group + "/weight_norm_layers"))
      config.weight_norm_layers.push_back(static_cast<int>(layer));
  config.output_activation = ParseEnum<OutputActivation>(file.ReadString(group + "/output_activation"),
                                                         file.path().string() + ": " + group + "/output_activation");
  const std::string problem = config.Check();
  NGDF_CHECK_INPUT(problem.empty(), file.path().string() << ": " << group << ": " << problem);
  return config;
}

void WriteVnEncoderConfig(H5File& file, const std::string& group, const VnEncoderConfig& config) {
  file.WriteScalar<int64_t>(group + "/neighbours", config.neighbours);
  file.WriteScalar<double>(group + "/input_scale", config.input_scale);
  file.WriteScalar<int64_t>(group + "/hidden", config.hidden);
  file.WriteScalar<int64_t>(group + "/latent_channels", config.latent_channels);
  file.WriteScalar<int64_t>(group + "/blocks", config.blocks);
  file.WriteScalar<double>(group + "/conv_pos_slope", config.conv_pos_slope);
  file.WriteScalar<double>(group + "/slope", config.slope);
}

VnEncoderConfig ReadVnEncoderConfig(const H5File& file, const std::string& group) {
  NGDF_CHECK_INPUT(file.Exists(group + "/hidden"), file.path().string()
                                                       << ": missing group " << group << " (the encoder's sizes)");
  VnEncoderConfig config;
  config.neighbours = file.ReadScalar<int64_t>(group + "/neighbours");
  config.input_scale = file.ReadScalar<double>(group + "/input_scale");
  config.hidden = file.ReadScalar<int64_t>(group + "/hidden");
  config.latent_channels = file.ReadScalar<int64_t>(group + "/latent_channels");
  const int64_t blocks = file.ReadScalar<int64_t>(group + "/blocks");
  NGDF_CHECK_INPUT(blocks >= 1 && blocks <= 256,
                   file.path().string() << ": " << group << "/blocks is " << blocks << ", expected 1..256");
  config.blocks = static_cast<int>(blocks);
  config.conv_pos_slope = file.ReadScalar<double>(group + "/conv_pos_slope");
  config.slope = file.ReadScalar<double>(group + "/slope");
  const std::string problem = config.Check();
  NGDF_CHECK_INPUT(problem.empty(), file.path().string() << ": " << group << ": " << problem);
  return config;
}

}  // namespace ngdf
