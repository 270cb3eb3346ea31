#include "planner/grasp_field.h"

#ifdef __AVX512F__
#include <immintrin.h>
#endif

#include <algorithm>
#include <cmath>
#include <cstring>

#include "core/error.h"
#include "io/hdf5_file.h"

namespace ngdf {

GraspField::GraspField(const MlpConfig& folded_config, ParameterVector<float> params, GraspFieldInfo info)
    : layout_(folded_config), info_(std::move(info)) {
  NGDF_CHECK(static_cast<int64_t>(params.size()) == layout_.parameter_count(), "parameter count mismatch");
  members_.push_back(std::move(params));
}

GraspField::GraspField(ModelRecord record)
    : GraspField(record.decoder, std::move(record.decoder_params), std::move(record.info)) {
  if (!record.encoder) return;
  encoder_ = std::make_shared<VnEncoderLayout>(*record.encoder);
  encoder_params_ = std::move(record.encoder_params);
}

// A model file is one a user names: libhdf5's own bugs contained (ReadUntrustedHdf5).
GraspField GraspField::Load(const std::filesystem::path& path) {
  return GraspField(ReadUntrustedHdf5(path, [&] { return ReadModelFile(path); }));
}

GraspField GraspField::LoadEnsemble(const std::vector<std::filesystem::path>& paths) {
  NGDF_CHECK_INPUT(!paths.empty(), "an ensemble needs at least one model file");
  GraspField field = Load(paths[0]);
  const GraspFieldInfo& a = field.info_;
  for (size_t i = 1; i < paths.size(); ++i) {
    GraspField other = Load(paths[i]);
    const GraspFieldInfo& b = other.info_;
    auto same = [&](bool condition, const char* what) {
      NGDF_CHECK_INPUT(condition, paths[i].string() << " cannot join an ensemble with " << paths[0].string() << ": "
                                                    << what << " differs");
    };
    const MlpConfig &ca = field.layout_.config(), &cb = other.layout_.config();
    same(ca.input_dim == cb.input_dim && ca.hidden_width == cb.hidden_width && ca.hidden_layers == cb.hidden_layers &&
             ca.output_dim == cb.output_dim,
         "the decoder's shape");
    same(a.frame == b.frame, "frame");
    same(a.cloud_axes == b.cloud_axes && a.axis_readout == b.axis_readout, "cloud_axes (or its fitted readout)");
    same(a.held_out_clouds == b.held_out_clouds, "held_out_clouds");
    same(a.latent == b.latent && a.latent_dim == b.latent_dim, "the latent");
    same(a.rotation_encoding == b.rotation_encoding, "rotation_encoding");
    same(a.tip_offset_m == b.tip_offset_m, "tip_offset_m");
    same((field.encoder_ == nullptr) == (other.encoder_ == nullptr) && field.encoder_params_ == other.encoder_params_,
         "the encoder (members must share one, so that one latent serves all)");
    field.members_.push_back(std::move(other.members_[0]));
  }
  return field;
}

std::vector<float> GraspField::Embed(const float* points, int64_t count) const {
  NGDF_CHECK_INPUT(encoder_, "this model has no encoder (trained with latent: " << EnumName(info_.latent) << ")");
  VnEncoderWorkspace<float> workspace;
  std::vector<float> latent(size_t(encoder_->config().latent_dim()));
  VnEncodeInference(*encoder_, encoder_params_.data(), points, count, workspace, latent.data());
  return latent;
}

void GraspField::EncodeWristPose(const Eigen::Isometry3d& frame_from_wrist, float* features) const {
  const Eigen::Isometry3d frame_from_tip = frame_from_wrist * Translation(Eigen::Vector3d(0, 0, info_.tip_offset_m));
  for (int k = 0; k < 3; ++k) features[k] = static_cast<float>(frame_from_tip.translation()[k]);
  double encoded[6];
  EncodeRotation(frame_from_tip.linear(), info_.rotation_encoding, encoded);
  for (int k = 0; k < EncodingSize(info_.rotation_encoding); ++k) features[3 + k] = static_cast<float>(encoded[k]);
}

namespace {

// The small-batch products of the planner's batched pass: each weight row is read once for all
// n <= kMaxPassBatch columns (a one-pose pass is bound by reading the weights; Eigen's GEMM
// would pack the whole matrix per call). Columns are contiguous: column j of x at x + j * in.
constexpr int kMaxPassBatch = 8;

// y (out x n) = W (out x in, row-major) x (in x n) + b.
template <int N>
void RowsTimesColumns(const float* w, const float* b, int64_t out, int64_t in, const float* x, float* y) {
  for (int64_t i = 0; i < out; ++i) {
    const float* row = w + i * in;
    float sum[N];
    int64_t k = 0;
#ifdef __AVX512F__
    __m512 acc[N];
    for (int j = 0; j < N; ++j) acc[j] = _mm512_setzero_ps();
    for (; k + 16 <= in; k += 16) {
      const __m512 wv = _mm512_loadu_ps(row + k);
      for (int j = 0; j < N; ++j) acc[j] = _mm512_fmadd_ps(wv, _mm512_loadu_ps(x + j * in + k), acc[j]);
    }
    for (int j = 0; j < N; ++j) sum[j] = _mm512_reduce_add_ps(acc[j]);
#else
    for (int j = 0; j < N; ++j) sum[j] = 0.0f;
#endif
    for (; k < in; ++k)
      for (int j = 0; j < N; ++j) sum[j] += row[k] * x[j * in + k];
    for (int j = 0; j < N; ++j) y[j * out + i] = sum[j] + b[i];
  }
}

// dx (in x n) = W^T (in x out) dy (out x n); rows whose n coefficients are all zero (a ReLU's
// closed units) are skipped.
template <int N>
void TransposedTimesColumns(const float* w, int64_t out, int64_t in, const float* dy, float* dx) {
  std::fill_n(dx, N * in, 0.0f);
  for (int64_t i = 0; i < out; ++i) {
    float c[N];
    bool any = false;
    for (int j = 0; j < N; ++j) {
      c[j] = dy[j * out + i];
      any = any || c[j] != 0.0f;
    }
    if (!any) continue;
    const float* row = w + i * in;
    int64_t k = 0;
#ifdef __AVX512F__
    __m512 cv[N];
    for (int j = 0; j < N; ++j) cv[j] = _mm512_set1_ps(c[j]);
    for (; k + 16 <= in; k += 16) {
      const __m512 wv = _mm512_loadu_ps(row + k);
      for (int j = 0; j < N; ++j)
        _mm512_storeu_ps(dx + j * in + k, _mm512_fmadd_ps(wv, cv[j], _mm512_loadu_ps(dx + j * in + k)));
    }
#endif
    for (; k < in; ++k)
      for (int j = 0; j < N; ++j) dx[j * in + k] += row[k] * c[j];
  }
}

template <int N>
void DispatchForward(int n, const float* w, const float* b, int64_t out, int64_t in, const float* x, float* y) {
  if constexpr (N > 1) {
    if (n < N) return DispatchForward<N - 1>(n, w, b, out, in, x, y);
  }
  RowsTimesColumns<N>(w, b, out, in, x, y);
}
template <int N>
void DispatchBackward(int n, const float* w, int64_t out, int64_t in, const float* dy, float* dx) {
  if constexpr (N > 1) {
    if (n < N) return DispatchBackward<N - 1>(n, w, out, in, dy, dx);
  }
  TransposedTimesColumns<N>(w, out, in, dy, dx);
}

inline float Bf16ToFloat(uint16_t v) {
  const uint32_t bits = uint32_t(v) << 16;
  float f;
  std::memcpy(&f, &bits, sizeof f);
  return f;
}
inline float ToFloat(float v) { return v; }
inline float ToFloat(uint16_t v) { return Bf16ToFloat(v); }
#ifdef __AVX512F__
inline __m512 Load16(const float* p) { return _mm512_loadu_ps(p); }
inline __m512 Load16(const uint16_t* p) {
  const __m256i half = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p));
  return _mm512_castsi512_ps(_mm512_slli_epi32(_mm512_cvtepu16_epi32(half), 16));
}
#endif

