// Occupancy pretraining: it learns a sphere's occupancy, resumes bit-exactly, and the cached
// latents the train stage reads are rotated with the augmentation.
#include <gtest/gtest.h>

#include <cmath>
#include <thread>

#include "core/error.h"
#include "core/random.h"
#include "geometry/geometry.h"
#include "stages/occupancy/occupancy.h"
#include "stages/pretrain/pretrain.h"
#include "tests/test_util.h"
#include "trainer/data_parallel.h"
#include "trainer/pretrain.h"
#include "trainer/pretrain_checkpoint.h"
#include "trainer/training_set.h"

namespace ngdf {
namespace {

// A sphere of radius r seen as clouds of surface points at random orientations.
PretrainObject SphereObject(const std::string& id, double radius, int clouds, uint64_t seed) {
  PretrainObject object;
  object.id = id;
  OccupancyOptions options;
  options.points = 600;
  object.occupancy = MakeOccupancy(id, testing::SphereMesh(radius, 12, 24), options, seed, nullptr);
  Random random(seed);
  for (int c = 0; c < clouds; ++c) {
    CloudSample sample;
    sample.world_from_object = MakeIsometry(UniformRotation(random), Eigen::Vector3d(0, 0, 0.8));
    sample.cloud_mean = Eigen::Vector3d(0, 0, 0.8);
    sample.points.resize(48, 3);
    for (int i = 0; i < 48; ++i)
      sample.points.row(i) = (UniformInBall(random, 1.0).normalized() * radius).cast<float>().transpose();
    object.clouds.push_back(sample);
  }
  return object;
}

VnEncoderConfig TinyEncoder() {
  VnEncoderConfig config;
  config.neighbours = 6;
  config.hidden = 8;
  config.latent_channels = 8;
  config.blocks = 2;
  return config;
}

OccupancyDecoderConfig TinyDecoder() {
  OccupancyDecoderConfig config;
  config.latent_channels = 8;
  config.width = 32;
  config.blocks = 1;
  return config;
}

PretrainOptions TinyOptions(int64_t steps) {
  PretrainOptions options;
  options.batch_size = 4;
  options.steps = steps;
  options.learning_rate = 3e-3;
  options.points_per_sample = 128;
  options.log_every = 10;
  options.validate_every = 50;
  return options;
}

// A run stopped at `stop_at`, saved to an encoder file, read back into a fresh trainer from
// `make` and run to the end: its final state (to compare with an uninterrupted run's).
template <typename Make>
PretrainState ResumedThroughAFile(const Make& make, int64_t stop_at, const std::filesystem::path& file_path,
                                  bool frame_head = false) {
  Pretrainer first = make();
  Pretrainer::Callbacks stop;
  stop.should_stop = [&] { return first.step() == stop_at; };
  EXPECT_FALSE(first.Run(stop));
  EncoderFile file;
  file.encoder = TinyEncoder();
  file.decoder = TinyDecoder();
  file.state = first.Snapshot();
  file.stamp = "s";
  file.frame_head = frame_head;
  if (frame_head) file.frame_turn_categories = {"Mug"};
  WriteEncoderFile(file_path, file);
  const EncoderFile back = ReadEncoderFile(file_path);
  EXPECT_EQ(back.frame_head, frame_head);
  Pretrainer second = make();
  second.Restore(back.state);
  EXPECT_TRUE(second.Run({}));
  return second.Snapshot();
}

TEST(OccupancyTest, WindingNumberSeparatesInsideFromOutside) {
  const TriangleMesh sphere = testing::SphereMesh(0.05, 16, 32);
  EXPECT_NEAR(WindingNumber(sphere, Eigen::Vector3d(0, 0, 0)), 1.0, 1e-6);
  EXPECT_NEAR(WindingNumber(sphere, Eigen::Vector3d(0.04, 0, 0)), 1.0, 1e-3);
  EXPECT_NEAR(WindingNumber(sphere, Eigen::Vector3d(0.2, 0.1, 0)), 0.0, 1e-6);
  OccupancyOptions options;
  options.points = 2000;
  const OccupancyRecord record = MakeOccupancy("sphere", sphere, options, 1, nullptr);
  int64_t inside = 0;
  for (int8_t v : record.inside) inside += v;
  // A sphere fills pi/6 of its bounding cube, which is (1/1.2)^3 of the padded box.
  EXPECT_NEAR(double(inside) / 2000, M_PI / 6 / (1.2 * 1.2 * 1.2), 0.03);
}

TEST(PretrainTest, LearnsASpheresOccupancyOnAHeldOutSphere) {
  std::vector<PretrainObject> train = {SphereObject("a", 0.04, 6, 1), SphereObject("b", 0.06, 6, 2)};
  std::vector<PretrainObject> held_out = {SphereObject("c", 0.05, 2, 3)};
  Pretrainer trainer(TinyEncoder(), TinyDecoder(), std::move(train), std::move(held_out), TinyOptions(150), 0, 2);
  const OccupancyScore before = trainer.Validate();
  ASSERT_TRUE(trainer.Run({}));
  const OccupancyScore after = trainer.Validate();
  EXPECT_LT(after.bce, 0.5 * before.bce) << "before " << before.bce;
  EXPECT_GT(after.iou, 0.7);
}

// Fine-tuning: a trainer started from another's weights holds them (and scores as it does) at
// step 0 with zero moments, then trains on from there.
TEST(PretrainTest, StartFromTakesAnotherEncodersWeightsWithFreshMoments) {
  auto make = [](int64_t steps, double frame_weight) {
    PretrainOptions options = TinyOptions(steps);
    options.frame_loss_weight = frame_weight;
    return Pretrainer(TinyEncoder(), TinyDecoder(), {SphereObject("a", 0.04, 4, 1), SphereObject("b", 0.06, 4, 2)},
                      {SphereObject("c", 0.05, 2, 3)}, options, 5, 2);
  };
  Pretrainer trained = make(60, 0.0);
  ASSERT_TRUE(trained.Run({}));
  const PretrainState weights = trained.Snapshot();
  Pretrainer tuned = make(20, 0.0);
  const double random_start_bce = tuned.Validate().bce;
  tuned.StartFrom(weights.params);
  const PretrainState start = tuned.Snapshot();
  EXPECT_EQ(start.params, weights.params);
  EXPECT_EQ(start.step, 0);
  for (float m : start.first_moment) ASSERT_EQ(m, 0.0f);
  EXPECT_EQ(tuned.Validate().bce, trained.Validate().bce);
  EXPECT_LT(tuned.Validate().bce, random_start_bce);
  ASSERT_TRUE(tuned.Run({}));
  EXPECT_NE(tuned.Snapshot().params, weights.params);
  // A start without a frame head into a trainer with one keeps the head's random start; any
  // other size is refused with both counts.
  Pretrainer with_head = make(20, 0.5);
  const PretrainState random_head = with_head.Snapshot();
  with_head.StartFrom(weights.params);
  const PretrainState headed = with_head.Snapshot();
  EXPECT_TRUE(std::equal(weights.params.begin(), weights.params.end(), headed.params.begin()));
  EXPECT_TRUE(std::equal(headed.params.begin() + long(weights.params.size()), headed.params.end(),
                         random_head.params.begin() + long(weights.params.size())));
  ParameterVector<float> short_params(weights.params.begin(), weights.params.end() - 1);
  Pretrainer other = make(20, 0.0);
  try {
    other.StartFrom(short_params);
    FAIL() << "a start of the wrong size was taken";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("the initial encoder has " + std::to_string(short_params.size())),
              std::string::npos)
        << e.what();
  }
}

// With either learning-rate schedule (the cosine's rate is a function of the step alone).
TEST(PretrainTest, ResumedPretrainingEqualsTheUninterruptedRun) {
  const testing::ScratchDir scratch("pretrain_resume");
  std::vector<PretrainState> finals;
  for (LearningRateSchedule schedule : {LearningRateSchedule::kConstant, LearningRateSchedule::kCosine}) {
    SCOPED_TRACE(EnumName(schedule));
    auto make = [&] {
      PretrainOptions options = TinyOptions(12);
      options.learning_rate_schedule = schedule;
      return Pretrainer(TinyEncoder(), TinyDecoder(), {SphereObject("a", 0.04, 4, 1), SphereObject("b", 0.06, 4, 2)},
                        {SphereObject("c", 0.05, 1, 3)}, options, 5, 2);
    };
    Pretrainer straight = make();
    straight.Run({});
    const PretrainState a = straight.Snapshot(), b = ResumedThroughAFile(make, 5, scratch / "step_5.h5");
    EXPECT_EQ(a.params, b.params);
    EXPECT_EQ(a.first_moment, b.first_moment);
    EXPECT_EQ(a.second_moment, b.second_moment);
    ASSERT_EQ(a.history.size(), b.history.size());
    for (size_t i = 0; i < a.history.size(); ++i) EXPECT_EQ(a.history[i].validation_iou, b.history[i].validation_iou);
    finals.push_back(a);
  }
  // The cosine schedule ends at other weights than the constant rate.
  EXPECT_NE(finals[0].params, finals[1].params) << "the schedule changed nothing";
}

// Issue 24, 9: each sample's gradient goes to a fixed slot and the slots are summed in order, so
// 1, 2 and 3 threads (3 does not divide the batch of 4) give the same weights and history.
TEST(PretrainTest, TheThreadCountDoesNotChangeTheWeights) {
  std::vector<PretrainState> states;
  for (int threads : {1, 2, 3}) {
    Pretrainer trainer(TinyEncoder(), TinyDecoder(), {SphereObject("a", 0.04, 4, 1), SphereObject("b", 0.06, 4, 2)},
                       {SphereObject("c", 0.05, 1, 3)}, TinyOptions(10), 5, threads);
    ASSERT_TRUE(trainer.Run({}));
    states.push_back(trainer.Snapshot());
  }
  for (size_t t = 1; t < states.size(); ++t) {
    EXPECT_EQ(states[0].params, states[t].params) << "threads " << t + 1;
    ASSERT_EQ(states[0].history.size(), states[t].history.size());
    for (size_t i = 0; i < states[0].history.size(); ++i) {
      EXPECT_EQ(states[0].history[i].train_bce, states[t].history[i].train_bce);
      EXPECT_EQ(states[0].history[i].validation_iou, states[t].history[i].validation_iou);
    }
  }
}

TEST(PretrainTest, HeldOutSplitIsStableAndNeverEmptiesTheTrainingSet) {
  const std::vector<std::string> ids = {"a", "b", "c", "d", "e", "f", "g", "h", "i", "j"};
  const auto held_out = HeldOutObjects(ids, 0.1, 0);
  ASSERT_EQ(held_out.size(), 1u);
  std::vector<std::string> reversed(ids.rbegin(), ids.rend());
  EXPECT_EQ(HeldOutObjects(reversed, 0.1, 0), held_out);
  EXPECT_EQ(HeldOutObjects({"a", "b"}, 0.9, 0).size(), 1u);
  EXPECT_TRUE(HeldOutObjects({"a"}, 0.5, 0).empty());
}

TEST(PretrainTest, HeldOutByCategoryHoldsOutObjectsOfEveryCategory) {
  std::vector<std::string> ids;
  for (const char* category : {"Bottle", "Bowl", "Mug"})
    for (int i = 0; i < 7; ++i) ids.push_back(std::string(category) + "_" + std::to_string(i) + "_1.0");
  const auto held_out = HeldOutObjectsByCategory(ids, 0.15, 0);
  ASSERT_EQ(held_out.size(), 3u);  // round(0.15 x 7) = 1 per category
  EXPECT_EQ(held_out[0].rfind("Bottle_", 0), 0u);
  EXPECT_EQ(held_out[1].rfind("Bowl_", 0), 0u);
  EXPECT_EQ(held_out[2].rfind("Mug_", 0), 0u);
  std::vector<std::string> reversed(ids.rbegin(), ids.rend());
  EXPECT_EQ(HeldOutObjectsByCategory(reversed, 0.15, 0), held_out);
}

TEST(OccupancyTest, JitteredGridPutsOnePointInEveryCell) {
  const TriangleMesh sphere = testing::SphereMesh(0.05, 16, 32);
  OccupancyOptions options;
  options.points = 1000;
  options.sampling = "jittered_grid";
  ASSERT_EQ(options.Check(), "");
  EXPECT_EQ(JitteredGridResolution(1000), 10);
  EXPECT_EQ(JitteredGridResolution(1001), 11);
  const OccupancyRecord record = MakeOccupancy("sphere", sphere, options, 1, nullptr);
  ASSERT_EQ(record.count(), 1000);
  // The padded box is [-0.06, 0.06]^3 (padding 0.1 of 0.1 on each side): cells of 0.012.
  std::vector<int> per_cell(1000, 0);
  for (int64_t i = 0; i < record.count(); ++i) {
    int cell = 0;
    for (int k = 2; k >= 0; --k) {
      const int c = int(std::floor((double(record.points[size_t(3 * i + k)]) + 0.06) / 0.012));
      ASSERT_GE(c, 0);
      ASSERT_LT(c, 10);
      cell = cell * 10 + c;
    }
    ++per_cell[size_t(cell)];
    const Eigen::Vector3d p(record.points[size_t(3 * i)], record.points[size_t(3 * i + 1)],
                            record.points[size_t(3 * i + 2)]);
    EXPECT_EQ(record.inside[size_t(i)] != 0, WindingNumber(sphere, p) >= 0.5);
  }
  EXPECT_EQ(*std::min_element(per_cell.begin(), per_cell.end()), 1);
  EXPECT_EQ(*std::max_element(per_cell.begin(), per_cell.end()), 1);
  // The stored order is shuffled: the first 100 points are spread over the box, not one corner.
  double mean_x = 0;
  for (int i = 0; i < 100; ++i) mean_x += record.points[size_t(3 * i)] / 100.0;
  EXPECT_LT(std::abs(mean_x), 0.015);
  options.sampling = "grid";
  EXPECT_NE(options.Check().find("sampling"), std::string::npos);
}

TEST(PretrainTest, OccupancyPointsFollowTheScaledMesh) {
  // A point inside the unit-scale sphere lies at S p in the scaled object the cloud shows.
  OccupancyRecord occupancy;
  occupancy.points = {0.03f, 0.0f, 0.0f, 0.0f, 0.045f, 0.0f};
  occupancy.inside = {1, 0};
  occupancy.winding_number = {1, 0};
  CloudSample cloud;
  const Eigen::Matrix3d rotation = Eigen::AngleAxisd(0.5, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  cloud.world_from_object = MakeIsometry(rotation, Eigen::Vector3d(0.5, 0, 0.5));
  cloud.cloud_mean = Eigen::Vector3d(0.51, 0.01, 0.52);
  cloud.object_scale = Eigen::Vector3d(2.0, 0.5, 1.0);
  ParameterVector<float> points;
  std::vector<int8_t> labels;
  OccupancyPointsInNetworkFrame(occupancy, cloud, {0, 1}, points, labels);
  const Eigen::Vector3d expected0 =
      rotation * Eigen::Vector3d(0.06, 0, 0) + Eigen::Vector3d(0.5, 0, 0.5) - cloud.cloud_mean;
  const Eigen::Vector3d expected1 =
      rotation * Eigen::Vector3d(0, 0.0225, 0) + Eigen::Vector3d(0.5, 0, 0.5) - cloud.cloud_mean;
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(points[size_t(k)], expected0[k], 1e-7);
    EXPECT_NEAR(points[size_t(3 + k)], expected1[k], 1e-7);
  }
  EXPECT_EQ(labels, (std::vector<int8_t>{1, 0}));
}

TEST(PretrainTest, EvaluationsReportTheEncodersHealthAndKeepItInTheCheckpoint) {
  const testing::ScratchDir scratch("pretrain_health");
  PretrainOptions options = TinyOptions(100);
  options.train_iou_objects = 2;
  Pretrainer trainer(TinyEncoder(), TinyDecoder(), {SphereObject("a", 0.04, 6, 1), SphereObject("b", 0.06, 6, 2)},
                     {SphereObject("c", 0.05, 2, 3)}, options, 0, 2);
  ASSERT_TRUE(trainer.Run({}));
  int evaluations = 0;
  for (const auto& row : trainer.history()) {
    if (row.validation_iou < 0) {
      EXPECT_EQ(row.validation_iou_best, -1);
      continue;
    }
    ++evaluations;
    EXPECT_GE(row.validation_iou_best, row.validation_iou);  // logit 0 is one of the thresholds
    EXPECT_GE(row.best_threshold, -8);
    EXPECT_LE(row.best_threshold, 8);
    EXPECT_GE(row.train_iou, 0);
    EXPECT_LE(row.train_iou, 1);
    EXPECT_GE(row.latent_second_fraction, 0);
    EXPECT_LE(row.latent_second_fraction, 0.5);  // descending fractions: the second is at most half
    EXPECT_GE(row.latent_rank2_fraction, 0);
    EXPECT_LE(row.latent_rank2_fraction, 1);
    EXPECT_GE(row.latent_up_cos, 0);
    EXPECT_LE(row.latent_up_cos, 1 + 1e-12);
  }
  EXPECT_EQ(evaluations, 2);  // steps 50 and 100
  // Spheres are learnt: the training objects' IoU is high too.
  EXPECT_GT(trainer.history().back().train_iou, 0.6);
  EncoderFile file;
  file.encoder = TinyEncoder();
  file.decoder = TinyDecoder();
  file.state = trainer.Snapshot();
  file.stamp = "s";
  WriteEncoderFile(scratch / "e.h5", file);
  const auto back = ReadEncoderFile(scratch / "e.h5").state.history;
  ASSERT_EQ(back.size(), trainer.history().size());
  for (size_t i = 0; i < back.size(); ++i) {
    EXPECT_EQ(back[i].validation_iou_best, trainer.history()[i].validation_iou_best);
    EXPECT_EQ(back[i].best_threshold, trainer.history()[i].best_threshold);
    EXPECT_EQ(back[i].train_iou, trainer.history()[i].train_iou);
    EXPECT_EQ(back[i].latent_second_fraction, trainer.history()[i].latent_second_fraction);
    EXPECT_EQ(back[i].latent_rank2_fraction, trainer.history()[i].latent_rank2_fraction);
    EXPECT_EQ(back[i].latent_up_cos, trainer.history()[i].latent_up_cos);
  }
}

TEST(PretrainTest, ACollapsedLatentStopsTheRunWithAClearMessage) {
  PretrainOptions options = TinyOptions(100);
  // The second of three descending fractions is at most 0.5 (and 0.5 only for an exactly rank-2
  // latent), so a floor of 0.49 stops the run at the first evaluation it checks.
  options.collapse_check_step = 50;
  options.collapse_floor = 0.49;
  Pretrainer trainer(TinyEncoder(), TinyDecoder(), {SphereObject("a", 0.04, 4, 1), SphereObject("b", 0.06, 4, 2)},
                     {SphereObject("c", 0.05, 1, 3)}, options, 0, 1);
  try {
    trainer.Run({});
    FAIL() << "the run did not stop";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("collapsed: at step 50"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("stages.pretrain.collapse_floor"), std::string::npos) << e.what();
  }
  EXPECT_EQ(trainer.step(), 50);
  options.collapse_floor = 1.0;
  EXPECT_NE(options.Check().find("collapse_floor"), std::string::npos);
}

// A mug-like shape: an egg (wider below its middle along z, so z has a sign) with a handle of
// points on +x, seen as clouds at random orientations; the ids name it a Mug.
PretrainObject HandledObject(const std::string& id, int clouds, uint64_t seed) {
  PretrainObject object;
  object.id = id;
  OccupancyOptions options;
  options.points = 600;
  object.occupancy = MakeOccupancy(id, testing::SphereMesh(0.04, 12, 24), options, seed, nullptr);
  Random random(seed);
  for (int c = 0; c < clouds; ++c) {
    CloudSample sample;
    const Eigen::Matrix3d rotation = UniformRotation(random);
    sample.world_from_object = MakeIsometry(rotation, Eigen::Vector3d(0, 0, 0.8));
    sample.cloud_mean = Eigen::Vector3d(0, 0, 0.8);
    sample.points.resize(64, 3);
    for (int i = 0; i < 64; ++i) {
      Eigen::Vector3d p = UniformInBall(random, 1.0).normalized();
      p = i < 12 ? Eigen::Vector3d(0.05 + 0.005 * p.x(), 0.005 * p.y(), 0.01 * p.z())  // the handle
                 : Eigen::Vector3d(0.03 * p.x() * (p.z() < 0 ? 1.4 : 1.0), 0.03 * p.y(), 0.05 * p.z());
      sample.points.row(i) = (rotation * p).cast<float>().transpose();
    }
    const Eigen::RowVector3f mean = sample.points.colwise().mean();
    sample.points.rowwise() -= mean;
    object.clouds.push_back(sample);
  }
  return object;
}

TEST(FrameHeadTest, LossGradientsMatchFiniteDifferences) {
  const int64_t channels = 5;
  Random random(3);
  std::vector<float> w(2 * channels), latent(3 * channels);
  for (auto& v : w) v = float(random.Normal());
  for (auto& v : latent) v = float(random.Normal());
  FrameHeadTargets targets;
  targets.z = Eigen::Vector3f(0.3f, -0.4f, 0.866f).normalized();
  targets.x = Eigen::Vector3f(0.9f, 0.1f, -0.2f).normalized();
  targets.has_z = targets.has_x = true;
  std::vector<float> w_grad(w.size(), 0.0f), latent_grad(latent.size(), 0.0f);
  FrameHeadLoss(w.data(), channels, latent.data(), targets, 1.0, w_grad.data(), latent_grad.data());
  const double h = 1e-3;
  for (auto* values : {&w, &latent}) {
    const auto& grad = values == &w ? w_grad : latent_grad;
    for (size_t i = 0; i < values->size(); ++i) {
      const float kept = (*values)[i];
      (*values)[i] = float(kept + h);
      const double up = FrameHeadLoss(w.data(), channels, latent.data(), targets, 1.0, nullptr, nullptr);
      (*values)[i] = float(kept - h);
      const double down = FrameHeadLoss(w.data(), channels, latent.data(), targets, 1.0, nullptr, nullptr);
      (*values)[i] = kept;
      EXPECT_NEAR(grad[i], (up - down) / (2 * h), 2e-3) << (values == &w ? "w " : "latent ") << i;
    }
  }
  // Without an x target the x readout gets no gradient.
  targets.has_x = false;
  std::fill(w_grad.begin(), w_grad.end(), 0.0f);
  FrameHeadLoss(w.data(), channels, latent.data(), targets, 1.0, w_grad.data(), nullptr);
  for (int64_t c = 0; c < channels; ++c) EXPECT_EQ(w_grad[size_t(channels + c)], 0.0f);
}

TEST(FrameHeadTest, LearnsTheAxesOfHeldOutTurnedObjectsAndResumesBitExactly) {
  const testing::ScratchDir scratch("frame_head");
  PretrainOptions options = TinyOptions(600);
  options.frame_loss_weight = 1.0;
  options.validate_every = 600;
  options.train_iou_objects = 0;
  auto make = [&](const PretrainOptions& o) {
    return Pretrainer(TinyEncoder(), TinyDecoder(), {HandledObject("Mug_a_1", 12, 1), HandledObject("Mug_b_1", 12, 2)},
                      {HandledObject("Mug_c_1", 8, 3)}, o, 0, 2);
  };
  Pretrainer trainer = make(options);
  ASSERT_NE(trainer.frame_head_params(), nullptr);
  const OccupancyScore before = trainer.Validate();
  ASSERT_TRUE(trainer.Run({}));
  const OccupancyScore after = trainer.Validate();
  // Learnt: each error falls to under 0.4 of where it started (release builds reach about a tenth;
  // the tiny network's path is chaotic, so builds with other float rounding, ASan's, end
  // elsewhere: z 106 -> 32, x 46 -> 13 deg measured).
  EXPECT_LT(after.frame_z_error_deg, 0.4 * before.frame_z_error_deg);
  EXPECT_LT(after.frame_x_error_deg, 0.4 * before.frame_x_error_deg);
  EXPECT_GT(trainer.history().back().train_frame_loss, 0.0);
  EXPECT_EQ(trainer.history().back().frame_z_error_deg, after.frame_z_error_deg);
  // Stopped at step 7, saved, read back and resumed: the same weights, moments and history.
  options.steps = 12;
  Pretrainer straight = make(options);
  straight.Run({});
  const PretrainState a = straight.Snapshot(),
                      b = ResumedThroughAFile([&] { return make(options); }, 7, scratch / "step_7.h5", true);
  EXPECT_EQ(a.params, b.params);
  EXPECT_EQ(a.first_moment, b.first_moment);
  EXPECT_EQ(a.second_moment, b.second_moment);
  ASSERT_EQ(a.history.size(), b.history.size());
  for (size_t i = 0; i < a.history.size(); ++i) EXPECT_EQ(a.history[i].train_frame_loss, b.history[i].train_frame_loss);
}

TEST(CachedLatentTest, AugmentationRotatesEveryLatentVector) {
  TrainingObject object;
  QueriesRecord& q = object.queries;
  q.object_id = "o";
  q.positives = {Eigen::Isometry3d::Identity()};
  q.positions = {0.1f, 0.0f, 0.0f};
  q.quaternions = {1, 0, 0, 0};
  q.nearest = {0};
  q.flipped = {0};
  q.distances = std::vector<float>(6, 0.1f);
  q.is_positive = {0};
  q.validation = {0};
  CloudSample cloud;
  cloud.cloud_mean = Eigen::Vector3d(0, 0, 0.8);
  cloud.world_from_object = Translation(Eigen::Vector3d(0, 0, 0.8));
  object.clouds = {cloud};
  object.latents = {1, 2, 3, -1, 0, 0.5};
  SamplerOptions options;
  options.frame = PoseFrame::kCloud;
  options.latent = LatentSource::kCached;
  options.latent_dim = 6;
  TrainingSet data({object}, options, 0);
  const Eigen::Matrix3d rotation = RotationZ(0.5) * RotationY(1.0);
  float input[13], target[6];
  data.Encode(0, 0, 0, rotation, input, target);
  const Eigen::Vector3d first = rotation * Eigen::Vector3d(1, 2, 3), second = rotation * Eigen::Vector3d(-1, 0, 0.5);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(input[7 + k], first[k], 1e-6);
    EXPECT_NEAR(input[10 + k], second[k], 1e-6);
  }
  options.frame = PoseFrame::kObject;
  EXPECT_NE(options.Check().find("latent: cached needs frame: cloud"), std::string::npos);
}

