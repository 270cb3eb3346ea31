// Occupancy pretraining of the VN encoder (NDF's recipe, ngdf-facts section 5.1): each sample is
// one rendered cloud of an object and `points_per_sample` of the object's labelled occupancy
// points, both in that cloud's network frame; the encoder's latent feeds the occupancy decoder;
// binary cross-entropy; Adam. Samples of a batch are split over the thread team (data parallel:
// each member its own caches and gradient buffer, summed in a fixed order), so a fixed thread
// count gives the same bytes. Batches are a function of (seed, step): resuming needs no RNG state.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/enum_names.h"
#include "distributed/communicator.h"
#include "io/clouds_file.h"
#include "io/occupancy_file.h"
#include "models/adam.h"
#include "models/mlp.h"
#include "models/occupancy_decoder.h"
#include "models/thread_team.h"
#include "models/vn_encoder.h"

namespace ngdf {

struct PretrainObject {
  std::string id;
  OccupancyRecord occupancy;
  std::vector<CloudSample> clouds;
};

// The frame head: two SO(3)-equivariant directions read linearly from the latent's 3-vectors,
// v_k = sum_c w_kc z_c (k = 0 names the object's z axis, k = 1 its x axis: a mug's handle side),
// so that turning the cloud turns them. Trained beside the occupancy with the loss
// 1 - cos(v_0, z) for every object and 1 - cos(v_1, x) for the categories whose turn about z is
// fixed (frame_turn_categories: a surface of revolution fixes only its axis). Its parameters
// (2 x latent_channels) follow the decoder's.
struct FrameHeadTargets {
  Eigen::Vector3f z = Eigen::Vector3f::Zero(), x = Eigen::Vector3f::Zero();  // in the network frame
  bool has_z = false, has_x = false;
};
inline int64_t FrameHeadParameterCount(const VnEncoderConfig& encoder) { return 2 * encoder.latent_channels; }
// The loss of one latent (0 when the targets are empty); accumulates `scale` times its gradients
// into w_grad (2C) and latent_grad (3C) when they are not null.
double FrameHeadLoss(const float* w, int64_t channels, const float* latent, const FrameHeadTargets& targets,
                     double scale, float* w_grad, float* latent_grad);
// The two directions (unnormalised) of a latent.
std::pair<Eigen::Vector3f, Eigen::Vector3f> FrameHeadDirections(const float* w, int64_t channels, const float* latent);
// The object's axes in a cloud's network frame (world axes), the frame head's targets: z always,
// x for an object whose category (the id up to its first '_') is one of `turn_categories`.
FrameHeadTargets FrameTargetsOf(const std::string& object_id, const CloudSample& cloud,
                                const std::vector<std::string>& turn_categories);

// The encoder's matrix products in training: float, or bfloat16 inputs with float sums
// (models/bf16_products.h). bfloat16 runs the encoder faster but its gradients differ from
// double's by 0.4-31% per tensor once the weights leave their initialisation (float: 1e-5;
// docs/experiments/encoder.md, "Shape encoder"), so float stays the default.
enum class EncoderProducts { kFloat32, kBfloat16 };
template <>
struct EnumTable<EncoderProducts> {
  static constexpr std::pair<EncoderProducts, const char*> kNames[] = {{EncoderProducts::kFloat32, "float32"},
                                                                       {EncoderProducts::kBfloat16, "bfloat16"}};
};

struct PretrainOptions {
  int64_t batch_size = 16;  // NDF's
  int64_t steps = 0;        // 0 = epochs x (training samples / batch_size)
  double epochs = 1.0;
  double learning_rate = 1e-4;
  LearningRateSchedule learning_rate_schedule = LearningRateSchedule::kConstant;
  int64_t points_per_sample = 1500;  // occupancy points per cloud (NDF: 1500)
  int64_t clouds_per_object = 0;     // clouds used per object; 0 = all
  double held_out_fraction = 0.1;    // objects kept for validation (NDF: 90/10)
  int64_t validation_clouds = 2;     // clouds per held-out object in a validation pass
  int64_t checkpoint_every = 200;
  int64_t log_every = 10;
  int64_t validate_every = 0;  // 0 = once per epoch and at the end
  EncoderProducts encoder_products = EncoderProducts::kFloat32;
  int64_t validation_points = 0;  // labelled points per evaluated cloud; 0 = all of the object's
  int64_t train_iou_objects = 8;  // training objects whose first cloud gives the training IoU
  // 0 (off) by default: the encoders of the recipes before 0.2.0 are rank 1 by the time they end
  // (docs/experiments/encoder.md, "Shape encoder"), and their results must stay reproducible.
  int64_t collapse_check_step = 0;  // from this step on, an evaluation whose latent collapsed stops the run
  double collapse_floor = 0.01;     // collapsed: the mean second eigenvalue fraction below this
  double frame_loss_weight = 0;     // the frame head's loss beside the BCE; 0 = no frame head
  std::vector<std::string> frame_turn_categories{"Mug"};  // categories whose x axis the head learns

