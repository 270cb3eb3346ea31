// Training throughput of the NGDF decoder (775 -> 8 x 512 -> 6, weight norm, softplus, L1, Adam)
// at batch 20 and 256 on 1 and 2 threads, the planner's call (distance + pose gradient, batch 1),
// and the float32 GEMM rate of this build, for the ratios printed by scripts/bench.sh against
// shared/bench/peers/train_throughput.py, pose_grad.py and sgemm.py.
//
//   build/bench/train_bench [min_seconds]
// The step is Trainer::StepOnBatch on a pool of 8 pre-generated random batches, like the peer.
#include <Eigen/Core>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <vector>

#include "bench/trainer_fixtures.h"
#include "core/allocator.h"
#include "core/random.h"
#include "models/adam.h"
#include "models/mlp.h"
#include "models/thread_team.h"
#include "planner/grasp_field.h"
#include "trainer/trainer.h"

namespace ngdf {
namespace {

using Clock = std::chrono::steady_clock;

template <typename F>
double MedianSeconds(F&& call, double min_seconds) {
  call();
  std::vector<double> repeats;
  for (int r = 0; r < 5; ++r) {
    const auto start = Clock::now();
    int64_t n = 0;
    double elapsed = 0;
    do {
      call();
      ++n;
      elapsed = std::chrono::duration<double>(Clock::now() - start).count();
    } while (elapsed < min_seconds / 5);
    repeats.push_back(elapsed / double(n));
  }
  std::sort(repeats.begin(), repeats.end());
  return repeats[2];
}

void TrainThroughput(int64_t batch, int threads, double min_seconds) {
  const MlpConfig config = PeerArchitecture();
  TrainingSet data = DummySet(batch * 2);
  TrainOptions options;
  options.batch_size = batch;
  options.steps = 1;
  Trainer trainer(config, data, options, 0, threads);
  Random random(1);
  std::vector<std::vector<float>> inputs(8), targets(8);
  for (int b = 0; b < 8; ++b) {
    for (int64_t i = 0; i < config.input_dim * batch; ++i) inputs[b].push_back(static_cast<float>(random.Normal()));
    for (int64_t i = 0; i < 6 * batch; ++i) targets[b].push_back(static_cast<float>(random.Uniform()));
  }
  int next = 0;
  const double seconds = MedianSeconds(
      [&] {
        trainer.StepOnBatch(inputs[next & 7].data(), targets[next & 7].data());
        ++next;
      },
      min_seconds);
  const double samples = double(batch) / seconds;
  const double gflops = samples * 6.0 * double(trainer.layout().forward_macs()) / 1e9;
  std::printf("INFO train batch %lld threads %d: %.3f ms/step, %.1f GFLOP/s (3 x forward FLOPs)\n",
              static_cast<long long>(batch), threads, seconds * 1e3, gflops);
  std::printf("RESULT train_wn_b%lld_t%d_ngdf %.6g samples/s\n", static_cast<long long>(batch), threads, samples);
  std::printf("RESULT train_gflops_b%lld_t%d_ngdf %.4g GFLOP/s\n", static_cast<long long>(batch), threads, gflops);
}

// The alternative to splitting layers by rows: each thread runs forward and backward on its half
// of the batch with its own workspace and gradient buffer, then the halves are summed (in a fixed
// order) and Adam runs split by ranges. Measured here to choose between the two.
void DataParallelThroughput(int64_t batch, double min_seconds) {
  const MlpConfig config = PeerArchitecture();
  const MlpLayout layout(config);
  const int threads = 2;
  ThreadTeam team(threads);
  ParameterVector<float> params(layout.parameter_count());
  InitializeMlp(layout, 0, params.data());
  std::vector<ParameterVector<float>> grads(threads, ParameterVector<float>(layout.parameter_count(), 0.0f));
  std::vector<std::unique_ptr<MlpWorkspace<float>>> workspaces;
  for (int t = 0; t < threads; ++t) workspaces.push_back(std::make_unique<MlpWorkspace<float>>(layout, batch));
  Adam<float> adam(layout.parameter_count(), AdamOptions{});
  Random random(1);
  Eigen::MatrixXf inputs(config.input_dim, batch), targets(6, batch);
  for (int64_t i = 0; i < inputs.size(); ++i) inputs.data()[i] = static_cast<float>(random.Normal());
  for (int64_t i = 0; i < targets.size(); ++i) targets.data()[i] = static_cast<float>(random.Uniform());
  int64_t step = 0;
  const double seconds = MedianSeconds(
      [&] {
        ++step;
        team.Run([&](int member) {
          const auto [c0, c1] = SplitRows(batch, member, threads, 1);
          MlpWorkspace<float>& ws = *workspaces[size_t(member)];
          const int64_t count = c1 - c0;
          ws.input().leftCols(count) = inputs.middleCols(c0, count);
          MlpForward(layout, params.data(), ws, count);
          const float scale = 1.0f / float(6 * batch);
          ws.output_grad().leftCols(count) =
              (ws.output().leftCols(count) - targets.middleCols(c0, count)).unaryExpr([scale](float d) {
                return d > 0 ? scale : (d < 0 ? -scale : 0.0f);
              });
          MlpBackward(layout, params.data(), ws, count, grads[size_t(member)].data(), false);
          team.Sync();
          const auto [p0, p1] = SplitRows(layout.parameter_count(), member, threads, kTensorAlignment);
          for (int64_t i = p0; i < p1; ++i) grads[0][size_t(i)] += grads[1][size_t(i)];
          adam.Update(params.data(), grads[0].data(), p0, p1, step);
        });
      },
      min_seconds);
  std::printf("RESULT train_dataparallel_b%lld_t2_ngdf %.6g samples/s\n", static_cast<long long>(batch),
              double(batch) / seconds);
}

void PoseGradient(double min_seconds) {
  MlpConfig config = PeerArchitecture();
  const MlpLayout layout(config);
  ParameterVector<float> params(layout.parameter_count());
  InitializeMlp(layout, 0, params.data());
  GraspFieldInfo info;
  info.latent = LatentSource::kZero;
  info.latent_dim = 768;
  const GraspField field(FoldedConfig(config), FoldWeightNorm(layout, params.data()), info);
  GraspFieldEvaluator evaluator(field, 1);
  std::vector<float> input(775, 0.0f), gradient(775);
  Random random(2);
  for (auto& value : input) value = static_cast<float>(random.Normal());
  const double full = MedianSeconds(
      [&] {
        evaluator.MeanDistanceWithGradient(input.data(), gradient.data());
        for (int k = 0; k < 7; ++k) input[size_t(k)] -= 1e-4f * gradient[size_t(k)];  // like a planner step
      },
      min_seconds);
  std::printf("INFO pose gradient through the whole input (latent included): %.1f us/call\n", full * 1e6);
  // The planner's call: the object's latent is fixed while the pose moves.
  evaluator.SetLatent(input.data() + 7);
  std::vector<float> pose(input.begin(), input.begin() + 7), pose_gradient(7);
  const double seconds = MedianSeconds(
      [&] {
        evaluator.MeanDistanceWithPoseGradient(pose.data(), pose_gradient.data());
        for (int k = 0; k < 7; ++k) pose[size_t(k)] -= 1e-4f * pose_gradient[size_t(k)];
      },
      min_seconds);
  std::printf("RESULT posegrad_folded_b1_t1_ngdf %.6g us/call\n", seconds * 1e6);
}

void GemmRate(int threads, double min_seconds) {
  const int64_t n = 2048;
  using RowMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  const RowMatrix a = RowMatrix::Random(n, n), b = RowMatrix::Random(n, n);
  RowMatrix c(n, n);
  ThreadTeam team(threads);
  const double seconds = MedianSeconds(
      [&] {
        team.Run([&](int member) {
          const auto [r0, r1] = SplitRows(n, member, team.size());
          c.middleRows(r0, r1 - r0).noalias() = a.middleRows(r0, r1 - r0) * b;
        });
      },
      min_seconds);
  std::printf("RESULT gemm_eigen_fp32_n2048_t%d %.4g GFLOP/s\n", threads, 2.0 * n * n * n / seconds / 1e9);
}

}  // namespace
}  // namespace ngdf

int main(int argc, char** argv) {
  ngdf::KeepLargeAllocationsOnTheHeap();
  const double min_seconds = argc > 1 ? std::atof(argv[1]) : 3.0;
  for (int threads : {1, 2}) ngdf::GemmRate(threads, min_seconds);
  for (int64_t batch : {20, 256})
    for (int threads : {1, 2}) ngdf::TrainThroughput(batch, threads, min_seconds);
  for (int64_t batch : {20, 256}) ngdf::DataParallelThroughput(batch, min_seconds);
  ngdf::PoseGradient(min_seconds);
  return 0;
}
