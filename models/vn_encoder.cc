#include "models/vn_encoder.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <type_traits>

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

constexpr int64_t kBlockChunk = 96;  // points per block chunk: the chunk's matrices stay in L2

// One VN-ResNet block's weights; the input's columns [0, h) meet the previous output, [h, 2h)
// its mean (blocks after the first).
template <typename S>
struct BlockWeights {
  BlockWeights(const VnEncoderLayout& layout, const S* params, const VnEncoderLayout::Block& slot,
               const typename VnEncoderWorkspace<S>::Bf16Block* packs)
      : packs(packs),
        h(layout.config().hidden),
        dir0(Weights(params, slot.actvn_0_dir, 2 * h, 2 * h)),
        fc_0(Weights(params, slot.fc_0, h, 2 * h)),
        dir1(Weights(params, slot.actvn_1_dir, h, h)),
        fc_1(Weights(params, slot.fc_1, h, h)),
        shortcut(Weights(params, slot.shortcut, h, 2 * h)) {}
  const typename VnEncoderWorkspace<S>::Bf16Block* packs;  // null: float or double products
  int64_t h;
  VnWeights<S> dir0, fc_0, dir1, fc_1, shortcut;
};

// out = W x, or out += W x: Eigen's product, or for float with a packed W the bfloat16 product.
// x and out are whole columns (data() and outerStride() describe them); out is sized already.
template <typename S, typename W, typename X, typename Out>
void Product(const W& w, const Bf16PackedMatrix* packed, const X& x, Out&& out, bool accumulate,
             std::vector<uint16_t>& scratch) {
  if constexpr (std::is_same_v<S, float>) {
    if (packed) {
      Bf16Product(*packed, x.data(), x.outerStride(), x.cols(), out.data(), out.outerStride(), accumulate, scratch);
      return;
    }
  }
  if (accumulate)
    out.noalias() += w * x;
  else
    out.noalias() = w * x;
}

// Packs fc_pos's and every block's weights (and their transposes) for bfloat16 products.
template <typename S>
void PackForBf16(const VnEncoderLayout& layout, const S* params, VnEncoderWorkspace<S>& ws) {
  if constexpr (std::is_same_v<S, float>) {
    const int64_t h = layout.config().hidden;
    ws.bf16_fc_pos.Pack(params + layout.fc_pos, 2 * h, h, h, false);
    ws.bf16_fc_pos_t.Pack(params + layout.fc_pos, 2 * h, h, h, true);
    ws.bf16_blocks.resize(layout.blocks.size());
    for (size_t b = 0; b < layout.blocks.size(); ++b) {
      const auto& slot = layout.blocks[b];
      auto& packs = ws.bf16_blocks[b];
      const int64_t in = b == 0 ? 2 * h : h;  // later blocks: the mean half is multiplied once per cloud
      for (bool t : {false, true}) {
        (t ? packs.dir0_t : packs.dir0).Pack(params + slot.actvn_0_dir, 2 * h, in, 2 * h, t);
        (t ? packs.fc_0_t : packs.fc_0).Pack(params + slot.fc_0, h, 2 * h, 2 * h, t);
        (t ? packs.dir1_t : packs.dir1).Pack(params + slot.actvn_1_dir, h, h, h, t);
        (t ? packs.fc_1_t : packs.fc_1).Pack(params + slot.fc_1, h, h, h, t);
        (t ? packs.shortcut_t : packs.shortcut).Pack(params + slot.shortcut, h, in, 2 * h, t);
      }
    }
  }
}

template <typename S>
struct BlockGrads {
  BlockGrads(const VnEncoderLayout& layout, S* grads, const VnEncoderLayout::Block& slot)
      : h(layout.config().hidden),
        dir0(Grads(grads, slot.actvn_0_dir, 2 * h, 2 * h)),
        fc_0(Grads(grads, slot.fc_0, h, 2 * h)),
        dir1(Grads(grads, slot.actvn_1_dir, h, h)),
        fc_1(Grads(grads, slot.fc_1, h, h)),
        shortcut(Grads(grads, slot.shortcut, h, 2 * h)) {}
  int64_t h;
  VnWeightGrads<S> dir0, fc_0, dir1, fc_1, shortcut;
};