// Issue 23: pretraining over several ranks (in-process here, MPI ranks in CliTest) sums the same
// gradient slots in the same order, so every rank count gives the one-process bytes, a
// checkpoint of one rank count resumes under another, and more ranks than slots is refused.
PretrainState PretrainInGroup(int ranks, const PretrainState* resume = nullptr, int64_t stop_at = -1) {
  InProcessGroup group(ranks);
  std::vector<std::thread> serving;
  for (int r = 1; r < ranks; ++r) serving.emplace_back([&, r] { ServeDataParallelJobs(group.Rank(r)); });
  PretrainState state;
  {
    Pretrainer trainer(TinyEncoder(), TinyDecoder(), {SphereObject("a", 0.04, 4, 1), SphereObject("b", 0.06, 4, 2)},
                       {SphereObject("c", 0.05, 1, 3)}, TinyOptions(10), 5, 1, &group.Rank(0));
    if (resume) trainer.Restore(*resume);
    Pretrainer::Callbacks callbacks;
    callbacks.should_stop = [&] { return trainer.step() == stop_at; };
    trainer.Run(callbacks);
    state = trainer.Snapshot();
  }
  EndDataParallelJobs(group.Rank(0));
  for (auto& thread : serving) thread.join();
  return state;
}

void ExpectSameState(const PretrainState& a, const PretrainState& b, const std::string& what) {
  EXPECT_EQ(a.params, b.params) << what;
  EXPECT_EQ(a.first_moment, b.first_moment) << what;
  ASSERT_EQ(a.history.size(), b.history.size()) << what;
  for (size_t i = 0; i < a.history.size(); ++i) {
    EXPECT_EQ(a.history[i].train_bce, b.history[i].train_bce) << what << ", row " << i;
    EXPECT_EQ(a.history[i].validation_iou, b.history[i].validation_iou) << what << ", row " << i;
  }
}

TEST(PretrainTest, TheRankCountDoesNotChangeTheWeights) {
  Pretrainer alone(TinyEncoder(), TinyDecoder(), {SphereObject("a", 0.04, 4, 1), SphereObject("b", 0.06, 4, 2)},
                   {SphereObject("c", 0.05, 1, 3)}, TinyOptions(10), 5, 2);
  ASSERT_TRUE(alone.Run({}));
  const PretrainState one = alone.Snapshot();
  for (int ranks : {2, 3, 4}) ExpectSameState(one, PretrainInGroup(ranks), std::to_string(ranks) + " ranks");
  const PretrainState half = PretrainInGroup(3, nullptr, 4);
  ASSERT_EQ(half.step, 4);
  ExpectSameState(one, PretrainInGroup(2, &half), "3 ranks resumed as 2");
  InProcessGroup five(5);
  EXPECT_THROW(Pretrainer(TinyEncoder(), TinyDecoder(), {SphereObject("a", 0.04, 4, 1)}, {}, TinyOptions(2), 5, 1,
                          &five.Rank(0)),
               InputError);
}

}  // namespace
}  // namespace ngdf
