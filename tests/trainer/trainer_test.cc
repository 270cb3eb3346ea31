// The training loop (learns, resumes bit-exactly, same bytes for a fixed thread or rank count),
// the streamed sampler and the planner's loader. The sampler's frames and augmentation:
// training_set_test.cc.
#include <gtest/gtest.h>

#include <thread>

#include <algorithm>
#include <cmath>
#include <set>

#include "core/error.h"
#include "core/random.h"
#include "geometry/control_points.h"
#include "geometry/farthest_point_sampling.h"
#include "geometry/geometry.h"
#include "geometry/gripper.h"
#include "io/queries_file.h"
#include "pipeline/options.h"
#include "planner/grasp_field.h"
#include "stages/export/export.h"
#include "tests/test_util.h"
#include "tests/trainer/synthetic_objects.h"
#include "trainer/checkpoint.h"
#include "trainer/trainer.h"
#include "trainer/training_set.h"

namespace ngdf {
namespace {

using namespace trainer_testing;

MlpConfig TinyModel(int64_t input_dim) {
  MlpConfig model;
  model.input_dim = input_dim;
  model.hidden_width = 32;
  model.hidden_layers = 3;
  model.weight_norm_layers = {1, 2, 3};
  return model;
}

TrainOptions TinyTraining(int64_t steps) {
  TrainOptions options;
  options.batch_size = 16;
  options.steps = steps;
  options.learning_rate = 1e-3;
  options.log_every = 10;
  options.validate_every = 25;
  options.checkpoint_every = 1000;
  return options;
}

TEST(TrainerTest, LearnsTheSyntheticField) {
  TrainingSet data({SyntheticObject(600, 4, false)}, SamplerOptions{}, 0);
  Trainer trainer(TinyModel(7), data, TinyTraining(400), 0, 1);
  const double before = trainer.Validate();
  const TrainSummary summary = trainer.Run();
  EXPECT_TRUE(summary.finished);
  EXPECT_EQ(summary.step, 400);
  EXPECT_LT(summary.final_validation_loss, 0.6 * before) << "before " << before;
  EXPECT_NEAR(summary.final_validation_loss, trainer.Validate(), 1e-12);
}

// Issue 24, 4: a diverged training stops at the step where the loss stops being finite, so no
// NaN model reaches export.
TEST(TrainerTest, ANonFiniteLossStopsTrainingNamingTheStep) {
  TrainingSet data({SyntheticObject(600, 4, false)}, SamplerOptions{}, 0);
  TrainOptions options = TinyTraining(400);
  options.learning_rate = 1e12;
  Trainer trainer(TinyModel(7), data, options, 0, 1);
  try {
    trainer.Run();
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("training step "), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("not finite"), std::string::npos) << e.what();
  }
}

TEST(TrainerTest, KilledAndResumedTrainingEqualsTheUninterruptedRun) {
  SamplerOptions options;
  options.frame = PoseFrame::kCloud;
  options.rotation_augmentation = 0.7;
  const testing::ScratchDir scratch("trainer_resume");
  auto make_data = [&] { return TrainingSet({SyntheticObject(300, 5, true)}, options, 11); };
  TrainingSet straight_data = make_data();
  Trainer straight(TinyModel(7), straight_data, TinyTraining(60), 11, 2);
  straight.Run();

  TrainingSet first_data = make_data();
  Trainer first(TinyModel(7), first_data, TinyTraining(60), 11, 2);
  TrainCallbacks stop_at_30;
  stop_at_30.should_stop = [&] { return first.step() == 30; };
  EXPECT_FALSE(first.Run(stop_at_30).finished);
  const auto path = scratch.path() / "step_30.h5";
  WriteCheckpoint(path, first.Snapshot("stamp"));

  TrainingSet second_data = make_data();
  Trainer second(TinyModel(7), second_data, TinyTraining(60), 11, 2);
  const TrainingCheckpoint loaded = ReadCheckpoint(path);
  EXPECT_EQ(loaded.stamp, "stamp");
  EXPECT_EQ(loaded.step, 30);
  second.Restore(loaded);
  EXPECT_TRUE(second.Run().finished);
  EXPECT_EQ(second.params(), straight.params());
  const auto a = second.Snapshot("s"), b = straight.Snapshot("s");
  EXPECT_EQ(a.first_moment, b.first_moment);
  EXPECT_EQ(a.second_moment, b.second_moment);
  ASSERT_EQ(a.history.size(), b.history.size());
  for (size_t i = 0; i < a.history.size(); ++i) {
    EXPECT_EQ(a.history[i].train_loss, b.history[i].train_loss);
    EXPECT_EQ(a.history[i].validation_loss, b.history[i].validation_loss);
  }
  // And the files: same state, same bytes.
  WriteCheckpoint(scratch.path() / "a.h5", a);
  WriteCheckpoint(scratch.path() / "b.h5", b);
  EXPECT_EQ(testing::FileBytes(scratch.path() / "a.h5"), testing::FileBytes(scratch.path() / "b.h5"));
}

TEST(TrainerTest, CosineScheduleAnnealsFromTheRateToZeroAndNamesABadSchedule) {
  TrainOptions options = TinyTraining(100);
  EXPECT_EQ(LearningRateScale(options.learning_rate_schedule, 37, 100), 1.0) << "constant is the default";
  options.learning_rate_schedule = LearningRateSchedule::kCosine;
  EXPECT_EQ(LearningRateScale(options.learning_rate_schedule, 0, 100), 1.0);
  EXPECT_NEAR(LearningRateScale(options.learning_rate_schedule, 50, 100), 0.5, 1e-15);
  EXPECT_NEAR(LearningRateScale(options.learning_rate_schedule, 25, 100), 0.5 * (1 + std::sqrt(0.5)), 1e-15);
  EXPECT_GT(LearningRateScale(options.learning_rate_schedule, 99, 100), 0.0);
  EXPECT_LT(LearningRateScale(options.learning_rate_schedule, 99, 100), 1e-3);
  for (int64_t step = 1; step < 100; ++step)
    EXPECT_LT(LearningRateScale(options.learning_rate_schedule, step, 100),
              LearningRateScale(options.learning_rate_schedule, step - 1, 100))
        << step;
  try {
    ReadOptions(YAML::Load("{learning_rate_schedule: linear}"), "stages.train", PathContext{}, options);
    ADD_FAILURE() << "a linear schedule was accepted";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what())
                  .find("'stages.train.learning_rate_schedule' must be constant or cosine, got 'linear'"),
              std::string::npos)
        << error.what();
  }
}