// acc (width) += sum over r < count of coef[r] * row rows[r] of m (row-major, float or bfloat16),
// each column summed in the order of `rows` with one fused multiply-add per term, so the vector
// and scalar paths give the same numbers. (Splitting the columns between the two cores, one
// fork-join per layer, was measured 2026-12-25: 1.14x for float32 weights and slower for bfloat16
// ones, so the passes run on the caller's thread.)
template <typename T>
void AccumulateRows(const T* m, int64_t width, const int32_t* rows, const float* coef, int64_t count, float* acc) {
  int64_t c = 0;
#ifdef __AVX512F__
  constexpr int kTile = 16;      // 16 accumulators of 16 floats: 256 columns per sweep over the rows
  constexpr int64_t kAhead = 8;  // rows (measured 2026-12-25: 4-8 ahead 15-20% faster than none)
  for (; c + 16 * kTile <= width; c += 16 * kTile) {
    __m512 a[kTile];
    for (int t = 0; t < kTile; ++t) a[t] = _mm512_loadu_ps(acc + c + 16 * t);
    for (int64_t r = 0; r < count; ++r) {
      const T* row = m + int64_t(rows[r]) * width + c;
      if (r + kAhead < count) {  // the open rows are irregular: fetch the one kAhead on ahead
        const char* next = reinterpret_cast<const char*>(m + int64_t(rows[r + kAhead]) * width + c);
        for (size_t b = 0; b < 16 * kTile * sizeof(T); b += 64) _mm_prefetch(next + b, _MM_HINT_T0);
      }
      const __m512 s = _mm512_set1_ps(coef[r]);
      for (int t = 0; t < kTile; ++t) a[t] = _mm512_fmadd_ps(Load16(row + 16 * t), s, a[t]);
    }
    for (int t = 0; t < kTile; ++t) _mm512_storeu_ps(acc + c + 16 * t, a[t]);
  }
  for (; c + 16 <= width; c += 16) {
    __m512 a = _mm512_loadu_ps(acc + c);
    for (int64_t r = 0; r < count; ++r)
      a = _mm512_fmadd_ps(Load16(m + int64_t(rows[r]) * width + c), _mm512_set1_ps(coef[r]), a);
    _mm512_storeu_ps(acc + c, a);
  }
#endif
  for (; c < width; ++c) {
    float sum = acc[c];
    for (int64_t r = 0; r < count; ++r) sum = std::fma(ToFloat(m[int64_t(rows[r]) * width + c]), coef[r], sum);
    acc[c] = sum;
  }
}

