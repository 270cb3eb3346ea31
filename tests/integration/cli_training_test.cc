// The `ngdf` binary through the data and training stages: relabel, train and pretraining killed
// and resumed, the robust filter, and the level-set command on an exported field.
#include <gtest/gtest.h>

#include <array>
#include <fstream>
#include <map>
#include <numeric>
#include <set>

#include <nlohmann/json.hpp>
#include "core/strings.h"
#include "geometry/gripper.h"
#include "io/clouds_file.h"
#include "io/grasps_file.h"
#include "io/hdf5_file.h"
#include "io/latents_file.h"
#include "io/queries_file.h"
#include "planner/grasp_field.h"
#include "tests/integration/cli_fixture.h"
#include "tests/test_util.h"
#include "trainer/training_set.h"

namespace ngdf::testing {
namespace {

namespace fs = std::filesystem;

TEST_F(CliTest, RelabelKilledMidObjectResumesToIdenticalLabels) {
  std::ofstream(dir_ / "relabel.yaml")
      << "workdir: work\nthreads: 2\nobjects: {source: acronym, root: acronym, limit: 1}\n"
         "stages:\n  ingest: {}\n  relabel: {checkpoint_every: 10}\n";
  const std::string recipe = (dir_ / "relabel.yaml").string();
  std::string log;
  ASSERT_EQ(Ngdf("run " + recipe + " --workdir " + (dir_ / "clean").string(), &log), 0) << log;
  const std::string killed = " --workdir " + (dir_ / "killed").string();
  EXPECT_EQ(Ngdf("run " + recipe + killed, &log, "NGDF_FAULT_KILL_AT=relabel_checkpoint:2"), 128 + 9) << log;
  EXPECT_TRUE(fs::exists(dir_ / "killed/relabel/Mug_fake0_0.001.partial.h5"));
  ASSERT_EQ(Ngdf("run " + recipe + killed, &log), 0) << log;
  EXPECT_EQ(ReadManifestJson(dir_ / "killed/relabel")["items"]["Mug_fake0_0.001"]["summary"]["resumed_after_grasps"],
            20);
  EXPECT_FALSE(fs::exists(dir_ / "killed/relabel/Mug_fake0_0.001.partial.h5"));
  EXPECT_EQ(FileBytes(dir_ / "clean/relabel/Mug_fake0_0.001.h5"),
            FileBytes(dir_ / "killed/relabel/Mug_fake0_0.001.h5"));
  // The FleX-against-Bullet table covers every grasp.
  const nlohmann::json summary = ReadManifestJson(dir_ / "clean/relabel")["items"]["Mug_fake0_0.001"]["summary"];
  int64_t tabled = 0;
  for (const auto& [cell, count] : summary["flex_table"].items()) tabled += count.get<int64_t>();
  EXPECT_EQ(tabled, summary["grasps"].get<int64_t>()) << summary;
  EXPECT_EQ(Ngdf("inspect " + (dir_ / "clean/relabel/Mug_fake0_0.001.h5").string() + " " +
                     (dir_ / "clean/relabel/manifest.json").string(),
                 &log),
            0)
      << log;
}

TEST_F(CliTest, TrainingKilledAfterACheckpointResumesToIdenticalModel) {
  std::ofstream(dir_ / "train.yaml")
      << "workdir: work\nthreads: 2\nobjects: {source: acronym, root: acronym, limit: 1}\n"
         "stages:\n  ingest: {}\n  queries: {count: 3000}\n"
         "  train: {hidden_width: 32, hidden_layers: 3, weight_norm_layers: [1, 2, 3], batch_size: 16, steps: 90,\n"
         "          checkpoint_every: 30, log_every: 10, validate_every: 45, learning_rate: 0.001}\n"
         "  export: {}\n";
  const std::string recipe = (dir_ / "train.yaml").string();
  std::string log;
  ASSERT_EQ(Ngdf("run " + recipe + " --workdir " + (dir_ / "clean").string(), &log), 0) << log;
  const std::string killed = " --workdir " + (dir_ / "killed").string();
  EXPECT_EQ(Ngdf("run " + recipe + killed, &log, "NGDF_FAULT_KILL_AT=checkpoint:2"), 128 + 9) << log;
  EXPECT_FALSE(fs::exists(dir_ / "killed/train/model.h5"));
  EXPECT_EQ(FileBytes(dir_ / "killed/train/checkpoints/latest"), "step_000000060.h5\n");
  ASSERT_EQ(Ngdf("run " + recipe + killed, &log), 0) << log;
  EXPECT_EQ(ReadManifestJson(dir_ / "killed/train")["items"]["model"]["summary"]["resumed_from"], "step_000000060.h5");
  EXPECT_EQ(FileBytes(dir_ / "clean/train/model.h5"), FileBytes(dir_ / "killed/train/model.h5"));
  EXPECT_EQ(FileBytes(dir_ / "clean/export/ngdf_model.h5"), FileBytes(dir_ / "killed/export/ngdf_model.h5"));
  EXPECT_EQ(FileBytes(dir_ / "clean/train/loss.png").substr(1, 3), "PNG");
  const std::string csv = FileBytes(dir_ / "killed/train/log.csv");
  EXPECT_EQ(csv.rfind("step,epoch,train_l1,validation_l1\n10,", 0), 0u) << csv;
  EXPECT_NE(csv.find("\n90,"), std::string::npos) << csv;
  // The export re-evaluated the validation rows with the planner's loader.
  const nlohmann::json exported = ReadManifestJson(dir_ / "killed/export");
  EXPECT_TRUE(exported["items"]["model"]["summary"].contains("loader_validation_l1")) << exported;

  // Another run seed trains the same queries into another field.
  const std::string other = " --workdir " + (dir_ / "other").string();
  ASSERT_EQ(Ngdf("run " + recipe + other + " --set stages.train.run_seed=1", &log), 0) << log;
  const std::vector<fs::path> queries = Outputs(dir_ / "clean/queries");
  ASSERT_EQ(queries.size(), 1u);
  EXPECT_EQ(FileBytes(dir_ / "clean/queries" / queries[0]), FileBytes(dir_ / "other/queries" / queries[0]));
  EXPECT_NE(FileBytes(dir_ / "clean/train/model.h5"), FileBytes(dir_ / "other/train/model.h5"));
  EXPECT_NE(Ngdf("run " + recipe + other + " --set stages.train.run_seed=-1", &log), 0);
  EXPECT_NE(log.find("run_seed"), std::string::npos) << log;
}

TEST_F(CliTest, PretrainingKilledAfterACheckpointResumesAndEmbedsEveryCloud) {
  std::ofstream(dir_ / "pretrain.yaml")
      << "workdir: work\nthreads: 2\nobjects: {source: acronym, root: acronym, limit: 2}\n"
         "stages:\n  ingest: {}\n  render: {clouds_per_object: 3, points: 200}\n  occupancy: {points: 500}\n"
         "  pretrain: {hidden: 8, latent_channels: 8, encoder_blocks: 2, neighbours: 8, decoder_width: 16,\n"
         "             decoder_blocks: 1, points_per_sample: 100, batch_size: 2, steps: 6, checkpoint_every: 2,\n"
         "             log_every: 1, held_out_fraction: 0.5, learning_rate: 0.001}\n"
         "  embed: {}\n  queries: {count: 2000}\n"
         "  train: {objects: [Mug_fake0_0.001], frame: cloud, latent: cached, latent_dim: 24, rotation_augmentation: "
         "0.7,\n"
         "          hidden_width: 16, hidden_layers: 2, weight_norm_layers: [1, 2], batch_size: 16, steps: 20}\n"
         "  export: {}\n";
  const std::string recipe = (dir_ / "pretrain.yaml").string();
  std::string log;
  ASSERT_EQ(Ngdf("run " + recipe + " --workdir " + (dir_ / "clean").string(), &log), 0) << log;
  const std::string killed = " --workdir " + (dir_ / "killed").string();
  EXPECT_EQ(Ngdf("run " + recipe + killed, &log, "NGDF_FAULT_KILL_AT=checkpoint:2"), 128 + 9) << log;
  ASSERT_EQ(Ngdf("run " + recipe + killed, &log), 0) << log;
  const nlohmann::json pretrained = ReadManifestJson(dir_ / "killed/pretrain")["items"]["encoder"]["summary"];
  EXPECT_EQ(pretrained["resumed_from"], "step_000000004.h5") << pretrained;
  EXPECT_EQ(FileBytes(dir_ / "clean/pretrain/encoder.h5"), FileBytes(dir_ / "killed/pretrain/encoder.h5"));
  for (const char* id : {"Mug_fake0_0.001", "Mug_fake1_0.001"}) {
    const fs::path latents = dir_ / "killed/embed" / (std::string(id) + ".h5");
    ASSERT_TRUE(fs::exists(latents)) << latents;
    EXPECT_EQ(FileBytes(latents), FileBytes(dir_ / "clean/embed" / (std::string(id) + ".h5")));
  }
  EXPECT_TRUE(pretrained.contains("held_out_iou")) << pretrained;
  // The exported field carries the frozen encoder: it embeds a cloud as the embed stage did.
  const GraspField field = GraspField::Load(dir_ / "killed/export/ngdf_model.h5");
  ASSERT_TRUE(field.has_encoder());
  const CloudsRecord clouds = ReadCloudsFile(dir_ / "killed/render/Mug_fake0_0.001.h5");
  // The latents' rank diagnostic.
  ASSERT_EQ(Ngdf("inspect " + (dir_ / "killed/embed/Mug_fake0_0.001.h5").string(), &log), 0) << log;
  EXPECT_NE(log.find("rank (fractions >= 0.01): "), std::string::npos) << log;
  const LatentsRecord latents = ReadLatentsFile(dir_ / "killed/embed/Mug_fake0_0.001.h5");
  const std::vector<float> latent = field.Embed(clouds.samples[1].points.data(), clouds.samples[1].points.rows());
  ASSERT_EQ(int64_t(latent.size()), latents.latent_dim);
  for (size_t i = 0; i < latent.size(); ++i) EXPECT_EQ(latent[i], latents.latents[latent.size() + i]) << i;
}

// An encoder pretrained in one workdir embeds in another recipe that has no pretrain stage
// (stages.embed.encoder, named through upstream:): the same latents, and the train stage's frame
// head and the export's encoder read the same file.
TEST_F(CliTest, AGivenEncoderStandsInForThePretrainStage) {
  const std::string rest =
      "  queries: {count: 2000}\n"
      "  train: {frame: cloud, cloud_axes: frame_head, latent: cached, latent_dim: 24, hidden_width: 16,\n"
      "          hidden_layers: 2, weight_norm_layers: [1, 2], batch_size: 16, steps: 20}\n"
      "  export: {}\n";
  std::ofstream(dir_ / "own.yaml")
      << "workdir: own\nthreads: 2\nobjects: {source: acronym, root: acronym, limit: 2}\n"
         "stages:\n  ingest: {}\n  render: {clouds_per_object: 3, points: 200}\n  occupancy: {points: 500}\n"
         "  pretrain: {hidden: 8, latent_channels: 8, encoder_blocks: 2, neighbours: 8, decoder_width: 16,\n"
         "             decoder_blocks: 1, points_per_sample: 100, batch_size: 2, steps: 4, frame_loss_weight: 1,\n"
         "             held_out_fraction: 0}\n"
         "  embed: {}\n"
      << rest;
  std::ofstream(dir_ / "given.yaml") << "workdir: given\nthreads: 2\nupstream: own.yaml\nobjects: upstream\n"
                                        "stages:\n  ingest: {}\n  render: {clouds_per_object: 3, points: 200}\n"
                                        "  embed: {encoder: '{upstream}/pretrain/encoder.h5'}\n"
                                     << rest;
  std::string log;
  ASSERT_EQ(Ngdf("run " + (dir_ / "own.yaml").string(), &log), 0) << log;
  ASSERT_EQ(Ngdf("run " + (dir_ / "given.yaml").string(), &log), 0) << log;
  EXPECT_FALSE(fs::exists(dir_ / "given" / "pretrain"));
  for (const char* id : {"Mug_fake0_0.001", "Mug_fake1_0.001"})
    EXPECT_EQ(FileBytes(dir_ / "given/embed" / (std::string(id) + ".h5")),
              FileBytes(dir_ / "own/embed" / (std::string(id) + ".h5")))
        << id;
  const GraspField own = GraspField::Load(dir_ / "own/export/ngdf_model.h5");
  const GraspField given = GraspField::Load(dir_ / "given/export/ngdf_model.h5");
  ASSERT_TRUE(given.has_encoder());
  const CloudsRecord clouds = ReadCloudsFile(dir_ / "given/render/Mug_fake0_0.001.h5");
  const auto& points = clouds.samples[0].points;
  EXPECT_EQ(given.Embed(points.data(), points.rows()), own.Embed(points.data(), points.rows()));
  EXPECT_EQ(FileBytes(dir_ / "given/train/log.csv"), FileBytes(dir_ / "own/train/log.csv"))
      << "the same data, frame head and seed train the same field";
  // A missing encoder names the key.
  EXPECT_EQ(Ngdf("run " + (dir_ / "given.yaml").string() + " --set stages.embed.encoder=absent.h5", &log), 2) << log;
  EXPECT_NE(log.find("stages.embed.encoder"), std::string::npos) << log;
  // Fine-tuning (stages.pretrain.initial_encoder): the own recipe's pretraining started from its
  // own encoder, on single views (views_per_cloud), is another run that starts from those weights.
  const std::string tune = "run " + (dir_ / "own.yaml").string() + " --workdir " + (dir_ / "tuned").string() +
                           " --only ingest,render,occupancy,pretrain --set stages.render.views_per_cloud=[1,1]" +
                           " --set stages.pretrain.initial_encoder=" + (dir_ / "own/pretrain/encoder.h5").string();
  ASSERT_EQ(Ngdf(tune, &log), 0) << log;
  EXPECT_NE(log.find("pretrain: starting from the weights of"), std::string::npos) << log;
  const CloudsRecord single = ReadCloudsFile(dir_ / "tuned/render/Mug_fake0_0.001.h5");
  for (const auto& sample : single.samples)
    EXPECT_EQ(std::set<int8_t>(sample.camera_index.begin(), sample.camera_index.end()).size(), 1u);
  EXPECT_NE(FileBytes(dir_ / "tuned/pretrain/encoder.h5"), FileBytes(dir_ / "own/pretrain/encoder.h5"));
  EXPECT_EQ(Ngdf(tune + " --set stages.pretrain.hidden=16", &log), 2) << log;
  EXPECT_NE(log.find("stages.pretrain.initial_encoder " + (dir_ / "own/pretrain/encoder.h5").string() +
                     ": its encoder (k 8, hidden 8"),
            std::string::npos)
      << log;
  EXPECT_EQ(Ngdf(tune + " --set stages.pretrain.initial_encoder=absent.h5", &log), 2) << log;
  EXPECT_NE(log.find("stages.pretrain.initial_encoder"), std::string::npos) << log;
}

TEST_F(CliTest, RobustFilterKeepsTheNormalFiltersPositivesWhoseOffsetCopiesHold) {
  std::ofstream(dir_ / "filter.yaml")
      << "workdir: work\nthreads: 2\nobjects: {source: procedural, kinds: [bottle], count: 1, segments: 24}\n"
         "stages:\n  ingest: {}\n  sample_grasps: {candidates: 40}\n"
         "  relabel: {grasps: sample_grasps}\n  filter: {}\n";
  const std::string recipe = (dir_ / "filter.yaml").string();
  std::string log;
  ASSERT_EQ(Ngdf("run " + recipe + " --workdir " + (dir_ / "plain").string(), &log), 0) << log;
  const std::string robust = " --set stages.filter.robust_offsets=3 --set stages.filter.robust_min_held=0.6";
  ASSERT_EQ(Ngdf("run " + recipe + " --workdir " + (dir_ / "robust").string() + robust, &log), 0) << log;
  ASSERT_EQ(Ngdf("run " + recipe + " --threads 1 --workdir " + (dir_ / "one").string() + robust, &log), 0) << log;
  const ValidGraspsRecord plain = ReadValidGraspsFile(dir_ / "plain/filter/procedural_bottle_000.h5");
  const ValidGraspsRecord kept = ReadValidGraspsFile(dir_ / "robust/filter/procedural_bottle_000.h5");
  ASSERT_GE(plain.grasp_index.size(), 3u) << "the bottle needs some positives for this test";
  EXPECT_TRUE(plain.offsets_held.empty());
  EXPECT_EQ(plain.not_robust, 0);
  EXPECT_EQ(int64_t(kept.grasp_index.size()) + kept.not_robust, int64_t(plain.grasp_index.size()));
  ASSERT_EQ(kept.offsets_held.size(), kept.grasp_index.size());
  for (size_t i = 0; i < kept.grasp_index.size(); ++i) {
    EXPECT_GE(kept.offsets_held[i], 2) << "0.6 of 3 offset copies";
    EXPECT_LE(kept.offsets_held[i], 3);
    EXPECT_NE(std::find(plain.grasp_index.begin(), plain.grasp_index.end(), kept.grasp_index[i]),
              plain.grasp_index.end());
  }
  EXPECT_EQ(FileBytes(dir_ / "one/filter/procedural_bottle_000.h5"),
            FileBytes(dir_ / "robust/filter/procedural_bottle_000.h5"));
  EXPECT_EQ(ReadManifestJson(dir_ / "robust/filter")["items"]["procedural_bottle_000"]["summary"]["not_robust"],
            kept.not_robust);
  EXPECT_EQ(Ngdf("inspect " + (dir_ / "robust/filter/manifest.json").string(), &log), 0) << log;
  std::printf("procedural bottle: %zu positives after the normal test, %zu robust\n", plain.grasp_index.size(),
              kept.grasp_index.size());
}

// A field trained on one object, evaluated on it and on one it never saw (a category field's
// held-out shape): both get rows, marked by whether training saw them, and the unseen one's
// success is pooled in the table and the manifest.
TEST_F(CliTest, LevelSetMarksTheObjectsTheFieldNeverTrainedOn) {
  std::ofstream(dir_ / "unseen.yaml")
      << "workdir: work\nthreads: 2\nobjects: {source: acronym, root: acronym, limit: 2}\n"
         "stages:\n  ingest: {}\n  render: {clouds_per_object: 3, points: 200}\n  occupancy: {points: 500}\n"
         "  pretrain: {objects: [Mug_fake0_0.001], hidden: 8, latent_channels: 8, encoder_blocks: 2, neighbours: 8,\n"
         "             decoder_width: 16, decoder_blocks: 1, points_per_sample: 100, batch_size: 2, steps: 2,\n"
         "             held_out_fraction: 0}\n"
         "  embed: {}\n  queries: {count: 2000}\n"
         "  train: {objects: [Mug_fake0_0.001], frame: cloud, cloud_axes: object, held_out_clouds: 0.34,\n"
         "          latent: cached, latent_dim: 24, hidden_width: 16, hidden_layers: 2, weight_norm_layers: [1, 2],\n"
         "          batch_size: 16, steps: 30, learning_rate: 0.003}\n"
         "  export: {}\n  levelset: {objects: [Mug_fake0_0.001, Mug_fake1_0.001], samples: 3, steps: 100}\n";
  std::string log;
  ASSERT_EQ(Ngdf("run " + (dir_ / "unseen.yaml").string(), &log), 0) << log;
  const fs::path out = dir_ / "work/levelset";
  const std::vector<std::string> lines = Split(FileBytes(out / "table.csv"), '\n');
  ASSERT_GE(lines.size(), 3u);
  ASSERT_EQ(lines[0].substr(lines[0].rfind(',') + 1), "trained_on") << lines[0];
  std::map<std::string, std::string> trained_on;
  for (size_t i = 1; i < lines.size(); ++i)
    if (!lines[i].empty())
      trained_on[lines[i].substr(0, lines[i].find(','))] = lines[i].substr(lines[i].rfind(',') + 1);
  EXPECT_EQ(trained_on, (std::map<std::string, std::string>{{"Mug_fake0_0.001", "1"}, {"Mug_fake1_0.001", "0"}}));
  H5File file(out / "levelset.h5", H5File::Mode::kRead);
  EXPECT_EQ(file.GetIntAttribute("objects/Mug_fake0_0.001", "trained_on"), 1);
  EXPECT_EQ(file.GetIntAttribute("objects/Mug_fake1_0.001", "trained_on"), 0);
  EXPECT_EQ(file.Read<int64_t>("objects/Mug_fake1_0.001/cloud").size(), 3u);
  const std::string table = FileBytes(out / "table.md");
  EXPECT_NE(table.find("| Mug_fake1_0.001 | no | 3 |"), std::string::npos) << table;
  const nlohmann::json unseen =
      nlohmann::json::parse(FileBytes(out / "manifest.json"))["items"]["levelset"]["summary"]["unseen_objects"];
  ASSERT_TRUE(unseen.is_object()) << FileBytes(out / "manifest.json");
  EXPECT_EQ(unseen["objects"], 1);
  EXPECT_EQ(unseen["tested"], 3);
  const int successes = unseen["successes"];
  EXPECT_NEAR(unseen["grasp_success"].get<double>(), successes / 3.0, 1e-12);
  EXPECT_NE(table.find("Objects the field never trained on: 1, grasp success " + std::to_string(successes) + "/3"),
            std::string::npos)
      << table;
}

TEST_F(CliTest, LevelSetDescendsTheExportedFieldFromHeldOutQueriesAndClouds) {
  std::ofstream(dir_ / "levelset.yaml")
      << "workdir: work\nthreads: 2\nobjects: {source: acronym, root: acronym, limit: 1}\n"
         "stages:\n  ingest: {}\n  render: {clouds_per_object: 3, points: 200}\n  occupancy: {points: 500}\n"
         "  pretrain: {hidden: 8, latent_channels: 8, encoder_blocks: 2, neighbours: 8, decoder_width: 16,\n"
         "             decoder_blocks: 1, points_per_sample: 100, batch_size: 2, steps: 2, held_out_fraction: 0}\n"
         "  embed: {}\n  queries: {count: 2000}\n"
         "  train: {frame: cloud, cloud_axes: object, held_out_clouds: 0.34, latent: cached, latent_dim: 24,\n"
         "          hidden_width: 16, hidden_layers: 2, weight_norm_layers: [1, 2], batch_size: 16, steps: 60,\n"
         "          learning_rate: 0.003}\n"
         "  export: {}\n  levelset: {samples: 6, steps: 300}\n";
  const std::string recipe = (dir_ / "levelset.yaml").string();
  std::string log;
  ASSERT_EQ(Ngdf("run " + recipe, &log), 0) << log;
  const fs::path out = dir_ / "work/levelset";
  const std::string csv = FileBytes(out / "table.csv");
  ASSERT_EQ(csv.rfind("object,samples,start_predicted_m,final_predicted_m,train_set_error_mean_m,", 0), 0u) << csv;
  const std::string row = csv.substr(csv.find('\n') + 1);
  ASSERT_EQ(row.rfind("Mug_fake0_0.001,6,", 0), 0u) << csv;
  std::vector<double> values;
  for (const auto& field : Split(row.substr(0, row.find('\n')), ',')) values.push_back(std::atof(field.c_str()));
  EXPECT_LT(values[3], values[2]) << "the descent lowers the predicted distance: " << csv;
  EXPECT_GE(values[6], 0.0) << "every final pose was shake-tested: " << csv;
  H5File file(out / "levelset.h5", H5File::Mode::kRead);
  for (int64_t cloud : file.Read<int64_t>("objects/Mug_fake0_0.001/cloud"))
    EXPECT_EQ(cloud, 2) << "only the held-out cloud";
  for (int8_t phase : file.Read<int8_t>("objects/Mug_fake0_0.001/shake_phase")) EXPECT_GE(phase, 0);
  EXPECT_EQ(FileBytes(out / "paths_Mug_fake0_0.001.png").substr(1, 3), "PNG");
  EXPECT_NE(FileBytes(out / "table.md").find("| Mug_fake0_0.001 | yes | 6 |"), std::string::npos);

  // The stage's count of cloud points inside the open hand and its tip-to-cloud distance, against
  // the same made here in the object frame from the stored final poses: both must read the cloud
  // where the object was.
  const CloudSample held_out = ReadCloudsFile(dir_ / "work/render/Mug_fake0_0.001.h5").samples[2];
  auto expect_points_in_hand_match = [&](const std::string& what) {
    H5File result(out / "levelset.h5", H5File::Mode::kRead);
    const auto in_hand = result.Read<int64_t>("objects/Mug_fake0_0.001/cloud_points_in_hand");
    const auto finals = result.Read<double>("objects/Mug_fake0_0.001/object_from_wrist");
    const auto tip_to_cloud = result.Read<double>("objects/Mug_fake0_0.001/tip_to_cloud_m");
    const FrankaHand& hand = DefaultFrankaHand();
    ASSERT_EQ(tip_to_cloud.size(), in_hand.size()) << what;
    ASSERT_EQ(finals.size(), 16 * in_hand.size()) << what;
    for (size_t i = 0; i < in_hand.size(); ++i) {
      Eigen::Matrix4d object_from_wrist;
      for (int k = 0; k < 16; ++k) object_from_wrist(k / 4, k % 4) = finals[16 * i + size_t(k)];
      const Eigen::Isometry3d wrist_from_world =
          (held_out.world_from_object * Eigen::Isometry3d(object_from_wrist)).inverse();
      int64_t inside = 0;
      double nearest = 1e300;
      for (int64_t p = 0; p < held_out.points.rows(); ++p) {
        const Eigen::Vector3d point =
            wrist_from_world * (held_out.cloud_mean + held_out.points.row(p).cast<double>().transpose());
        nearest = std::min(nearest, (point - Eigen::Vector3d(0, 0, hand.tip_offset)).norm());
        for (const Box& box : hand.CollisionBoxes(hand.max_opening))
          if (((point - box.center).cwiseAbs() - box.half_extents).maxCoeff() < 0) {
            ++inside;
            break;
          }
      }
      EXPECT_EQ(in_hand[i], inside) << what << " sample " << i;
      EXPECT_NEAR(tip_to_cloud[i], nearest, 1e-6) << what << " sample " << i;
    }
  };
  expect_points_in_hand_match("field alone");

  // The command form on any exported file: same arguments, same bytes.
  const std::string command = "levelset " + (dir_ / "work/export/ngdf_model.h5").string() + " " + recipe +
                              " --samples 2 --steps 30 --seed 1 --no-physics";
  ASSERT_EQ(Ngdf(command, &log), 0) << log;
  EXPECT_NE(FileBytes(out / "table.md").find("| Mug_fake0_0.001 | yes | 2 |"), std::string::npos);
  {
    const std::vector<std::string> rows = Split(FileBytes(out / "table.csv"), '\n');
    ASSERT_GE(rows.size(), 2u);
    EXPECT_LT(std::atof(Split(rows[1], ',')[6].c_str()), 0.0) << "--no-physics shake-tests nothing: " << rows[1];
  }
  const std::string first = FileBytes(out / "levelset.h5");
  ASSERT_EQ(Ngdf(command, &log), 0) << log;
  EXPECT_EQ(FileBytes(out / "levelset.h5"), first);
  // The same field twice as an ensemble: the mean of equal members is the field to the bit.
  const std::string single_table = FileBytes(out / "table.md");
  const auto single_finals =
      H5File(out / "levelset.h5", H5File::Mode::kRead).Read<double>("objects/Mug_fake0_0.001/object_from_wrist");
  const std::string model = (dir_ / "work/export/ngdf_model.h5").string();
  ASSERT_EQ(
      Ngdf("levelset " + model + " " + model + " " + recipe + " --samples 2 --steps 30 --seed 1 --no-physics", &log), 0)
      << log;
  {
    H5File pair(out / "levelset.h5", H5File::Mode::kRead);
    EXPECT_EQ(pair.GetStringAttribute("", "ensemble"), model);
    EXPECT_EQ(pair.Read<double>("objects/Mug_fake0_0.001/object_from_wrist"), single_finals);
  }
  EXPECT_EQ(FileBytes(out / "table.md"), single_table);
  EXPECT_NE(Ngdf("levelset " + model + " " + (dir_ / "absent.h5").string() + " " + recipe, &log), 0);
  EXPECT_NE(log.find((dir_ / "absent.h5").string()), std::string::npos) << log;
  ASSERT_EQ(Ngdf(command + " --set stages.levelset.clearance_weight=100 --set stages.levelset.clearance_steps=0", &log),
            0)
      << log;
  {
    H5File result(out / "levelset.h5", H5File::Mode::kRead);
    EXPECT_EQ(result.GetDoubleAttribute("", "clearance_weight"), 100.0);
  }
  expect_points_in_hand_match("with clearance");
  // With no step the pose round-trips through the network frame and the tip offset unchanged,
  // and its train-set error is the queries stage's label of that row.
  auto expect_round_trip = [&](const std::string& axes) {
    ASSERT_EQ(Ngdf("levelset " + (dir_ / "work/export/ngdf_model.h5").string() + " " + recipe +
                       " --samples 5 --steps 0 --no-physics",
                   &log),
              0)
        << log;
    H5File still(out / "levelset.h5", H5File::Mode::kRead);
    const QueriesRecord queries = ReadQueriesFile(dir_ / "work/queries/Mug_fake0_0.001.h5");
    const auto rows = still.Read<int64_t>("objects/Mug_fake0_0.001/query_row");
    const auto errors = still.Read<double>("objects/Mug_fake0_0.001/train_set_error_m");
    const auto starts = still.Read<double>("objects/Mug_fake0_0.001/object_from_wrist_start");
    const auto finals = still.Read<double>("objects/Mug_fake0_0.001/object_from_wrist");
    ASSERT_EQ(rows.size(), 5u) << axes;
    for (size_t i = 0; i < rows.size(); ++i) {
      EXPECT_GE(rows[i], queries.near_rows);
      EXPECT_FALSE(queries.is_positive[size_t(rows[i])]);
      EXPECT_TRUE(queries.validation[size_t(rows[i])]) << "starts come from the held-out split";
      double label = 0;
      for (int k = 0; k < 6; ++k) label += queries.distances[size_t(6 * rows[i] + k)] / 6.0;
      EXPECT_NEAR(errors[i], label, 2e-5) << axes << " " << i;
      for (int k = 0; k < 16; ++k) EXPECT_NEAR(finals[16 * i + k], starts[16 * i + k], 1e-5) << axes;
    }
    // The stage's start prediction is the field on the trainer's own encoding of that row and
    // cloud: both read the same network frame and latent.
    SamplerOptions sampler;
    sampler.frame = PoseFrame::kCloud;
    sampler.cloud_axes = ParseEnum<CloudAxes>(axes, "cloud_axes");
    sampler.latent = LatentSource::kCached;
    sampler.latent_dim = 24;
    sampler.held_out_clouds = 0.34;
    TrainingObject object;
    object.queries = queries;
    object.clouds = ReadCloudsFile(dir_ / "work/render/Mug_fake0_0.001.h5").samples;
    object.latents = ReadLatentsFile(dir_ / "work/embed/Mug_fake0_0.001.h5").latents;
    const TrainingSet training_set({object}, sampler, 0);
    const GraspField field = GraspField::Load(dir_ / "work/export/ngdf_model.h5");
    GraspFieldEvaluator evaluator(field);
    const auto clouds = still.Read<int64_t>("objects/Mug_fake0_0.001/cloud");
    const auto predicted = still.Read<double>("objects/Mug_fake0_0.001/start_predicted_m");
    for (size_t i = 0; i < rows.size(); ++i) {
      std::vector<float> input(size_t(training_set.input_dim()));
      float target[6], distances[6];
      training_set.Encode(0, rows[i], int(clouds[i]), Eigen::Matrix3d::Identity(), input.data(), target);
      evaluator.Evaluate(input.data(), 1, distances);
      double mean = 0;
      for (float d : distances) mean += d / 6.0;
      EXPECT_NEAR(predicted[i], mean, 1e-6) << axes << " " << i;  // a latent left unturned moves it by 2e-5
    }
  };
  expect_round_trip("object");
  // The same in axes read from each cloud's latent: the model says so, and the frame round-trips.
  ASSERT_EQ(Ngdf("run " + recipe + " --set stages.train.cloud_axes=latent", &log), 0) << log;
  EXPECT_EQ(H5File(dir_ / "work/export/ngdf_model.h5", H5File::Mode::kRead).GetStringAttribute("", "cloud_axes"),
            "latent");
  expect_round_trip("latent");
  // And with z from the trainer's fitted readout, which the model carries to the stage.
  ASSERT_EQ(Ngdf("run " + recipe + " --set stages.train.cloud_axes=latent_fit", &log), 0) << log;
  {
    const H5File model(dir_ / "work/export/ngdf_model.h5", H5File::Mode::kRead);
    EXPECT_EQ(model.GetStringAttribute("", "cloud_axes"), "latent_fit");
    EXPECT_EQ(model.Read<double>("axis_readout").size(), 8u);
  }
  expect_round_trip("latent_fit");
  EXPECT_NE(Ngdf("levelset " + (dir_ / "work/export/ngdf_model.h5").string() + " " + recipe + " --objects nope", &log),
            0);
  EXPECT_NE(log.find("stages.levelset.objects"), std::string::npos) << log;
  EXPECT_NE(log.find("nope"), std::string::npos) << log;
  EXPECT_EQ(Ngdf("levelset " + (dir_ / "absent.h5").string() + " " + recipe, &log), 2);
  EXPECT_NE(log.find((dir_ / "absent.h5").string()), std::string::npos) << log;
}

}  // namespace
}  // namespace ngdf::testing