TEST(TrainerTest, CosineTrainingTakesSmallerStepsAndResumesBitExactly) {
  auto make_data = [] { return TrainingSet({SyntheticObject(300, 5, false)}, SamplerOptions{}, 3); };
  TrainOptions cosine = TinyTraining(60);
  cosine.learning_rate_schedule = LearningRateSchedule::kCosine;
  TrainingSet constant_data = make_data(), straight_data = make_data();
  Trainer constant(TinyModel(7), constant_data, TinyTraining(60), 3, 2);
  Trainer straight(TinyModel(7), straight_data, cosine, 3, 2);
  ASSERT_EQ(constant.params(), straight.params()) << "the schedule must not change the initialisation";
  const ParameterVector<float> initial = constant.params();
  constant.Run();
  straight.Run();
  // Every cosine step is at most the constant one (Adam's steps scale with the rate), so the
  // annealed run ends nearer its start.
  double moved_constant = 0, moved_cosine = 0;
  for (size_t i = 0; i < initial.size(); ++i) {
    moved_constant += std::abs(double(constant.params()[i]) - double(initial[i]));
    moved_cosine += std::abs(double(straight.params()[i]) - double(initial[i]));
  }
  EXPECT_LT(moved_cosine, moved_constant);

  TrainingSet first_data = make_data();
  Trainer first(TinyModel(7), first_data, cosine, 3, 2);
  TrainCallbacks stop_at_20;
  stop_at_20.should_stop = [&] { return first.step() == 20; };
  first.Run(stop_at_20);
  TrainingSet second_data = make_data();
  Trainer second(TinyModel(7), second_data, cosine, 3, 2);
  second.Restore(first.Snapshot("s"));
  second.Run();
  EXPECT_EQ(second.params(), straight.params());

  // A schedule's rates depend on the end, so a checkpoint of a run with another length is refused.
  TrainOptions longer = cosine;
  longer.steps = 90;
  TrainingSet longer_data = make_data();
  Trainer resumed_longer(TinyModel(7), longer_data, longer, 3, 2);
  try {
    resumed_longer.Restore(first.Snapshot("s"));
    FAIL() << "resumed a cosine run with another total_steps";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("total_steps"), std::string::npos) << error.what();
  }
}

