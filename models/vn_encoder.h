// NDF's VN-PointNet encoder (VNN_ResnetPointnet; ngdf-facts section 5.1): an SO(3)-equivariant
// map from a centred partial cloud (N x 3) to latent_channels 3-vectors, flattened row-major
// (c0x, c0y, c0z, c1x, ...) into the 768-d shape latent.
//
//   points x input_scale -> kNN edge features (p_j - p_i, p_i, p_j x p_i) -> conv_pos
//   (VN-Linear-LeakyReLU 3 -> hidden, mean over the k neighbours) -> fc_pos (hidden -> 2 hidden)
//   -> blocks VN-ResNet(2 hidden -> hidden), each but the last followed by concatenating the mean
//   over points -> mean over points -> VN-LeakyReLU -> fc_c (hidden -> latent_channels).
//
// Same split as the decoder: a constant layout (tensors named as NDF's state dict, in one flat
// buffer), a per-thread workspace holding the caches of one cloud, free forward/backward.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "models/mlp.h"
#include "models/vn_layers.h"

namespace ngdf {

struct VnEncoderConfig {
  int64_t neighbours = 20;    // k of the kNN graph (includes the point itself)
  double input_scale = 10.0;  // NDF multiplies the centred cloud by 10
  int64_t hidden = 128;
  int64_t latent_channels = 256;  // latent = 3 x latent_channels numbers
  int blocks = 5;
  double conv_pos_slope = 0.0;  // leaky slope of conv_pos
  double slope = 0.2;           // leaky slope of the other VN nonlinearities

  int64_t latent_dim() const { return 3 * latent_channels; }
  std::string Check() const;
};

class VnEncoderLayout {
 public:
  struct Block {
    int64_t in = 0;
    int64_t actvn_0_dir = 0, fc_0 = 0, actvn_1_dir = 0, fc_1 = 0, shortcut = 0;  // offsets
  };
  explicit VnEncoderLayout(const VnEncoderConfig& config);
  const VnEncoderConfig& config() const { return config_; }
  const std::vector<ParameterTensor>& tensors() const { return tensors_; }
  int64_t parameter_count() const { return parameter_count_; }
  int64_t conv_pos_feat = 0, conv_pos_dir = 0, fc_pos = 0, actvn_c_dir = 0, fc_c = 0;
  std::vector<Block> blocks;
  // Multiply-adds of one forward pass over `points` points.
  int64_t ForwardMacs(int64_t points) const;

 private:
  VnEncoderConfig config_;
  std::vector<ParameterTensor> tensors_;
  int64_t parameter_count_ = 0;
};

// PyTorch's nn.Linear initialisation (uniform in +-1/sqrt(in)); every block's fc_1 starts at
// zero, as in NDF.
template <typename S>
void InitializeVnEncoder(const VnEncoderLayout& layout, uint64_t seed, S* params);

template <typename S>
struct VnEncoderWorkspace {
  struct BlockCache {
    VnMatrix<S> input, dir0, dot0, norm0, act0, hidden, dir1, dot1, norm1, act1, output;
  };
  int64_t points = 0;
  std::vector<S> scaled;            // (N x 3) points x input_scale
  std::vector<int32_t> neighbours;  // (N x k)
  VnMatrix<S> conv_pos_out;         // hidden x 3N, after the neighbour mean
  std::vector<BlockCache> blocks;
  VnMatrix<S> pooled, dir_c, dot_c, norm_c, act_c, latent;  // latent: latent_channels x 3
  // Scratch reused from cloud to cloud: large buffers are never reallocated at a fixed size.
  VnMatrix<S> edges, edge_feat, edge_dir, edge_act, edge_dot, edge_norm, edge_grad;
  VnMatrix<S> d_output, d_input, d_hidden, d_tmp, d_dir, d_p;
  VnMatrix<S> previous, current, chunk_in, chunk_dir0, chunk_act0, chunk_hidden, chunk_dir1, chunk_act1, chunk_out;
  VnMatrix<S> chunk_dot, chunk_norm;
};

// The k nearest neighbours of every point (squared distance, ties by index, itself included).
template <typename S>
void NearestNeighbours(const S* points, int64_t count, int64_t k, int32_t* neighbours);

// Encodes one cloud (points: N x 3 row-major, in the network frame) into latent (latent_dim).
template <typename S>
void VnEncodeForward(const VnEncoderLayout& layout, const S* params, const S* points, int64_t count,
                     VnEncoderWorkspace<S>& ws, S* latent);
// The same latent without the caches a backward pass needs, for embedding: blocks run in chunks
// of points that stay in cache, and the mean-over-points half of each block input enters the
// direction and shortcut products once per cloud instead of once per point.
template <typename S>
void VnEncodeInference(const VnEncoderLayout& layout, const S* params, const S* points, int64_t count,
                       VnEncoderWorkspace<S>& ws, S* latent);
// Accumulates d loss / d params from d loss / d latent, for the cloud of the last forward.
template <typename S>
void VnEncodeBackward(const VnEncoderLayout& layout, const S* params, VnEncoderWorkspace<S>& ws, const S* latent_grad,
                      S* param_grads);

}  // namespace ngdf
