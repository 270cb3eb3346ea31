#include "trainer/data_parallel.h"

#include <algorithm>
#include <sstream>

#include "core/error.h"
#include "trainer/pretrain.h"

namespace ngdf {
namespace {

// What a serving rank needs to build the same network and plan: the MLP configuration, the
// plan's batch and leaves, and rank 0's thread count.
std::vector<int64_t> EncodeJob(const MlpConfig& config, const MicroBatchPlan& plan, int threads) {
  std::vector<int64_t> header{config.input_dim,
                              config.hidden_width,
                              config.hidden_layers,
                              config.output_dim,
                              static_cast<int64_t>(config.output_activation),
                              plan.batch,
                              plan.leaves,
                              threads,
                              static_cast<int64_t>(config.weight_norm_layers.size())};
  for (int layer : config.weight_norm_layers) header.push_back(layer);
  return header;
}

struct Job {
  MlpConfig config;
  MicroBatchPlan plan;
  int threads = 1;
};

Job DecodeJob(const std::vector<int64_t>& header, int ranks) {
  NGDF_CHECK(header.size() >= 9 && header.size() == 9 + static_cast<size_t>(header[8]),
             "data-parallel job header of " << header.size() << " words");
  Job job;
  job.config.input_dim = header[0];
  job.config.hidden_width = header[1];
  job.config.hidden_layers = static_cast<int>(header[2]);
  job.config.output_dim = header[3];
  job.config.output_activation = static_cast<OutputActivation>(header[4]);
  job.plan = MicroBatchPlan{header[5], header[6], ranks};
  job.threads = static_cast<int>(header[7]);
  job.config.weight_norm_layers.assign(header.begin() + 9, header.end());
  const std::string problem = job.config.Check() + job.plan.Check();
  NGDF_CHECK(problem.empty(), "data-parallel job header: " << problem);
  return job;
}

}  // namespace

ParallelControl ReceiveControl(Communicator& comm) {
  ParallelControl control;
  comm.Broadcast(&control, sizeof control, 0);
  return control;
}

void SendControl(Communicator& comm, ParallelOp op, int64_t value) {
  ParallelControl control{op, value};
  comm.Broadcast(&control, sizeof control, 0);
}

std::string MicroBatchPlan::Check() const {
  std::ostringstream problem;
  if (batch < 1)
    problem << "batch " << batch << " < 1";
  else if (leaves < 1 || leaves > batch)
    problem << "micro_batches must be in 1..batch_size (" << batch << "), got " << leaves;
  else if (ranks < 1 || ranks > leaves)
    problem << "training over " << ranks << " MPI ranks needs micro_batches >= " << ranks << " (it is " << leaves
            << "): each rank computes whole micro-batches, and the result is the same for every rank count up to "
               "micro_batches";
  return problem.str();
}

int MicroBatchPlan::Owner(int64_t leaf) const {
  int owner = static_cast<int>((leaf * ranks) / leaves);  // a lower bound; step up to the last r with FirstLeaf <= leaf
  while (owner + 1 < ranks && FirstLeaf(owner + 1) <= leaf) ++owner;
  while (FirstLeaf(owner) > leaf) --owner;
  return owner;
}

int64_t MicroBatchPlan::MaxLeafRows() const {
  int64_t rows = 0;
  for (int64_t leaf = 0; leaf < leaves; ++leaf) rows = std::max(rows, RowBegin(leaf + 1) - RowBegin(leaf));
  return rows;
}

void TreeReduce(Communicator& comm, const MicroBatchPlan& plan, const std::vector<float*>& leaves, int64_t count,
                std::vector<float>* scratch) {
  const int me = comm.rank();
  const int64_t first = plan.FirstLeaf(me);
  NGDF_CHECK(static_cast<int64_t>(leaves.size()) == plan.FirstLeaf(me + 1) - first,
             "TreeReduce: rank " << me << " passed " << leaves.size() << " leaves");
  const size_t bytes = static_cast<size_t>(count) * sizeof(float);
  auto add = [count](float* into, const float* from) {
    for (int64_t i = 0; i < count; ++i) into[i] += from[i];
  };
  int level = 0;
  // Within a level, nodes go in ascending order, so every rank sends to lower ranks before it
  // waits on higher ones: the highest rank never waits, and no cycle of waits can form.
  for (int64_t width = 1; width < plan.leaves; width *= 2, ++level) {
    for (int64_t left = 0; left + width < plan.leaves; left += 2 * width) {
      const int64_t right = left + width;
      const int left_owner = plan.Owner(left), right_owner = plan.Owner(right);
      if (left_owner == me && right_owner == me) {
        add(leaves[left - first], leaves[right - first]);
      } else if (left_owner == me) {
        scratch->resize(count);
        comm.Receive(scratch->data(), bytes, right_owner, kTreeTag + level);
        add(leaves[left - first], scratch->data());
      } else if (right_owner == me) {
        comm.Send(leaves[right - first], bytes, left_owner, kTreeTag + level);
      }
    }
  }
}

void ChainReduce(Communicator& comm, const MicroBatchPlan& plan, const std::vector<float*>& leaves, int64_t count,
                 std::vector<float>* scratch) {
  const int me = comm.rank(), ranks = comm.size();
  NGDF_CHECK(static_cast<int64_t>(leaves.size()) == plan.FirstLeaf(me + 1) - plan.FirstLeaf(me),
             "ChainReduce: rank " << me << " passed " << leaves.size() << " leaves");
  const size_t bytes = static_cast<size_t>(count) * sizeof(float);
  float* running = leaves[0];
  size_t next = 1;
  if (me > 0) {
    scratch->resize(count);
    running = scratch->data();
    comm.Receive(running, bytes, me - 1, kChainTag);
    next = 0;
  }
  for (; next < leaves.size(); ++next)
    for (int64_t i = 0; i < count; ++i) running[i] += leaves[next][i];
  if (ranks == 1) return;
  if (me + 1 < ranks) comm.Send(running, bytes, me + 1, kChainTag);
  if (me == ranks - 1) comm.Send(running, bytes, 0, kChainTag + 1);
  if (me == 0) comm.Receive(leaves[0], bytes, ranks - 1, kChainTag + 1);
}

void GatherLeafValues(Communicator& comm, const MicroBatchPlan& plan, std::vector<double>* values) {
  const int me = comm.rank();
  values->resize(plan.leaves);
  if (me != 0) {
    const int64_t begin = plan.FirstLeaf(me), end = plan.FirstLeaf(me + 1);
    comm.Send(values->data() + begin, sizeof(double) * (end - begin), 0, kLossTag);
    return;
  }
  for (int r = 1; r < plan.ranks; ++r) {
    const int64_t begin = plan.FirstLeaf(r), end = plan.FirstLeaf(r + 1);
    comm.Receive(values->data() + begin, sizeof(double) * (end - begin), r, kLossTag);
  }
}

MlpLeafGradient::MlpLeafGradient(const MlpLayout& layout, const MicroBatchPlan& plan, int rank, ThreadTeam* team)
    : layout_(layout),
      plan_(plan),
      rank_(rank),
      team_(team),
      workspace_(layout, plan.MaxLeafRows()),
      targets_(layout.config().output_dim, plan.MaxLeafRows()) {
  const std::string problem = plan.Check();
  NGDF_CHECK_INPUT(problem.empty(), "stages.train: " << problem);
  leaf_grads_.resize(plan.FirstLeaf(rank + 1) - plan.FirstLeaf(rank));
}

double MlpLeafGradient::Compute(Communicator& comm, const float* params, const float* inputs, const float* targets,
                                float* grads) {
  const int64_t first = plan_.FirstLeaf(rank_), last = plan_.FirstLeaf(rank_ + 1);
  const int64_t dim = layout_.config().input_dim, outputs = layout_.config().output_dim;
  const int64_t base = plan_.RankRowBegin(rank_), parameters = layout_.parameter_count();
  const float scale = static_cast<float>(1.0 / static_cast<double>(outputs * plan_.batch));
  std::vector<double> sums(plan_.leaves, 0.0);
  std::vector<float*> buffers;
  for (int64_t leaf = first; leaf < last; ++leaf) {
    float* buffer = rank_ == 0 && leaf == 0 && grads ? grads : nullptr;
    if (!buffer) {
      ParameterVector<float>& own = leaf_grads_[leaf - first];
      if (own.size() != static_cast<size_t>(parameters)) own.assign(parameters, 0.0f);
      buffer = own.data();
    }
    buffers.push_back(buffer);
    const int64_t r0 = plan_.RowBegin(leaf) - base, rows = plan_.RowBegin(leaf + 1) - plan_.RowBegin(leaf);
    std::copy(inputs + r0 * dim, inputs + (r0 + rows) * dim, workspace_.input().data());
    std::copy(targets + r0 * outputs, targets + (r0 + rows) * outputs, targets_.data());
    auto run = [&](ThreadTeam* team, int member) {
      MlpForwardMember(layout_, params, workspace_, rows, team, member);
      if (member == 0)
        sums[leaf] = L1LossSum<float>(workspace_.output(), targets_, rows, &workspace_.output_grad(), scale);
      if (team) team->Sync();
      MlpBackwardMember(layout_, params, workspace_, rows, buffer, false, team, member);
    };
    if (team_ && team_->size() > 1)
      team_->Run([&](int member) { run(team_, member); });
    else
      run(nullptr, 0);
  }
  TreeReduce(comm, plan_, buffers, parameters, &scratch_);
  GatherLeafValues(comm, plan_, &sums);
  if (rank_ != 0) return 0;
  double total = 0;
  for (double sum : sums) total += sum;
  if (buffers[0] != grads) std::copy(buffers[0], buffers[0] + parameters, grads);
  return total;
}

MlpDataParallel::MlpDataParallel(Communicator& comm, const MlpLayout& layout, const MicroBatchPlan& plan,
                                 ThreadTeam* team)
    : comm_(comm), layout_(layout), plan_(plan), gradient_(layout, plan, comm.rank(), team) {
  NGDF_CHECK(comm.rank() == 0, "MlpDataParallel runs on rank 0, not " << comm.rank());
  NGDF_CHECK(plan.ranks == comm.size(), "a plan for " << plan.ranks << " ranks in a group of " << comm.size());
  if (comm_.size() == 1) return;
  std::vector<int64_t> header = EncodeJob(layout.config(), plan, team ? team->size() : 1);
  SendControl(comm_, ParallelOp::kMlpJob, static_cast<int64_t>(header.size()));
  comm_.Broadcast(header.data(), header.size() * sizeof(int64_t), 0);
}

MlpDataParallel::~MlpDataParallel() {
  if (comm_.size() == 1) return;
  if (mid_step_) comm_.Abort(70);  // the other ranks wait inside the step's messages
  SendControl(comm_, ParallelOp::kEndJob);
}

double MlpDataParallel::Step(const float* params, const float* inputs, const float* targets, float* grads) {
  mid_step_ = true;
  if (comm_.size() > 1) {
    const int64_t dim = layout_.config().input_dim, outputs = layout_.config().output_dim;
    SendControl(comm_, ParallelOp::kStep);
    comm_.Broadcast(const_cast<float*>(params), sizeof(float) * layout_.parameter_count(), 0);
    for (int r = 1; r < comm_.size(); ++r) {
      const int64_t begin = plan_.RankRowBegin(r), rows = plan_.RankRows(r);
      comm_.Send(inputs + begin * dim, sizeof(float) * rows * dim, r, kInputsTag);
      comm_.Send(targets + begin * outputs, sizeof(float) * rows * outputs, r, kTargetsTag);
    }
  }
  const double sum = gradient_.Compute(comm_, params, inputs, targets, grads);
  mid_step_ = false;
  return sum;
}

namespace {

void ServeMlpJob(Communicator& comm, int64_t header_words) {
  std::vector<int64_t> header(header_words);
  comm.Broadcast(header.data(), header.size() * sizeof(int64_t), 0);
  const Job job = DecodeJob(header, comm.size());
  const MlpLayout layout(job.config);
  ThreadTeam team(job.threads);
  MlpLeafGradient gradient(layout, job.plan, comm.rank(), &team);
  const int64_t rows = job.plan.RankRows(comm.rank());
  ParameterVector<float> params(layout.parameter_count(), 0.0f);
  std::vector<float> inputs(rows * job.config.input_dim), targets(rows * job.config.output_dim);
  for (;;) {
    const ParallelControl control = ReceiveControl(comm);
    if (control.op == ParallelOp::kEndJob) return;
    NGDF_CHECK(control.op == ParallelOp::kStep,
               "data-parallel rank " << comm.rank() << ": unexpected op " << static_cast<int64_t>(control.op));
    comm.Broadcast(params.data(), sizeof(float) * params.size(), 0);
    comm.Receive(inputs.data(), sizeof(float) * inputs.size(), 0, kInputsTag);
    comm.Receive(targets.data(), sizeof(float) * targets.size(), 0, kTargetsTag);
    gradient.Compute(comm, params.data(), inputs.data(), targets.data(), nullptr);
  }
}

}  // namespace

void ServeDataParallelJobs(Communicator& comm) {
  for (;;) {
    const ParallelControl control = ReceiveControl(comm);
    switch (control.op) {
      case ParallelOp::kQuit:
        return;
      case ParallelOp::kMlpJob:
        ServeMlpJob(comm, control.value);
        break;
      case ParallelOp::kPretrainJob:
        ServePretrainJob(comm, control.value);
        break;
      default:
        throw Error("data-parallel rank " + std::to_string(comm.rank()) + ": unexpected op " +
                    std::to_string(static_cast<int64_t>(control.op)) + " between jobs");
    }
  }
}

void EndDataParallelJobs(Communicator& comm) {
  if (comm.size() > 1 && comm.rank() == 0) SendControl(comm, ParallelOp::kQuit);
}

}  // namespace ngdf