TEST(TrainerTest, RestoreRejectsAnotherConfiguration) {
  TrainingSet data({SyntheticObject(100, 6, false)}, SamplerOptions{}, 0);
  Trainer trainer(TinyModel(7), data, TinyTraining(10), 0, 1);
  TrainingCheckpoint checkpoint = trainer.Snapshot("");
  checkpoint.batch_size = 99;
  try {
    trainer.Restore(checkpoint);
    FAIL() << "restored a checkpoint with another batch size";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("batch_size differs"), std::string::npos) << error.what();
  }
}

TEST(GraspFieldTest, ExportedFieldMatchesTheTrainerAndItsPoseGradientMatchesFiniteDifferences) {
  const testing::ScratchDir scratch("grasp_field");
  TrainingSet data({SyntheticObject(200, 7, false)}, SamplerOptions{}, 0);
  Trainer trainer(TinyModel(7), data, TinyTraining(50), 3, 1);
  trainer.Run();
  TrainingCheckpoint checkpoint = trainer.Snapshot("stamp");
  checkpoint.objects = {"synthetic"};
  WriteModelFile(scratch.path() / "ngdf_model.h5", ModelFromCheckpoint(checkpoint));
  const GraspField field = GraspField::Load(scratch.path() / "ngdf_model.h5");
  EXPECT_EQ(field.info().frame, PoseFrame::kObject);
  EXPECT_EQ(field.info().trained_steps, 50);
  EXPECT_EQ(field.input_dim(), 7);

  // Weight normalisation folded: the same outputs as the training network.
  const int64_t rows = data.validation_rows();
  std::vector<float> inputs(size_t(rows * 7)), targets(size_t(rows * 6)), outputs(size_t(rows * 6));
  data.FillValidation(0, rows, inputs.data(), targets.data());
  GraspFieldEvaluator evaluator(field, 8);
  evaluator.Evaluate(inputs.data(), rows, outputs.data());
  MlpWorkspace<float> ws(trainer.layout(), rows);
  std::copy(inputs.begin(), inputs.end(), ws.input().data());
  MlpForward(trainer.layout(), trainer.params().data(), ws, rows);
  for (int64_t i = 0; i < rows * 6; ++i) EXPECT_NEAR(outputs[size_t(i)], ws.output().data()[i], 1e-5);

  // d(mean distance)/d(input) against central differences of the loaded field.
  Random random(3);
  float input[7];
  field.EncodeWristPose(RandomPose(random, 0.2), input);
  float gradient[7];
  evaluator.MeanDistanceWithGradient(input, gradient);
  for (int k = 0; k < 7; ++k) {
    float up[7], down[7], unused[7];
    std::copy(input, input + 7, up);
    std::copy(input, input + 7, down);
    up[k] += 1e-3f;
    down[k] -= 1e-3f;
    const double numeric =
        (evaluator.MeanDistanceWithGradient(up, unused) - evaluator.MeanDistanceWithGradient(down, unused)) / 2e-3;
    EXPECT_NEAR(gradient[k], numeric, 2e-3 * (1 + std::abs(numeric))) << "input " << k;
  }
  // The planner's path (latent fixed once, pose columns only) gives the same value and gradient.
  evaluator.SetLatent(input + 7);
  float pose_gradient[7];
  const float mean = evaluator.MeanDistanceWithPoseGradient(input, pose_gradient);
  EXPECT_NEAR(mean, evaluator.MeanDistanceWithGradient(input, gradient), 1e-6);
  for (int k = 0; k < 7; ++k) EXPECT_NEAR(pose_gradient[k], gradient[k], 1e-6 * (1 + std::abs(gradient[k])));
}

