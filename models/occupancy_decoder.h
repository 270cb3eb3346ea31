// NDF's occupancy decoder (ngdf-facts section 5.1), used to pretrain the VN encoder: for each
// query point p (network frame, x input_scale) and latent z (C 3-vectors) the rotation-invariant
// features [<p, z_i> (C), |p|^2, <z_i, (W_in z)_i> (C)] go through Linear(2C+1 -> width), `blocks`
// ResNet-FC blocks (x + fc_1(relu(fc_0(relu(x)))), fc_1 zero-initialised), leaky ReLU 0.2 and
// Linear(width -> 1): the occupancy logit. Forward/backward per cloud over T points.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "models/mlp.h"
#include "models/vn_layers.h"

namespace ngdf {

struct OccupancyDecoderConfig {
  int64_t latent_channels = 256;
  int64_t width = 256;
  int blocks = 5;
  double input_scale = 10.0;
  std::string Check() const;
};

class OccupancyDecoderLayout {
 public:
  struct Linear {
    int64_t in = 0, out = 0, weight = 0, bias = 0;
  };
  explicit OccupancyDecoderLayout(const OccupancyDecoderConfig& config);
  const OccupancyDecoderConfig& config() const { return config_; }
  const std::vector<ParameterTensor>& tensors() const { return tensors_; }
  int64_t parameter_count() const { return parameter_count_; }
  int64_t z_in = 0;  // (C x C) VN-Linear, no bias
  Linear fc_p, fc_out;
  std::vector<std::pair<Linear, Linear>> blocks;  // fc_0, fc_1

 private:
  OccupancyDecoderConfig config_;
  std::vector<ParameterTensor> tensors_;
  int64_t parameter_count_ = 0;
};

template <typename S>
void InitializeOccupancyDecoder(const OccupancyDecoderLayout& layout, uint64_t seed, S* params);
// The float parameters of `config` at that initialisation.
ParameterVector<float> InitialOccupancyDecoderParams(const OccupancyDecoderConfig& config, uint64_t seed);

template <typename S>
struct OccupancyDecoderWorkspace {
  using Matrix = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;
  Matrix points;                 // 3 x T, scaled
  VnMatrix<S> z, z_dir;          // C x 3
  Matrix features;               // (2C + 1) x T
  std::vector<Matrix> residual;  // block inputs, then the final x
  std::vector<Matrix> hidden;    // fc_0 outputs (before relu) per block
  Matrix logits;                 // 1 x T
  Matrix d_x, d_h, d_a, d_features;
  Eigen::Matrix<S, 1, Eigen::Dynamic> d_logits;
};

// logits (T) for T query points (row-major T x 3, network frame) given one cloud's latent.
template <typename S>
void OccupancyForward(const OccupancyDecoderLayout& layout, const S* params, const S* latent, const S* points,
                      int64_t count, OccupancyDecoderWorkspace<S>& ws, S* logits);
// From d loss / d logits: accumulates parameter gradients and writes d loss / d latent.
template <typename S>
void OccupancyBackward(const OccupancyDecoderLayout& layout, const S* params, OccupancyDecoderWorkspace<S>& ws,
                       const S* logit_grads, S* param_grads, S* latent_grad);

// Mean binary cross-entropy of logits against 0/1 labels (numerically stable form); writes
// d loss / d logit = (sigmoid - label) / count.
template <typename S>
double BinaryCrossEntropyWithLogits(const S* logits, const int8_t* labels, int64_t count, S* grads);

}  // namespace ngdf