// Adds `constant` (rows x 3) to every point's 3 columns of x.
template <typename S, typename Cols>
void AddToEveryPoint(const VnMatrix<S>& constant, Cols&& x) {
  for (int64_t i = 0; i < x.cols() / 3; ++i) x.middleCols(3 * i, 3) += constant;
}
// Adds the sum over points of x's 3-column groups to sum (rows x 3).
template <typename S, typename Cols>
void AddSumOverPoints(const Cols& x, VnMatrix<S>& sum) {
  for (int64_t i = 0; i < x.cols() / 3; ++i) sum += x.middleCols(3 * i, 3);
}

// The block's input and hidden layers on one chunk: block 0 reads its whole input from in_top;
// later blocks read the previous output there and get the mean half from `mean`, whose product
// with the direction weights is dir0_mean. Fills ws.chunk_* (input, directions, activations,
// dots, norms).
template <typename S, typename Cols>
void BlockChunkHidden(const BlockWeights<S>& w, S slope, const Cols& in_top, const VnMatrix<S>* mean,
                      const VnMatrix<S>& dir0_mean, VnEncoderWorkspace<S>& ws) {
  const int64_t h = w.h, columns = in_top.cols();
  const auto* packs = w.packs;
  ws.chunk_dir0.resize(2 * h, columns);
  if (!mean) {
    ws.chunk_in = in_top;
    Product<S>(w.dir0, packs ? &packs->dir0 : nullptr, in_top, ws.chunk_dir0, false, ws.bf16_scratch);
  } else {
    ws.chunk_in.resize(2 * h, columns);
    ws.chunk_in.topRows(h) = in_top;
    for (int64_t i = 0; i < columns / 3; ++i) ws.chunk_in.block(h, 3 * i, h, 3) = *mean;
    Product<S>(w.dir0.leftCols(h), packs ? &packs->dir0 : nullptr, in_top, ws.chunk_dir0, false, ws.bf16_scratch);
    AddToEveryPoint(dir0_mean, ws.chunk_dir0);
  }
  VnLeakyForward(ws.chunk_in, ws.chunk_dir0, slope, ws.chunk_act0, ws.chunk_dot0, ws.chunk_norm0);
  ws.chunk_hidden.resize(h, columns);
  Product<S>(w.fc_0, packs ? &packs->fc_0 : nullptr, ws.chunk_act0, ws.chunk_hidden, false, ws.bf16_scratch);
  ws.chunk_dir1.resize(h, columns);
  Product<S>(w.dir1, packs ? &packs->dir1 : nullptr, ws.chunk_hidden, ws.chunk_dir1, false, ws.bf16_scratch);
  VnLeakyForward(ws.chunk_hidden, ws.chunk_dir1, slope, ws.chunk_act1, ws.chunk_dot1, ws.chunk_norm1);
}

