#include "models/vn_encoder.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>

#include "core/random.h"

namespace ngdf {
namespace {

template <typename S>
VnWeights<S> Weights(const S* params, int64_t offset, int64_t out, int64_t in) {
  return VnWeights<S>(params + offset, out, in);
}
template <typename S>
VnWeightGrads<S> Grads(S* grads, int64_t offset, int64_t out, int64_t in) {
  return VnWeightGrads<S>(grads + offset, out, in);
}

// Edge features of points [first, last): 3 channels x 3 (last - first) k columns, neighbour-major
// inside a point: column 3 (m k + j) + c for local point m, neighbour j.
template <typename S>
void EdgeFeatures(const VnEncoderWorkspace<S>& ws, int64_t k, int64_t first, int64_t last, VnMatrix<S>& edges) {
  edges.resize(3, 3 * (last - first) * k);
  for (int64_t n = first; n < last; ++n) {
    const S* p = &ws.scaled[size_t(3 * n)];
    for (int64_t j = 0; j < k; ++j) {
      const S* q = &ws.scaled[size_t(3 * ws.neighbours[size_t(n * k + j)])];
      const int64_t column = 3 * ((n - first) * k + j);
      const S cross[3] = {q[1] * p[2] - q[2] * p[1], q[2] * p[0] - q[0] * p[2], q[0] * p[1] - q[1] * p[0]};
      for (int c = 0; c < 3; ++c) {
        edges(0, column + c) = q[c] - p[c];
        edges(1, column + c) = p[c];
        edges(2, column + c) = cross[c];
      }
    }
  }
}

constexpr int64_t kConvChunk = 64;  // points per conv_pos chunk: bounds the edge buffers

// Scales the points and finds their neighbours (the part of a forward pass before any weight).
template <typename S>
void PrepareCloud(const VnEncoderLayout& layout, const S* points, int64_t count, VnEncoderWorkspace<S>& ws) {
  const int64_t k = std::min<int64_t>(layout.config().neighbours, count);
  ws.points = count;
  ws.scaled.resize(size_t(3 * count));
  for (int64_t i = 0; i < 3 * count; ++i) ws.scaled[size_t(i)] = points[i] * S(layout.config().input_scale);
  ws.neighbours.resize(size_t(count * k));
  NearestNeighbours<S>(ws.scaled.data(), count, k, ws.neighbours.data());
}

// conv_pos on the edge features, chunk by chunk, pooled over the neighbours into ws.conv_pos_out.
template <typename S>
void ConvPosForward(const VnEncoderLayout& layout, const S* params, VnEncoderWorkspace<S>& ws) {
  const int64_t h = layout.config().hidden, count = ws.points;
  const int64_t k = std::min<int64_t>(layout.config().neighbours, count);
  ws.conv_pos_out.resize(h, 3 * count);
  const auto feat_w = Weights(params, layout.conv_pos_feat, h, 3);
  const auto dir_w = Weights(params, layout.conv_pos_dir, h, 3);
  for (int64_t first = 0; first < count; first += kConvChunk) {
    const int64_t last = std::min(count, first + kConvChunk);
    EdgeFeatures(ws, k, first, last, ws.edges);
    ws.edge_feat.noalias() = feat_w * ws.edges;
    ws.edge_dir.noalias() = dir_w * ws.edges;
    VnLeakyForward(ws.edge_feat, ws.edge_dir, S(layout.config().conv_pos_slope), ws.edge_act, ws.edge_dot,
                   ws.edge_norm);
    for (int64_t n = first; n < last; ++n) {
      auto out = ws.conv_pos_out.middleCols(3 * n, 3);
      out = ws.edge_act.middleCols(3 * (n - first) * k, 3);
      for (int64_t j = 1; j < k; ++j) out += ws.edge_act.middleCols(3 * ((n - first) * k + j), 3);
      out /= S(k);
    }
  }
}

// From the pooled last block (ws.pooled): VN leaky ReLU, fc_c, flattened row-major into `latent`.
template <typename S>
void LatentHead(const VnEncoderLayout& layout, const S* params, VnEncoderWorkspace<S>& ws, S* latent) {
  const int64_t h = layout.config().hidden, channels = layout.config().latent_channels;
  ws.dir_c.noalias() = Weights(params, layout.actvn_c_dir, h, h) * ws.pooled;
  VnLeakyForward(ws.pooled, ws.dir_c, S(layout.config().slope), ws.act_c, ws.dot_c, ws.norm_c);
  ws.latent.noalias() = Weights(params, layout.fc_c, channels, h) * ws.act_c;
  for (int64_t c = 0; c < channels; ++c)
    for (int k = 0; k < 3; ++k) latent[3 * c + k] = ws.latent(c, k);
}

}  // namespace

std::string VnEncoderConfig::Check() const {
  std::ostringstream problem;
  if (neighbours < 1)
    problem << "neighbours must be >= 1, got " << neighbours;
  else if (!(input_scale > 0))
    problem << "input_scale must be > 0, got " << input_scale;
  else if (hidden < 1 || latent_channels < 1)
    problem << "hidden and latent_channels must be >= 1";
  else if (blocks < 1)
    problem << "blocks must be >= 1, got " << blocks;
  else if (neighbours > 1024 || hidden > (1 << 14) || latent_channels > (1 << 14) || blocks > 256 ||
           !std::isfinite(input_scale))
    problem << "sizes beyond the bounds (neighbours <= 1024, hidden and latent_channels <= 2^14, blocks <= 256, "
               "a finite input_scale)";
  return problem.str();
}

VnEncoderLayout::VnEncoderLayout(const VnEncoderConfig& config) : config_(config) {
  auto add = [&](const std::string& name, int64_t out, int64_t in) { return AppendTensor(tensors_, name, {out, in}); };
  const int64_t h = config.hidden;
  conv_pos_feat = add("conv_pos.map_to_feat.weight", h, 3);
  conv_pos_dir = add("conv_pos.map_to_dir.weight", h, 3);
  fc_pos = add("fc_pos.map_to_feat.weight", 2 * h, h);
  for (int b = 0; b < config.blocks; ++b) {
    const std::string prefix = "block_" + std::to_string(b) + ".";
    Block block;
    block.in = 2 * h;
    block.actvn_0_dir = add(prefix + "actvn_0.map_to_dir.weight", 2 * h, 2 * h);
    block.fc_0 = add(prefix + "fc_0.map_to_feat.weight", h, 2 * h);
    block.actvn_1_dir = add(prefix + "actvn_1.map_to_dir.weight", h, h);
    block.fc_1 = add(prefix + "fc_1.map_to_feat.weight", h, h);
    block.shortcut = add(prefix + "shortcut.map_to_feat.weight", h, 2 * h);
    blocks.push_back(block);
  }
  actvn_c_dir = add("actvn_c.map_to_dir.weight", h, h);
  fc_c = add("fc_c.map_to_feat.weight", config.latent_channels, h);
  parameter_count_ = LayoutLength(tensors_);
}

int64_t VnEncoderLayout::ForwardMacs(int64_t points) const {
  const int64_t h = config_.hidden, columns = 3 * points;
  int64_t macs = 2 * h * 3 * columns * config_.neighbours + 2 * h * h * columns;
  macs += int64_t(blocks.size()) * columns * (4 * h * h + 2 * h * h + h * h + h * h + 2 * h * h);
  return macs + 3 * (h * h + config_.latent_channels * h);
}

template <typename S>
void InitializeVnEncoder(const VnEncoderLayout& layout, uint64_t seed, S* params) {
  Random random(MixSeed(seed, 0x766e656e63));
  std::fill(params, params + layout.parameter_count(), S(0));
  for (const auto& tensor : layout.tensors()) {
    const bool zero = tensor.name.find(".fc_1.") != std::string::npos;
    const double bound = 1.0 / std::sqrt(double(tensor.shape[1]));
    for (int64_t i = 0; i < tensor.size(); ++i)
      params[tensor.offset + i] = zero ? S(0) : S(random.Uniform(-bound, bound));
  }
}

template <typename S>
void NearestNeighbours(const S* points, int64_t count, int64_t k, int32_t* neighbours) {
  k = std::min(k, count);
  std::vector<std::pair<S, int32_t>> candidates(static_cast<size_t>(count));
  for (int64_t i = 0; i < count; ++i) {
    const S x = points[3 * i], y = points[3 * i + 1], z = points[3 * i + 2];
    for (int64_t j = 0; j < count; ++j) {
      const S dx = points[3 * j] - x, dy = points[3 * j + 1] - y, dz = points[3 * j + 2] - z;
      candidates[size_t(j)] = {dx * dx + dy * dy + dz * dz, int32_t(j)};
    }
    std::partial_sort(candidates.begin(), candidates.begin() + k, candidates.end());
    for (int64_t j = 0; j < k; ++j) neighbours[i * k + j] = candidates[size_t(j)].second;
  }
}

template <typename S>
void VnEncodeForward(const VnEncoderLayout& layout, const S* params, const S* points, int64_t count,
                     VnEncoderWorkspace<S>& ws, S* latent) {
  const VnEncoderConfig& config = layout.config();
  const int64_t h = config.hidden;
  const S slope = S(config.slope);
  PrepareCloud(layout, points, count, ws);

  ConvPosForward(layout, params, ws);

  ws.blocks.resize(layout.blocks.size());
  ws.blocks[0].input.resize(2 * h, 3 * count);
  ws.blocks[0].input.noalias() = Weights(params, layout.fc_pos, 2 * h, h) * ws.conv_pos_out;
  for (size_t b = 0; b < layout.blocks.size(); ++b) {
    const auto& slot = layout.blocks[b];
    auto& cache = ws.blocks[b];
    cache.dir0.noalias() = Weights(params, slot.actvn_0_dir, 2 * h, 2 * h) * cache.input;
    VnLeakyForward(cache.input, cache.dir0, slope, cache.act0, cache.dot0, cache.norm0);
    cache.hidden.noalias() = Weights(params, slot.fc_0, h, 2 * h) * cache.act0;
    cache.dir1.noalias() = Weights(params, slot.actvn_1_dir, h, h) * cache.hidden;
    VnLeakyForward(cache.hidden, cache.dir1, slope, cache.act1, cache.dot1, cache.norm1);
    cache.output.noalias() = Weights(params, slot.shortcut, h, 2 * h) * cache.input;
    cache.output.noalias() += Weights(params, slot.fc_1, h, h) * cache.act1;
    if (b + 1 < layout.blocks.size()) {
      VnMatrix<S>& net = ws.blocks[b + 1].input;
      net.resize(2 * h, 3 * count);
      net.topRows(h) = cache.output;
      const VnMatrix<S> mean = VnMeanOverPoints(cache.output);
      for (int64_t n = 0; n < count; ++n) net.block(h, 3 * n, h, 3) = mean;
    }
  }
  ws.pooled = VnMeanOverPoints(ws.blocks.back().output);
  LatentHead(layout, params, ws, latent);
}

template <typename S>
void VnEncodeInference(const VnEncoderLayout& layout, const S* params, const S* points, int64_t count,
                       VnEncoderWorkspace<S>& ws, S* latent) {
  const VnEncoderConfig& config = layout.config();
  const int64_t h = config.hidden;
  const S slope = S(config.slope);
  PrepareCloud(layout, points, count, ws);
  ConvPosForward(layout, params, ws);
  // previous: block 0's input (fc_pos output, 2h rows), then each block's output (h rows).
  ws.previous.resize(2 * h, 3 * count);
  ws.previous.noalias() = Weights(params, layout.fc_pos, 2 * h, h) * ws.conv_pos_out;
  VnMatrix<S> mean = VnMatrix<S>::Zero(h, 3);
  constexpr int64_t kChunk = 96;  // points per chunk: the chunk's matrices stay in L2
  for (size_t b = 0; b < layout.blocks.size(); ++b) {
    const auto& slot = layout.blocks[b];
    const auto dir0_w = Weights(params, slot.actvn_0_dir, 2 * h, 2 * h);
    const auto shortcut_w = Weights(params, slot.shortcut, h, 2 * h);
    // With input [o; mean], W [o; mean] = W_left o + (W_right mean), the second the same for all points.
    VnMatrix<S> dir0_const, shortcut_const;
    if (b > 0) {
      dir0_const = dir0_w.rightCols(h) * mean;
      shortcut_const = shortcut_w.rightCols(h) * mean;
    }
    ws.current.resize(h, 3 * count);
    VnMatrix<S> next_mean = VnMatrix<S>::Zero(h, 3);
    for (int64_t first = 0; first < count; first += kChunk) {
      const int64_t n = std::min(count, first + kChunk) - first;
      const auto in_cols = ws.previous.middleCols(3 * first, 3 * n);
      ws.chunk_in.resize(2 * h, 3 * n);
      if (b == 0) {
        ws.chunk_in = in_cols;
        ws.chunk_dir0.noalias() = dir0_w * ws.chunk_in;
      } else {
        ws.chunk_in.topRows(h) = in_cols;
        for (int64_t i = 0; i < n; ++i) ws.chunk_in.block(h, 3 * i, h, 3) = mean;
        ws.chunk_dir0.noalias() = dir0_w.leftCols(h) * in_cols;
        for (int64_t i = 0; i < n; ++i) ws.chunk_dir0.middleCols(3 * i, 3) += dir0_const;
      }
      VnLeakyForward(ws.chunk_in, ws.chunk_dir0, slope, ws.chunk_act0, ws.chunk_dot, ws.chunk_norm);
      ws.chunk_hidden.noalias() = Weights(params, slot.fc_0, h, 2 * h) * ws.chunk_act0;
      ws.chunk_dir1.noalias() = Weights(params, slot.actvn_1_dir, h, h) * ws.chunk_hidden;
      VnLeakyForward(ws.chunk_hidden, ws.chunk_dir1, slope, ws.chunk_act1, ws.chunk_dot, ws.chunk_norm);
      auto out = ws.current.middleCols(3 * first, 3 * n);
      if (b == 0) {
        out.noalias() = shortcut_w * ws.chunk_in;
      } else {
        out.noalias() = shortcut_w.leftCols(h) * in_cols;
        for (int64_t i = 0; i < n; ++i) out.middleCols(3 * i, 3) += shortcut_const;
      }
      out.noalias() += Weights(params, slot.fc_1, h, h) * ws.chunk_act1;
      for (int64_t i = 0; i < n; ++i) next_mean += out.middleCols(3 * i, 3);
    }
    mean = next_mean / S(count);
    std::swap(ws.previous, ws.current);
  }
  ws.pooled = mean;
  LatentHead(layout, params, ws, latent);
}

template <typename S>
void VnEncodeBackward(const VnEncoderLayout& layout, const S* params, VnEncoderWorkspace<S>& ws, const S* latent_grad,
                      S* param_grads) {
  const VnEncoderConfig& config = layout.config();
  const int64_t h = config.hidden, count = ws.points, k = std::min<int64_t>(config.neighbours, count);
  const S conv_slope = S(config.conv_pos_slope), slope = S(config.slope);
  VnMatrix<S> d_latent(config.latent_channels, 3);
  for (int64_t c = 0; c < config.latent_channels; ++c)
    for (int k3 = 0; k3 < 3; ++k3) d_latent(c, k3) = latent_grad[3 * c + k3];

  auto fc_c_grad = Grads(param_grads, layout.fc_c, config.latent_channels, h);
  VnMatrix<S> d_act;
  VnLinearBackward<S>(Weights(params, layout.fc_c, config.latent_channels, h), ws.act_c, d_latent, &fc_c_grad, &d_act);
  VnMatrix<S>& d_p = ws.d_p;
  VnMatrix<S> d_d;
  VnLeakyBackward(ws.pooled, ws.dir_c, ws.dot_c, ws.norm_c, slope, d_act, d_p, d_d);
  auto dir_c_grad = Grads(param_grads, layout.actvn_c_dir, h, h);
  dir_c_grad.noalias() += d_d * ws.pooled.transpose();
  const VnMatrix<S> d_pooled = d_p + Weights(params, layout.actvn_c_dir, h, h).transpose() * d_d;

  // d output of the last block: the mean spreads evenly over the points.
  VnMatrix<S>&d_output = ws.d_output, &d_input = ws.d_input, &d_hidden = ws.d_hidden, &d_tmp = ws.d_tmp,
  &d_dir = ws.d_dir;
  d_output.resize(h, 3 * count);
  for (int64_t n = 0; n < count; ++n) d_output.middleCols(3 * n, 3) = d_pooled / S(count);
  for (int64_t b = int64_t(layout.blocks.size()) - 1; b >= 0; --b) {
    const auto& slot = layout.blocks[size_t(b)];
    auto& cache = ws.blocks[size_t(b)];
    auto shortcut_grad = Grads(param_grads, slot.shortcut, h, 2 * h);
    VnLinearBackward<S>(Weights(params, slot.shortcut, h, 2 * h), cache.input, d_output, &shortcut_grad, &d_input);
    auto fc_1_grad = Grads(param_grads, slot.fc_1, h, h);
    VnLinearBackward<S>(Weights(params, slot.fc_1, h, h), cache.act1, d_output, &fc_1_grad, &d_tmp);
    VnLeakyBackward(cache.hidden, cache.dir1, cache.dot1, cache.norm1, slope, d_tmp, d_hidden, d_dir);
    auto dir1_grad = Grads(param_grads, slot.actvn_1_dir, h, h);
    dir1_grad.noalias() += d_dir * cache.hidden.transpose();
    d_hidden.noalias() += Weights(params, slot.actvn_1_dir, h, h).transpose() * d_dir;
    auto fc_0_grad = Grads(param_grads, slot.fc_0, h, 2 * h);
    VnLinearBackward<S>(Weights(params, slot.fc_0, h, 2 * h), cache.act0, d_hidden, &fc_0_grad, &d_tmp);
    VnLeakyBackward(cache.input, cache.dir0, cache.dot0, cache.norm0, slope, d_tmp, d_p, d_dir);
    auto dir0_grad = Grads(param_grads, slot.actvn_0_dir, 2 * h, 2 * h);
    dir0_grad.noalias() += d_dir * cache.input.transpose();
    d_input += d_p;
    d_input.noalias() += Weights(params, slot.actvn_0_dir, 2 * h, 2 * h).transpose() * d_dir;
    if (b > 0) {
      // Input of block b = [output of block b-1; its mean over points].
      d_output.resize(h, 3 * count);
      d_output = d_input.topRows(h);
      const VnMatrix<S> d_mean = [&] {
        VnMatrix<S> sum = VnMatrix<S>::Zero(h, 3);
        for (int64_t n = 0; n < count; ++n) sum += d_input.block(h, 3 * n, h, 3);
        return VnMatrix<S>(sum / S(count));
      }();
      for (int64_t n = 0; n < count; ++n) d_output.middleCols(3 * n, 3) += d_mean;
    }
  }
  // fc_pos, then conv_pos edge by edge (recomputed chunk by chunk instead of cached).
  auto fc_pos_grad = Grads(param_grads, layout.fc_pos, 2 * h, h);
  VnMatrix<S> d_conv;
  VnLinearBackward<S>(Weights(params, layout.fc_pos, 2 * h, h), ws.conv_pos_out, d_input, &fc_pos_grad, &d_conv);
  const auto feat_w = Weights(params, layout.conv_pos_feat, h, 3);
  const auto dir_w = Weights(params, layout.conv_pos_dir, h, 3);
  auto feat_grad = Grads(param_grads, layout.conv_pos_feat, h, 3);
  auto dir_grad = Grads(param_grads, layout.conv_pos_dir, h, 3);
  VnMatrix<S>&edges = ws.edges, &feat = ws.edge_feat, &dir = ws.edge_dir, &act = ws.edge_act, &dot = ws.edge_dot,
  &norm = ws.edge_norm, &d_act_edges = ws.edge_grad;
  for (int64_t first = 0; first < count; first += kConvChunk) {
    const int64_t last = std::min(count, first + kConvChunk);
    EdgeFeatures(ws, k, first, last, edges);
    feat.noalias() = feat_w * edges;
    dir.noalias() = dir_w * edges;
    VnLeakyForward(feat, dir, conv_slope, act, dot, norm);
    d_act_edges.resize(h, edges.cols());
    for (int64_t n = first; n < last; ++n)
      for (int64_t j = 0; j < k; ++j)
        d_act_edges.middleCols(3 * ((n - first) * k + j), 3) = d_conv.middleCols(3 * n, 3) / S(k);
    VnLeakyBackward(feat, dir, dot, norm, conv_slope, d_act_edges, d_p, d_dir);
    feat_grad.noalias() += d_p * edges.transpose();
    dir_grad.noalias() += d_dir * edges.transpose();
  }
}

#define NGDF_INSTANTIATE_VN_ENCODER(S)                                                                                 \
  template void InitializeVnEncoder<S>(const VnEncoderLayout&, uint64_t, S*);                                          \
  template struct VnEncoderWorkspace<S>;                                                                               \
  template void NearestNeighbours<S>(const S*, int64_t, int64_t, int32_t*);                                            \
  template void VnEncodeForward<S>(const VnEncoderLayout&, const S*, const S*, int64_t, VnEncoderWorkspace<S>&, S*);   \
  template void VnEncodeInference<S>(const VnEncoderLayout&, const S*, const S*, int64_t, VnEncoderWorkspace<S>&, S*); \
  template void VnEncodeBackward<S>(const VnEncoderLayout&, const S*, VnEncoderWorkspace<S>&, const S*, S*);

NGDF_INSTANTIATE_VN_ENCODER(float)
NGDF_INSTANTIATE_VN_ENCODER(double)

}  // namespace ngdf