// Round to the nearest bfloat16, ties to even.
uint16_t FloatToBf16(float f) {
  uint32_t bits;
  std::memcpy(&bits, &f, sizeof bits);
  bits += 0x7FFFu + ((bits >> 16) & 1u);
  return uint16_t(bits >> 16);
}

}  // namespace

const std::vector<SparseLayers>& GraspField::Sparse(FieldArithmetic arithmetic) const {
  NGDF_CHECK(arithmetic != FieldArithmetic::kDense, "the dense arithmetic has no sparse layers");
  const int which = arithmetic == FieldArithmetic::kSparse ? 0 : 1;
  std::call_once(sparse_->once[which], [&] {
    const std::vector<LinearSlot>& slots = layout_.layers();
    for (const ParameterVector<float>& params : members_) {
      SparseLayers member;
      for (size_t l = 1; l < slots.size(); ++l) {
        const LinearSlot& slot = slots[l];
        NGDF_CHECK_INPUT(!slot.weight_norm, "the field arithmetic " << EnumName(arithmetic)
                                                                    << " needs folded weights (an exported field)");
        SparseLayers::Layer layer;
        layer.in = slot.in;
        layer.out = slot.out;
        layer.bias = params.data() + slot.bias;
        const float* w = params.data() + slot.weight;  // out x in, row-major
        if (which == 0) {
          layer.backward = w;
          layer.forward.resize(size_t(slot.in * slot.out));
          for (int64_t i = 0; i < slot.out; ++i)
            for (int64_t k = 0; k < slot.in; ++k) layer.forward[size_t(k * slot.out + i)] = w[i * slot.in + k];
        } else {
          layer.forward_bf16.resize(size_t(slot.in * slot.out));
          layer.backward_bf16.resize(size_t(slot.in * slot.out));
          for (int64_t i = 0; i < slot.out; ++i)
            for (int64_t k = 0; k < slot.in; ++k) {
              const uint16_t v = FloatToBf16(w[i * slot.in + k]);
              layer.forward_bf16[size_t(k * slot.out + i)] = v;
              layer.backward_bf16[size_t(i * slot.in + k)] = v;
            }
        }
        member.layers.push_back(std::move(layer));
      }
      sparse_->members[which].push_back(std::move(member));
    }
  });
  return sparse_->members[which];
}