TEST(GraspFieldTest, PosePathWithAFixedLatentMatchesTheFullGradient) {
  MlpConfig config = TinyModel(7 + 5);
  config.weight_norm_layers.clear();
  const MlpLayout layout(config);
  ParameterVector<float> params(layout.parameter_count());
  InitializeMlp(layout, 4, params.data());
  GraspFieldInfo info;
  info.latent = LatentSource::kZero;
  info.latent_dim = 5;
  const GraspField field(config, params, info);
  GraspFieldEvaluator evaluator(field, 1);
  Random random(8);
  float input[12], gradient[12], pose_gradient[7];
  for (float& v : input) v = static_cast<float>(random.Normal());
  const float full = evaluator.MeanDistanceWithGradient(input, gradient);
  evaluator.SetLatent(input + 7);
  const float fast = evaluator.MeanDistanceWithPoseGradient(input, pose_gradient);
  EXPECT_NEAR(fast, full, 1e-6);
  for (int k = 0; k < 7; ++k) EXPECT_NEAR(pose_gradient[k], gradient[k], 1e-5 * (1 + std::abs(gradient[k]))) << k;
}

TEST(GraspFieldTest, AnEnsembleIsTheMeanOfItsMembersAndItsGradientMatchesFiniteDifferences) {
  const testing::ScratchDir scratch("grasp_field_ensemble");
  TrainingSet data({SyntheticObject(200, 7, false)}, SamplerOptions{}, 0);
  auto train_and_export = [&](const MlpConfig& model, uint64_t seed, const std::string& name) {
    Trainer trainer(model, data, TinyTraining(30), seed, 1);
    trainer.Run();
    TrainingCheckpoint checkpoint = trainer.Snapshot("stamp");
    checkpoint.objects = {"synthetic"};
    WriteModelFile(scratch.path() / name, ModelFromCheckpoint(checkpoint));
    return scratch.path() / name;
  };
  const auto a = train_and_export(TinyModel(7), 3, "a.h5"), b = train_and_export(TinyModel(7), 4, "b.h5");
  const GraspField field_a = GraspField::Load(a), field_b = GraspField::Load(b);
  const GraspField ensemble = GraspField::LoadEnsemble({a, b});
  EXPECT_EQ(field_a.members(), 1);
  EXPECT_EQ(ensemble.members(), 2);

  const int64_t rows = 20;
  std::vector<float> inputs(size_t(rows * 7)), targets(size_t(rows * 6));
  data.FillValidation(0, rows, inputs.data(), targets.data());
  std::vector<float> out_a(size_t(rows * 6)), out_b(out_a), out_mean(out_a), out_alone(out_a);
  GraspFieldEvaluator eval_a(field_a, 8), eval_b(field_b, 8), eval_mean(ensemble, 8);
  eval_a.Evaluate(inputs.data(), rows, out_a.data());
  eval_b.Evaluate(inputs.data(), rows, out_b.data());
  eval_mean.Evaluate(inputs.data(), rows, out_mean.data());
  double largest_gap = 0;
  for (size_t i = 0; i < out_a.size(); ++i) {
    EXPECT_NEAR(out_mean[i], 0.5f * (out_a[i] + out_b[i]), 1e-6);
    largest_gap = std::max(largest_gap, double(std::abs(out_a[i] - out_b[i])));
  }
  EXPECT_GT(largest_gap, 1e-3) << "two initialisations should give two different fields";
  // A one-member ensemble is the field itself, to the bit.
  const GraspField alone = GraspField::LoadEnsemble({a});
  GraspFieldEvaluator eval_alone(alone, 8);
  eval_alone.Evaluate(inputs.data(), rows, out_alone.data());
  EXPECT_EQ(out_alone, out_a);

  // The gradient of the mean, checked against central differences and against the pose path.
  float input[7], gradient[7], unused[7], pose_gradient[7];
  std::copy_n(inputs.data(), 7, input);
  const float mean = eval_mean.MeanDistanceWithGradient(input, gradient);
  float ga[7], gb[7];
  EXPECT_NEAR(mean, 0.5f * (eval_a.MeanDistanceWithGradient(input, ga) + eval_b.MeanDistanceWithGradient(input, gb)),
              1e-6);
  for (int k = 0; k < 7; ++k) {
    float up[7], down[7];
    std::copy_n(input, 7, up);
    std::copy_n(input, 7, down);
    up[k] += 1e-3f;
    down[k] -= 1e-3f;
    const double numeric =
        (eval_mean.MeanDistanceWithGradient(up, unused) - eval_mean.MeanDistanceWithGradient(down, unused)) / 2e-3;
    EXPECT_NEAR(gradient[k], numeric, 2e-3 * (1 + std::abs(numeric))) << "input " << k;
    EXPECT_NEAR(gradient[k], 0.5f * (ga[k] + gb[k]), 1e-6) << "input " << k;
  }
  eval_mean.SetLatent(input + 7);
  EXPECT_NEAR(eval_mean.MeanDistanceWithPoseGradient(input, pose_gradient), mean, 1e-6);
  for (int k = 0; k < 7; ++k) EXPECT_NEAR(pose_gradient[k], gradient[k], 1e-6 * (1 + std::abs(gradient[k]))) << k;

  // A member of another shape is refused, naming both files.
  MlpConfig wider = TinyModel(7);
  wider.hidden_width = 48;
  const auto c = train_and_export(wider, 3, "wider.h5");
  try {
    GraspField::LoadEnsemble({a, c});
    FAIL() << "joined fields of two shapes";
  } catch (const InputError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("wider.h5 cannot join an ensemble with"), std::string::npos) << message;
    EXPECT_NE(message.find("the decoder's shape differs"), std::string::npos) << message;
  }
}

