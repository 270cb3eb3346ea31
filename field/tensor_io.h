// Network tensors and configurations in HDF5, shared by every file that holds a network: the
// exported model (field/model_file.h), the training checkpoint and the encoder file. Tensors are
// f32, uncompressed, in torch's layout and under the original's state-dict names.
#pragma once

#include <string>
#include <vector>

#include "models/mlp.h"
#include "models/vn_encoder.h"

namespace ngdf {

class H5File;

// Writes the tensors of a flat layout from `values` under `group` and reads them back, checking
// each dataset's shape (a difference names the file, the dataset and both shapes).
void WriteTensors(H5File& file, const std::string& group, const std::vector<ParameterTensor>& tensors,
                  const float* values);
void ReadTensorsInto(const H5File& file, const std::string& group, const std::vector<ParameterTensor>& tensors,
                     float* values);
ParameterVector<float> ReadTensors(const H5File& file, const std::string& group,
                                   const std::vector<ParameterTensor>& tensors);

// The decoder's sizes: group/{input_dim, hidden_width, hidden_layers, output_dim,
// weight_norm_layers, output_activation}.
void WriteMlpConfig(H5File& file, const std::string& group, const MlpConfig& config);
MlpConfig ReadMlpConfig(const H5File& file, const std::string& group);

// The VN encoder's sizes: group/{neighbours, input_scale, hidden, latent_channels, blocks,
// conv_pos_slope, slope}; the reader runs VnEncoderConfig::Check.
void WriteVnEncoderConfig(H5File& file, const std::string& group, const VnEncoderConfig& config);
VnEncoderConfig ReadVnEncoderConfig(const H5File& file, const std::string& group);

}  // namespace ngdf