GraspFieldEvaluator::GraspFieldEvaluator(const GraspField& field, int64_t max_batch)
    : field_(field), workspace_(field.layout(), max_batch) {
  const MlpConfig& config = field.layout().config();
  if (config.hidden_layers >= 1) {
    MlpConfig rest = config;
    rest.input_dim = config.hidden_width;
    rest.hidden_layers = config.hidden_layers - 1;
    rest_ = std::make_unique<MlpLayout>(rest);
    rest_workspace_ = std::make_unique<MlpWorkspace<float>>(*rest_, 1);
    rest_offset_ = field.layout().layers()[1].weight;
    NGDF_CHECK(rest_offset_ + rest_->parameter_count() <= field.layout().parameter_count(), "layout mismatch");
  }
}

void GraspFieldEvaluator::SetLatent(const float* latent) {
  NGDF_CHECK(rest_, "the pose-gradient path needs at least one hidden layer");
  const LinearSlot& first = field_.layout().layers()[0];
  const int64_t pose = field_.pose_features(), latent_dim = first.in - pose;
  // Copied into aligned storage so the result does not depend on where the caller's array lives.
  const Eigen::VectorXf latent_vector = Eigen::Map<const Eigen::VectorXf>(latent, latent_dim);
  latent_biases_.resize(size_t(field_.members()));
  for (int64_t m = 0; m < field_.members(); ++m) {
    const float* params = field_.member_params(m);
    const Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> weight(
        params + first.weight, first.out, first.in);
    Eigen::VectorXf& bias = latent_biases_[size_t(m)];
    bias = Eigen::Map<const Eigen::VectorXf>(params + first.bias, first.out);
    if (latent_dim > 0) bias.noalias() += weight.rightCols(latent_dim) * latent_vector;
  }
  have_latent_ = true;
}

void GraspFieldEvaluator::SetArithmetic(FieldArithmetic arithmetic) {
  if (arithmetic != FieldArithmetic::kDense) (void)field_.Sparse(arithmetic);  // made now, and checked
  arithmetic_ = arithmetic;
}

