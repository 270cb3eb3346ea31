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

#include "models/bf16_products.h"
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
// The float parameters of `config` at that initialisation.
ParameterVector<float> InitialVnEncoderParams(const VnEncoderConfig& config, uint64_t seed);

// Forward and backward run each VN-ResNet block over chunks of points that stay in cache. A
// training forward keeps only the block inputs (fc_pos's output and every block's output with its
// mean); the backward recomputes a chunk's hidden layers from them. Inside a block the input is
// [previous output; its mean over points], so the mean half enters the direction and shortcut
// products (and their gradients) once per cloud instead of once per point.
template <typename S>
struct VnEncoderWorkspace {
  // float only: VnEncodeForward and VnEncodeBackward run the products of fc_pos and the blocks
  // with bfloat16 inputs (models/bf16_products.h); the weights are packed once per forward.
  bool bf16_products = false;
  struct Bf16Block {
    Bf16PackedMatrix dir0, fc_0, dir1, fc_1, shortcut;            // the per-point halves of dir0 and shortcut
    Bf16PackedMatrix dir0_t, fc_0_t, dir1_t, fc_1_t, shortcut_t;  // their transposes
  };
  std::vector<Bf16Block> bf16_blocks;
  Bf16PackedMatrix bf16_fc_pos, bf16_fc_pos_t;
  std::vector<uint16_t> bf16_scratch;
  int64_t points = 0;
  std::vector<S> scaled;             // (N x 3) points x input_scale
  std::vector<int32_t> neighbours;   // (N x k)
  VnMatrix<S> conv_pos_out;          // hidden x 3N, after the neighbour mean
  VnMatrix<S> first_input;           // fc_pos output: block 0's input, 2 hidden x 3N
  std::vector<VnMatrix<S>> outputs;  // block outputs (hidden x 3N): all for training, two for inference
  std::vector<VnMatrix<S>> means;    // their means over points (hidden x 3)
  bool keeps_outputs = false;        // whether the last forward kept every block's output
  VnMatrix<S> pooled, dir_c, dot_c, norm_c, act_c, latent;  // latent: latent_channels x 3
  // Scratch reused from cloud to cloud: large buffers are never reallocated at a fixed size.
  VnMatrix<S> edges, edge_feat, edge_dir, edge_act, edge_dot, edge_norm, edge_grad;
  VnMatrix<S> chunk_in, chunk_dir0, chunk_act0, chunk_dot0, chunk_norm0, chunk_hidden, chunk_dir1, chunk_act1,
      chunk_dot1, chunk_norm1;
  VnMatrix<S> d_chunk_out, d_chunk_act1, d_chunk_hidden, d_chunk_dir1, d_chunk_act0, d_chunk_dir0, d_chunk_in;
  VnMatrix<S> d_top, d_next_top, d_first_input, d_conv, d_edge_feat, d_edge_dir;
};

// The k nearest neighbours of every point (squared distance, ties by index, itself included).
template <typename S>
void NearestNeighbours(const S* points, int64_t count, int64_t k, int32_t* neighbours);

// Encodes one cloud (points: N x 3 row-major, in the network frame) into latent (latent_dim),
// keeping what VnEncodeBackward needs.
template <typename S>
void VnEncodeForward(const VnEncoderLayout& layout, const S* params, const S* points, int64_t count,
                     VnEncoderWorkspace<S>& ws, S* latent);
// The same latent, keeping two block outputs instead of all of them, for embedding.
template <typename S>
void VnEncodeInference(const VnEncoderLayout& layout, const S* params, const S* points, int64_t count,
                       VnEncoderWorkspace<S>& ws, S* latent);
// Accumulates d loss / d params from d loss / d latent, for the cloud of the last VnEncodeForward.
template <typename S>
void VnEncodeBackward(const VnEncoderLayout& layout, const S* params, VnEncoderWorkspace<S>& ws, const S* latent_grad,
                      S* param_grads);

}  // namespace ngdf
