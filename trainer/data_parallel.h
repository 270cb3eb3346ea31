// Data-parallel gradients whose bytes do not depend on the number of processes.
//
// A batch is cut into `leaves` fixed micro-batches (rows [l * batch / leaves, (l + 1) * batch /
// leaves)); each micro-batch's gradient is computed whole by one rank, and the gradients are
// summed over a fixed binary tree of leaf indices: level k adds node 2j + 1 into node 2j, each sum
// in the buffer of its leftmost leaf, left + right, element by element. The tree is the same for
// every rank count, so the sum is too: any number of ranks up to `leaves` (rank r holds the
// contiguous leaves [r * leaves / P, (r + 1) * leaves / P)) gives the bytes of one process.
// Where two halves of a node live on different ranks, the right half is sent to the left's owner.
//
// The job protocol (rank 0 drives, ranks above 0 serve): rank 0 runs the command; a trainer on
// rank 0 opens a job (a broadcast control word and header), then per step broadcasts the
// parameters and sends every rank its rows; the ranks return their gradient through the tree and
// their leaves' loss sums. Rank 0 alone applies the optimiser, validates and writes files, so a
// checkpoint resumes under any rank count. Ranks above 0 hold no state between steps.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "distributed/communicator.h"
#include "models/mlp.h"
#include "models/thread_team.h"

namespace ngdf {

// The control word rank 0 broadcasts between steps and jobs.
enum class ParallelOp : int64_t { kQuit = 0, kMlpJob = 1, kStep = 2, kEndJob = 3, kPretrainJob = 4 };
struct ParallelControl {
  ParallelOp op = ParallelOp::kQuit;
  int64_t value = 0;
};
ParallelControl ReceiveControl(Communicator& comm);
void SendControl(Communicator& comm, ParallelOp op, int64_t value = 0);
// Message tags of the protocol (collectives need none).
inline constexpr int kInputsTag = 1, kTargetsTag = 2, kLossTag = 3, kSampleTag = 4, kChainTag = 8, kTreeTag = 16;

struct MicroBatchPlan {
  int64_t batch = 1;   // rows per optimiser step
  int64_t leaves = 1;  // micro-batches per step
  int ranks = 1;       // processes sharing the leaves

  std::string Check() const;  // "" or what is wrong
  int64_t RowBegin(int64_t leaf) const { return leaf * batch / leaves; }
  int64_t FirstLeaf(int rank) const { return static_cast<int64_t>(rank) * leaves / ranks; }
  int Owner(int64_t leaf) const;
  int64_t RankRowBegin(int rank) const { return RowBegin(FirstLeaf(rank)); }
  int64_t RankRows(int rank) const { return RankRowBegin(rank + 1) - RankRowBegin(rank); }
  int64_t MaxLeafRows() const;
};

// Sums the leaf buffers of the plan over its tree. `leaves[i]` is this rank's leaf
// FirstLeaf(rank) + i, `count` floats each; on return rank 0's leaves[0] holds the total (other
// buffers hold partial sums). `scratch` is resized as needed.
void TreeReduce(Communicator& comm, const MicroBatchPlan& plan, const std::vector<float*>& leaves, int64_t count,
                std::vector<float>* scratch);

// Sums the leaf buffers in leaf order, element by element (((l0 + l1) + l2) + ...), the running
// sum handed from rank to rank: the bytes of the one-process fold for every rank count (the
// pretraining's slot sum). On return rank 0's leaves[0] holds the total.
void ChainReduce(Communicator& comm, const MicroBatchPlan& plan, const std::vector<float*>& leaves, int64_t count,
                 std::vector<float>* scratch);
// Rank 0 receives the other ranks' leaf values (one double per leaf) into `values` (size leaves);
// the other ranks send theirs.
void GatherLeafValues(Communicator& comm, const MicroBatchPlan& plan, std::vector<double>* values);

// The L1 gradient of an MLP over this rank's leaves: forward, loss and backward per leaf (with
// the team), then the tree. The loss gradient is scaled by 1 / (outputs x batch), so the tree's
// sum is the gradient of the batch's mean L1.
class MlpLeafGradient {
 public:
  MlpLeafGradient(const MlpLayout& layout, const MicroBatchPlan& plan, int rank, ThreadTeam* team);
  // `inputs` (input_dim x RankRows) and `targets` (outputs x RankRows): this rank's rows,
  // column-major. On rank 0 the total gradient is written to `grads` and the batch's sum of
  // absolute errors returned (leaf sums added in leaf order); elsewhere 0 is returned.
  double Compute(Communicator& comm, const float* params, const float* inputs, const float* targets, float* grads);

 private:
  const MlpLayout& layout_;
  MicroBatchPlan plan_;
  int rank_;
  ThreadTeam* team_;
  MlpWorkspace<float> workspace_;
  Eigen::MatrixXf targets_;
  std::vector<ParameterVector<float>> leaf_grads_;
  std::vector<float> scratch_;
};

// Rank 0's end of an MLP job: opens it on the other ranks (when there are any), runs its steps,
// and closes it when destroyed (aborting the group if a step failed midway).
class MlpDataParallel {
 public:
  MlpDataParallel(Communicator& comm, const MlpLayout& layout, const MicroBatchPlan& plan, ThreadTeam* team);
  ~MlpDataParallel();
  MlpDataParallel(const MlpDataParallel&) = delete;
  MlpDataParallel& operator=(const MlpDataParallel&) = delete;

  // One step on the whole batch (inputs input_dim x batch, targets outputs x batch): the mean-L1
  // gradient into `grads`; returns the batch's sum of absolute errors.
  double Step(const float* params, const float* inputs, const float* targets, float* grads);

 private:
  Communicator& comm_;
  const MlpLayout& layout_;
  MicroBatchPlan plan_;
  MlpLeafGradient gradient_;
  bool mid_step_ = false;
};

// Ranks above 0: serve jobs until rank 0 ends them (EndDataParallelJobs).
void ServeDataParallelJobs(Communicator& comm);
// Rank 0, once, before leaving the group: releases the serving ranks.
void EndDataParallelJobs(Communicator& comm);

}  // namespace ngdf