float GraspFieldEvaluator::SparsePass(const SparseLayers& member, const float* first_preactivation,
                                      float* hidden0_grad) {
  const std::vector<SparseLayers::Layer>& layers = member.layers;
  const bool bf16 = arithmetic_ == FieldArithmetic::kSparseBf16;
  const size_t count = layers.size();
  open_.resize(count);
  open_values_.resize(count);
  auto gather_open = [&](const float* values, int64_t n, size_t l) {
    open_[l].clear();
    open_values_[l].clear();
    for (int64_t i = 0; i < n; ++i)
      if (values[i] > 0.0f) {
        open_[l].push_back(int32_t(i));
        open_values_[l].push_back(values[i]);
      }
  };
  gather_open(first_preactivation, layers[0].in, 0);
  for (size_t l = 0; l < count; ++l) {
    const SparseLayers::Layer& layer = layers[l];
    sparse_y_.assign(layer.bias, layer.bias + layer.out);
    const int64_t n = int64_t(open_[l].size());
    if (bf16)
      AccumulateRows(layer.forward_bf16.data(), layer.out, open_[l].data(), open_values_[l].data(), n,
                     sparse_y_.data());
    else
      AccumulateRows(layer.forward.data(), layer.out, open_[l].data(), open_values_[l].data(), n, sparse_y_.data());
    if (l + 1 < count) gather_open(sparse_y_.data(), layer.out, l + 1);
  }
  // The output: softplus (or none) of the last layer, its mean; d mean / d pre-activation.
  const SparseLayers::Layer& last = layers.back();
  const bool softplus = rest_->config().output_activation == OutputActivation::kSoftplus;
  std::vector<int32_t>& rows = output_rows_;  // every output has a gradient
  rows.resize(size_t(last.out));
  sparse_coef_.resize(size_t(last.out));
  float sum = 0;
  for (int64_t i = 0; i < last.out; ++i) {
    const float z = sparse_y_[size_t(i)];
    sum += softplus ? Softplus(z) : z;
    rows[size_t(i)] = int32_t(i);
    sparse_coef_[size_t(i)] = (softplus ? SoftplusDerivative(z) : 1.0f) / float(last.out);
  }
  for (size_t l = count; l-- > 0;) {
    const SparseLayers::Layer& layer = layers[l];
    // Rows: the layer's outputs with a gradient (every output of the last layer; the open units of
    // a hidden one, whose gradient is the next layer's input gradient at them).
    const std::vector<int32_t>& out_rows = l + 1 == count ? rows : open_[l + 1];
    if (l + 1 < count) {
      sparse_coef_.resize(out_rows.size());
      for (size_t r = 0; r < out_rows.size(); ++r) sparse_coef_[r] = sparse_dx_[size_t(out_rows[r])];
    }
    sparse_dx_next_.assign(size_t(layer.in), 0.0f);
    float* dx = sparse_dx_next_.data();
    const int64_t n = int64_t(out_rows.size());
    if (bf16)
      AccumulateRows(layer.backward_bf16.data(), layer.in, out_rows.data(), sparse_coef_.data(), n, dx);
    else
      AccumulateRows(layer.backward, layer.in, out_rows.data(), sparse_coef_.data(), n, dx);
    sparse_dx_.swap(sparse_dx_next_);
  }
  std::copy(sparse_dx_.begin(), sparse_dx_.end(), hidden0_grad);
  return sum / float(last.out);
}

float GraspFieldEvaluator::MeanDistanceWithPoseGradient(const float* pose, float* pose_gradient) {
  NGDF_CHECK(have_latent_, "call SetLatent before MeanDistanceWithPoseGradient");
  const LinearSlot& first = field_.layout().layers()[0];
  const int64_t features = field_.pose_features();
  pose_vector_ = Eigen::Map<const Eigen::VectorXf>(pose, features);
  const Eigen::VectorXf& pose_vector = pose_vector_;
  Eigen::Map<Eigen::VectorXf> gradient(pose_gradient, features);
  gradient.setZero();
  float distance = 0;
  for (int64_t m = 0; m < field_.members(); ++m) {
    const float* params = field_.member_params(m);
    const Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> weight(
        params + first.weight, first.out, first.in);
    first_preactivation_.noalias() = weight.leftCols(features) * pose_vector;
    first_preactivation_ += latent_biases_[size_t(m)];
    const float* hidden_grad = nullptr;
    if (arithmetic_ == FieldArithmetic::kDense) {
      rest_workspace_->input().col(0) = first_preactivation_.cwiseMax(0.0f);
      const float* rest_params = params + rest_offset_;
      MlpForward(*rest_, rest_params, *rest_workspace_, 1);
      rest_workspace_->output_grad().col(0).setConstant(1.0f / float(rest_->config().output_dim));
      MlpBackward<float>(*rest_, rest_params, *rest_workspace_, 1, nullptr, true);
      hidden_grad = rest_workspace_->input_grad().col(0).data();
      distance += rest_workspace_->output().col(0).mean();
    } else {
      sparse_hidden_grad_.resize(first.out);
      distance +=
          SparsePass(field_.Sparse(arithmetic_)[size_t(m)], first_preactivation_.data(), sparse_hidden_grad_.data());
      hidden_grad = sparse_hidden_grad_.data();
    }
    const Eigen::VectorXf masked = (first_preactivation_.array() > 0.0f)
                                       .select(Eigen::Map<const Eigen::VectorXf>(hidden_grad, first.out).array(), 0.0f)
                                       .matrix();
    gradient.noalias() += weight.leftCols(features).transpose() * masked;
  }
  const float scale = 1.0f / float(field_.members());
  gradient *= scale;
  return distance * scale;
}