// fc_pos, then every block over chunks of points. `keep`: every block's output stays in
// ws.outputs (for a backward pass); otherwise two buffers alternate.
template <typename S>
void BlocksForward(const VnEncoderLayout& layout, const S* params, bool keep, VnEncoderWorkspace<S>& ws) {
  const int64_t h = layout.config().hidden, count = ws.points;
  const S slope = S(layout.config().slope);
  const size_t blocks = layout.blocks.size();
  const bool bf16 = std::is_same_v<S, float> && ws.bf16_products && keep;
  if (bf16) PackForBf16(layout, params, ws);
  ws.first_input.resize(2 * h, 3 * count);
  Product<S>(Weights(params, layout.fc_pos, 2 * h, h), bf16 ? &ws.bf16_fc_pos : nullptr, ws.conv_pos_out,
             ws.first_input, false, ws.bf16_scratch);
  ws.keeps_outputs = keep;
  ws.outputs.resize(keep ? blocks : std::min<size_t>(blocks, 2));
  ws.means.resize(blocks);
  auto slot_of = [&](size_t b) { return keep ? b : b % 2; };
  for (size_t b = 0; b < blocks; ++b) {
    const BlockWeights<S> w(layout, params, layout.blocks[b], bf16 ? &ws.bf16_blocks[b] : nullptr);
    const VnMatrix<S>* mean = b > 0 ? &ws.means[b - 1] : nullptr;
    VnMatrix<S> dir0_mean, shortcut_mean;
    if (mean) {
      dir0_mean = w.dir0.rightCols(h) * *mean;
      shortcut_mean = w.shortcut.rightCols(h) * *mean;
    }
    const VnMatrix<S>& input = b == 0 ? ws.first_input : ws.outputs[slot_of(b - 1)];
    VnMatrix<S>& output = ws.outputs[slot_of(b)];
    output.resize(h, 3 * count);
    VnMatrix<S> sum = VnMatrix<S>::Zero(h, 3);
    for (int64_t first = 0; first < count; first += kBlockChunk) {
      const int64_t n = std::min(count, first + kBlockChunk) - first;
      const auto in_cols = input.middleCols(3 * first, 3 * n);
      BlockChunkHidden(w, slope, in_cols, mean, dir0_mean, ws);
      auto out = output.middleCols(3 * first, 3 * n);
      const Bf16PackedMatrix* shortcut_pack = w.packs ? &w.packs->shortcut : nullptr;
      if (!mean) {
        Product<S>(w.shortcut, shortcut_pack, in_cols, out, false, ws.bf16_scratch);
      } else {
        Product<S>(w.shortcut.leftCols(h), shortcut_pack, in_cols, out, false, ws.bf16_scratch);
        AddToEveryPoint(shortcut_mean, out);
      }
      Product<S>(w.fc_1, w.packs ? &w.packs->fc_1 : nullptr, ws.chunk_act1, out, true, ws.bf16_scratch);
      AddSumOverPoints(out, sum);
    }
    ws.means[b] = sum / S(count);
  }
  ws.pooled = ws.means.back();
}

// Sums over a block's points that the mean half of its input needs: of d output, of d direction
// (first half of the input) and of the leaky ReLU's gradient for the mean rows.
template <typename S>
struct MeanHalfSums {
  explicit MeanHalfSums(int64_t h) : dy(VnMatrix<S>::Zero(h, 3)), d_dir0(VnMatrix<S>::Zero(2 * h, 3)), d_in(dy) {}
  VnMatrix<S> dy, d_dir0, d_in;
};

// Backward of one block on one chunk whose hidden layers BlockChunkHidden has just recomputed:
// dy (ws.d_chunk_out) in, weight gradients accumulated, d loss / d in_top written to d_top_cols.
template <typename S, typename In, typename Out>
void BlockChunkBackward(const BlockWeights<S>& w, BlockGrads<S>& g, S slope, const In& in_cols, bool has_mean,
                        VnEncoderWorkspace<S>& ws, Out&& d_top_cols, MeanHalfSums<S>& sums) {
  const int64_t h = w.h, columns = in_cols.cols();
  const auto* packs = w.packs;
  auto& scratch = ws.bf16_scratch;
  const VnMatrix<S>& dy = ws.d_chunk_out;
  g.fc_1.noalias() += dy * ws.chunk_act1.transpose();
  ws.d_chunk_act1.resize(h, columns);
  Product<S>(w.fc_1.transpose(), packs ? &packs->fc_1_t : nullptr, dy, ws.d_chunk_act1, false, scratch);
  VnLeakyBackward(ws.chunk_hidden, ws.chunk_dir1, ws.chunk_dot1, ws.chunk_norm1, slope, ws.d_chunk_act1,
                  ws.d_chunk_hidden, ws.d_chunk_dir1);
  g.dir1.noalias() += ws.d_chunk_dir1 * ws.chunk_hidden.transpose();
  Product<S>(w.dir1.transpose(), packs ? &packs->dir1_t : nullptr, ws.d_chunk_dir1, ws.d_chunk_hidden, true, scratch);
  g.fc_0.noalias() += ws.d_chunk_hidden * ws.chunk_act0.transpose();
  ws.d_chunk_act0.resize(2 * h, columns);
  Product<S>(w.fc_0.transpose(), packs ? &packs->fc_0_t : nullptr, ws.d_chunk_hidden, ws.d_chunk_act0, false, scratch);
  VnLeakyBackward(ws.chunk_in, ws.chunk_dir0, ws.chunk_dot0, ws.chunk_norm0, slope, ws.d_chunk_act0, ws.d_chunk_in,
                  ws.d_chunk_dir0);
  const Bf16PackedMatrix* dir0_t = packs ? &packs->dir0_t : nullptr;
  const Bf16PackedMatrix* shortcut_t = packs ? &packs->shortcut_t : nullptr;
  if (!has_mean) {
    g.dir0.noalias() += ws.d_chunk_dir0 * ws.chunk_in.transpose();
    g.shortcut.noalias() += dy * in_cols.transpose();
    d_top_cols = ws.d_chunk_in;
    Product<S>(w.dir0.transpose(), dir0_t, ws.d_chunk_dir0, d_top_cols, true, scratch);
    Product<S>(w.shortcut.transpose(), shortcut_t, dy, d_top_cols, true, scratch);
    return;
  }
  g.dir0.leftCols(h).noalias() += ws.d_chunk_dir0 * in_cols.transpose();
  g.shortcut.leftCols(h).noalias() += dy * in_cols.transpose();
  d_top_cols = ws.d_chunk_in.topRows(h);
  Product<S>(w.dir0.leftCols(h).transpose(), dir0_t, ws.d_chunk_dir0, d_top_cols, true, scratch);
  Product<S>(w.shortcut.leftCols(h).transpose(), shortcut_t, dy, d_top_cols, true, scratch);
  AddSumOverPoints(dy, sums.dy);
  AddSumOverPoints(ws.d_chunk_dir0, sums.d_dir0);
  AddSumOverPoints(ws.d_chunk_in.bottomRows(h), sums.d_in);
}

