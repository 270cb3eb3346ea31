// Data-parallel training throughput and the communication of one step, for the scaling model in
// docs/experiments/scaling.md. Run alone (one process) or under an MPI launcher:
//
//   build/bench/data_parallel_bench [batch] [micro_batches] [threads] [seconds]
//   mpirun -np 2 build/bench/data_parallel_bench 256 2 1 3
//
// Prints the training samples/s of Trainer::StepOnBatch over the group (the NGDF decoder,
// 775 -> 8 x 512 -> 6, weight norm, L1, Adam) and, timed apart, the per-step communication: the
// parameters' broadcast plus the tree reduction of one gradient per rank.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "bench/bench_util.h"
#include "bench/trainer_fixtures.h"
#include "core/random.h"
#include "distributed/communicator.h"
#include "trainer/data_parallel.h"
#include "trainer/trainer.h"

namespace ngdf {
namespace {

struct Settings {
  int64_t batch = 256;
  int64_t micro_batches = 2;
  int threads = 1;
  double seconds = 3;
};

// Rank 0: steps on 8 pre-generated random batches for about `seconds`; returns samples/s.
double TrainingSamplesPerSecond(Communicator& world, const Settings& s) {
  const MlpConfig config = PeerArchitecture();
  TrainingSet data = DummySet(s.batch * 2);
  TrainOptions options;
  options.batch_size = s.batch;
  options.micro_batches = s.micro_batches;
  options.steps = 1;
  Trainer trainer(config, data, options, 0, s.threads, &world);
  Random random(1);
  std::vector<std::vector<float>> inputs(8), targets(8);
  for (int b = 0; b < 8; ++b) {
    for (int64_t i = 0; i < config.input_dim * s.batch; ++i) inputs[b].push_back(static_cast<float>(random.Normal()));
    for (int64_t i = 0; i < 6 * s.batch; ++i) targets[b].push_back(static_cast<float>(random.Uniform()));
  }
  trainer.StepOnBatch(inputs[0].data(), targets[0].data());
  int64_t steps = 0;
  const double start = bench::Now();
  while (bench::Now() - start < s.seconds) {
    trainer.StepOnBatch(inputs[steps & 7].data(), targets[steps & 7].data());
    ++steps;
  }
  return static_cast<double>(steps * s.batch) / (bench::Now() - start);
}

// Every rank: the messages of one step without the arithmetic (broadcast of the parameters,
// tree reduction of one gradient per rank); returns seconds per step on rank 0.
double CommunicationSeconds(Communicator& world, int64_t parameters, double seconds) {
  const MicroBatchPlan plan{world.size(), world.size(), world.size()};
  std::vector<float> params(parameters, 0.5f), gradient(parameters, 0.25f), scratch;
  auto step = [&] {
    world.Broadcast(params.data(), sizeof(float) * params.size(), 0);
    TreeReduce(world, plan, {gradient.data()}, parameters, &scratch);
  };
  // Rank 0 times a first step and tells every rank the repeat count, so all run the same loop.
  const double first = bench::Now();
  step();
  int64_t repeats = std::max<int64_t>(5, static_cast<int64_t>(seconds / std::max(1e-6, bench::Now() - first)));
  world.Broadcast(&repeats, sizeof repeats, 0);
  const double start = bench::Now();
  for (int64_t r = 0; r < repeats; ++r) step();
  return (bench::Now() - start) / static_cast<double>(repeats);
}

int Run(int argc, char** argv) {
  Settings s;
  if (argc > 1) s.batch = std::atoll(argv[1]);
  if (argc > 2) s.micro_batches = std::atoll(argv[2]);
  if (argc > 3) s.threads = std::atoi(argv[3]);
  if (argc > 4) s.seconds = std::atof(argv[4]);
  Communicator& world = World();
  const int64_t parameters = MlpLayout(PeerArchitecture()).parameter_count();
  double samples_per_second = 0;
  if (world.rank() == 0)
    samples_per_second = TrainingSamplesPerSecond(world, s);
  else
    ServeDataParallelJobs(world);
  EndDataParallelJobs(world);
  const double communication = world.size() > 1 ? CommunicationSeconds(world, parameters, s.seconds) : 0;
  if (world.rank() == 0) {
    std::printf("%s\n", bench::MachineLine().c_str());
    std::printf(
        "RESULT ranks=%d threads_per_rank=%d batch=%lld micro_batches=%lld samples_per_second=%.1f "
        "step_seconds=%.6f communication_seconds=%.6f gradient_mb=%.2f\n",
        world.size(), s.threads, static_cast<long long>(s.batch), static_cast<long long>(s.micro_batches),
        samples_per_second, static_cast<double>(s.batch) / samples_per_second, communication,
        static_cast<double>(parameters) * 4 / 1e6);
  }
  return 0;
}

}  // namespace
}  // namespace ngdf

int main(int argc, char** argv) {
  ngdf::StartWorld(&argc, &argv);
  const int code = ngdf::Run(argc, argv);
  ngdf::StopWorld();
  return code;
}