Eigen::Matrix<double, 6, 1> GraspFieldEvaluator::TwistGradient(const float* features,
                                                               const float* feature_gradient) const {
  const Eigen::Vector3d tip(features[0], features[1], features[2]);
  const Eigen::Vector3d position_gradient(feature_gradient[0], feature_gradient[1], feature_gradient[2]);
  // A left turn w moves the tip by w x tip and turns the rotation: R' = (I + [w]x) R.
  Eigen::Vector3d turn_gradient = tip.cross(position_gradient);
  if (field_.info().rotation_encoding == RotationEncoding::kTwoColumn) {
    // Features: columns c0, c1 of R; dc = w x c, so g . dc = w . (c x g).
    for (int column = 0; column < 2; ++column) {
      const Eigen::Vector3d c(features[3 + 3 * column], features[4 + 3 * column], features[5 + 3 * column]);
      const Eigen::Vector3d g(feature_gradient[3 + 3 * column], feature_gradient[4 + 3 * column],
                              feature_gradient[5 + 3 * column]);
      turn_gradient += c.cross(g);
    }
  } else {
    // Features: the quaternion (w, v) as fed; (1, w/2) * q changes it by (-(w . v) / 2, (s w + w x v) / 2).
    const double s = features[3], gs = feature_gradient[3];
    const Eigen::Vector3d v(features[4], features[5], features[6]);
    const Eigen::Vector3d gv(feature_gradient[4], feature_gradient[5], feature_gradient[6]);
    turn_gradient += 0.5 * (s * gv - gs * v + v.cross(gv));
  }
  Eigen::Matrix<double, 6, 1> twist;
  twist.head<3>() = position_gradient;
  twist.tail<3>() = turn_gradient;
  return twist;
}

std::vector<double> GraspFieldEvaluator::MemberDistances(const Eigen::Isometry3d& frame_from_wrist) {
  NGDF_CHECK(have_latent_, "call SetLatent before MemberDistances");
  float features[9];
  field_.EncodeWristPose(frame_from_wrist, features);
  const LinearSlot& first = field_.layout().layers()[0];
  const int64_t count = field_.pose_features();
  const Eigen::Map<const Eigen::VectorXf> pose(features, count);
  std::vector<double> out;
  for (int64_t m = 0; m < field_.members(); ++m) {
    const float* params = field_.member_params(m);
    const Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> weight(
        params + first.weight, first.out, first.in);
    first_preactivation_.noalias() = weight.leftCols(count) * pose;
    first_preactivation_ += latent_biases_[size_t(m)];
    rest_workspace_->input().col(0) = first_preactivation_.cwiseMax(0.0f);
    MlpForward(*rest_, params + rest_offset_, *rest_workspace_, 1);
    out.push_back(double(rest_workspace_->output().col(0).mean()));
  }
  return out;
}

double GraspFieldEvaluator::MeanDistanceWithWristGradient(const Eigen::Isometry3d& frame_from_wrist,
                                                          Eigen::Matrix<double, 6, 1>* twist_gradient) {
  float features[9], feature_gradient[9];
  field_.EncodeWristPose(frame_from_wrist, features);
  const double distance = MeanDistanceWithPoseGradient(features, feature_gradient);
  if (twist_gradient) *twist_gradient = TwistGradient(features, feature_gradient);
  return distance;
}

