#include "trainer/pretrain.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <sstream>

#include "core/error.h"
#include "core/random.h"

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
  return problem.str();
}

Pretrainer::Pretrainer(const VnEncoderConfig& encoder, const OccupancyDecoderConfig& decoder,
                       std::vector<PretrainObject> train, std::vector<PretrainObject> held_out,
                       const PretrainOptions& options, uint64_t seed, int threads)
    : encoder_(encoder),
      decoder_(decoder),
      train_(std::move(train)),
      held_out_(std::move(held_out)),
      options_(options),
      seed_(seed),
      team_(threads),
      decoder_offset_(encoder_.parameter_count()),
      params_(encoder_.parameter_count() + decoder_.parameter_count(), 0.0f),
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
  InitializeVnEncoder(encoder_, seed, params_.data());
  InitializeOccupancyDecoder(decoder_, seed, params_.data() + decoder_offset_);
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
}

PretrainState Pretrainer::Snapshot() const {
  PretrainState state;
  state.step = step_;
  state.params = params_;
  state.first_moment = adam_.first_moment();
  state.second_moment = adam_.second_moment();
  state.pending_loss_sum = pending_loss_sum_;
  state.pending_loss_count = pending_loss_count_;
  state.history = history_;
  return state;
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
  history_ = state.history;
}

void Pretrainer::PrepareEpoch(int64_t epoch) {
  if (permutation_epoch_ == epoch) return;
  Random random(MixSeed(seed_, 0x7072657400000000ULL + uint64_t(epoch)));
  permutation_ = ShuffledIndices(samples_.size(), random);
  permutation_epoch_ = epoch;
}

void Pretrainer::NetworkPoints(const PretrainObject& object, const CloudSample& cloud,
                               const std::vector<int64_t>& indices, std::vector<float>& points,
                               std::vector<int8_t>& labels) {
  const Eigen::Isometry3d network_from_object = Eigen::Translation3d(-cloud.cloud_mean) * cloud.world_from_object;
  points.resize(3 * indices.size());
  labels.resize(indices.size());
  for (size_t i = 0; i < indices.size(); ++i) {
    const size_t r = size_t(indices[i]);
    const Eigen::Vector3d p =
        network_from_object * Eigen::Vector3d(object.occupancy.points[3 * r], object.occupancy.points[3 * r + 1],
                                              object.occupancy.points[3 * r + 2]);
    for (int k = 0; k < 3; ++k) points[3 * i + size_t(k)] = float(p[k]);
    labels[i] = object.occupancy.inside[r];
  }
}

double Pretrainer::Step() {
  const int64_t batch = options_.batch_size;
  const int64_t epoch = step_ / steps_per_epoch_;
  PrepareEpoch(epoch);
  const int64_t start = (step_ % steps_per_epoch_) * batch;
  const int slots = int(slot_grads_.size());
  std::vector<double> slot_loss(size_t(slots), 0.0);
  const int64_t adam_step = step_ + 1;
  team_.Run([&](int member) {
    std::vector<int64_t> indices(size_t(options_.points_per_sample));
    std::vector<float> points, logits, logit_grads, latent(size_t(encoder_.config().latent_dim())),
        latent_grad(latent.size());
    std::vector<int8_t> labels;
    for (int slot = member; slot < slots; slot += team_.size()) {
      auto& grads = slot_grads_[size_t(slot)];
      std::fill(grads.begin(), grads.end(), 0.0f);
      for (int64_t b = slot; b < batch; b += slots) {
        const Sample sample = samples_[size_t(permutation_[size_t(start + b)])];
        const PretrainObject& object = train_[size_t(sample.object)];
        const CloudSample& cloud = object.clouds[size_t(sample.cloud)];
        Random random(MixSeed(seed_ ^ (uint64_t(epoch) << 32), uint64_t(sample.object) << 20 ^ uint64_t(sample.cloud)));
        for (auto& index : indices) index = int64_t(random.UniformInt(uint64_t(object.occupancy.count())));
        NetworkPoints(object, cloud, indices, points, labels);
        VnEncodeForward(encoder_, params_.data(), cloud.points.data(), int64_t(cloud.points.size() / 3),
                        encoder_ws_[size_t(member)], latent.data());
        logits.resize(indices.size());
        logit_grads.resize(indices.size());
        OccupancyForward(decoder_, params_.data() + decoder_offset_, latent.data(), points.data(),
                         int64_t(indices.size()), decoder_ws_[size_t(member)], logits.data());
        slot_loss[size_t(slot)] +=
            BinaryCrossEntropyWithLogits(logits.data(), labels.data(), int64_t(indices.size()), logit_grads.data()) /
            double(batch);
        for (auto& g : logit_grads) g /= float(batch);
        OccupancyBackward(decoder_, params_.data() + decoder_offset_, decoder_ws_[size_t(member)], logit_grads.data(),
                          grads.data() + decoder_offset_, latent_grad.data());
        VnEncodeBackward(encoder_, params_.data(), encoder_ws_[size_t(member)], latent_grad.data(), grads.data());
      }
    }
    team_.Sync();
    const auto [p0, p1] = SplitRows(int64_t(params_.size()), member, team_.size(), kTensorAlignment);
    auto& total = slot_grads_[0];
    for (size_t m = 1; m < slot_grads_.size(); ++m)
      for (int64_t i = p0; i < p1; ++i) total[size_t(i)] += slot_grads_[m][size_t(i)];
    adam_.Update(params_.data(), total.data(), p0, p1, adam_step);
  });
  ++step_;
  double loss = 0;
  for (double l : slot_loss) loss += l;
  return loss;
}