  template <class V>
  void Visit(V& v) {
    v("batch_size", batch_size, "clouds per optimiser step");
    v("steps", steps, "total optimiser steps; 0 = epochs x (training clouds / batch_size)");
    v("epochs", epochs, "passes over the training clouds when steps is 0");
    v("learning_rate", learning_rate, "Adam learning rate");
    v("learning_rate_schedule", learning_rate_schedule,
      "constant (NDF's) or cosine (half a cosine from learning_rate at the first step to 0 after the last)");
    v("points_per_sample", points_per_sample, "occupancy points per cloud and step");
    v("clouds_per_object", clouds_per_object, "rendered clouds used per object; 0 = all");
    v("held_out_fraction", held_out_fraction, "fraction of objects held out for the validation IoU");
    v("validation_clouds", validation_clouds, "clouds per held-out object in a validation pass");
    v("checkpoint_every", checkpoint_every, "steps between resumable checkpoints");
    v("log_every", log_every, "steps per row of the loss log");
    v("validate_every", validate_every, "steps between validation passes; 0 = once per epoch");
    v("encoder_products", encoder_products,
      "the encoder's training products: float32, or bfloat16 (faster; gradients up to 31% off, "
      "docs/experiments/encoder.md)");
    v("validation_points", validation_points,
      "labelled points per evaluated cloud (the first ones of the object's occupancy file); 0 = all");
    v("train_iou_objects", train_iou_objects,
      "training objects (spread evenly over them) whose first cloud gives the training-object IoU; 0 = none");
    v("collapse_check_step", collapse_check_step,
      "from this step on, an evaluation whose held-out latents' mean second eigenvalue fraction is below "
      "collapse_floor stops the run with an error; 0 = never (the default: the encoders of earlier recipes end rank "
      "1)");
    v("collapse_floor", collapse_floor, "the second eigenvalue fraction below which the latent counts as collapsed");
    v("frame_loss_weight", frame_loss_weight,
      "weight of the frame head's loss (1 - cos of its two equivariant directions against the object's z and x "
      "axes) beside the occupancy BCE; 0 = no frame head");
    v("frame_turn_categories", frame_turn_categories,
      "categories whose turn about z the frame head learns (its x axis; set ingest.canonical_turn so that x "
      "means the same on every object, e.g. a mug's handle); other objects train the z axis alone");
  }
  std::string Check() const;
};

struct PretrainHistoryRow {
  int64_t step = 0;
  double epoch = 0;
  double train_bce = -1;
  double validation_bce = -1;
  double validation_iou = -1;
  // The encoder's health at an evaluation (-1 where not measured): the held-out IoU at the best
  // logit threshold and that threshold, the training objects' IoU at logit 0, and of the
  // held-out clouds' latents the mean second eigenvalue fraction of sum z z^T, the fraction of
  // clouds of rank >= 2 (second fraction >= 0.01) and the mean |cos| between the principal
  // direction and world z (0.5 for directions at random).
  double validation_iou_best = -1;
  double best_threshold = -1;
  double train_iou = -1;
  double latent_second_fraction = -1;
  double latent_rank2_fraction = -1;
  double latent_up_cos = -1;
  // With a frame head: the training frame loss of the row's steps, and on the held-out clouds the
  // median angle (degrees) of its z direction from the object's z and of its x direction (made
  // orthogonal to z) from the object's x, the latter over the turn categories' clouds.
  double train_frame_loss = -1;
  double frame_z_error_deg = -1;
  double frame_x_error_deg = -1;
};

struct PretrainState {
  int64_t step = 0;
  ParameterVector<float> params, first_moment, second_moment;  // encoder then decoder
  double pending_loss_sum = 0;
  int64_t pending_loss_count = 0;
  double pending_frame_loss_sum = 0;
  std::vector<PretrainHistoryRow> history;
};

struct OccupancyScore {
  double bce = 0;
  double iou = 0;  // |predicted inside & inside| / |predicted inside | inside|, pooled, at logit 0
  int64_t points = 0;
  double best_iou = 0;         // the pooled IoU at the best threshold of the logit
  double best_threshold = 0;   // that logit threshold (on a grid of 0.25 in [-8, 8])
  double second_fraction = 0;  // the latents' mean second eigenvalue fraction
  double rank2_fraction = 0;   // fraction of the clouds of rank >= 2
  double up_cos = 0;           // mean |cos| of the principal direction with world z
  int64_t clouds = 0;
  double frame_z_error_deg = -1;  // with a frame head: median angles of its directions (see above)
  double frame_x_error_deg = -1;
};

// The object's labelled points of `indices` in the cloud's network frame: the object frame's
// points scaled by the sample's object_scale, placed by world_from_object, less the cloud mean.
void OccupancyPointsInNetworkFrame(const OccupancyRecord& occupancy, const CloudSample& cloud,
                                   const std::vector<int64_t>& indices, ParameterVector<float>& points,
                                   std::vector<int8_t>& labels);

// One sample of a batch as the networks see it: a cloud (network frame) and labelled points.
struct PretrainSampleView {
  const float* cloud = nullptr;
  int64_t cloud_points = 0;
  const float* points = nullptr;  // (points_per_sample, 3)
  const int8_t* labels = nullptr;
  FrameHeadTargets frame;  // used when the frame head trains
};

// Slots [first, last) of a batch (sample b in slot b % slots): each slot's gradient (written)
// and its summed loss, sample by sample in batch order; the team splits the slots.
// With frame_weight > 0 the frame head (its parameters after the decoder's) trains too, and
// slot_frame_loss gets each slot's summed frame loss.
void PretrainSlotGradients(const VnEncoderLayout& encoder, const OccupancyDecoderLayout& decoder, const float* params,
                           int64_t batch, int slots, int first, int last, int64_t points_per_sample,
                           const std::function<PretrainSampleView(int64_t)>& sample, ThreadTeam& team,
                           std::vector<VnEncoderWorkspace<float>>& encoder_ws,
                           std::vector<OccupancyDecoderWorkspace<float>>& decoder_ws, const std::vector<float*>& grads,
                           double* slot_loss, double frame_weight = 0, double* slot_frame_loss = nullptr);

// Occupancy (pooled IoU at logit 0 and at the best threshold, BCE) and latent health of the
// (object, cloud) pairs `work` of `objects` under the encoder and decoder whose parameters are
// `params` (encoder then decoder), with at most `max_points` labelled points a cloud (0 = all);
// the team splits the clouds, one workspace per member.
// `frame_head`: its parameters (null: none), scored against the objects' axes.
OccupancyScore EvaluateOccupancy(const VnEncoderLayout& encoder, const OccupancyDecoderLayout& decoder,
                                 const float* params, const std::vector<PretrainObject>& objects,
                                 const std::vector<std::pair<int, int>>& work, int64_t max_points, ThreadTeam& team,
                                 std::vector<VnEncoderWorkspace<float>>& encoder_ws,
                                 std::vector<OccupancyDecoderWorkspace<float>>& decoder_ws,
                                 const float* frame_head = nullptr,
                                 const std::vector<std::string>& turn_categories = {});

// A rank above 0 serves one pretraining job (trainer/data_parallel.h).
void ServePretrainJob(Communicator& comm, int64_t header_words);

class Pretrainer {
 public:
  // `group`: the processes sharing each batch, one gradient slot or more each (null: World()).
  Pretrainer(const VnEncoderConfig& encoder, const OccupancyDecoderConfig& decoder, std::vector<PretrainObject> train,
             std::vector<PretrainObject> held_out, const PretrainOptions& options, uint64_t seed, int threads,
             Communicator* group = nullptr);
  ~Pretrainer();

