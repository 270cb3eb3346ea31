#include "models/mlp.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/random.h"

namespace ngdf {
namespace {

using Eigen::Dynamic;

template <typename S>
using RowMap = Eigen::Map<const Eigen::Matrix<S, Dynamic, Dynamic, Eigen::RowMajor>>;
template <typename S>
using MutableRowMap = Eigen::Map<Eigen::Matrix<S, Dynamic, Dynamic, Eigen::RowMajor>>;
template <typename S>
using VectorMap = Eigen::Map<const Eigen::Matrix<S, Dynamic, 1>>;
template <typename S>
using MutableVectorMap = Eigen::Map<Eigen::Matrix<S, Dynamic, 1>>;

void Sync(ThreadTeam* team) {
  if (team) team->Sync();
}
int Parts(ThreadTeam* team) { return team ? team->size() : 1; }

// Rows go to Eigen's products in fixed blocks of kRowChunk, whatever the team size: a product
// kernel accumulates a row differently depending on where the row falls in the block it is given
// (its tail rows take other kernels), so blocks cut by the thread count would make the bytes
// depend on it. Each member takes whole blocks.
constexpr int64_t kRowChunk = 64;

template <typename F>
void ForEachRowChunk(int64_t n, int member, int parts, F&& f) {
  const int64_t chunks = (n + kRowChunk - 1) / kRowChunk;
  for (int64_t c = chunks * member / parts; c < chunks * (member + 1) / parts; ++c)
    f(c * kRowChunk, std::min(n, (c + 1) * kRowChunk));
}

}  // namespace

bool MlpConfig::WeightNorm(int layer) const {
  return std::find(weight_norm_layers.begin(), weight_norm_layers.end(), layer) != weight_norm_layers.end();
}

std::string MlpConfig::Check() const {
  std::ostringstream problem;
  if (input_dim < 1)
    problem << "input_dim must be >= 1, got " << input_dim;
  else if (hidden_width < 1)
    problem << "hidden_width must be >= 1, got " << hidden_width;
  else if (hidden_layers < 0)
    problem << "hidden_layers must be >= 0, got " << hidden_layers;
  else if (output_dim < 1)
    problem << "output_dim must be >= 1, got " << output_dim;
  else if (input_dim > (1 << 20) || hidden_width > (1 << 16) || hidden_layers > 1024 || output_dim > (1 << 16))
    problem << "sizes beyond the bounds (input_dim <= 2^20, hidden_width <= 2^16, hidden_layers <= 1024, "
               "output_dim <= 2^16): "
            << input_dim << ", " << hidden_width << ", " << hidden_layers << ", " << output_dim;
  else if (double(hidden_width) * double(hidden_width + input_dim + output_dim) * double(hidden_layers + 1) > 8e9)
    problem << "more than 8e9 parameters (hidden_width " << hidden_width << ", hidden_layers " << hidden_layers << ")";
  for (int layer : weight_norm_layers) {
    if (!problem.str().empty()) break;
    if (layer < 0 || layer > hidden_layers)
      problem << "weight_norm_layers: layer " << layer << " is not in 0.." << hidden_layers;
  }
  return problem.str();
}

int64_t ParameterTensor::size() const {
  int64_t n = 1;
  for (int64_t d : shape) n *= d;
  return n;
}

int64_t LayoutLength(const std::vector<ParameterTensor>& tensors) {
  if (tensors.empty()) return 0;
  const ParameterTensor& last = tensors.back();
  return last.offset + (last.size() + kTensorAlignment - 1) / kTensorAlignment * kTensorAlignment;
}

int64_t AppendTensor(std::vector<ParameterTensor>& tensors, const std::string& name, std::vector<int64_t> shape) {
  tensors.push_back(ParameterTensor{name, LayoutLength(tensors), std::move(shape)});
  return tensors.back().offset;
}

MlpLayout::MlpLayout(const MlpConfig& config) : config_(config) {
  auto add = [&](const std::string& name, std::vector<int64_t> shape) {
    return AppendTensor(tensors_, name, std::move(shape));
  };
  for (int l = 0; l < config.linear_layers(); ++l) {
    LinearSlot slot;
    slot.in = config.LayerInput(l);
    slot.out = config.LayerOutput(l);
    slot.weight_norm = config.WeightNorm(l);
    const std::string prefix = "lin" + std::to_string(l) + ".";
    if (slot.weight_norm) {
      slot.gain = add(prefix + "weight_g", {slot.out, 1});
      slot.weight = add(prefix + "weight_v", {slot.out, slot.in});
    } else {
      slot.weight = add(prefix + "weight", {slot.out, slot.in});
    }
    slot.bias = add(prefix + "bias", {slot.out});
    layers_.push_back(slot);
  }
  parameter_count_ = LayoutLength(tensors_);
}

int64_t MlpLayout::forward_macs() const {
  int64_t macs = 0;
  for (const auto& slot : layers_) macs += slot.in * slot.out;
  return macs;
}

template <typename S>
void InitializeMlp(const MlpLayout& layout, uint64_t seed, S* params) {
  Random random(MixSeed(seed, 0x6d6c70));
  for (const auto& slot : layout.layers()) {
    const double bound = 1.0 / std::sqrt(static_cast<double>(slot.in));
    for (int64_t i = 0; i < slot.out * slot.in; ++i) params[slot.weight + i] = S(random.Uniform(-bound, bound));
    for (int64_t i = 0; i < slot.out; ++i) params[slot.bias + i] = S(random.Uniform(-bound, bound));
    if (slot.weight_norm) {
      RowMap<S> v(params + slot.weight, slot.out, slot.in);
      for (int64_t i = 0; i < slot.out; ++i) params[slot.gain + i] = v.row(i).norm();
    }
  }
}

template <typename S>
MlpWorkspace<S>::MlpWorkspace(const MlpLayout& layout, int64_t max_batch) : max_batch_(max_batch) {
  const auto& layers = layout.layers();
  int64_t widest = layout.config().input_dim;
  int64_t largest_weight = 0;
  activations_.emplace_back(Matrix::Zero(layout.config().input_dim, max_batch));
  effective_weights_.resize(layers.size());
  inverse_norms_.resize(layers.size());
  for (size_t l = 0; l < layers.size(); ++l) {
    activations_.emplace_back(Matrix::Zero(layers[l].out, max_batch));
    widest = std::max(widest, layers[l].out);
    if (layers[l].weight_norm) {
      effective_weights_[l] = RowMatrix::Zero(layers[l].out, layers[l].in);
      inverse_norms_[l] = Vector::Zero(layers[l].out);
      largest_weight = std::max(largest_weight, layers[l].out * layers[l].in);
    }
  }
  output_preactivation_ = Matrix::Zero(layers.back().out, max_batch);
  gradient_a_ = Matrix::Zero(widest, max_batch);
  gradient_b_ = Matrix::Zero(widest, max_batch);
  output_grad_ = Matrix::Zero(layers.back().out, max_batch);
  input_grad_ = Matrix::Zero(layout.config().input_dim, max_batch);
  // Rows of different layers never share scratch at the same time, so the largest one serves all.
  weight_grad_scratch_ = RowMatrix::Zero(largest_weight, 1);
}

template <typename S>
void MlpForwardMember(const MlpLayout& layout, const S* params, MlpWorkspace<S>& ws, int64_t batch, ThreadTeam* team,
                      int member) {
  const auto& layers = layout.layers();
  const int parts = Parts(team);
  const int last = static_cast<int>(layers.size()) - 1;
  for (int l = 0; l <= last; ++l) {
    const LinearSlot& slot = layers[l];
    ForEachRowChunk(slot.out, member, parts, [&](int64_t r0, int64_t r1) {
      const int64_t rows = r1 - r0;
      if (slot.weight_norm) {
        RowMap<S> v(params + slot.weight, slot.out, slot.in);
        auto& weight = ws.effective_weights_[l];
        auto& inverse = ws.inverse_norms_[l];
        for (int64_t i = r0; i < r1; ++i) {
          inverse[i] = S(1) / v.row(i).norm();
          weight.row(i) = (params[slot.gain + i] * inverse[i]) * v.row(i);
        }
      }
      const auto& input = ws.activations_[l];
      auto& out = l == last ? ws.output_preactivation_ : ws.activations_[l + 1];
      auto out_rows = out.block(r0, 0, rows, batch);
      if (slot.weight_norm) {
        out_rows.noalias() = ws.effective_weights_[l].middleRows(r0, rows) * input.leftCols(batch);
      } else {
        RowMap<S> weight(params + slot.weight, slot.out, slot.in);
        out_rows.noalias() = weight.middleRows(r0, rows) * input.leftCols(batch);
      }
      out_rows.colwise() += VectorMap<S>(params + slot.bias + r0, rows);
      if (l < last) {
        out_rows = out_rows.cwiseMax(S(0));
      } else {
        auto result = ws.activations_[l + 1].block(r0, 0, rows, batch);
        if (layout.config().output_activation == OutputActivation::kSoftplus)
          result = out_rows.unaryExpr([](S x) { return Softplus(x); });
        else
          result = out_rows;
      }
    });
    Sync(team);
  }
}

template <typename S>
void MlpBackwardMember(const MlpLayout& layout, const S* params, MlpWorkspace<S>& ws, int64_t batch, S* param_grads,
                       bool want_input_grad, ThreadTeam* team, int member) {
  const auto& layers = layout.layers();
  const int parts = Parts(team);
  const int last = static_cast<int>(layers.size()) - 1;
  // `upstream` holds d loss / d (output of layer l); it becomes d loss / d (pre-activation) in place.
  typename MlpWorkspace<S>::Matrix* upstream = &ws.output_grad_;
  for (int l = last; l >= 0; --l) {
    const LinearSlot& slot = layers[l];
    ForEachRowChunk(slot.out, member, parts, [&](int64_t r0, int64_t r1) {
      const int64_t rows = r1 - r0;
      auto g = upstream->block(r0, 0, rows, batch);
      if (l == last) {
        if (layout.config().output_activation == OutputActivation::kSoftplus)
          g = g.cwiseProduct(
              ws.output_preactivation_.block(r0, 0, rows, batch).unaryExpr([](S x) { return SoftplusDerivative(x); }));
      } else {
        const auto a = ws.activations_[l + 1].block(r0, 0, rows, batch);
        g = (a.array() > S(0)).select(g, S(0));
      }
      if (param_grads) {
        const auto& input = ws.activations_[l].leftCols(batch);
        MutableVectorMap<S>(param_grads + slot.bias + r0, rows) = g.rowwise().sum();
        if (slot.weight_norm) {
          // d/dv_i = g_i/|v_i| (dW_i - (dW_i . v^_i) v^_i), d/dg_i = dW_i . v^_i
          MutableRowMap<S> scratch(ws.weight_grad_scratch_.data() + r0 * slot.in, rows, slot.in);
          scratch.noalias() = g * input.transpose();
          RowMap<S> v(params + slot.weight, slot.out, slot.in);
          MutableRowMap<S> dv(param_grads + slot.weight, slot.out, slot.in);
          const auto& inverse = ws.inverse_norms_[l];
          for (int64_t i = r0; i < r1; ++i) {
            const auto dw = scratch.row(i - r0);
            const S dgain = dw.dot(v.row(i)) * inverse[i];
            param_grads[slot.gain + i] = dgain;
            dv.row(i) = (params[slot.gain + i] * inverse[i]) * (dw - (dgain * inverse[i]) * v.row(i));
          }
        } else {
          MutableRowMap<S> dw(param_grads + slot.weight, slot.out, slot.in);
          dw.middleRows(r0, rows).noalias() = g * input.transpose();
        }
      }
    });
    Sync(team);
    if (l > 0 || want_input_grad) {
      auto& downstream = l == 0 ? ws.input_grad_ : (upstream == &ws.gradient_a_ ? ws.gradient_b_ : ws.gradient_a_);
      ForEachRowChunk(slot.in, member, parts, [&](int64_t c0, int64_t c1) {
        auto out_rows = downstream.block(c0, 0, c1 - c0, batch);
        const auto g_all = upstream->block(0, 0, slot.out, batch);
        if (slot.weight_norm)
          out_rows.noalias() = ws.effective_weights_[l].middleCols(c0, c1 - c0).transpose() * g_all;
        else
          out_rows.noalias() =
              RowMap<S>(params + slot.weight, slot.out, slot.in).middleCols(c0, c1 - c0).transpose() * g_all;
      });
      upstream = &downstream;
      Sync(team);
    }
  }
}

template <typename S>
void MlpForward(const MlpLayout& layout, const S* params, MlpWorkspace<S>& ws, int64_t batch, ThreadTeam* team) {
  if (!team || team->size() == 1) return MlpForwardMember(layout, params, ws, batch, nullptr, 0);
  team->Run([&](int member) { MlpForwardMember(layout, params, ws, batch, team, member); });
}

template <typename S>
void MlpBackward(const MlpLayout& layout, const S* params, MlpWorkspace<S>& ws, int64_t batch, S* param_grads,
                 bool want_input_grad, ThreadTeam* team) {
  if (!team || team->size() == 1)
    return MlpBackwardMember(layout, params, ws, batch, param_grads, want_input_grad, nullptr, 0);
  team->Run(
      [&](int member) { MlpBackwardMember(layout, params, ws, batch, param_grads, want_input_grad, team, member); });
}

template <typename S>
double L1LossSum(const Eigen::Matrix<S, Dynamic, Dynamic>& output, const Eigen::Matrix<S, Dynamic, Dynamic>& target,
                 int64_t batch, Eigen::Matrix<S, Dynamic, Dynamic>* grad, S grad_scale) {
  const int64_t rows = output.rows();
  double sum = 0;
  for (int64_t c = 0; c < batch; ++c) {
    for (int64_t r = 0; r < rows; ++r) {
      const S difference = output(r, c) - target(r, c);
      sum += std::abs(static_cast<double>(difference));
      if (grad) (*grad)(r, c) = difference > S(0) ? grad_scale : (difference < S(0) ? -grad_scale : S(0));
    }
  }
  return sum;
}

template <typename S>
double L1Loss(const Eigen::Matrix<S, Dynamic, Dynamic>& output, const Eigen::Matrix<S, Dynamic, Dynamic>& target,
              int64_t batch, Eigen::Matrix<S, Dynamic, Dynamic>* grad) {
  const double count = static_cast<double>(output.rows() * batch);
  return L1LossSum<S>(output, target, batch, grad, S(1.0 / count)) / count;
}

MlpConfig FoldedConfig(const MlpConfig& config) {
  MlpConfig folded = config;
  folded.weight_norm_layers.clear();
  return folded;
}

template <typename S>
ParameterVector<S> FoldWeightNorm(const MlpLayout& layout, const S* params) {
  const MlpLayout folded_layout(FoldedConfig(layout.config()));
  ParameterVector<S> folded(folded_layout.parameter_count(), S(0));
  for (size_t l = 0; l < layout.layers().size(); ++l) {
    const LinearSlot& slot = layout.layers()[l];
    const LinearSlot& target = folded_layout.layers()[l];
    RowMap<S> v(params + slot.weight, slot.out, slot.in);
    MutableRowMap<S> weight(folded.data() + target.weight, slot.out, slot.in);
    for (int64_t i = 0; i < slot.out; ++i) {
      if (slot.weight_norm)
        weight.row(i) = (params[slot.gain + i] / v.row(i).norm()) * v.row(i);
      else
        weight.row(i) = v.row(i);
    }
    std::copy_n(params + slot.bias, slot.out, folded.data() + target.bias);
  }
  return folded;
}

#define NGDF_INSTANTIATE_MLP(S)                                                                                      \
  template void InitializeMlp<S>(const MlpLayout&, uint64_t, S*);                                                    \
  template class MlpWorkspace<S>;                                                                                    \
  template void MlpForwardMember<S>(const MlpLayout&, const S*, MlpWorkspace<S>&, int64_t, ThreadTeam*, int);        \
  template void MlpBackwardMember<S>(const MlpLayout&, const S*, MlpWorkspace<S>&, int64_t, S*, bool, ThreadTeam*,   \
                                     int);                                                                           \
  template void MlpForward<S>(const MlpLayout&, const S*, MlpWorkspace<S>&, int64_t, ThreadTeam*);                   \
  template void MlpBackward<S>(const MlpLayout&, const S*, MlpWorkspace<S>&, int64_t, S*, bool, ThreadTeam*);        \
  template double L1Loss<S>(const Eigen::Matrix<S, Dynamic, Dynamic>&, const Eigen::Matrix<S, Dynamic, Dynamic>&,    \
                            int64_t, Eigen::Matrix<S, Dynamic, Dynamic>*);                                           \
  template double L1LossSum<S>(const Eigen::Matrix<S, Dynamic, Dynamic>&, const Eigen::Matrix<S, Dynamic, Dynamic>&, \
                               int64_t, Eigen::Matrix<S, Dynamic, Dynamic>*, S);                                     \
  template ParameterVector<S> FoldWeightNorm<S>(const MlpLayout&, const S*);

NGDF_INSTANTIATE_MLP(float)
NGDF_INSTANTIATE_MLP(double)

ParameterVector<float> InitialMlpParams(const MlpConfig& config, uint64_t seed) {
  const MlpLayout layout(config);
  ParameterVector<float> params(size_t(layout.parameter_count()));
  InitializeMlp(layout, seed, params.data());
  return params;
}

}  // namespace ngdf
