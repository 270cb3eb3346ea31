// The NGDF decoder: an MLP of Linear layers (optionally weight-normalised) with ReLU between them
// and softplus on the output (DeepSDF style; ngdf-facts section 5).
//
// Pinocchio-style split: MlpLayout is the constant model (sizes and where each tensor lives in one
// flat parameter buffer, in PyTorch's state-dict layout), MlpWorkspace the mutable per-caller
// buffers, and free functions run forward and backward over a batch. Activations are
// (features x batch), column-major, one sample per column. No allocation happens after the
// workspace is built.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "core/enum_names.h"

#include "models/thread_team.h"

namespace ngdf {

// Flat parameter / gradient / moment buffers. Eigen picks its vectorised code paths (and so the
// order of floating-point sums) by address alignment, so every buffer is 64-byte aligned and every
// tensor starts on a 16-element boundary: results then never depend on where memory landed.
template <typename Scalar>
using ParameterVector = std::vector<Scalar, Eigen::aligned_allocator<Scalar>>;
inline constexpr int64_t kTensorAlignment = 16;

enum class OutputActivation { kSoftplus, kNone };
template <>
struct EnumTable<OutputActivation> {
  static constexpr std::pair<OutputActivation, const char*> kNames[] = {{OutputActivation::kSoftplus, "softplus"},
                                                                        {OutputActivation::kNone, "none"}};
};

// PyTorch's softplus with beta 1 and threshold 20 (linear above it), and its derivative.
template <typename S>
S Softplus(S x) {
  return x > S(20) ? x : std::log1p(std::exp(x));
}
template <typename S>
S SoftplusDerivative(S x) {
  if (x > S(20)) return S(1);
  const S z = std::exp(x);
  return z / (z + S(1));
}

struct MlpConfig {
  int64_t input_dim = 775;
  int64_t hidden_width = 512;
  int hidden_layers = 8;
  int64_t output_dim = 6;
  // Linear layers 0..hidden_layers that carry weight normalisation (the original: 1..8).
  std::vector<int> weight_norm_layers = {1, 2, 3, 4, 5, 6, 7, 8};
  OutputActivation output_activation = OutputActivation::kSoftplus;

  int linear_layers() const { return hidden_layers + 1; }
  int64_t LayerInput(int layer) const { return layer == 0 ? input_dim : hidden_width; }
  int64_t LayerOutput(int layer) const { return layer == hidden_layers ? output_dim : hidden_width; }
  bool WeightNorm(int layer) const;
  // Empty when valid, else what is wrong.
  std::string Check() const;
};

// One tensor of the flat buffer, named as in the original's state dict ("lin3.weight_v").
struct ParameterTensor {
  std::string name;
  int64_t offset = 0;
  std::vector<int64_t> shape;
  int64_t size() const;
};

// Appends a tensor to a flat layout after the previous one, on a kTensorAlignment boundary;
// returns its offset. LayoutLength is the buffer length the tensors need.
int64_t AppendTensor(std::vector<ParameterTensor>& tensors, const std::string& name, std::vector<int64_t> shape);
int64_t LayoutLength(const std::vector<ParameterTensor>& tensors);

struct LinearSlot {
  int64_t in = 0, out = 0;
  bool weight_norm = false;
  int64_t weight = 0;  // offset of the (out x in) row-major weight (weight_v when normalised)
  int64_t gain = -1;   // offset of weight_g (out) when normalised
  int64_t bias = 0;    // offset of the bias (out)
};

class MlpLayout {
 public:
  explicit MlpLayout(const MlpConfig& config);
  const MlpConfig& config() const { return config_; }
  const std::vector<LinearSlot>& layers() const { return layers_; }
  const std::vector<ParameterTensor>& tensors() const { return tensors_; }
  // Length of the flat buffer (tensors plus alignment padding, which stays zero).
  int64_t parameter_count() const { return parameter_count_; }
  // Multiply-adds of one sample's forward pass.
  int64_t forward_macs() const;