// Every block backward, last first, from d loss / d pooled; leaves d loss / d fc_pos output in
// ws.d_first_input. The gradient reaching a block's output is a per-point part (ws.d_top, from
// the next block's input) plus one part shared by all points (from the mean, or the pooling).
template <typename S>
void BlocksBackward(const VnEncoderLayout& layout, const S* params, VnEncoderWorkspace<S>& ws,
                    const VnMatrix<S>& d_pooled, S* param_grads) {
  const int64_t h = layout.config().hidden, count = ws.points;
  const S slope = S(layout.config().slope);
  const bool bf16 = std::is_same_v<S, float> && ws.bf16_products;
  VnMatrix<S> d_shared = d_pooled / S(count);
  bool has_top = false;
  for (int64_t b = int64_t(layout.blocks.size()) - 1; b >= 0; --b) {
    const BlockWeights<S> w(layout, params, layout.blocks[size_t(b)], bf16 ? &ws.bf16_blocks[size_t(b)] : nullptr);
    BlockGrads<S> g(layout, param_grads, layout.blocks[size_t(b)]);
    const VnMatrix<S>* mean = b > 0 ? &ws.means[size_t(b - 1)] : nullptr;
    VnMatrix<S> dir0_mean;
    if (mean) dir0_mean = w.dir0.rightCols(h) * *mean;
    const VnMatrix<S>& input = b == 0 ? ws.first_input : ws.outputs[size_t(b - 1)];
    VnMatrix<S>& d_in_top = b == 0 ? ws.d_first_input : ws.d_next_top;
    d_in_top.resize(input.rows(), 3 * count);
    MeanHalfSums<S> sums(h);
    for (int64_t first = 0; first < count; first += kBlockChunk) {
      const int64_t n = std::min(count, first + kBlockChunk) - first;
      const auto in_cols = input.middleCols(3 * first, 3 * n);
      BlockChunkHidden(w, slope, in_cols, mean, dir0_mean, ws);
      if (has_top)
        ws.d_chunk_out = ws.d_top.middleCols(3 * first, 3 * n);
      else
        ws.d_chunk_out.setZero(h, 3 * n);
      AddToEveryPoint(d_shared, ws.d_chunk_out);
      BlockChunkBackward(w, g, slope, in_cols, mean != nullptr, ws, d_in_top.middleCols(3 * first, 3 * n), sums);
    }
    if (!mean) break;
    g.dir0.rightCols(h).noalias() += sums.d_dir0 * mean->transpose();
    g.shortcut.rightCols(h).noalias() += sums.dy * mean->transpose();
    VnMatrix<S> d_mean = sums.d_in;
    d_mean.noalias() += w.dir0.rightCols(h).transpose() * sums.d_dir0;
    d_mean.noalias() += w.shortcut.rightCols(h).transpose() * sums.dy;
    d_shared = d_mean / S(count);
    std::swap(ws.d_top, ws.d_next_top);
    has_top = true;
  }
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

namespace {

// The forward pass; `training` keeps what the backward pass needs.
template <typename S>
void Encode(const VnEncoderLayout& layout, const S* params, const S* points, int64_t count, bool training,
            VnEncoderWorkspace<S>& ws, S* latent) {
  PrepareCloud(layout, points, count, ws);
  ConvPosForward(layout, params, ws);
  BlocksForward(layout, params, training, ws);
  LatentHead(layout, params, ws, latent);
}

}  // namespace

template <typename S>
void VnEncodeForward(const VnEncoderLayout& layout, const S* params, const S* points, int64_t count,
                     VnEncoderWorkspace<S>& ws, S* latent) {
  Encode(layout, params, points, count, true, ws, latent);
}

template <typename S>
void VnEncodeInference(const VnEncoderLayout& layout, const S* params, const S* points, int64_t count,
                       VnEncoderWorkspace<S>& ws, S* latent) {
  Encode(layout, params, points, count, false, ws, latent);
}

template <typename S>
void VnEncodeBackward(const VnEncoderLayout& layout, const S* params, VnEncoderWorkspace<S>& ws, const S* latent_grad,
                      S* param_grads) {
  if (!ws.keeps_outputs) throw std::logic_error("VnEncodeBackward needs a VnEncodeForward (not an inference) first");
  const VnEncoderConfig& config = layout.config();
  const int64_t h = config.hidden, count = ws.points, k = std::min<int64_t>(config.neighbours, count);
  const S conv_slope = S(config.conv_pos_slope), slope = S(config.slope);
  VnMatrix<S> d_latent(config.latent_channels, 3);
  for (int64_t c = 0; c < config.latent_channels; ++c)
    for (int k3 = 0; k3 < 3; ++k3) d_latent(c, k3) = latent_grad[3 * c + k3];

  auto fc_c_grad = Grads(param_grads, layout.fc_c, config.latent_channels, h);
  VnMatrix<S> d_act;
  VnLinearBackward<S>(Weights(params, layout.fc_c, config.latent_channels, h), ws.act_c, d_latent, &fc_c_grad, &d_act);
  VnMatrix<S> d_p, d_d;
  VnLeakyBackward(ws.pooled, ws.dir_c, ws.dot_c, ws.norm_c, slope, d_act, d_p, d_d);
  auto dir_c_grad = Grads(param_grads, layout.actvn_c_dir, h, h);
  dir_c_grad.noalias() += d_d * ws.pooled.transpose();
  const VnMatrix<S> d_pooled = d_p + Weights(params, layout.actvn_c_dir, h, h).transpose() * d_d;
  BlocksBackward(layout, params, ws, d_pooled, param_grads);

  // fc_pos, then conv_pos edge by edge (recomputed chunk by chunk instead of cached).
  auto fc_pos_grad = Grads(param_grads, layout.fc_pos, 2 * h, h);
  fc_pos_grad.noalias() += ws.d_first_input * ws.conv_pos_out.transpose();
  ws.d_conv.resize(h, 3 * count);
  Product<S>(Weights(params, layout.fc_pos, 2 * h, h).transpose(), ws.bf16_products ? &ws.bf16_fc_pos_t : nullptr,
             ws.d_first_input, ws.d_conv, false, ws.bf16_scratch);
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
        d_act_edges.middleCols(3 * ((n - first) * k + j), 3) = ws.d_conv.middleCols(3 * n, 3) / S(k);
    VnLeakyBackward(feat, dir, dot, norm, conv_slope, d_act_edges, ws.d_edge_feat, ws.d_edge_dir);
    feat_grad.noalias() += ws.d_edge_feat * edges.transpose();
    dir_grad.noalias() += ws.d_edge_dir * edges.transpose();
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

ParameterVector<float> InitialVnEncoderParams(const VnEncoderConfig& config, uint64_t seed) {
  const VnEncoderLayout layout(config);
  ParameterVector<float> params(size_t(layout.parameter_count()));
  InitializeVnEncoder(layout, seed, params.data());
  return params;
}

}  // namespace ngdf