void GraspFieldEvaluator::RestPass(const float* rest_params, int n, const float* hidden0, float* distances,
                                   float* hidden0_grad) {
  const std::vector<LinearSlot>& layers = rest_->layers();
  const int last = int(layers.size()) - 1;
  pass_activations_.resize(layers.size() + 1);
  pass_activations_[0].assign(hidden0, hidden0 + layers[0].in * n);
  for (int l = 0; l <= last; ++l) {
    const LinearSlot& slot = layers[size_t(l)];
    std::vector<float>& y = pass_activations_[size_t(l + 1)];
    y.resize(size_t(slot.out * n));
    DispatchForward<kMaxPassBatch>(n, rest_params + slot.weight, rest_params + slot.bias, slot.out, slot.in,
                                   pass_activations_[size_t(l)].data(), y.data());
    if (l < last)
      for (float& v : y) v = std::max(v, 0.0f);
  }
  // The output: softplus (or none) of the last layer, its mean; d mean / d pre-activation.
  const LinearSlot& out = layers[size_t(last)];
  const std::vector<float>& o = pass_activations_[size_t(last + 1)];
  const bool softplus = rest_->config().output_activation == OutputActivation::kSoftplus;
  pass_grad_.resize(size_t(out.out * n));
  for (int j = 0; j < n; ++j) {
    float sum = 0;
    for (int64_t i = 0; i < out.out; ++i) {
      const float z = o[size_t(j * out.out + i)];
      sum += softplus ? Softplus(z) : z;
      pass_grad_[size_t(j * out.out + i)] = (softplus ? SoftplusDerivative(z) : 1.0f) / float(out.out);
    }
    distances[j] = sum / float(out.out);
  }
  for (int l = last; l >= 0; --l) {
    const LinearSlot& slot = layers[size_t(l)];
    pass_next_grad_.resize(size_t(slot.in * n));
    DispatchBackward<kMaxPassBatch>(n, rest_params + slot.weight, slot.out, slot.in, pass_grad_.data(),
                                    pass_next_grad_.data());
    // Through the ReLU that made this layer's input (l > 0; layer 0's input is hidden0, masked
    // by the caller).
    if (l > 0) {
      const std::vector<float>& h = pass_activations_[size_t(l)];
      for (size_t i = 0; i < pass_next_grad_.size(); ++i)
        if (!(h[i] > 0.0f)) pass_next_grad_[i] = 0.0f;
    }
    std::swap(pass_grad_, pass_next_grad_);
  }
  std::copy(pass_grad_.begin(), pass_grad_.end(), hidden0_grad);
}