TEST(GraspFieldTest, LoadNamesTheFileAndTheProblem) {
  const testing::ScratchDir scratch("grasp_field_bad");
  try {
    GraspField::Load(scratch.path() / "absent.h5");
    FAIL();
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("absent.h5: no such model file"), std::string::npos);
  }
}

// Issue 24, 9: the thread count does not change what training computes. The layers are wide
// enough (200 rows) that the members' row blocks end at different places for 1, 2 and 3 threads.
TEST(TrainerTest, TheThreadCountDoesNotChangeTheWeights) {
  MlpConfig model = TinyModel(7);
  model.hidden_width = 200;
  std::vector<ParameterVector<float>> params;
  std::vector<double> losses;
  for (int threads : {1, 2, 3}) {
    TrainingSet data({SyntheticObject(300, 5, false)}, SamplerOptions{}, 3);
    Trainer trainer(model, data, TinyTraining(12), 3, threads);
    const TrainSummary summary = trainer.Run();
    params.push_back(trainer.params());
    losses.push_back(summary.final_validation_loss);
  }
  EXPECT_EQ(params[0], params[1]);
  EXPECT_EQ(params[0], params[2]);
  EXPECT_EQ(losses[0], losses[1]);
  EXPECT_EQ(losses[0], losses[2]);
}

