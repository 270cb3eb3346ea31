#include "trainer/trainer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include "core/error.h"

namespace ngdf {
namespace {
constexpr int64_t kValidationBatch = 256;
}

std::string TrainOptions::Check() const {
  std::ostringstream problem;
  if (batch_size < 1)
    problem << "batch_size must be >= 1, got " << batch_size;
  else if (steps < 0)
    problem << "steps must be >= 0, got " << steps;
  else if (steps == 0 && !(epochs > 0))
    problem << "epochs must be > 0 when steps is 0, got " << epochs;
  else if (!(learning_rate > 0))
    problem << "learning_rate must be > 0, got " << learning_rate;
  else if (checkpoint_every < 1)
    problem << "checkpoint_every must be >= 1, got " << checkpoint_every;
  else if (log_every < 1)
    problem << "log_every must be >= 1, got " << log_every;
  else if (validate_every < 0)
    problem << "validate_every must be >= 0, got " << validate_every;
  else if (keep_checkpoints < 1)
    problem << "keep_checkpoints must be >= 1, got " << keep_checkpoints;
  else if (micro_batches < 1 || micro_batches > batch_size)
    problem << "micro_batches must be in 1..batch_size (" << batch_size << "), got " << micro_batches;
  return problem.str();
}

Trainer::Trainer(const MlpConfig& model, TrainingSet& data, const TrainOptions& options, uint64_t seed, int threads,
                 Communicator* group)
    : model_(model),
      layout_(model),
      data_(data),
      options_(options),
      seed_(seed),
      team_(threads),
      params_(layout_.parameter_count(), 0.0f),
      grads_(layout_.parameter_count(), 0.0f),
      adam_(layout_.parameter_count(), AdamOptions{options.learning_rate}),
      workspace_(layout_, options.batch_size),
      targets_(Eigen::MatrixXf::Zero(model.output_dim, options.batch_size)) {
  const std::string problem = options.Check();
  NGDF_CHECK_INPUT(problem.empty(), "training options: " << problem);
  NGDF_CHECK_INPUT(model.input_dim == data.input_dim(),
                   "the network takes " << model.input_dim << " inputs but the sampler makes " << data.input_dim());
  NGDF_CHECK_INPUT(model.output_dim == 6,
                   "the network must have 6 outputs (one per control point), not " << model.output_dim);
  steps_per_epoch_ = data.steps_per_epoch(options.batch_size);
  NGDF_CHECK_INPUT(steps_per_epoch_ > 0,
                   "batch_size " << options.batch_size << " exceeds the " << data.training_rows() << " training rows");
  total_steps_ = options.steps > 0
                     ? options.steps
                     : std::max<int64_t>(1, std::llround(options.epochs * static_cast<double>(steps_per_epoch_)));
  InitializeMlp(layout_, seed, params_.data());
  Communicator& processes = group ? *group : World();
  NGDF_CHECK(processes.rank() == 0, "the Trainer runs on rank 0; rank " << processes.rank() << " serves");
  if (options.micro_batches > 1 || processes.size() > 1) {
    const MicroBatchPlan plan{options.batch_size, options.micro_batches, processes.size()};
    const std::string plan_problem = plan.Check();
    NGDF_CHECK_INPUT(plan_problem.empty(), "training options: " << plan_problem);
    parallel_ = std::make_unique<MlpDataParallel>(processes, layout_, plan, &team_);
  }
}

Trainer::~Trainer() = default;

void Trainer::Restore(const TrainingCheckpoint& c) {
  auto same = [&](bool condition, const char* what) {
    NGDF_CHECK_INPUT(condition, "checkpoint does not match this training run: " << what << " differs");
  };
  same(c.model.input_dim == model_.input_dim && c.model.hidden_width == model_.hidden_width &&
           c.model.hidden_layers == model_.hidden_layers && c.model.output_dim == model_.output_dim &&
           c.model.weight_norm_layers == model_.weight_norm_layers,
       "the network configuration");
  same(c.batch_size == options_.batch_size, "batch_size");
  same(c.seed == seed_, "seed");
  // The schedule's rates depend on where training ends.
  same(options_.learning_rate_schedule == LearningRateSchedule::kConstant || c.total_steps == total_steps_,
       "total_steps (under a learning-rate schedule)");
  same(c.axis_readout == data_.axis_readout(), "the fitted axis readout");
  same(static_cast<int64_t>(c.params.size()) == layout_.parameter_count(), "the parameter count");
  params_ = c.params;
  adam_.first_moment() = c.first_moment;
  adam_.second_moment() = c.second_moment;
  step_ = c.step;
  pending_loss_sum_ = c.pending_loss_sum;
  pending_loss_count_ = c.pending_loss_count;
  history_ = c.history;
}

TrainingCheckpoint Trainer::Snapshot(const std::string& stamp) const {
  TrainingCheckpoint c;
  c.model = model_;
  c.sampler = data_.options();
  c.axis_readout = data_.axis_readout();
  c.step = step_;
  c.total_steps = total_steps_;
  c.batch_size = options_.batch_size;
  c.seed = seed_;
  c.stamp = stamp;
  c.params = params_;
  c.first_moment = adam_.first_moment();
  c.second_moment = adam_.second_moment();
  c.pending_loss_sum = pending_loss_sum_;
  c.pending_loss_count = pending_loss_count_;
  c.history = history_;
  return c;
}

template <typename Fill>
void Trainer::RunStep(const Fill& fill) {
  const int64_t batch = options_.batch_size;
  const int64_t adam_step = step_ + 1;
  const double learning_rate_scale = LearningRateScale(options_.learning_rate_schedule, step_, total_steps_);
  team_.Run([&](int member) {
    const int parts = team_.size();
    const auto [c0, c1] = SplitRows(batch, member, parts, 1);
    fill(c0, c1);
    team_.Sync();
    MlpForwardMember(layout_, params_.data(), workspace_, batch, &team_, member);
    if (member == 0) last_loss_ = L1Loss(workspace_.output(), targets_, batch, &workspace_.output_grad());
    team_.Sync();
    MlpBackwardMember(layout_, params_.data(), workspace_, batch, grads_.data(), false, &team_, member);
    const auto [p0, p1] = SplitRows(layout_.parameter_count(), member, parts, kTensorAlignment);
    adam_.Update(params_.data(), grads_.data(), p0, p1, adam_step, learning_rate_scale);
  });
  ++step_;
}

void Trainer::Step() {
  const int64_t batch = options_.batch_size;
  data_.PrepareBatch(step_, batch);
  const auto fill = [&](int64_t c0, int64_t c1) {
    data_.FillTrainingBatch(step_, batch, c0, c1, workspace_.input().data(), targets_.data());
  };
  if (parallel_) {
    team_.Run([&](int member) {
      const auto [c0, c1] = SplitRows(batch, member, team_.size(), 1);
      fill(c0, c1);
    });
    MicroBatchStep();
  } else {
    RunStep(fill);
  }
  pending_loss_sum_ += last_loss_;
  ++pending_loss_count_;
}

void Trainer::MicroBatchStep() {
  const int64_t batch = options_.batch_size;
  const double sum = parallel_->Step(params_.data(), workspace_.input().data(), targets_.data(), grads_.data());
  last_loss_ = sum / static_cast<double>(model_.output_dim * batch);
  const int64_t adam_step = step_ + 1;
  const double learning_rate_scale = LearningRateScale(options_.learning_rate_schedule, step_, total_steps_);
  team_.Run([&](int member) {
    const auto [p0, p1] = SplitRows(layout_.parameter_count(), member, team_.size(), kTensorAlignment);
    adam_.Update(params_.data(), grads_.data(), p0, p1, adam_step, learning_rate_scale);
  });
  ++step_;
}

double Trainer::StepOnBatch(const float* inputs, const float* targets) {
  const int64_t dim = layout_.config().input_dim;
  if (parallel_) {
    const int64_t batch = options_.batch_size;
    std::copy(inputs, inputs + batch * dim, workspace_.input().data());
    std::copy(targets, targets + batch * 6, targets_.data());
    MicroBatchStep();
    return last_loss_;
  }
  RunStep([&](int64_t c0, int64_t c1) {
    std::copy(inputs + c0 * dim, inputs + c1 * dim, workspace_.input().data() + c0 * dim);
    std::copy(targets + c0 * 6, targets + c1 * 6, targets_.data() + c0 * 6);
  });
  return last_loss_;
}

double Trainer::Validate() {
  const int64_t rows = data_.validation_rows();
  if (rows == 0) return -1;
  if (!validation_workspace_) validation_workspace_ = std::make_unique<MlpWorkspace<float>>(layout_, kValidationBatch);
  MlpWorkspace<float>& ws = *validation_workspace_;
  Eigen::MatrixXf targets(6, kValidationBatch);
  double sum = 0;
  for (int64_t begin = 0; begin < rows; begin += kValidationBatch) {
    const int64_t count = std::min(kValidationBatch, rows - begin);
    data_.FillValidation(begin, begin + count, ws.input().data(), targets.data());
    MlpForward(layout_, params_.data(), ws, count, &team_);
    sum += L1Loss<float>(ws.output(), targets, count, nullptr) * static_cast<double>(count);
  }
  return sum / static_cast<double>(rows);
}

TrainSummary Trainer::Run(const TrainCallbacks& callbacks) {
  using Clock = std::chrono::steady_clock;
  TrainSummary summary;
  const auto started = Clock::now();
  double training_seconds = 0, interval_seconds = 0;
  int64_t interval_samples = 0;
  const int64_t validate_every = options_.validate_every > 0 ? options_.validate_every : steps_per_epoch_;
  while (step_ < total_steps_) {
    if (callbacks.should_stop && callbacks.should_stop()) break;
    const auto step_started = Clock::now();
    Step();
    if (!std::isfinite(last_loss_))
      throw Error("training step " + std::to_string(step_) + ": the training loss is " + std::to_string(last_loss_) +
                  " (the weights diverged or an input is not finite); lower learning_rate or check the data's "
                  "magnitudes");
    const double seconds = std::chrono::duration<double>(Clock::now() - step_started).count();
    training_seconds += seconds;
    interval_seconds += seconds;
    interval_samples += options_.batch_size;
    ++summary.steps_done;
    const bool last = step_ == total_steps_;
    const bool validate = step_ % validate_every == 0 || last;
    if (step_ % options_.log_every == 0 || validate) {
      HistoryRow row;
      row.step = step_;
      row.epoch = static_cast<double>(step_) / static_cast<double>(steps_per_epoch_);
      row.train_loss = pending_loss_count_ > 0 ? pending_loss_sum_ / static_cast<double>(pending_loss_count_) : -1;
      if (validate) row.validation_loss = Validate();
      if (!std::isfinite(row.validation_loss))
        throw Error("training step " + std::to_string(step_) + ": the validation loss is " +
                    std::to_string(row.validation_loss) + " (not finite)");
      history_.push_back(row);
      pending_loss_sum_ = 0;
      pending_loss_count_ = 0;
      if (callbacks.log)
        callbacks.log(row, interval_seconds > 0 ? static_cast<double>(interval_samples) / interval_seconds : 0);
      interval_seconds = 0;
      interval_samples = 0;
    }
    if ((step_ % options_.checkpoint_every == 0 || last) && callbacks.checkpoint) callbacks.checkpoint(Snapshot(""));
  }
  summary.step = step_;
  summary.finished = step_ >= total_steps_;
  for (auto it = history_.rbegin(); it != history_.rend(); ++it) {
    if (summary.final_train_loss < 0 && it->train_loss >= 0) summary.final_train_loss = it->train_loss;
    if (summary.final_validation_loss < 0 && it->validation_loss >= 0)
      summary.final_validation_loss = it->validation_loss;
  }
  summary.seconds = std::chrono::duration<double>(Clock::now() - started).count();
  summary.samples_per_second =
      training_seconds > 0 ? static_cast<double>(summary.steps_done * options_.batch_size) / training_seconds : 0;
  return summary;
}

}  // namespace ngdf