void GraspFieldEvaluator::MeanDistancesWithWristGradients(const std::vector<Eigen::Isometry3d>& frame_from_wrists,
                                                          std::vector<double>* distances,
                                                          std::vector<Eigen::Matrix<double, 6, 1>>* twist_gradients) {
  NGDF_CHECK(have_latent_, "call SetLatent before MeanDistancesWithWristGradients");
  const int64_t n = int64_t(frame_from_wrists.size());
  distances->assign(size_t(n), 0.0);
  twist_gradients->resize(size_t(n));
  if (n == 0) return;
  if (arithmetic_ != FieldArithmetic::kDense) {
    // The sparse pass's open units differ from pose to pose: one pass each.
    for (int64_t i = 0; i < n; ++i)
      (*distances)[size_t(i)] =
          MeanDistanceWithWristGradient(frame_from_wrists[size_t(i)], &(*twist_gradients)[size_t(i)]);
    return;
  }
  bool folded = true;
  for (const LinearSlot& slot : rest_->layers()) folded = folded && !slot.weight_norm;
  const LinearSlot& first = field_.layout().layers()[0];
  const int64_t features = field_.pose_features();
  batch_features_.resize(features, n);
  for (int64_t i = 0; i < n; ++i) field_.EncodeWristPose(frame_from_wrists[size_t(i)], batch_features_.col(i).data());
  batch_gradient_.setZero(features, n);
  Eigen::VectorXf sum = Eigen::VectorXf::Zero(n);
  const int64_t outputs = rest_->config().output_dim;
  if (!folded && (!batch_workspace_ || batch_workspace_->max_batch() < n))
    batch_workspace_ = std::make_unique<MlpWorkspace<float>>(*rest_, n);
  for (int64_t m = 0; m < field_.members(); ++m) {
    const float* params = field_.member_params(m);
    const Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> weight(
        params + first.weight, first.out, first.in);
    batch_preactivation_.noalias() = weight.leftCols(features) * batch_features_;
    batch_preactivation_.colwise() += latent_biases_[size_t(m)];
    const float* rest_params = params + rest_offset_;
    Eigen::MatrixXf hidden_grad(first.out, n);
    if (folded) {
      // The hand-blocked pass, kMaxPassBatch poses at a time.
      const Eigen::MatrixXf hidden = batch_preactivation_.cwiseMax(0.0f);
      std::vector<float> part(kMaxPassBatch);
      for (int64_t begin = 0; begin < n; begin += kMaxPassBatch) {
        const int count = int(std::min<int64_t>(kMaxPassBatch, n - begin));
        RestPass(rest_params, count, hidden.col(begin).data(), part.data(), hidden_grad.col(begin).data());
        for (int j = 0; j < count; ++j) sum[begin + j] += part[size_t(j)];
      }
    } else {
      MlpWorkspace<float>& ws = *batch_workspace_;
      ws.input().leftCols(n) = batch_preactivation_.cwiseMax(0.0f);
      MlpForward(*rest_, rest_params, ws, n);
      ws.output_grad().leftCols(n).setConstant(1.0f / float(outputs));
      MlpBackward<float>(*rest_, rest_params, ws, n, nullptr, true);
      hidden_grad = ws.input_grad().leftCols(n);
      sum += ws.output().leftCols(n).colwise().mean().transpose();
    }
    const Eigen::MatrixXf masked = (batch_preactivation_.array() > 0.0f).select(hidden_grad.array(), 0.0f).matrix();
    batch_gradient_.noalias() += weight.leftCols(features).transpose() * masked;
  }
  const float scale = 1.0f / float(field_.members());
  batch_gradient_ *= scale;
  for (int64_t i = 0; i < n; ++i) {
    (*distances)[size_t(i)] = double(sum[i] * scale);
    (*twist_gradients)[size_t(i)] = TwistGradient(batch_features_.col(i).data(), batch_gradient_.col(i).data());
  }
}

void GraspFieldEvaluator::Evaluate(const float* inputs, int64_t n, float* distances) {
  const int64_t dim = field_.input_dim();
  const int64_t chunk_max = workspace_.max_batch();
  const float scale = 1.0f / float(field_.members());
  for (int64_t begin = 0; begin < n; begin += chunk_max) {
    const int64_t count = std::min(chunk_max, n - begin);
    float* out = distances + begin * 6;
    std::fill_n(out, count * 6, 0.0f);
    for (int64_t m = 0; m < field_.members(); ++m) {
      std::copy_n(inputs + begin * dim, count * dim, workspace_.input().data());
      MlpForward(field_.layout(), field_.member_params(m), workspace_, count);
      const float* member = workspace_.output().data();
      for (int64_t i = 0; i < count * 6; ++i) out[i] += member[i];
    }
    for (int64_t i = 0; i < count * 6; ++i) out[i] *= scale;
  }
}

float GraspFieldEvaluator::MeanDistanceWithGradient(const float* input, float* input_gradient) {
  const int64_t dim = field_.input_dim();
  const float scale = 1.0f / float(field_.members());
  std::fill_n(input_gradient, dim, 0.0f);
  float distance = 0;
  for (int64_t m = 0; m < field_.members(); ++m) {
    std::copy_n(input, dim, workspace_.input().data());
    MlpForward(field_.layout(), field_.member_params(m), workspace_, 1);
    workspace_.output_grad().col(0).setConstant(1.0f / 6.0f);
    MlpBackward<float>(field_.layout(), field_.member_params(m), workspace_, 1, nullptr, true);
    const float* member = workspace_.input_grad().data();
    for (int64_t i = 0; i < dim; ++i) input_gradient[i] += member[i];
    distance += workspace_.output().col(0).head(6).mean();
  }
  for (int64_t i = 0; i < dim; ++i) input_gradient[i] *= scale;
  return distance * scale;
}

}  // namespace ngdf