// Issue 23: query rows beyond the memory budget are streamed from the files. An epoch holds the
// same rows, each with the same cloud and rotation, in another order; validation is the same;
// a batch depends on the step alone (a fresh set asked for step k gives step k).
TEST(TrainingSetTest, StreamedRowsAreTheLoadedRowsInAnotherOrder) {
  testing::ScratchDir dir("stream");
  std::vector<TrainingObject> loaded, streamed;
  for (int o = 0; o < 3; ++o) {
    TrainingObject object = SyntheticObject(230 + 40 * o, 20 + o, true);
    object.queries.object_id = "object" + std::to_string(o);
    const auto path = dir.path() / ("q" + std::to_string(o) + ".h5");
    WriteQueriesFile(path, object.queries);
    TrainingObject header = object;
    header.queries = ReadQueriesHeader(path);
    header.queries_path = path;
    loaded.push_back(object);
    streamed.push_back(header);
  }
  SamplerOptions options;
  options.frame = PoseFrame::kCloud;
  options.rotation_augmentation = 0.5;
  options.max_validation_rows = 37;
  options.stream_chunk_rows = 50;
  options.memory_budget_mb = 100.0 * (QueriesRecord::kRowBytes + 8) / 1048576.0;  // windows of one chunk
  TrainingSet memory(loaded, options, 9), stream(streamed, options, 9), resumed(streamed, options, 9);
  ASSERT_TRUE(stream.streaming());
  ASSERT_FALSE(memory.streaming());
  ASSERT_EQ(stream.training_rows(), memory.training_rows());
  ASSERT_EQ(stream.validation_rows(), memory.validation_rows());
  const int64_t dim = memory.input_dim(), batch = 32, steps = memory.steps_per_epoch(batch);
  auto validation = [&](TrainingSet& set) {
    std::vector<float> inputs(dim * set.validation_rows()), targets(6 * set.validation_rows());
    set.FillValidation(0, set.validation_rows(), inputs.data(), targets.data());
    return std::make_pair(inputs, targets);
  };
  EXPECT_EQ(validation(stream), validation(memory));
  // Epoch 1 (not 0: the draws depend on the epoch), every row of it as a column of inputs and targets.
  auto epoch_rows = [&](TrainingSet& set, std::vector<std::vector<float>>* batches) {
    std::vector<std::vector<float>> rows;
    for (int64_t step = steps; step < 2 * steps; ++step) {
      std::vector<float> inputs(dim * batch), targets(6 * batch);
      set.PrepareBatch(step, batch);
      set.FillTrainingBatch(step, batch, 0, batch, inputs.data(), targets.data());
      for (int64_t c = 0; c < batch; ++c) {
        std::vector<float> row(inputs.begin() + c * dim, inputs.begin() + (c + 1) * dim);
        row.insert(row.end(), targets.begin() + c * 6, targets.begin() + (c + 1) * 6);
        rows.push_back(row);
      }
      if (batches) batches->push_back(inputs);
    }
    return rows;
  };
  std::vector<std::vector<float>> stream_batches;
  auto in_memory = epoch_rows(memory, nullptr), in_stream = epoch_rows(stream, &stream_batches);
  EXPECT_NE(in_memory, in_stream);  // another order
  // Both drop the same number of rows at the epoch's end (drop_last), but not the same rows:
  // compare all the rows of a whole number of chunks instead, the epoch's multiset up to that.
  std::sort(in_memory.begin(), in_memory.end());
  std::sort(in_stream.begin(), in_stream.end());
  int64_t common = 0;
  for (size_t i = 0, j = 0; i < in_memory.size() && j < in_stream.size();) {
    if (in_memory[i] == in_stream[j])
      ++common, ++i, ++j;
    else if (in_memory[i] < in_stream[j])
      ++i;
    else
      ++j;
  }
  const int64_t dropped = memory.training_rows() - steps * batch;
  EXPECT_GE(common, steps * batch - dropped) << "rows of one epoch that both orders hold, identically encoded";
  // A fresh streamed set asked for one step of the epoch gives that step.
  const int64_t step = steps + steps / 2;
  std::vector<float> inputs(dim * batch), targets(6 * batch);
  resumed.PrepareBatch(step, batch);
  resumed.FillTrainingBatch(step, batch, 0, batch, inputs.data(), targets.data());
  EXPECT_EQ(inputs, stream_batches[size_t(step - steps)]);
}

