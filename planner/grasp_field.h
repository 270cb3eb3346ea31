// The planner's view of a trained grasp distance field: loads the exported checkpoint
// (schema "ngdf.model", read by field/model_file.h) and evaluates the 6 control-point distances and their
// gradient with respect to the network input (pose features first, then the latent).
//
// GraspField is constant and shared; each thread evaluates with its own GraspFieldEvaluator.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "core/enum_names.h"
#include "field/model_file.h"
#include "geometry/geometry.h"
#include "models/mlp.h"
#include "models/vn_encoder.h"

namespace ngdf {

// The exported file's root attributes (field/model_file.h owns the schema).
using GraspFieldInfo = ModelInfo;

// How the evaluator's one-pose pass (the planner's and the level set's call) multiplies by the
// hidden layers. The pass reads every weight of the network twice (forward and backward), so it is
// bound by reading them; the sparse passes read only the rows of units a ReLU left open (about half
// of them): the forward pass from a transposed copy of each layer's weights, the backward pass
// from the weights themselves, both as sums of rows over the open units in index order.
enum class FieldArithmetic : int8_t {
  kDense,       // Eigen's products over every unit (the results published before 2026-12-25)
  kSparse,      // float32 weights, closed units skipped: the same sums in another order
  kSparseBf16,  // weights rounded to bfloat16 (8 significant bits), sums in float32: half the bytes again
};
template <>
struct EnumTable<FieldArithmetic> {
  static constexpr std::pair<FieldArithmetic, const char*> kNames[] = {{FieldArithmetic::kDense, "dense"},
                                                                       {FieldArithmetic::kSparse, "sparse"},
                                                                       {FieldArithmetic::kSparseBf16, "sparse_bf16"}};
};

// One member's hidden and output layers (layers 1..L) laid out for the sparse passes.
struct SparseLayers {
  struct Layer {
    int64_t in = 0, out = 0;
    const float* bias = nullptr;
    std::vector<float> forward;           // kSparse: W^T (in x out, row-major)
    const float* backward = nullptr;      // kSparse: W (out x in, row-major), the member's own
    std::vector<uint16_t> forward_bf16;   // kSparseBf16: W^T rounded
    std::vector<uint16_t> backward_bf16;  // kSparseBf16: W rounded
  };
  std::vector<Layer> layers;
};

class GraspField {
 public:
  static GraspField Load(const std::filesystem::path& path);
  // An ensemble: the mean of the fields in `paths` (the first one's info and encoder). Every
  // file must have the same decoder shape, input encoding and frame, and the same encoder, so
  // one latent serves every member; a difference names the file and what differs.
  static GraspField LoadEnsemble(const std::vector<std::filesystem::path>& paths);
  GraspField(const MlpConfig& folded_config, ParameterVector<float> params, GraspFieldInfo info);
  explicit GraspField(ModelRecord record);

  const GraspFieldInfo& info() const { return info_; }
  const MlpLayout& layout() const { return layout_; }
  const float* params() const { return members_[0].data(); }
  // Decoders averaged by the evaluator: 1 for a single field; member 0 is params().
  int64_t members() const { return static_cast<int64_t>(members_.size()); }
  const float* member_params(int64_t member) const { return members_[size_t(member)].data(); }
  int64_t input_dim() const { return layout_.config().input_dim; }
  int64_t pose_features() const { return info_.pose_features(); }

  // The pose features of a wrist (hand base) pose given in the field's frame.
  void EncodeWristPose(const Eigen::Isometry3d& frame_from_wrist, float* features) const;

  // With the frozen encoder exported beside the decoder (latent: cached): the latent of a cloud
  // (N x 3, row-major, in its network frame: centred on its mean, world axes).
  bool has_encoder() const { return encoder_ != nullptr; }
  std::vector<float> Embed(const float* points, int64_t count) const;

  // The members' layers for a sparse arithmetic, made on first use (thread-safe; the field
  // stays constant to its users). Needs folded weights (an exported field).
  const std::vector<SparseLayers>& Sparse(FieldArithmetic arithmetic) const;

 private:
  MlpLayout layout_;
  std::vector<ParameterVector<float>> members_;
  GraspFieldInfo info_;
  std::shared_ptr<const VnEncoderLayout> encoder_;
  std::vector<float> encoder_params_;
  struct SparseCache {
    std::once_flag once[2];
    std::vector<SparseLayers> members[2];
  };
  std::shared_ptr<SparseCache> sparse_ = std::make_shared<SparseCache>();
};

class GraspFieldEvaluator {
 public:
  explicit GraspFieldEvaluator(const GraspField& field, int64_t max_batch = 1);