OccupancyScore Pretrainer::Validate() {
  OccupancyScore score;
  std::vector<std::pair<int, int>> work;
  for (size_t o = 0; o < held_out_.size(); ++o)
    for (int64_t c = 0; c < std::min<int64_t>(options_.validation_clouds, int64_t(held_out_[o].clouds.size())); ++c)
      work.emplace_back(int(o), int(c));
  if (work.empty()) return OccupancyScore{-1, -1, 0};
  std::vector<double> bce(work.size());
  std::vector<int64_t> intersection(work.size()), union_count(work.size()), counts(work.size());
  team_.Run([&](int member) {
    std::vector<float> points, logits, latent(size_t(encoder_.config().latent_dim()));
    std::vector<int8_t> labels;
    for (size_t w = size_t(member); w < work.size(); w += size_t(team_.size())) {
      const PretrainObject& object = held_out_[size_t(work[w].first)];
      const CloudSample& cloud = object.clouds[size_t(work[w].second)];
      std::vector<int64_t> indices(size_t(object.occupancy.count()));
      std::iota(indices.begin(), indices.end(), int64_t{0});
      NetworkPoints(object, cloud, indices, points, labels);
      VnEncodeInference(encoder_, params_.data(), cloud.points.data(), int64_t(cloud.points.size() / 3),
                        encoder_ws_[size_t(member)], latent.data());
      logits.resize(indices.size());
      OccupancyForward(decoder_, params_.data() + decoder_offset_, latent.data(), points.data(),
                       int64_t(indices.size()), decoder_ws_[size_t(member)], logits.data());
      bce[w] = BinaryCrossEntropyWithLogits<float>(logits.data(), labels.data(), int64_t(indices.size()), nullptr);
      for (size_t i = 0; i < indices.size(); ++i) {
        const bool predicted = logits[i] > 0, actual = labels[i] != 0;
        intersection[w] += predicted && actual;
        union_count[w] += predicted || actual;
      }
      counts[w] = int64_t(indices.size());
    }
  });
  int64_t total_intersection = 0, total_union = 0;
  double weighted_bce = 0;
  for (size_t w = 0; w < work.size(); ++w) {
    total_intersection += intersection[w];
    total_union += union_count[w];
    weighted_bce += bce[w] * double(counts[w]);
    score.points += counts[w];
  }
  score.bce = weighted_bce / double(score.points);
  score.iou = total_union > 0 ? double(total_intersection) / double(total_union) : 0;
  return score;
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
      if (validate) {
        const OccupancyScore score = Validate();
        row.validation_bce = score.bce;
        row.validation_iou = score.iou;
      }
      history_.push_back(row);
      pending_loss_sum_ = 0;
      pending_loss_count_ = 0;
      if (callbacks.log) callbacks.log(row, interval_seconds > 0 ? double(interval_samples) / interval_seconds : 0);
      interval_seconds = 0;
      interval_samples = 0;
    }
    if ((step_ % options_.checkpoint_every == 0 || last) && callbacks.checkpoint) callbacks.checkpoint(Snapshot());
  }
  return true;
}

}  // namespace ngdf
