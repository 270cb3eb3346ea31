#include "trainer/pretrain.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <bit>
#include <chrono>
#include <cmath>
#include <numeric>
#include <sstream>

#include "core/error.h"
#include "core/random.h"
#include "field/network_frame.h"
#include "trainer/data_parallel.h"

namespace ngdf {

std::string PretrainOptions::Check() const {
  std::ostringstream problem;
  if (batch_size < 1)
    problem << "batch_size must be >= 1, got " << batch_size;
  else if (steps < 0)
    problem << "steps must be >= 0";
  else if (steps == 0 && !(epochs > 0))
    problem << "epochs must be > 0 when steps is 0";
  else if (!(learning_rate > 0))
    problem << "learning_rate must be > 0";
  else if (points_per_sample < 1)
    problem << "points_per_sample must be >= 1";
  else if (clouds_per_object < 0)
    problem << "clouds_per_object must be >= 0";
  else if (!(held_out_fraction >= 0 && held_out_fraction < 1))
    problem << "held_out_fraction must be in [0, 1)";
  else if (validation_clouds < 1)
    problem << "validation_clouds must be >= 1";
  else if (checkpoint_every < 1 || log_every < 1 || validate_every < 0)
    problem << "checkpoint_every and log_every must be >= 1";
  else if (validation_points < 0 || train_iou_objects < 0 || collapse_check_step < 0)
    problem << "validation_points, train_iou_objects and collapse_check_step must be >= 0";
  else if (!(collapse_floor >= 0 && collapse_floor < 1))
    problem << "collapse_floor must be in [0, 1)";
  else if (!(frame_loss_weight >= 0 && frame_loss_weight <= 1e6))
    problem << "frame_loss_weight must be in [0, 1e6], got " << frame_loss_weight;
  return problem.str();
}

namespace {

// What a serving rank needs to build the same networks and split: both configurations, the
// batch, the points per sample, the slot count and rank 0's thread count.
std::vector<int64_t> EncodePretrainJob(const VnEncoderConfig& e, const OccupancyDecoderConfig& d, int64_t batch,
                                       int64_t points_per_sample, int slots, int threads, bool bf16) {
  return {e.neighbours,
          std::bit_cast<int64_t>(e.input_scale),
          e.hidden,
          e.latent_channels,
          e.blocks,
          std::bit_cast<int64_t>(e.conv_pos_slope),
          std::bit_cast<int64_t>(e.slope),
          d.latent_channels,
          d.width,
          d.blocks,
          std::bit_cast<int64_t>(d.input_scale),
          batch,
          points_per_sample,
          slots,
          threads,
          bf16 ? 1 : 0};
}

struct PretrainJob {
  VnEncoderConfig encoder;
  OccupancyDecoderConfig decoder;
  int64_t batch = 0, points_per_sample = 0;
  int slots = 0, threads = 1;
  bool bf16 = false;
};

PretrainJob DecodePretrainJob(const std::vector<int64_t>& h) {
  NGDF_CHECK(h.size() == 16, "pretraining job header of " << h.size() << " words");
  PretrainJob job;
  job.encoder.neighbours = h[0];
  job.encoder.input_scale = std::bit_cast<double>(h[1]);
  job.encoder.hidden = h[2];
  job.encoder.latent_channels = h[3];
  job.encoder.blocks = static_cast<int>(h[4]);
  job.encoder.conv_pos_slope = std::bit_cast<double>(h[5]);
  job.encoder.slope = std::bit_cast<double>(h[6]);
  job.decoder.latent_channels = h[7];
  job.decoder.width = h[8];
  job.decoder.blocks = static_cast<int>(h[9]);
  job.decoder.input_scale = std::bit_cast<double>(h[10]);
  job.batch = h[11];
  job.points_per_sample = h[12];
  job.slots = static_cast<int>(h[13]);
  job.threads = static_cast<int>(h[14]);
  job.bf16 = h[15] != 0;
  const std::string problem = job.encoder.Check() + job.decoder.Check();
  NGDF_CHECK(problem.empty(), "pretraining job header: " << problem);
  return job;
}

// The samples of `slots` [first, last) of a batch, in the order both ends walk them.
template <typename F>
void ForEachSlotSample(int64_t batch, int slots, int first, int last, F&& f) {
  for (int slot = first; slot < last; ++slot)
    for (int64_t b = slot; b < batch; b += slots) f(b);
}

}  // namespace

struct Pretrainer::GroupJob {
  Communicator* comm = nullptr;
  bool mid_step = false;
  std::vector<float> scratch;
  ~GroupJob() {
    if (mid_step) comm->Abort(70);  // the other ranks wait inside the step's messages
    SendControl(*comm, ParallelOp::kEndJob);
  }
};

void PretrainSlotGradients(const VnEncoderLayout& encoder, const OccupancyDecoderLayout& decoder, const float* params,
                           int64_t batch, int slots, int first, int last, int64_t points_per_sample,
                           const std::function<PretrainSampleView(int64_t)>& sample, ThreadTeam& team,
                           std::vector<VnEncoderWorkspace<float>>& encoder_ws,
                           std::vector<OccupancyDecoderWorkspace<float>>& decoder_ws, const std::vector<float*>& grads,
                           double* slot_loss, double frame_weight, double* slot_frame_loss) {
  const int64_t decoder_offset = encoder.parameter_count();
  const int64_t frame_offset = encoder.parameter_count() + decoder.parameter_count();
  const int64_t channels = encoder.config().latent_channels;
  const size_t parameters = size_t(frame_offset + (frame_weight > 0 ? FrameHeadParameterCount(encoder.config()) : 0));
  team.Run([&](int member) {
    std::vector<float> logits(static_cast<size_t>(points_per_sample)), logit_grads(logits.size()),
        latent(size_t(encoder.config().latent_dim())), latent_grad(latent.size());
    for (int slot = first + member; slot < last; slot += team.size()) {
      float* g = grads[size_t(slot - first)];
      std::fill(g, g + parameters, 0.0f);
      for (int64_t b = slot; b < batch; b += slots) {
        const PretrainSampleView view = sample(b);
        VnEncodeForward(encoder, params, view.cloud, view.cloud_points, encoder_ws[size_t(member)], latent.data());
        OccupancyForward(decoder, params + decoder_offset, latent.data(), view.points, points_per_sample,
                         decoder_ws[size_t(member)], logits.data());
        slot_loss[slot] +=
            BinaryCrossEntropyWithLogits(logits.data(), view.labels, points_per_sample, logit_grads.data()) /
            double(batch);
        for (auto& v : logit_grads) v /= float(batch);
        OccupancyBackward(decoder, params + decoder_offset, decoder_ws[size_t(member)], logit_grads.data(),
                          g + decoder_offset, latent_grad.data());
        if (frame_weight > 0) {
          const double frame = FrameHeadLoss(params + frame_offset, channels, latent.data(), view.frame,
                                             frame_weight / double(batch), g + frame_offset, latent_grad.data());
          if (slot_frame_loss) slot_frame_loss[slot] += frame / double(batch);
        }
        VnEncodeBackward(encoder, params, encoder_ws[size_t(member)], latent_grad.data(), g);
      }
    }
  });
}

Pretrainer::Pretrainer(const VnEncoderConfig& encoder, const OccupancyDecoderConfig& decoder,
                       std::vector<PretrainObject> train, std::vector<PretrainObject> held_out,
                       const PretrainOptions& options, uint64_t seed, int threads, Communicator* group)
    : encoder_(encoder),
      decoder_(decoder),
      train_(std::move(train)),
      held_out_(std::move(held_out)),
      options_(options),
      seed_(seed),
      team_(threads),
      decoder_offset_(encoder_.parameter_count()),
      frame_offset_(options.frame_loss_weight > 0 ? encoder_.parameter_count() + decoder_.parameter_count() : 0),
      params_(encoder_.parameter_count() + decoder_.parameter_count() +
                  (options.frame_loss_weight > 0 ? FrameHeadParameterCount(encoder) : 0),
              0.0f),
      slot_grads_(size_t(std::clamp<int64_t>(options.batch_size, 1, kGradientSlots)),
                  ParameterVector<float>(params_.size(), 0.0f)),
      adam_(static_cast<int64_t>(params_.size()), AdamOptions{options.learning_rate}),
      encoder_ws_(team_.size()),
      decoder_ws_(team_.size()) {
  const std::string problem = options.Check();
  NGDF_CHECK_INPUT(problem.empty(), "pretraining options: " << problem);
  NGDF_CHECK_INPUT(encoder.latent_channels == decoder.latent_channels,
                   "encoder latent_channels " << encoder.latent_channels << " != decoder latent_channels "
                                              << decoder.latent_channels);
  for (auto& ws : encoder_ws_) ws.bf16_products = options.encoder_products == EncoderProducts::kBfloat16;
  InitializeVnEncoder(encoder_, seed, params_.data());
  InitializeOccupancyDecoder(decoder_, seed, params_.data() + decoder_offset_);
  if (frame_offset_ > 0) {
    // Small random readouts: a zero one has no direction to start from.
    Random random(MixSeed(seed, 0x6672616d65ULL));
    const double sigma = 1.0 / std::sqrt(double(encoder.latent_channels));
    for (int64_t i = 0; i < FrameHeadParameterCount(encoder); ++i)
      params_[size_t(frame_offset_ + i)] = float(sigma * random.Normal());
  }
  for (size_t o = 0; o < train_.size(); ++o) {
    NGDF_CHECK_INPUT(!train_[o].clouds.empty(), train_[o].id << " has no rendered clouds to pretrain on");
    const int64_t clouds = options.clouds_per_object > 0
                               ? std::min<int64_t>(options.clouds_per_object, int64_t(train_[o].clouds.size()))
                               : int64_t(train_[o].clouds.size());
    for (int64_t c = 0; c < clouds; ++c) samples_.push_back(Sample{int32_t(o), int32_t(c)});
  }
  steps_per_epoch_ = static_cast<int64_t>(samples_.size()) / options.batch_size;
  NGDF_CHECK_INPUT(steps_per_epoch_ > 0, "pretraining has " << samples_.size()
                                                            << " training clouds, fewer than batch_size "
                                                            << options.batch_size);
  total_steps_ =
      options.steps > 0 ? options.steps : std::max<int64_t>(1, std::llround(options.epochs * double(steps_per_epoch_)));
  Communicator& processes = group ? *group : World();
  NGDF_CHECK(processes.rank() == 0, "the Pretrainer runs on rank 0; rank " << processes.rank() << " serves");
  if (processes.size() == 1) return;
  NGDF_CHECK_INPUT(frame_offset_ == 0, "stages.pretrain.frame_loss_weight > 0 runs in one process only (got "
                                           << processes.size() << " MPI ranks)");
  const int slots = int(slot_grads_.size());
  NGDF_CHECK_INPUT(processes.size() <= slots, "pretraining over " << processes.size()
                                                                  << " MPI ranks needs as many gradient slots, one "
                                                                     "rank or more each: there are min(batch_size, "
                                                                  << kGradientSlots << ") = " << slots);
  group_ = std::make_unique<GroupJob>();
  group_->comm = &processes;
  std::vector<int64_t> header =
      EncodePretrainJob(encoder, decoder, options.batch_size, options.points_per_sample, slots, team_.size(),
                        options.encoder_products == EncoderProducts::kBfloat16);
  SendControl(processes, ParallelOp::kPretrainJob, int64_t(header.size()));
  processes.Broadcast(header.data(), header.size() * sizeof(int64_t), 0);
}

Pretrainer::~Pretrainer() = default;

PretrainState Pretrainer::Snapshot() const {
  PretrainState state;
  state.step = step_;
  state.params = params_;
  state.first_moment = adam_.first_moment();
  state.second_moment = adam_.second_moment();
  state.pending_loss_sum = pending_loss_sum_;
  state.pending_loss_count = pending_loss_count_;
  state.pending_frame_loss_sum = pending_frame_loss_sum_;
  state.history = history_;
  return state;
}

void Pretrainer::StartFrom(const ParameterVector<float>& params) {
  NGDF_CHECK(step_ == 0, "StartFrom after " << step_ << " steps");
  const size_t without_head = size_t(encoder_.parameter_count() + decoder_.parameter_count());
  NGDF_CHECK_INPUT(params.size() == params_.size() || params.size() == without_head,
                   "the initial encoder has "
                       << params.size() << " parameters, this configuration " << params_.size()
                       << (frame_offset_ > 0 ? " (or " + std::to_string(without_head) + " without its frame head)"
                                             : std::string()));
  std::copy(params.begin(), params.end(), params_.begin());
}

void Pretrainer::Restore(const PretrainState& state) {
  NGDF_CHECK_INPUT(state.params.size() == params_.size(), "pretraining checkpoint has "
                                                              << state.params.size()
                                                              << " parameters, this configuration " << params_.size());
  step_ = state.step;
  params_ = state.params;
  adam_.first_moment() = state.first_moment;
  adam_.second_moment() = state.second_moment;
  pending_loss_sum_ = state.pending_loss_sum;
  pending_loss_count_ = state.pending_loss_count;
  pending_frame_loss_sum_ = state.pending_frame_loss_sum;
  history_ = state.history;
}

void Pretrainer::PrepareEpoch(int64_t epoch) {
  if (permutation_epoch_ == epoch) return;
  Random random(MixSeed(seed_, 0x7072657400000000ULL + uint64_t(epoch)));
  permutation_ = ShuffledIndices(samples_.size(), random);
  permutation_epoch_ = epoch;
}

void OccupancyPointsInNetworkFrame(const OccupancyRecord& occupancy, const CloudSample& cloud,
                                   const std::vector<int64_t>& indices, ParameterVector<float>& points,
                                   std::vector<int8_t>& labels) {
  // Scaling the mesh maps its inside onto the scaled inside, so a point's label holds at S p.
  const Eigen::Affine3d network_from_object =
      Eigen::Translation3d(-cloud.cloud_mean) * cloud.world_from_object * Eigen::Scaling(cloud.object_scale);
  points.resize(3 * indices.size());
  labels.resize(indices.size());
  for (size_t i = 0; i < indices.size(); ++i) {
    const size_t r = size_t(indices[i]);
    const Eigen::Vector3d p =
        network_from_object *
        Eigen::Vector3d(occupancy.points[3 * r], occupancy.points[3 * r + 1], occupancy.points[3 * r + 2]);
    for (int k = 0; k < 3; ++k) points[3 * i + size_t(k)] = float(p[k]);
    labels[i] = occupancy.inside[r];
  }
}

double Pretrainer::Step() {
  const int64_t batch = options_.batch_size;
  const int64_t epoch = step_ / steps_per_epoch_;
  PrepareEpoch(epoch);
  const int64_t start = (step_ % steps_per_epoch_) * batch;
  const int slots = int(slot_grads_.size());
  // The batch's samples as the networks see them, each drawn from its own seed.
  std::vector<ParameterVector<float>> points(static_cast<size_t>(batch));
  std::vector<std::vector<int8_t>> labels(static_cast<size_t>(batch));
  std::vector<const CloudSample*> clouds(static_cast<size_t>(batch));
  std::vector<FrameHeadTargets> frames(static_cast<size_t>(batch));
  team_.Run([&](int member) {
    std::vector<int64_t> indices(static_cast<size_t>(options_.points_per_sample));
    for (int64_t b = member; b < batch; b += team_.size()) {
      const Sample sample = samples_[size_t(permutation_[size_t(start + b)])];
      const PretrainObject& object = train_[size_t(sample.object)];
      clouds[size_t(b)] = &object.clouds[size_t(sample.cloud)];
      Random random(MixSeed(seed_ ^ (uint64_t(epoch) << 32), uint64_t(sample.object) << 20 ^ uint64_t(sample.cloud)));
      for (auto& index : indices) index = int64_t(random.UniformInt(uint64_t(object.occupancy.count())));
      OccupancyPointsInNetworkFrame(object.occupancy, *clouds[size_t(b)], indices, points[size_t(b)],
                                    labels[size_t(b)]);
      if (frame_offset_ > 0)
        frames[size_t(b)] = FrameTargetsOf(object.id, *clouds[size_t(b)], options_.frame_turn_categories);
    }
  });
  const auto view = [&](int64_t b) {
    const CloudSample& cloud = *clouds[size_t(b)];
    return PretrainSampleView{cloud.points.data(), int64_t(cloud.points.size() / 3), points[size_t(b)].data(),
                              labels[size_t(b)].data(), frames[size_t(b)]};
  };
  if (group_) return GroupStep(view);
  std::vector<double> slot_loss(static_cast<size_t>(slots), 0.0), slot_frame_loss(static_cast<size_t>(slots), 0.0);
  std::vector<float*> grads;
  for (auto& g : slot_grads_) grads.push_back(g.data());
  PretrainSlotGradients(encoder_, decoder_, params_.data(), batch, slots, 0, slots, options_.points_per_sample, view,
                        team_, encoder_ws_, decoder_ws_, grads, slot_loss.data(),
                        frame_offset_ > 0 ? options_.frame_loss_weight : 0.0, slot_frame_loss.data());
  last_frame_loss_ = 0;
  for (double l : slot_frame_loss) last_frame_loss_ += l;
  const int64_t adam_step = step_ + 1;
  const double scale = LearningRateScale(options_.learning_rate_schedule, step_, total_steps_);
  team_.Run([&](int member) {
    const auto [p0, p1] = SplitRows(int64_t(params_.size()), member, team_.size(), kTensorAlignment);
    auto& total = slot_grads_[0];
    for (size_t m = 1; m < slot_grads_.size(); ++m)
      for (int64_t i = p0; i < p1; ++i) total[size_t(i)] += slot_grads_[m][size_t(i)];
    adam_.Update(params_.data(), total.data(), p0, p1, adam_step, scale);
  });
  ++step_;
  double loss = 0;
  for (double l : slot_loss) loss += l;
  return loss;
}

double Pretrainer::GroupStep(const std::function<PretrainSampleView(int64_t)>& view) {
  Communicator& comm = *group_->comm;
  const int64_t batch = options_.batch_size, pps = options_.points_per_sample;
  const int slots = int(slot_grads_.size());
  const MicroBatchPlan plan{batch, slots, comm.size()};
  group_->mid_step = true;
  SendControl(comm, ParallelOp::kStep);
  comm.Broadcast(params_.data(), params_.size() * sizeof(float), 0);
  for (int r = 1; r < comm.size(); ++r) {
    std::vector<int64_t> counts;
    std::vector<float> floats;
    std::vector<int8_t> sample_labels;
    ForEachSlotSample(batch, slots, int(plan.FirstLeaf(r)), int(plan.FirstLeaf(r + 1)), [&](int64_t b) {
      const PretrainSampleView v = view(b);
      counts.push_back(v.cloud_points);
      floats.insert(floats.end(), v.cloud, v.cloud + 3 * v.cloud_points);
      floats.insert(floats.end(), v.points, v.points + 3 * pps);
      sample_labels.insert(sample_labels.end(), v.labels, v.labels + pps);
    });
    comm.Send(counts.data(), counts.size() * sizeof(int64_t), r, kSampleTag);
    comm.Send(floats.data(), floats.size() * sizeof(float), r, kSampleTag + 1);
    comm.Send(sample_labels.data(), sample_labels.size(), r, kSampleTag + 2);
  }
  const int own = int(plan.FirstLeaf(1));
  std::vector<double> slot_loss(static_cast<size_t>(slots), 0.0);
  std::vector<float*> grads;
  for (int slot = 0; slot < own; ++slot) grads.push_back(slot_grads_[size_t(slot)].data());
  PretrainSlotGradients(encoder_, decoder_, params_.data(), batch, slots, 0, own, pps, view, team_, encoder_ws_,
                        decoder_ws_, grads, slot_loss.data());
  ChainReduce(comm, plan, grads, int64_t(params_.size()), &group_->scratch);
  GatherLeafValues(comm, plan, &slot_loss);
  group_->mid_step = false;
  const int64_t adam_step = step_ + 1;
  const double scale = LearningRateScale(options_.learning_rate_schedule, step_, total_steps_);
  team_.Run([&](int member) {
    const auto [p0, p1] = SplitRows(int64_t(params_.size()), member, team_.size(), kTensorAlignment);
    adam_.Update(params_.data(), slot_grads_[0].data(), p0, p1, adam_step, scale);
  });
  ++step_;
  double loss = 0;
  for (double l : slot_loss) loss += l;
  return loss;
}

void ServePretrainJob(Communicator& comm, int64_t header_words) {
  std::vector<int64_t> header(header_words);
  comm.Broadcast(header.data(), header.size() * sizeof(int64_t), 0);
  const PretrainJob job = DecodePretrainJob(header);
  const VnEncoderLayout encoder(job.encoder);
  const OccupancyDecoderLayout decoder(job.decoder);
  ThreadTeam team(job.threads);
  std::vector<VnEncoderWorkspace<float>> encoder_ws(size_t(team.size()));
  for (auto& ws : encoder_ws) ws.bf16_products = job.bf16;
  std::vector<OccupancyDecoderWorkspace<float>> decoder_ws(size_t(team.size()));
  const MicroBatchPlan plan{job.batch, job.slots, comm.size()};
  const int first = int(plan.FirstLeaf(comm.rank())), last = int(plan.FirstLeaf(comm.rank() + 1));
  const int64_t parameters = encoder.parameter_count() + decoder.parameter_count(), pps = job.points_per_sample;
  ParameterVector<float> params(static_cast<size_t>(parameters));
  std::vector<float> scratch;
  std::vector<ParameterVector<float>> slot_grads(size_t(last - first), ParameterVector<float>(size_t(parameters)));
  std::vector<float*> grads;
  for (auto& g : slot_grads) grads.push_back(g.data());
  int64_t samples = 0;
  ForEachSlotSample(job.batch, job.slots, first, last, [&](int64_t) { ++samples; });
  for (;;) {
    const ParallelControl control = ReceiveControl(comm);
    if (control.op == ParallelOp::kEndJob) return;
    NGDF_CHECK(control.op == ParallelOp::kStep,
               "pretraining rank " << comm.rank() << ": unexpected op " << static_cast<int64_t>(control.op));
    comm.Broadcast(params.data(), params.size() * sizeof(float), 0);
    std::vector<int64_t> counts(static_cast<size_t>(samples));
    comm.Receive(counts.data(), counts.size() * sizeof(int64_t), 0, kSampleTag);
    int64_t floats = 0;
    for (int64_t n : counts) floats += 3 * n + 3 * pps;
    std::vector<float> data(static_cast<size_t>(floats));
    std::vector<int8_t> labels(static_cast<size_t>(samples * pps));
    comm.Receive(data.data(), data.size() * sizeof(float), 0, kSampleTag + 1);
    comm.Receive(labels.data(), labels.size(), 0, kSampleTag + 2);
    // Each sample in its own aligned buffers, as on rank 0 (vectorised loops may start
    // differently at another alignment).
    std::vector<PretrainSampleView> views(static_cast<size_t>(job.batch));
    std::vector<ParameterVector<float>> clouds(static_cast<size_t>(samples)), points(static_cast<size_t>(samples));
    int64_t offset = 0, index = 0;
    ForEachSlotSample(job.batch, job.slots, first, last, [&](int64_t b) {
      const int64_t n = counts[size_t(index)];
      clouds[size_t(index)].assign(data.begin() + offset, data.begin() + offset + 3 * n);
      points[size_t(index)].assign(data.begin() + offset + 3 * n, data.begin() + offset + 3 * n + 3 * pps);
      views[size_t(b)] = PretrainSampleView{clouds[size_t(index)].data(), n, points[size_t(index)].data(),
                                            labels.data() + index * pps, FrameHeadTargets{}};
      offset += 3 * n + 3 * pps;
      ++index;
    });
    std::vector<double> slot_loss(static_cast<size_t>(job.slots), 0.0);
    PretrainSlotGradients(
        encoder, decoder, params.data(), job.batch, job.slots, first, last, pps,
        [&](int64_t b) { return views[size_t(b)]; }, team, encoder_ws, decoder_ws, grads, slot_loss.data());
    ChainReduce(comm, plan, grads, parameters, &scratch);
    GatherLeafValues(comm, plan, &slot_loss);
  }
}

OccupancyScore Pretrainer::Validate() {
  std::vector<std::pair<int, int>> work;
  for (size_t o = 0; o < held_out_.size(); ++o)
    for (int64_t c = 0; c < std::min<int64_t>(options_.validation_clouds, int64_t(held_out_[o].clouds.size())); ++c)
      work.emplace_back(int(o), int(c));
  return Evaluate(held_out_, work);
}

OccupancyScore Pretrainer::ValidateTraining() {
  std::vector<std::pair<int, int>> work;
  const int64_t n = std::min<int64_t>(options_.train_iou_objects, int64_t(train_.size()));
  for (int64_t i = 0; i < n; ++i) work.emplace_back(int(i * int64_t(train_.size()) / n), 0);
  return Evaluate(train_, work);
}

OccupancyScore Pretrainer::Evaluate(const std::vector<PretrainObject>& objects,
                                    const std::vector<std::pair<int, int>>& work) {
  return EvaluateOccupancy(encoder_, decoder_, params_.data(), objects, work, options_.validation_points, team_,
                           encoder_ws_, decoder_ws_, frame_head_params(), options_.frame_turn_categories);
}

bool Pretrainer::Run(const Callbacks& callbacks) {
  using Clock = std::chrono::steady_clock;
  const int64_t validate_every = options_.validate_every > 0 ? options_.validate_every : steps_per_epoch_;
  double interval_seconds = 0;
  int64_t interval_samples = 0;
  while (step_ < total_steps_) {
    if (callbacks.should_stop && callbacks.should_stop()) return false;
    const auto started = Clock::now();
    pending_loss_sum_ += Step();
    pending_frame_loss_sum_ += last_frame_loss_;
    ++pending_loss_count_;
    interval_seconds += std::chrono::duration<double>(Clock::now() - started).count();
    interval_samples += options_.batch_size;
    const bool last = step_ == total_steps_;
    const bool validate = step_ % validate_every == 0 || last;
    if (step_ % options_.log_every == 0 || validate) {
      PretrainHistoryRow row;
      row.step = step_;
      row.epoch = double(step_) / double(steps_per_epoch_);
      row.train_bce = pending_loss_sum_ / double(pending_loss_count_);
      if (frame_offset_ > 0) row.train_frame_loss = pending_frame_loss_sum_ / double(pending_loss_count_);
      if (validate) {
        const OccupancyScore score = Validate();
        row.validation_bce = score.bce;
        row.validation_iou = score.iou;
        if (score.clouds > 0) {
          row.validation_iou_best = score.best_iou;
          row.best_threshold = score.best_threshold;
          row.latent_second_fraction = score.second_fraction;
          row.latent_rank2_fraction = score.rank2_fraction;
          row.latent_up_cos = score.up_cos;
          row.frame_z_error_deg = score.frame_z_error_deg;
          row.frame_x_error_deg = score.frame_x_error_deg;
        }
        const OccupancyScore training = ValidateTraining();
        if (training.clouds > 0) row.train_iou = training.iou;
      }
      history_.push_back(row);
      pending_loss_sum_ = 0;
      pending_loss_count_ = 0;
      pending_frame_loss_sum_ = 0;
      if (callbacks.log) callbacks.log(row, interval_seconds > 0 ? double(interval_samples) / interval_seconds : 0);
      interval_seconds = 0;
      interval_samples = 0;
    }
    if ((step_ % options_.checkpoint_every == 0 || last) && callbacks.checkpoint) callbacks.checkpoint(Snapshot());
    const PretrainHistoryRow* evaluated = history_.empty() ? nullptr : &history_.back();
    if (validate && evaluated && evaluated->step == step_ && options_.collapse_check_step > 0 &&
        step_ >= options_.collapse_check_step && evaluated->latent_second_fraction >= 0 &&
        evaluated->latent_second_fraction < options_.collapse_floor)
      throw InputError("pretraining: the encoder's latent collapsed: at step " + std::to_string(step_) +
                       " the held-out clouds' mean second eigenvalue fraction of sum z z^T is " +
                       std::to_string(evaluated->latent_second_fraction) + ", below stages.pretrain.collapse_floor " +
                       std::to_string(options_.collapse_floor) +
                       " (the latent names one direction only; docs/stages.md, pretrain, lists the causes: a "
                       "world-fixed visibility cue, too high a learning rate). The last checkpoint is kept.");
  }
  return true;
}

}  // namespace ngdf
