// The training loop: Options in, Summary out. One ThreadTeam job per step fills the batch, runs
// forward, the L1 loss, backward and Adam, each split by rows over the team, so a fixed thread
// count gives the same bytes every run. The full state is a TrainingCheckpoint; restoring one and
// continuing gives exactly the run that was never interrupted.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "models/adam.h"
#include "models/mlp.h"
#include "models/thread_team.h"
#include "trainer/checkpoint.h"
#include "trainer/data_parallel.h"
#include "trainer/training_set.h"

namespace ngdf {

struct TrainOptions {
  int64_t batch_size = 20;  // the original's per-object experiments
  int64_t steps = 0;        // total optimiser steps; 0 = epochs x steps per epoch
  double epochs = 1.0;
  double learning_rate = 1e-4;
  LearningRateSchedule learning_rate_schedule = LearningRateSchedule::kConstant;
  int64_t checkpoint_every = 5000;  // steps
  int64_t log_every = 200;          // steps per history row
  int64_t validate_every = 0;       // steps; 0 = once per epoch (and always at the end)
  int keep_checkpoints = 2;         // newest checkpoint files kept besides the final model
  int64_t micro_batches = 1;        // fixed slices of a batch whose gradients a fixed tree sums

  template <class V>
  void Visit(V& v) {
    v("batch_size", batch_size, "samples per optimiser step");
    v("steps", steps, "total optimiser steps; 0 = epochs x (training rows / batch_size)");
    v("epochs", epochs, "passes over the training rows when steps is 0");
    v("learning_rate", learning_rate, "Adam learning rate");
    v("learning_rate_schedule", learning_rate_schedule,
      "constant (the original's) or cosine (half a cosine from learning_rate at the first step to 0 after the last)");
    v("checkpoint_every", checkpoint_every, "steps between resumable checkpoints");
    v("log_every", log_every, "steps per row of the loss log");
    v("validate_every", validate_every, "steps between validation passes; 0 = once per epoch");
    v("keep_checkpoints", keep_checkpoints, "newest step checkpoints kept on disk");
    v("micro_batches", micro_batches,
      "fixed slices of each batch, each slice's gradient computed whole and the slices summed over a fixed binary "
      "tree: the weights are the same bytes for every number of MPI ranks up to micro_batches (1 = one product over "
      "the batch; an MPI run needs micro_batches >= its rank count)");
  }
  std::string Check() const;
};

struct TrainSummary {
  int64_t steps_done = 0;        // steps run by this call
  int64_t step = 0;              // where training stands
  bool finished = false;         // reached total_steps
  double final_train_loss = -1;  // mean of the last history row
  double final_validation_loss = -1;
  double samples_per_second = 0;  // this call's training throughput (validation excluded)
  double seconds = 0;
};

struct TrainCallbacks {
  std::function<void(const TrainingCheckpoint&)> checkpoint;  // every checkpoint_every steps
  std::function<void(const HistoryRow&, double samples_per_second)> log;
  std::function<bool()> should_stop;  // polled every step
};

class Trainer {
 public:
  // `group`: the processes that share each batch (rank 0 constructs the Trainer; the others run
  // ServeDataParallelJobs). Null: World(), one process unless started by an MPI launcher.
  Trainer(const MlpConfig& model, TrainingSet& data, const TrainOptions& options, uint64_t seed, int threads,
          Communicator* group = nullptr);
  ~Trainer();

  const MlpLayout& layout() const { return layout_; }
  int64_t step() const { return step_; }
  int64_t total_steps() const { return total_steps_; }
  const ParameterVector<float>& params() const { return params_; }

  // Continues from a checkpoint of the same configuration (checked; a mismatch names the field).
  void Restore(const TrainingCheckpoint& checkpoint);
  TrainingCheckpoint Snapshot(const std::string& stamp) const;

  TrainSummary Run(const TrainCallbacks& callbacks = {});
  // One optimiser step on a batch given by the caller ((input_dim x batch_size) inputs and
  // (6 x batch_size) targets, column-major), exactly the step Run takes; returns its loss.
  // For benchmarks: it does not touch the sampler or the history.
  double StepOnBatch(const float* inputs, const float* targets);
  // Mean L1 over the training set's validation rows with the current parameters.
  double Validate();
  const std::vector<HistoryRow>& history() const { return history_; }

 private:
  void Step();
  // The step of micro_batches > 1 or several ranks, on the batch already in the workspace.
  void MicroBatchStep();
  template <typename Fill>
  void RunStep(const Fill& fill);

  MlpConfig model_;
  MlpLayout layout_;
  TrainingSet& data_;
  TrainOptions options_;
  uint64_t seed_;
  int64_t total_steps_;
  int64_t steps_per_epoch_;
  ThreadTeam team_;
  ParameterVector<float> params_, grads_;
  Adam<float> adam_;
  MlpWorkspace<float> workspace_;
  Eigen::MatrixXf targets_;
  std::unique_ptr<MlpWorkspace<float>> validation_workspace_;
  int64_t step_ = 0;
  double pending_loss_sum_ = 0;
  int64_t pending_loss_count_ = 0;
  double last_loss_ = 0;
  std::vector<HistoryRow> history_;
  std::unique_ptr<MlpDataParallel> parallel_;  // micro_batches > 1 or a group of several ranks
};

}  // namespace ngdf
