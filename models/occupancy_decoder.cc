#include "models/occupancy_decoder.h"

#include <cmath>
#include <sstream>

#include "core/random.h"

namespace ngdf {
namespace {

template <typename S>
using RowMap = Eigen::Map<const Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>;
template <typename S>
using MutableRowMap = Eigen::Map<Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>;
template <typename S>
using VectorMap = Eigen::Map<const Eigen::Matrix<S, Eigen::Dynamic, 1>>;
template <typename S>
using MutableVectorMap = Eigen::Map<Eigen::Matrix<S, Eigen::Dynamic, 1>>;

template <typename S, typename In, typename Out>
void LinearForward(const OccupancyDecoderLayout::Linear& slot, const S* params, const In& x, Out& y) {
  y.noalias() = RowMap<S>(params + slot.weight, slot.out, slot.in) * x;
  y.colwise() += VectorMap<S>(params + slot.bias, slot.out);
}

// Accumulates dW, db; writes dx.
template <typename S, typename In, typename Grad, typename Out>
void LinearBackward(const OccupancyDecoderLayout::Linear& slot, const S* params, const In& x, const Grad& dy, S* grads,
                    Out& dx) {
  MutableRowMap<S>(grads + slot.weight, slot.out, slot.in).noalias() += dy * x.transpose();
  MutableVectorMap<S>(grads + slot.bias, slot.out) += dy.rowwise().sum();
  dx.noalias() = RowMap<S>(params + slot.weight, slot.out, slot.in).transpose() * dy;
}

constexpr double kLeakySlope = 0.2;

}  // namespace

std::string OccupancyDecoderConfig::Check() const {
  std::ostringstream problem;
  if (latent_channels < 1 || width < 1)
    problem << "latent_channels and width must be >= 1";
  else if (blocks < 0)
    problem << "blocks must be >= 0";
  else if (!(input_scale > 0))
    problem << "input_scale must be > 0";
  else if (latent_channels > (1 << 14) || width > (1 << 16) || blocks > 256 || !std::isfinite(input_scale))
    problem << "sizes beyond the bounds (latent_channels <= 2^14, width <= 2^16, blocks <= 256)";
  return problem.str();
}

OccupancyDecoderLayout::OccupancyDecoderLayout(const OccupancyDecoderConfig& config) : config_(config) {
  auto add = [&](const std::string& name, std::vector<int64_t> shape) {
    return AppendTensor(tensors_, name, std::move(shape));
  };
  auto linear = [&](const std::string& name, int64_t in, int64_t out) {
    Linear slot;
    slot.in = in;
    slot.out = out;
    slot.weight = add(name + ".weight", {out, in});
    slot.bias = add(name + ".bias", {out});
    return slot;
  };
  const int64_t c = config.latent_channels, w = config.width;
  z_in = add("z_in.map_to_feat.weight", {c, c});
  fc_p = linear("fc_p", 2 * c + 1, w);
  for (int b = 0; b < config.blocks; ++b) {
    const std::string prefix = "block" + std::to_string(b);
    blocks.emplace_back(linear(prefix + ".fc_0", w, w), linear(prefix + ".fc_1", w, w));
  }
  fc_out = linear("fc_out", w, 1);
  parameter_count_ = LayoutLength(tensors_);
}

template <typename S>
void InitializeOccupancyDecoder(const OccupancyDecoderLayout& layout, uint64_t seed, S* params) {
  Random random(MixSeed(seed, 0x6f636375));
  std::fill(params, params + layout.parameter_count(), S(0));
  for (const auto& tensor : layout.tensors()) {
    if (tensor.name.find(".fc_1.") != std::string::npos) continue;  // zero, as NDF
    const int64_t fan_in = tensor.shape.size() == 2 ? tensor.shape[1] : 0;
    // A bias takes its layer's fan-in: the weight tensor just before it.
    const int64_t in = fan_in > 0 ? fan_in : (&tensor - &layout.tensors()[0] > 0 ? (&tensor - 1)->shape[1] : 1);
    const double bound = 1.0 / std::sqrt(double(in));
    for (int64_t i = 0; i < tensor.size(); ++i) params[tensor.offset + i] = S(random.Uniform(-bound, bound));
  }
}

template <typename S>
void OccupancyForward(const OccupancyDecoderLayout& layout, const S* params, const S* latent, const S* points,
                      int64_t count, OccupancyDecoderWorkspace<S>& ws, S* logits) {
  const auto& config = layout.config();
  const int64_t c = config.latent_channels;
  ws.points.resize(3, count);
  for (int64_t t = 0; t < count; ++t)
    for (int k = 0; k < 3; ++k) ws.points(k, t) = points[3 * t + k] * S(config.input_scale);
  ws.z.resize(c, 3);
  for (int64_t i = 0; i < c; ++i)
    for (int k = 0; k < 3; ++k) ws.z(i, k) = latent[3 * i + k];
  ws.z_dir.noalias() = RowMap<S>(params + layout.z_in, c, c) * ws.z;
  ws.features.resize(2 * c + 1, count);
  ws.features.topRows(c).noalias() = ws.z * ws.points;
  ws.features.row(c) = ws.points.colwise().squaredNorm();
  const Eigen::Matrix<S, Eigen::Dynamic, 1> invariant = ws.z.cwiseProduct(ws.z_dir).rowwise().sum();
  ws.features.bottomRows(c) = invariant.replicate(1, count);

  ws.residual.resize(layout.blocks.size() + 1);
  ws.hidden.resize(layout.blocks.size());
  ws.residual[0].resize(config.width, count);
  LinearForward(layout.fc_p, params, ws.features, ws.residual[0]);
  for (size_t b = 0; b < layout.blocks.size(); ++b) {
    ws.hidden[b].resize(config.width, count);
    LinearForward(layout.blocks[b].first, params, ws.residual[b].cwiseMax(S(0)), ws.hidden[b]);
    ws.residual[b + 1].resize(config.width, count);
    LinearForward(layout.blocks[b].second, params, ws.hidden[b].cwiseMax(S(0)), ws.residual[b + 1]);
    ws.residual[b + 1] += ws.residual[b];
  }
  const auto& x = ws.residual.back();
  const auto leaky = x.unaryExpr([](S v) { return v > S(0) ? v : S(kLeakySlope) * v; });
  ws.logits.resize(1, count);
  LinearForward(layout.fc_out, params, leaky, ws.logits);
  for (int64_t t = 0; t < count; ++t) logits[t] = ws.logits(0, t);
}

template <typename S>
void OccupancyBackward(const OccupancyDecoderLayout& layout, const S* params, OccupancyDecoderWorkspace<S>& ws,
                       const S* logit_grads, S* param_grads, S* latent_grad) {
  const auto& config = layout.config();
  const int64_t c = config.latent_channels, count = ws.points.cols();
  // Copied into aligned storage: Eigen's summation order follows the address's alignment.
  ws.d_logits = Eigen::Map<const Eigen::Matrix<S, 1, Eigen::Dynamic>>(logit_grads, count);
  const auto& d_logits = ws.d_logits;
  const auto& x = ws.residual.back();
  const auto leaky = x.unaryExpr([](S v) { return v > S(0) ? v : S(kLeakySlope) * v; });
  LinearBackward(layout.fc_out, params, leaky, d_logits, param_grads, ws.d_a);
  ws.d_x = (x.array() > S(0)).select(ws.d_a, S(kLeakySlope) * ws.d_a);
  for (int64_t b = int64_t(layout.blocks.size()) - 1; b >= 0; --b) {
    // residual[b+1] = residual[b] + fc_1(relu(fc_0(relu(residual[b])))).
    const auto& [fc_0, fc_1] = layout.blocks[size_t(b)];
    LinearBackward(fc_1, params, ws.hidden[size_t(b)].cwiseMax(S(0)), ws.d_x, param_grads, ws.d_a);
    ws.d_h = (ws.hidden[size_t(b)].array() > S(0)).select(ws.d_a, S(0));
    LinearBackward(fc_0, params, ws.residual[size_t(b)].cwiseMax(S(0)), ws.d_h, param_grads, ws.d_a);
    ws.d_x += (ws.residual[size_t(b)].array() > S(0)).select(ws.d_a, S(0));
  }
  LinearBackward(layout.fc_p, params, ws.features, ws.d_x, param_grads, ws.d_features);
  // Features -> latent: <p, z_i> and <z_i, (W z)_i>.
  VnMatrix<S> d_z = ws.d_features.topRows(c) * ws.points.transpose();  // C x 3
  const Eigen::Matrix<S, Eigen::Dynamic, 1> d_invariant = ws.d_features.bottomRows(c).rowwise().sum();
  d_z += d_invariant.asDiagonal() * ws.z_dir;
  const VnMatrix<S> d_z_dir = d_invariant.asDiagonal() * ws.z;
  MutableRowMap<S>(param_grads + layout.z_in, c, c).noalias() += d_z_dir * ws.z.transpose();
  d_z.noalias() += RowMap<S>(params + layout.z_in, c, c).transpose() * d_z_dir;
  for (int64_t i = 0; i < c; ++i)
    for (int k = 0; k < 3; ++k) latent_grad[3 * i + k] = d_z(i, k);
}

template <typename S>
double BinaryCrossEntropyWithLogits(const S* logits, const int8_t* labels, int64_t count, S* grads) {
  double sum = 0;
  for (int64_t t = 0; t < count; ++t) {
    const double x = double(logits[t]), y = labels[t] ? 1.0 : 0.0;
    sum += std::max(x, 0.0) - x * y + std::log1p(std::exp(-std::abs(x)));
    if (grads) grads[t] = S((1.0 / (1.0 + std::exp(-x)) - y) / double(count));
  }
  return sum / double(count);
}

#define NGDF_INSTANTIATE_OCCUPANCY(S)                                                                                  \
  template void InitializeOccupancyDecoder<S>(const OccupancyDecoderLayout&, uint64_t, S*);                            \
  template struct OccupancyDecoderWorkspace<S>;                                                                        \
  template void OccupancyForward<S>(const OccupancyDecoderLayout&, const S*, const S*, const S*, int64_t,              \
                                    OccupancyDecoderWorkspace<S>&, S*);                                                \
  template void OccupancyBackward<S>(const OccupancyDecoderLayout&, const S*, OccupancyDecoderWorkspace<S>&, const S*, \
                                     S*, S*);                                                                          \
  template double BinaryCrossEntropyWithLogits<S>(const S*, const int8_t*, int64_t, S*);

NGDF_INSTANTIATE_OCCUPANCY(float)
NGDF_INSTANTIATE_OCCUPANCY(double)

ParameterVector<float> InitialOccupancyDecoderParams(const OccupancyDecoderConfig& config, uint64_t seed) {
  const OccupancyDecoderLayout layout(config);
  ParameterVector<float> params(size_t(layout.parameter_count()));
  InitializeOccupancyDecoder(layout, seed, params.data());
  return params;
}

}  // namespace ngdf