  const VnEncoderLayout& encoder_layout() const { return encoder_; }
  const OccupancyDecoderLayout& decoder_layout() const { return decoder_; }
  const float* encoder_params() const { return params_.data(); }
  const float* decoder_params() const { return params_.data() + decoder_offset_; }
  // The frame head's parameters (2 x latent_channels), null without one.
  const float* frame_head_params() const { return frame_offset_ > 0 ? params_.data() + frame_offset_ : nullptr; }
  int64_t step() const { return step_; }
  int64_t total_steps() const { return total_steps_; }
  int64_t training_samples() const { return static_cast<int64_t>(samples_.size()); }
  const std::vector<PretrainHistoryRow>& history() const { return history_; }

  PretrainState Snapshot() const;
  void Restore(const PretrainState& state);
  // Before the first step: the weights of another encoder of the same sizes (the encoder, the
  // decoder and, when given, the frame head; a missing head keeps its random start). Adam's
  // moments and the step stay at zero: fine-tuning, not resuming.
  void StartFrom(const ParameterVector<float>& params);

  struct Callbacks {
    std::function<void(const PretrainState&)> checkpoint;
    std::function<void(const PretrainHistoryRow&, double samples_per_second)> log;
    std::function<bool()> should_stop;
  };
  // Returns true when all steps are done.
  bool Run(const Callbacks& callbacks);
  // Occupancy of the held-out objects' clouds (validation_clouds each, validation_points each).
  OccupancyScore Validate();
  // The same over the first cloud of train_iou_objects training objects (-1 IoU when none).
  OccupancyScore ValidateTraining();