  // Every call returns the mean over the field's members (one unless an ensemble).
  // Distances (6 x n, column-major) for n inputs (input_dim x n, column-major).
  void Evaluate(const float* inputs, int64_t n, float* distances);
  // The mean of the 6 distances of one input, and its gradient with respect to the input.
  float MeanDistanceWithGradient(const float* input, float* input_gradient);

  // The planner's call: the latent stays fixed while the pose moves, so its share of the first
  // layer (W0[:, pose:] latent + b0) is computed once here...
  void SetLatent(const float* latent);
  // The one-pose pass's arithmetic (default kDense); the sparse ones need folded weights.
  void SetArithmetic(FieldArithmetic arithmetic);
  FieldArithmetic arithmetic() const { return arithmetic_; }
  // ...and each pose then costs the pose columns of the first layer plus the rest of the network.
  // Returns the mean distance; writes d mean / d pose features (pose_features() values).
  float MeanDistanceWithPoseGradient(const float* pose, float* pose_gradient);
  // The same for a wrist (hand base) pose in the field's frame: the mean distance, and its
  // gradient with respect to a left perturbation of that pose, frame_from_wrist' =
  // exp([v; w]) frame_from_wrist, as [d/dv; d/dw] (what a planner chains through its kinematics).
  double MeanDistanceWithWristGradient(const Eigen::Isometry3d& frame_from_wrist,
                                       Eigen::Matrix<double, 6, 1>* twist_gradient);
  // Each member's mean distance at a wrist pose (the ensemble's spread: its disagreement).
  std::vector<double> MemberDistances(const Eigen::Isometry3d& frame_from_wrist);
  // Both for n wrist poses in one pass over each member's weights (a one-pose pass is bound by
  // reading them, so n poses cost little more than one): distances (n) and twist gradients (n).
  // The values agree with the one-pose calls to float rounding (another summation order).
  void MeanDistancesWithWristGradients(const std::vector<Eigen::Isometry3d>& frame_from_wrists,
                                       std::vector<double>* distances,
                                       std::vector<Eigen::Matrix<double, 6, 1>>* twist_gradients);

 private:
  const GraspField& field_;
  MlpWorkspace<float> workspace_;
  // Layers 1..L as a network of their own over the same parameters (the layout repeats).
  std::unique_ptr<MlpLayout> rest_;
  std::unique_ptr<MlpWorkspace<float>> rest_workspace_;
  std::unique_ptr<MlpWorkspace<float>> batch_workspace_;  // the rest for several poses, grown on demand
  int64_t rest_offset_ = 0;
  std::vector<Eigen::VectorXf> latent_biases_;  // per member
  Eigen::VectorXf first_preactivation_, pose_vector_;
  Eigen::MatrixXf batch_preactivation_, batch_features_, batch_gradient_;
  // Layers 1..L for n <= 8 poses (hidden0: the first layer's ReLU output, first.out x n): the mean
  // distances (n) and d mean / d hidden0 (first.out x n). Weight norm folded only.
  void RestPass(const float* rest_params, int n, const float* hidden0, float* distances, float* hidden0_grad);
  std::vector<std::vector<float>> pass_activations_;
  std::vector<float> pass_grad_, pass_next_grad_;
  // The twist gradient of a wrist pose from the gradient of its pose features.
  Eigen::Matrix<double, 6, 1> TwistGradient(const float* features, const float* feature_gradient) const;
  bool have_latent_ = false;
  FieldArithmetic arithmetic_ = FieldArithmetic::kDense;
  // The sparse pass of one member from the first layer's pre-activation: the mean distance, and
  // d mean / d hidden0 (unmasked by the first ReLU, as RestPass).
  float SparsePass(const SparseLayers& member, const float* first_preactivation, float* hidden0_grad);
  std::vector<std::vector<int32_t>> open_;  // per layer input: the open units, in order
  std::vector<std::vector<float>> open_values_;
  std::vector<int32_t> output_rows_;
  std::vector<float> sparse_y_, sparse_dx_, sparse_dx_next_, sparse_coef_;
  Eigen::VectorXf sparse_hidden_grad_;
};

}  // namespace ngdf