// Issue 23: data-parallel training. Rank 0 trains; ranks 1.. serve in threads of this process
// (an InProcessGroup), as MPI ranks do in separate processes (tests/tools/mpi_train_test.sh).
struct GroupRun {
  ParameterVector<float> params;
  std::vector<HistoryRow> history;
  TrainingCheckpoint at_step_4;
};

GroupRun TrainInGroup(int ranks, int64_t micro_batches, int threads, const TrainingCheckpoint* resume = nullptr) {
  MlpConfig model = TinyModel(7);
  model.hidden_width = 96;
  TrainOptions options = TinyTraining(9);
  options.batch_size = 21;  // leaves of unequal rows
  options.micro_batches = micro_batches;
  options.checkpoint_every = 4;
  options.validate_every = 3;
  InProcessGroup group(ranks);
  std::vector<std::thread> serving;
  for (int r = 1; r < ranks; ++r) serving.emplace_back([&, r] { ServeDataParallelJobs(group.Rank(r)); });
  GroupRun result;
  {
    TrainingSet data({SyntheticObject(300, 5, false)}, SamplerOptions{}, 3);
    Trainer trainer(model, data, options, 3, threads, &group.Rank(0));
    if (resume) trainer.Restore(*resume);
    TrainCallbacks callbacks;
    callbacks.checkpoint = [&](const TrainingCheckpoint& c) {
      if (c.step == 4) result.at_step_4 = c;
    };
    trainer.Run(callbacks);
    result.params = trainer.params();
    result.history = trainer.history();
  }
  EndDataParallelJobs(group.Rank(0));
  for (auto& thread : serving) thread.join();
  return result;
}

void ExpectSameRun(const GroupRun& a, const GroupRun& b, const std::string& what) {
  EXPECT_EQ(a.params, b.params) << what;
  ASSERT_EQ(a.history.size(), b.history.size()) << what;
  for (size_t i = 0; i < a.history.size(); ++i) {
    EXPECT_EQ(a.history[i].train_loss, b.history[i].train_loss) << what << ", history row " << i;
    EXPECT_EQ(a.history[i].validation_loss, b.history[i].validation_loss) << what << ", history row " << i;
  }
}

TEST(TrainerTest, TheRankCountDoesNotChangeTheWeights) {
  const GroupRun one = TrainInGroup(1, 4, 1);
  ExpectSameRun(one, TrainInGroup(2, 4, 1), "2 ranks");
  ExpectSameRun(one, TrainInGroup(3, 4, 2), "3 ranks of 2 threads");
  ExpectSameRun(one, TrainInGroup(4, 4, 1), "4 ranks");
  // The micro-batches are what the sum is over: one product over the batch rounds otherwise.
  const GroupRun unsplit = TrainInGroup(1, 1, 1);
  EXPECT_NE(one.params, unsplit.params);
  EXPECT_NEAR(one.history.back().validation_loss, unsplit.history.back().validation_loss, 1e-4);
}

TEST(TrainerTest, ACheckpointOfOneRankCountResumesUnderAnother) {
  const GroupRun whole = TrainInGroup(2, 4, 1);
  ASSERT_EQ(whole.at_step_4.step, 4);
  ExpectSameRun(whole, TrainInGroup(1, 4, 2, &whole.at_step_4), "2 ranks resumed as 1");
  ExpectSameRun(whole, TrainInGroup(3, 4, 1, &whole.at_step_4), "2 ranks resumed as 3");
}

TEST(TrainerTest, MoreRanksThanMicroBatchesIsRefusedNamingTheOption) {
  InProcessGroup group(3);
  TrainingSet data({SyntheticObject(300, 5, false)}, SamplerOptions{}, 3);
  TrainOptions options = TinyTraining(2);
  options.micro_batches = 2;
  try {
    Trainer trainer(TinyModel(7), data, options, 3, 1, &group.Rank(0));
    FAIL() << "3 ranks with 2 micro-batches were accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("micro_batches >= 3"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ngdf