 private:
  MlpConfig config_;
  std::vector<LinearSlot> layers_;
  std::vector<ParameterTensor> tensors_;
  int64_t parameter_count_ = 0;
};

// PyTorch's nn.Linear initialisation (uniform in +-1/sqrt(in) for weight and bias) from our
// portable generator; weight_g starts at the row norms of weight_v, so W = v at step 0.
template <typename Scalar>
void InitializeMlp(const MlpLayout& layout, uint64_t seed, Scalar* params);
// The float parameters of `config` at that initialisation.
ParameterVector<float> InitialMlpParams(const MlpConfig& config, uint64_t seed);

template <typename Scalar>
class MlpWorkspace {
 public:
  using Matrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  using RowMatrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;

  MlpWorkspace(const MlpLayout& layout, int64_t max_batch);
  int64_t max_batch() const { return max_batch_; }

  Matrix& input() { return activations_[0]; }                   // (input_dim x max_batch)
  const Matrix& output() const { return activations_.back(); }  // (output_dim x max_batch)
  Matrix& output_grad() { return output_grad_; }                // d loss / d output, set by the caller
  const Matrix& input_grad() const { return input_grad_; }      // d loss / d input after Backward
  // The weights the forward pass used (weight normalisation applied), row-major (out x in).
  const RowMatrix& effective_weight(int layer) const { return effective_weights_[layer]; }

 private:
  template <typename S>
  friend void MlpForwardMember(const MlpLayout&, const S*, MlpWorkspace<S>&, int64_t, ThreadTeam*, int);
  template <typename S>
  friend void MlpBackwardMember(const MlpLayout&, const S*, MlpWorkspace<S>&, int64_t, S*, bool, ThreadTeam*, int);

  int64_t max_batch_;
  std::vector<Matrix> activations_;           // [0] input, [l+1] output of layer l after its activation
  Matrix output_preactivation_;               // last layer before softplus
  std::vector<RowMatrix> effective_weights_;  // only for normalised layers
  std::vector<Vector> inverse_norms_;         // 1 / ||v_i|| per row, normalised layers
  Matrix gradient_a_, gradient_b_;            // ping-pong buffers of the backward pass
  Matrix output_grad_, input_grad_;
  RowMatrix weight_grad_scratch_;  // dL/dW before the weight-norm chain rule
};

// Forward over the first `batch` columns of ws.input(). With a team, every member must call the
// *Member variant with its index inside ThreadTeam::Run; the plain variants do that themselves.
template <typename Scalar>
void MlpForward(const MlpLayout& layout, const Scalar* params, MlpWorkspace<Scalar>& ws, int64_t batch,
                ThreadTeam* team = nullptr);
// Backward from ws.output_grad(): writes (not accumulates) d loss / d params into param_grads
// (skipped when null) and, when want_input_grad, d loss / d input into ws.input_grad().
template <typename Scalar>
void MlpBackward(const MlpLayout& layout, const Scalar* params, MlpWorkspace<Scalar>& ws, int64_t batch,
                 Scalar* param_grads, bool want_input_grad, ThreadTeam* team = nullptr);

template <typename Scalar>
void MlpForwardMember(const MlpLayout& layout, const Scalar* params, MlpWorkspace<Scalar>& ws, int64_t batch,
                      ThreadTeam* team, int member);
template <typename Scalar>
void MlpBackwardMember(const MlpLayout& layout, const Scalar* params, MlpWorkspace<Scalar>& ws, int64_t batch,
                       Scalar* param_grads, bool want_input_grad, ThreadTeam* team, int member);

// Mean absolute error over the first `batch` columns; writes its gradient (sign / count, 0 at
// ties, as PyTorch) into `grad`. Returns the loss in double.
template <typename Scalar>
double L1Loss(const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& output,
              const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& target, int64_t batch,
              Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>* grad);

// Sum of absolute errors over the first `batch` columns, in double, in column order; writes
// sign * grad_scale (0 at ties) into `grad`. L1Loss is this with grad_scale 1 / count, divided by
// count; a micro-batch of a larger batch passes that batch's 1 / count.
template <typename Scalar>
double L1LossSum(const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& output,
                 const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& target, int64_t batch,
                 Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>* grad, Scalar grad_scale);

// Folds weight normalisation into plain weights: a layout without normalised layers and its
// parameters (what the planner checkpoint stores).
MlpConfig FoldedConfig(const MlpConfig& config);
template <typename Scalar>
ParameterVector<Scalar> FoldWeightNorm(const MlpLayout& layout, const Scalar* params);

}  // namespace ngdf