 private:
  struct Sample {
    int32_t object, cloud;
  };
  double Step();
  // Rank 0's part of a step over several ranks: the samples sent, own slots, the chain sum.
  double GroupStep(const std::function<PretrainSampleView(int64_t)>& sample);
  void PrepareEpoch(int64_t epoch);
  // Occupancy and latent health over (object, cloud) pairs of `objects`.
  OccupancyScore Evaluate(const std::vector<PretrainObject>& objects, const std::vector<std::pair<int, int>>& work);

  VnEncoderLayout encoder_;
  OccupancyDecoderLayout decoder_;
  std::vector<PretrainObject> train_, held_out_;
  PretrainOptions options_;
  uint64_t seed_;
  ThreadTeam team_;
  int64_t decoder_offset_ = 0;
  int64_t frame_offset_ = 0;  // 0: no frame head
  ParameterVector<float> params_;
  // Gradients of the batch in kGradientSlots fixed slots (sample b in slot b % slots), summed in
  // slot order: the bytes do not depend on the thread count, and more threads than slots idle.
  static constexpr int64_t kGradientSlots = 16;
  std::vector<ParameterVector<float>> slot_grads_;
  Adam<float> adam_;
  std::vector<Sample> samples_;
  std::vector<int64_t> permutation_;
  int64_t permutation_epoch_ = -1;
  int64_t steps_per_epoch_ = 0, total_steps_ = 0, step_ = 0;
  double pending_loss_sum_ = 0;
  int64_t pending_loss_count_ = 0;
  double pending_frame_loss_sum_ = 0;
  double last_frame_loss_ = 0;  // the last step's
  std::vector<PretrainHistoryRow> history_;
  std::vector<VnEncoderWorkspace<float>> encoder_ws_;
  std::vector<OccupancyDecoderWorkspace<float>> decoder_ws_;
  struct GroupJob;  // several ranks: the job is open on them until destruction
  std::unique_ptr<GroupJob> group_;
};

}  // namespace ngdf
