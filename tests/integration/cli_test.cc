// The `ngdf` binary end to end: kill and resume, errors on bad input, status, inspect.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <fstream>
#include <map>
#include <numeric>

#include <nlohmann/json.hpp>
#include "core/strings.h"
#include "geometry/geometry.h"
#include "geometry/gripper.h"
#include "geometry/sdf_grid.h"
#include "io/clouds_file.h"
#include "io/grasps_file.h"
#include "io/hdf5_file.h"
#include "io/latents_file.h"
#include "io/mesh_io.h"
#include "io/object_file.h"
#include "io/point_cloud_io.h"
#include "io/queries_file.h"
#include "io/sdf_file.h"
#include "planner/grasp_field.h"
#include "robot/robot_model.h"
#include "tests/test_util.h"
#include "trainer/training_set.h"

namespace ngdf::testing {
namespace {

namespace fs = std::filesystem;

class CliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    for (int i = 0; i < 8; ++i) {
      const std::string id = "fake" + std::to_string(i);
      WriteFakeAcronymObject(dir_ / "acronym", {"Mug_" + id + "_0.001", "meshes/Mug/" + id + ".obj", 0.001, 40});
    }
    std::ofstream(dir_ / "r.yaml") << "workdir: work\nthreads: 1\nobjects: {source: acronym, root: acronym}\n"
                                      "stages:\n  ingest: {}\n";
  }
  int Ngdf(const std::string& args, std::string* output = nullptr, const std::string& env = "") {
    return RunCommand(env + " " + NgdfBinary().string() + " " + args, output);
  }
  std::string Recipe() const { return (dir_ / "r.yaml").string(); }
  std::vector<fs::path> Outputs(const fs::path& stage_dir) {
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(stage_dir))
      if (e.path().extension() == ".h5") files.push_back(e.path().filename());
    std::sort(files.begin(), files.end());
    return files;
  }

  ScratchDir dir_{"cli"};
};

// ngdf perceive on a shared capture writes the object's files, each readable and consistent with
// perceive.json; bad captures and a plan without perceive's files give one clear error each.
TEST_F(CliTest, PerceiveWritesACapturesFilesAndBadCapturesFailClearly) {
  std::string log;
  EXPECT_EQ(Ngdf("perceive " + (dir_ / "none.npy").string() + " --out " + (dir_ / "p").string(), &log), 2);
  EXPECT_NE(log.find("none.npy: no such capture"), std::string::npos) << log;
  std::ofstream(dir_ / "lonely_depth.npy") << "x";
  EXPECT_EQ(Ngdf("perceive " + (dir_ / "lonely_depth.npy").string() + " --out " + (dir_ / "p").string(), &log), 2);
  EXPECT_NE(log.find("a depth image needs its intrinsics: pass --intrinsics"), std::string::npos) << log;
  EXPECT_EQ(Ngdf("plan --capture " + (dir_ / "p").string() + " --model m.h5", &log), 2);
  EXPECT_NE(log.find("cloud.h5 is missing: run ngdf perceive"), std::string::npos) << log;
  const fs::path captures = SharedDataDir() / "real-captures";
  if (!fs::exists(captures)) GTEST_SKIP() << captures << " is not here";
  const fs::path out = dir_ / "mustard";
  EXPECT_EQ(Ngdf("perceive " + (captures / "mustard_depth.npy").string() + " --out " + out.string() +
                     " --set cluster_voxel_m=0.05",
                 &log),
            2);
  EXPECT_NE(log.find("perceive: cluster_voxel_m must be >= 0 and below cluster_tolerance_m"), std::string::npos) << log;
  EXPECT_EQ(Ngdf("perceive " + (captures / "mustard_depth.npy").string() + " --out " + out.string() +
                     " --set cluster_tolerance_m=0.03",
                 &log),
            0)
      << log;
  for (const char* name : {"object.pcd", "cloud.h5", "surface.obj", "sdf.h5", "perceive.png", "perceive.json"})
    EXPECT_TRUE(fs::exists(out / name)) << name;
  const nlohmann::json report = nlohmann::json::parse(FileBytes(out / "perceive.json"));
  EXPECT_EQ(report["options"]["cluster_tolerance_m"].get<double>(), 0.03);
  const LoadedCloud object = LoadPointCloud(out / "object.pcd");
  EXPECT_EQ(object.points.rows(), report["segmentation"]["object_points"].get<int64_t>());
  const CloudsRecord clouds = ReadCloudsFile(out / "cloud.h5");
  ASSERT_EQ(clouds.samples.size(), 1u);
  EXPECT_EQ(clouds.samples[0].points.rows(), 1500);
  EXPECT_EQ(clouds.source, fs::absolute(captures / "mustard_depth.npy").string());
  // The base frame's z is the table's normal: the cloud stands upright, its mean where asked.
  EXPECT_NEAR((clouds.samples[0].cloud_mean - Eigen::Vector3d(0.5, 0, 0.5)).norm(), 0, 0.01);
  const Eigen::Vector4d plane(report["segmentation"]["plane"][0].get<double>(),
                              report["segmentation"]["plane"][1].get<double>(),
                              report["segmentation"]["plane"][2].get<double>(), 0.0);
  EXPECT_GT((clouds.cameras[0].world_from_camera.linear() * plane.head<3>()).z(), 0.9999);
  const SdfGrid sdf = ReadSdfFile(out / "sdf.h5");
  EXPECT_EQ(sdf.cells.x(), report["surface"]["sdf_cells"][0].get<int>());
}

TEST_F(CliTest, KilledRunResumesToIdenticalOutputs) {
  std::string log;
  ASSERT_EQ(Ngdf("run " + Recipe() + " --workdir " + (dir_ / "clean").string(), &log), 0) << log;

  const std::string killed = " --workdir " + (dir_ / "killed").string();
  // Killed right after the third object was committed, before the manifest recorded it.
  EXPECT_EQ(Ngdf("run " + Recipe() + killed, &log, "NGDF_FAULT_KILL_AT=item_done:3"), 128 + 9) << log;
  // Killed with a complete temporary on disk, not yet renamed.
  EXPECT_EQ(Ngdf("run " + Recipe() + killed, &log, "NGDF_FAULT_KILL_AT=before_rename:2"), 128 + 9) << log;
  bool temporary_left = false;
  for (const auto& e : fs::directory_iterator(dir_ / "killed" / "ingest"))
    temporary_left = temporary_left || e.path().string().find(".tmp.") != std::string::npos;
  EXPECT_TRUE(temporary_left);
  std::string status;
  EXPECT_NE(Ngdf("status " + Recipe() + killed, &status), 0);
  EXPECT_NE(status.find("incomplete"), std::string::npos) << status;

  ASSERT_EQ(Ngdf("run " + Recipe() + killed, &log), 0) << log;
  EXPECT_NE(log.find("removed 1 half-written"), std::string::npos) << log;
  const auto clean_files = Outputs(dir_ / "clean" / "ingest");
  ASSERT_EQ(clean_files.size(), 8u);
  ASSERT_EQ(Outputs(dir_ / "killed" / "ingest"), clean_files);
  for (const auto& name : clean_files)
    EXPECT_EQ(FileBytes(dir_ / "clean" / "ingest" / name), FileBytes(dir_ / "killed" / "ingest" / name)) << name;
  for (const auto& e : fs::directory_iterator(dir_ / "killed" / "ingest"))
    EXPECT_EQ(e.path().string().find(".tmp."), std::string::npos) << e.path();
}

// Issue 23 (and 24): a sharded build of 6 objects (ingest, grasps, relabel, filter, render,
// queries) as 3 shard processes at once on one workdir (scripts/shards.sh), then the merge,
// gives the bytes of a single-process build and `status --verify` calls every stage fresh; so
// does a build where shard 0 is killed inside relabel while the others finish, and is rerun
// alone; and so does the Slurm submission (scripts/slurm/submit.sh) under a stand-in sbatch.
TEST_F(CliTest, ShardedBuildsGiveTheBytesOfOneRun) {
  const fs::path recipe = dir_ / "shards.yaml";
  std::ofstream(recipe)
      << "workdir: single\nthreads: 1\nobjects: {source: procedural, kinds: [mug, bottle, bowl], "
         "count: 2, segments: 16}\nstages:\n  ingest: {}\n  sample_grasps: {candidates: 12}\n"
         "  relabel: {grasps: sample_grasps}\n  filter: {}\n"
         "  render: {clouds_per_object: 2, points: 64}\n  queries: {count: 400, positives: relabel}\n";
  const std::string run = "run " + recipe.string();
  const std::string scripts = std::string(NGDF_SOURCE_DIR) + "/scripts/";
  const std::string env = "NGDF=" + NgdfBinary().string() + " NGDF_SHARD_LOGS=" + (dir_ / "logs").string() + " ";
  std::string log;
  ASSERT_EQ(Ngdf(run, &log), 0) << log;
  const std::string where_sharded = " --workdir " + (dir_ / "sharded").string();
  EXPECT_EQ(RunCommand(env + scripts + "shards.sh " + recipe.string() + " 3" + where_sharded, &log), 0) << log;
  // Shard 0 killed inside relabel (after its second object), shards 1 and 2 finishing meanwhile.
  const std::string where_killed = " --workdir " + (dir_ / "killed").string();
  const std::string shard = NgdfBinary().string() + " " + run + where_killed + " --shard ";
  EXPECT_NE(RunCommand("NGDF_FAULT_KILL_AT=item_done:2@relabel " + shard + "0/3 & p=$!; " + shard + "1/3 & q=$!; " +
                           shard + "2/3; c=$?; wait $q; b=$?; wait $p; a=$?; echo shards=$a,$b,$c; [ $a -eq 0 ]",
                       &log),
            0);
  EXPECT_NE(log.find("shards=137,0,0"), std::string::npos) << log;
  ASSERT_EQ(Ngdf(run + where_killed + " --shard 0/3", &log), 0) << log;
  ASSERT_EQ(Ngdf(run + where_killed, &log), 0) << log;  // the merge
  // Slurm: a 3-task array, the merge after it (the workdir comes through the recipe's options).
  const std::string where_slurm = " -- --workdir " + (dir_ / "slurm").string();
  EXPECT_EQ(RunCommand(env + "SBATCH=" + std::string(NGDF_SOURCE_DIR) +
                           "/tests/tools/fake_sbatch.sh FAKE_SBATCH_DIR=" + (dir_ / "sbatch").string() + " " + scripts +
                           "slurm/submit.sh " + recipe.string() + " 3" + where_slurm,
                       &log),
            0)
      << log;
  for (const std::string workdir : {"sharded", "killed", "slurm"}) {
    for (const std::string stage : {"ingest", "sample_grasps", "relabel", "filter", "render", "queries"}) {
      const auto names = Outputs(dir_ / "single" / stage);
      ASSERT_EQ(names.size(), 6u) << stage;
      ASSERT_EQ(Outputs(dir_ / workdir / stage), names) << workdir << " " << stage;
      for (const auto& name : names)
        EXPECT_EQ(FileBytes(dir_ / "single" / stage / name), FileBytes(dir_ / workdir / stage / name))
            << workdir << " " << stage << "/" << name;
      EXPECT_TRUE(fs::exists(dir_ / workdir / stage / "manifest.json")) << workdir << " " << stage;
    }
    std::string status;
    EXPECT_EQ(Ngdf("status " + recipe.string() + " --workdir " + (dir_ / workdir).string() + " --verify", &status), 0)
        << workdir << "\n"
        << status;
    EXPECT_EQ(status.find("stale"), std::string::npos) << status;
    EXPECT_EQ(status.find("incomplete"), std::string::npos) << status;
  }
}

// Issue 23: `ngdf run --only train` under `mpirun -np 2` writes the model and loss log of one
// process; so does a 2-rank run killed at its second checkpoint and resumed as one process; and
// more ranks than micro-batches is refused. Skipped where MPI is not installed.
TEST_F(CliTest, MpiTrainingGivesTheBytesOfOneProcess) {
  std::string out;
  if (RunCommand("command -v mpirun", &out) != 0) GTEST_SKIP() << "mpirun not found (openmpi-bin): MPI test skipped";
  Ngdf("--version", &out);
  if (out.find("unavailable") != std::string::npos) GTEST_SKIP() << "ngdf was built without MPI: MPI test skipped";
  const fs::path recipe = dir_ / "mpi.yaml";
  std::ofstream(recipe)
      << "workdir: single\nthreads: 1\nobjects: {source: procedural, kinds: [mug, bottle], count: 1, "
         "segments: 16}\nstages:\n  ingest: {}\n  sample_grasps: {candidates: 12}\n"
         "  relabel: {grasps: sample_grasps}\n  filter: {}\n  queries: {count: 400, positives: relabel}\n"
         "  render: {clouds_per_object: 2, points: 64}\n  occupancy: {points: 500}\n"
         "  pretrain: {hidden: 8, latent_channels: 4, encoder_blocks: 1, decoder_width: 8, decoder_blocks: 1, "
         "points_per_sample: 200, batch_size: 4, steps: 6, checkpoint_every: 3, held_out_fraction: 0}\n"
         "  train: {hidden_width: 64, hidden_layers: 3, weight_norm_layers: [1, 2], batch_size: 24, "
         "micro_batches: 3, steps: 12, checkpoint_every: 4, log_every: 2, validate_every: 6}\n";
  const std::string run = "run " + recipe.string();
  std::string log;
  ASSERT_EQ(Ngdf(run, &log), 0) << log;
  for (const std::string copy : {"mpi", "killed", "sbatch"}) {
    fs::copy(dir_ / "single", dir_ / copy, fs::copy_options::recursive);
    fs::remove_all(dir_ / copy / "train");
    fs::remove_all(dir_ / copy / "pretrain");
  }
  // Open MPI 4.1 leaks its own buffers at exit, which a sanitizer build would report as the
  // run's failure: leak checks are off in the MPI runs (the in-process rank tests keep them).
  const std::string mpi_environment =
      "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 ASAN_OPTIONS=${ASAN_OPTIONS:+$ASAN_OPTIONS:}"
      "detect_leaks=0 ";
  const std::string mpirun = mpi_environment + "mpirun --oversubscribe -np ";
  const std::string ngdf = " " + NgdfBinary().string() + " " + run + " --only pretrain,train --workdir ";
  ASSERT_EQ(RunCommand(mpirun + "2" + ngdf + (dir_ / "mpi").string(), &log), 0) << log;
  EXPECT_NE(log.find("train: data-parallel over 2 MPI ranks"), std::string::npos) << log;
  EXPECT_NE(log.find("pretrain: data-parallel over 2 MPI ranks"), std::string::npos) << log;
  // Killed at the train stage's second checkpoint (pretraining wrote 2 before it).
  EXPECT_NE(RunCommand("NGDF_FAULT_KILL_AT=checkpoint:4 " + mpirun + "2" + ngdf + (dir_ / "killed").string(), &log), 0);
  ASSERT_TRUE(fs::exists(dir_ / "killed" / "train" / "checkpoints" / "step_000000008.h5")) << log;
  ASSERT_FALSE(fs::exists(dir_ / "killed" / "train" / "model.h5")) << log;
  ASSERT_EQ(Ngdf(run + " --only pretrain,train --workdir " + (dir_ / "killed").string(), &log), 0) << log;
  EXPECT_NE(log.find("resuming from step_000000008.h5"), std::string::npos) << log;
  // The Slurm script, with the launcher it would get from the allocation given here.
  ASSERT_EQ(RunCommand(mpi_environment + "SLURM_CPUS_PER_TASK=1 MPIRUN='mpirun --oversubscribe -np 2' NGDF=" +
                           NgdfBinary().string() + " " + std::string(NGDF_SOURCE_DIR) + "/scripts/slurm/train.sbatch " +
                           recipe.string() + " pretrain,train --workdir " + (dir_ / "sbatch").string(),
                       &log),
            0)
      << log;
  EXPECT_NE(log.find("over 2 MPI ranks"), std::string::npos) << log;
  for (const std::string copy : {"mpi", "killed", "sbatch"}) {
    for (const std::string file : {"train/model.h5", "train/log.csv", "pretrain/encoder.h5", "pretrain/log.csv"})
      EXPECT_EQ(FileBytes(dir_ / "single" / file), FileBytes(dir_ / copy / file)) << copy << "/" << file;
    EXPECT_EQ(Ngdf("status " + recipe.string() + " --verify --workdir " + (dir_ / copy).string(), &out), 0) << out;
  }
  EXPECT_EQ(RunCommand(mpirun + "4" + ngdf + (dir_ / "mpi").string() + " --force", &log), 1) << log;
  EXPECT_NE(log.find("micro_batches >= 4"), std::string::npos) << log;
}

// Issue 24: a forced rerun that is killed leaves the stage incomplete (its old records dropped
// before any item ran), so the next plain run finishes the redo, with the same bytes.
TEST_F(CliTest, AKilledForcedRunLeavesTheRedoToTheNextRun) {
  std::string log;
  ASSERT_EQ(Ngdf("run " + Recipe(), &log), 0) << log;
  const auto names = Outputs(dir_ / "work" / "ingest");
  std::map<fs::path, std::string> before;
  for (const auto& name : names) before[name] = FileBytes(dir_ / "work" / "ingest" / name);
  EXPECT_EQ(Ngdf("run " + Recipe() + " --force", &log, "NGDF_FAULT_KILL_AT=item_done:2"), 128 + 9) << log;
  std::string status;
  EXPECT_NE(Ngdf("status " + Recipe(), &status), 0);
  EXPECT_NE(status.find("incomplete"), std::string::npos) << status;
  ASSERT_EQ(Ngdf("run " + Recipe(), &log), 0) << log;
  EXPECT_NE(log.find("ingest: 7 of 8 items to do"), std::string::npos) << log;
  for (const auto& name : names) EXPECT_EQ(FileBytes(dir_ / "work" / "ingest" / name), before[name]) << name;
  EXPECT_EQ(Ngdf("status " + Recipe() + " --verify", &status), 0) << status;
}

TEST_F(CliTest, SecondRunDoesNoWorkAndAChangedOptionRerunsIngest) {
  std::string log;
  ASSERT_EQ(Ngdf("run " + Recipe(), &log), 0) << log;
  ASSERT_EQ(Ngdf("run " + Recipe(), &log), 0) << log;
  EXPECT_NE(log.find("ingest: fresh, 8 items, skipped"), std::string::npos) << log;
  EXPECT_EQ(Ngdf("status " + Recipe(), &log), 0) << log;
  EXPECT_NE(log.find("fresh"), std::string::npos) << log;
  EXPECT_NE(log.find("8 done"), std::string::npos) << log;
  ASSERT_EQ(Ngdf("run " + Recipe() + " --set stages.ingest.max_grasps=5", &log), 0) << log;
  EXPECT_NE(log.find("8 of 8 items to do"), std::string::npos) << log;
  ASSERT_EQ(Ngdf("run " + Recipe() + " --force --set stages.ingest.max_grasps=5", &log), 0) << log;
  EXPECT_NE(log.find("8 of 8 items to do"), std::string::npos) << log;
  ASSERT_EQ(Ngdf("inspect " + (dir_ / "work/ingest/Mug_fake1_0.001.h5").string(), &log), 0) << log;
  EXPECT_NE(log.find("grasps       5"), std::string::npos) << log;
  EXPECT_NE(log.find("FleX labels  3 positive, 2 negative"), std::string::npos) << log;
}

TEST_F(CliTest, BadInputGivesOneLineErrorsAndNonZeroExit) {
  std::ofstream(dir_ / "typo.yaml") << "objects: {source: acronym, root: acronym}\nstages:\n  ingest: {max_grasp: 3}\n";
  std::string log;
  EXPECT_EQ(Ngdf("run " + (dir_ / "typo.yaml").string(), &log), 2);
  EXPECT_NE(log.find("unknown key 'stages.ingest.max_grasp'; did you mean 'stages.ingest.max_grasps'?"),
            std::string::npos)
      << log;
  EXPECT_EQ(std::count(log.begin(), log.end(), '\n'), 1) << log;

  FakeAcronymObject nan{"Mug_nan_0.001", "meshes/Mug/nan.obj"};
  nan.nan_transform = true;
  WriteFakeAcronymObject(dir_ / "acronym", nan);
  EXPECT_EQ(Ngdf("run " + Recipe(), &log), 1) << log;
  EXPECT_NE(log.find("1 items failed"), std::string::npos) << log;
  EXPECT_NE(log.find("ingest/Mug_nan_0.001: "), std::string::npos) << log;
  EXPECT_EQ(Outputs(dir_ / "work" / "ingest").size(), 8u);
  EXPECT_EQ(Ngdf("status " + Recipe(), &log), 3);
  EXPECT_NE(log.find("1 failed"), std::string::npos) << log;

  EXPECT_EQ(Ngdf("run " + (dir_ / "absent.yaml").string(), &log), 2);
  EXPECT_NE(log.find("absent.yaml: recipe file does not exist"), std::string::npos) << log;
  EXPECT_EQ(Ngdf("frobnicate", &log), 2);
  EXPECT_NE(log.find("unknown command"), std::string::npos);
}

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
  EXPECT_NE(log.find("resuming after 20 grasps"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(dir_ / "killed/relabel/Mug_fake0_0.001.partial.h5"));
  EXPECT_EQ(FileBytes(dir_ / "clean/relabel/Mug_fake0_0.001.h5"),
            FileBytes(dir_ / "killed/relabel/Mug_fake0_0.001.h5"));
  ASSERT_EQ(Ngdf("inspect " + (dir_ / "clean/relabel/Mug_fake0_0.001.h5").string() + " " +
                     (dir_ / "clean/relabel/manifest.json").string(),
                 &log),
            0)
      << log;
  EXPECT_NE(log.find("FleX success"), std::string::npos) << log;
  EXPECT_NE(log.find("P(bullet success | FleX success)"), std::string::npos) << log;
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
  EXPECT_NE(log.find("resuming from step_000000060.h5 at step 60 of 90"), std::string::npos) << log;
  EXPECT_EQ(FileBytes(dir_ / "clean/train/model.h5"), FileBytes(dir_ / "killed/train/model.h5"));
  EXPECT_EQ(FileBytes(dir_ / "clean/export/ngdf_model.h5"), FileBytes(dir_ / "killed/export/ngdf_model.h5"));
  EXPECT_EQ(FileBytes(dir_ / "clean/train/loss.png").substr(1, 3), "PNG");
  const std::string csv = FileBytes(dir_ / "killed/train/log.csv");
  EXPECT_EQ(csv.rfind("step,epoch,train_l1,validation_l1\n10,", 0), 0u) << csv;
  EXPECT_NE(csv.find("\n90,"), std::string::npos) << csv;
  // The export re-evaluated the validation rows with the planner's loader.
  const std::string manifest = FileBytes(dir_ / "killed/export/manifest.json");
  EXPECT_NE(manifest.find("loader_validation_l1"), std::string::npos) << manifest;

  // Another run seed trains the same queries into another field.
  const std::string other = " --workdir " + (dir_ / "other").string();
  ASSERT_EQ(Ngdf("run " + recipe + other + " --set stages.train.run_seed=1", &log), 0) << log;
  const std::vector<fs::path> queries = Outputs(dir_ / "clean/queries");
  ASSERT_EQ(queries.size(), 1u);
  EXPECT_EQ(FileBytes(dir_ / "clean/queries" / queries[0]), FileBytes(dir_ / "other/queries" / queries[0]));
  EXPECT_NE(FileBytes(dir_ / "clean/train/model.h5"), FileBytes(dir_ / "other/train/model.h5"));
  EXPECT_NE(Ngdf("run " + recipe + other + " --set stages.train.run_seed=-1", &log), 0);
  EXPECT_NE(log.find("run_seed must be >= 0, got -1"), std::string::npos) << log;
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
  EXPECT_NE(log.find("pretrain: resuming from step_000000004.h5 at step 4 of 6"), std::string::npos) << log;
  EXPECT_EQ(FileBytes(dir_ / "clean/pretrain/encoder.h5"), FileBytes(dir_ / "killed/pretrain/encoder.h5"));
  for (const char* id : {"Mug_fake0_0.001", "Mug_fake1_0.001"}) {
    const fs::path latents = dir_ / "killed/embed" / (std::string(id) + ".h5");
    ASSERT_TRUE(fs::exists(latents)) << latents;
    EXPECT_EQ(FileBytes(latents), FileBytes(dir_ / "clean/embed" / (std::string(id) + ".h5")));
  }
  const std::string manifest = FileBytes(dir_ / "killed/pretrain/manifest.json");
  EXPECT_NE(manifest.find("held_out_iou"), std::string::npos) << manifest;
  // The exported field carries the frozen encoder: it embeds a cloud as the embed stage did.
  const GraspField field = GraspField::Load(dir_ / "killed/export/ngdf_model.h5");
  ASSERT_TRUE(field.has_encoder());
  const CloudsRecord clouds = ReadCloudsFile(dir_ / "killed/render/Mug_fake0_0.001.h5");
  // Issue 22: the latents' rank diagnostic.
  ASSERT_EQ(Ngdf("inspect " + (dir_ / "killed/embed/Mug_fake0_0.001.h5").string(), &log), 0) << log;
  EXPECT_NE(log.find("ngdf.latents v1"), std::string::npos) << log;
  EXPECT_NE(log.find("eigenvalue fractions of sum z z^T, mean over the clouds: "), std::string::npos) << log;
  EXPECT_NE(log.find("rank (fractions >= 0.01): "), std::string::npos) << log;
  const LatentsRecord latents = ReadLatentsFile(dir_ / "killed/embed/Mug_fake0_0.001.h5");
  const std::vector<float> latent = field.Embed(clouds.samples[1].points.data(), clouds.samples[1].points.rows());
  ASSERT_EQ(int64_t(latent.size()), latents.latent_dim);
  for (size_t i = 0; i < latent.size(); ++i) EXPECT_EQ(latent[i], latents.latents[latent.size() + i]) << i;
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
  ASSERT_EQ(Ngdf("inspect " + (dir_ / "robust/filter/manifest.json").string(), &log), 0) << log;
  EXPECT_NE(log.find(std::to_string(kept.not_robust) + " dropped by the robustness test"), std::string::npos) << log;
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
  EXPECT_NE(log.find("| Mug_fake0_0.001 | yes | 2 |"), std::string::npos) << log;
  EXPECT_NE(log.find("not tested"), std::string::npos) << log;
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
  EXPECT_NE(log.find("absent.h5: no such model file"), std::string::npos) << log;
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
  EXPECT_NE(log.find("stages.levelset.objects: 'nope' is not an object of the queries stage"), std::string::npos)
      << log;
  EXPECT_EQ(Ngdf("levelset " + (dir_ / "absent.h5").string() + " " + recipe, &log), 2);
  EXPECT_NE(log.find("absent.h5: no such model file"), std::string::npos) << log;
}

TEST_F(CliTest, PlanExecutesReachAndGraspsAndReproducesItsTables) {
  std::ofstream(dir_ / "plan.yaml")
      << "workdir: work\nthreads: 2\nobjects: {source: procedural, kinds: [mug], count: 2, segments: 48}\n"
         "stages:\n  ingest: {require_watertight: true}\n  sample_grasps: {candidates: 150}\n"
         "  relabel: {grasps: sample_grasps}\n  filter: {}\n  queries: {count: 4000, positives: filter}\n"
         "  train: {objects: [procedural_mug_001], frame: object, latent: none, hidden_width: 32, hidden_layers: 2, "
         "weight_norm_layers: [1, 2],\n"
         "          batch_size: 32, steps: 200, learning_rate: 0.003}\n"
         "  export: {}\n  plan: {trials: 2, iterations: 60, steps_per_waypoint: 20, variants: [ngdf, o1], pictures: "
         "1}\n";
  const std::string recipe = (dir_ / "plan.yaml").string();
  std::string log;
  ASSERT_EQ(Ngdf("run " + recipe + " --only ingest,sample_grasps,relabel,filter,queries,train,export", &log), 0) << log;
  ASSERT_EQ(Ngdf("plan " + recipe, &log), 0) << log;
  const fs::path out = dir_ / "work/plan";
  const std::string csv = FileBytes(out / "table.csv");
  ASSERT_EQ(csv.rfind("object,planner,pose_known,trials,successes,execution_success,ik,collision,closing,lift,", 0), 0u)
      << csv;
  EXPECT_NE(csv.find("\nprocedural_mug_001,ngdf,1,2,"), std::string::npos) << "an object-frame field is told the pose";
  EXPECT_NE(csv.find("\nprocedural_mug_001,o1,1,2,"), std::string::npos) << csv;
  H5File file(out / "plan.h5", H5File::Mode::kRead);
  EXPECT_EQ(file.GetStringAttribute("", "schema"), "ngdf.plan");
  for (const std::string variant : {"ngdf", "o1"}) {
    const std::string g = "objects/procedural_mug_001/" + variant + "/";
    EXPECT_EQ(file.DatasetShape(g + "trajectory"), (Shape{2, 30, 9}));
    const auto outcomes = file.Read<int8_t>(g + "outcome"), executed = file.Read<int8_t>(g + "executed_outcome");
    const auto statuses = file.Read<int8_t>(g + "planner_status");
    ASSERT_EQ(outcomes.size(), 2u);
    ASSERT_EQ(statuses.size(), 2u);
    for (size_t t = 0; t < outcomes.size(); ++t) {
      EXPECT_TRUE(outcomes[t] >= 0 && outcomes[t] <= 5);
      // A plan its planner failed is never counted a success, whatever its execution did; a plan
      // it passed is counted as executed.
      if (statuses[t] != 0) {
        EXPECT_NE(outcomes[t], 0) << variant << " trial " << t;
      } else {
        EXPECT_EQ(outcomes[t], executed[t]) << variant << " trial " << t;
      }
    }
  }
  // The field planner ran every trial: its trajectories stay inside the Panda's limits.
  const RobotModel& panda = RobotModel::Panda();
  const auto trajectory = file.Read<double>("objects/procedural_mug_001/ngdf/trajectory");
  for (size_t i = 0; i < trajectory.size(); ++i) {
    const int joint = int(i % 9);
    EXPECT_GE(trajectory[i], panda.lower_limits()[joint] - 5e-3);
    EXPECT_LE(trajectory[i], panda.upper_limits()[joint] + 5e-3);
  }
  EXPECT_EQ(FileBytes(out / "reach_procedural_mug_001_0_ngdf.png").substr(1, 3), "PNG");
  // Same recipe and seed, another thread count: the same tables and trials.
  const std::string table = FileBytes(out / "table.md");
  ASSERT_EQ(Ngdf("plan " + recipe + " --threads 1", &log), 0) << log;
  EXPECT_EQ(FileBytes(out / "table.md"), table);
  EXPECT_EQ(H5File(out / "plan.h5", H5File::Mode::kRead).Read<double>("objects/procedural_mug_001/ngdf/trajectory"),
            trajectory);
  // Restarts keep the best of three plans per trial: no final field distance above the single
  // plan's unless that plan came within the optimiser's collision clearance (0.01 m).
  const std::string g = "objects/procedural_mug_001/ngdf/";
  const auto single = file.Read<double>(g + "field_distance_m");
  const auto single_clearance = file.Read<double>(g + "min_clearance_m");
  ASSERT_EQ(Ngdf("plan " + recipe + " --set stages.plan.restarts=3", &log), 0) << log;
  const auto best = H5File(out / "plan.h5", H5File::Mode::kRead).Read<double>(g + "field_distance_m");
  ASSERT_EQ(best.size(), single.size());
  for (size_t t = 0; t < best.size(); ++t) {
    if (single_clearance[t] < 0.01) continue;
    EXPECT_LE(best[t], single[t] + 1e-12) << "trial " << t;
  }
  EXPECT_LT(std::accumulate(best.begin(), best.end(), 0.0), std::accumulate(single.begin(), single.end(), 0.0))
      << "the turned targets found no better plan";
  EXPECT_EQ(Ngdf("plan " + recipe + " --set stages.plan.restarts=0", &log), 2) << log;
  EXPECT_NE(log.find("stages.plan.restarts must be in [1, 1000]"), std::string::npos) << log;
  // A bad variant names the key and the choices.
  EXPECT_EQ(Ngdf("plan " + recipe + " --variants ngdf,o2", &log), 2) << log;
  EXPECT_NE(log.find("stages.plan.variants: 'o2'"), std::string::npos) << log;
}

// A capture folder as ngdf perceive --reference-mesh writes it: the mesh (surface and reference),
// its SDF and a cloud of its vertices, all in a camera frame placed so that the object sits at
// `base_from_object`, and perceive.json with the registration's camera_from_object.
void WriteCapture(const fs::path& dir, const TriangleMesh& object_mesh, const Eigen::Isometry3d& base_from_object,
                  const Eigen::Isometry3d& camera_from_object) {
  fs::create_directories(dir);
  TriangleMesh mesh = object_mesh;
  for (Eigen::Index i = 0; i < mesh.vertices.rows(); ++i)
    mesh.vertices.row(i) = (camera_from_object * Eigen::Vector3d(mesh.vertices.row(i))).transpose();
  SaveMeshObj(mesh, dir / "surface.obj");
  SaveMeshObj(mesh, dir / "reference.obj");
  WriteSdfFile(dir / "sdf.h5", BuildSdf(mesh));
  const Eigen::Isometry3d base_from_camera = base_from_object * camera_from_object.inverse();
  CloudsRecord record;
  record.object_id = "capture";
  record.source = "synthetic";
  record.cameras.emplace_back().world_from_camera = base_from_camera;
  CloudSample& sample = record.samples.emplace_back();
  sample.points.resize(1500, 3);
  for (int p = 0; p < 1500; ++p)
    sample.points.row(p) =
        (base_from_camera * Eigen::Vector3d(mesh.vertices.row(p % mesh.vertices.rows()))).cast<float>().transpose();
  const Eigen::RowVector3f mean = sample.points.colwise().mean();
  sample.points.rowwise() -= mean;
  sample.cloud_mean = mean.transpose().cast<double>();
  sample.camera_index.assign(1500, 0);
  sample.world_from_object = base_from_camera;  // a capture's object frame is its camera's
  WriteCloudsFile(dir / "cloud.h5", record);
  std::array<double, 16> rows{};
  IsometryToRowMajor(camera_from_object, rows.data());
  std::ofstream(dir / "perceive.json") << nlohmann::json{{"reference", {{"camera_from_object", rows}}}}.dump();
}

// ngdf plan --capture with a field in the object's axes: the pose comes from the registration
// (--registered-pose), so the same scene seen from two camera frames gives the same plan.
TEST_F(CliTest, PlanCaptureTakesTheRegisteredPoseForAnObjectAxesField) {
  std::ofstream(dir_ / "plan.yaml")
      << "workdir: work\nthreads: 1\nobjects: {source: procedural, kinds: [mug], count: 1, segments: 32}\n"
         "stages:\n  ingest: {require_watertight: true}\n  sample_grasps: {candidates: 150}\n"
         "  relabel: {grasps: sample_grasps}\n  filter: {}\n  queries: {count: 3000, positives: filter}\n"
         "  train: {frame: object, latent: none, hidden_width: 32, hidden_layers: 2, weight_norm_layers: [1, 2],\n"
         "          batch_size: 32, steps: 2000, learning_rate: 0.003}\n  export: {}\n";
  std::string log;
  ASSERT_EQ(Ngdf("run " + (dir_ / "plan.yaml").string(), &log), 0) << log;
  const std::string model =
      " --model " + (dir_ / "work/export/ngdf_model.h5").string() + " --set stages.plan.steps_per_waypoint=20";
  const TriangleMesh mug = ReadObjectFile(dir_ / "work/ingest/procedural_mug_000.h5").mesh;
  const Eigen::Isometry3d base_from_object(Eigen::Translation3d(0.5, 0, 0.5));
  Eigen::Isometry3d turned(Eigen::AngleAxisd(2.0, Eigen::Vector3d(1, 2, 3).normalized()));
  turned.translation() = Eigen::Vector3d(0.02, -0.01, 0.6);
  WriteCapture(dir_ / "plain", mug, base_from_object, Eigen::Isometry3d::Identity());
  WriteCapture(dir_ / "turned", mug, base_from_object, turned);
  EXPECT_EQ(Ngdf("plan --capture " + (dir_ / "turned").string() + model, &log), 2) << log;
  EXPECT_NE(log.find("the field is in the object's axes, which a capture does not give"), std::string::npos) << log;
  std::vector<Eigen::Vector3d> hands;
  for (const char* name : {"plain", "turned"}) {
    const int rc = Ngdf("plan --capture " + (dir_ / name).string() + model + " --registered-pose", &log);
    EXPECT_TRUE(rc == 0 || rc == 3) << log;
    const nlohmann::json plan = nlohmann::json::parse(FileBytes(dir_ / name / "plan.json"));
    EXPECT_EQ(plan["field_axes"], "registered");
    ASSERT_EQ(plan["final_q"].size(), 9u) << plan;
    Eigen::VectorXd q(9);
    for (int j = 0; j < 9; ++j) q[j] = plan["final_q"][size_t(j)].get<double>();
    RobotData data(RobotModel::Panda());
    ForwardKinematics(RobotModel::Panda(), q, &data);
    hands.push_back(data.base_from_link[size_t(RobotModel::Panda().Link("panda_hand"))].translation());
  }
  // The same object pose in the base frame: the same goal, up to the two SDF grids' sampling.
  EXPECT_LT((hands[0] - hands[1]).norm(), 0.01) << hands[0].transpose() << " / " << hands[1].transpose();
  // A registration that perceive did not write is named.
  std::ofstream(dir_ / "turned/perceive.json") << "{}";
  EXPECT_EQ(Ngdf("plan --capture " + (dir_ / "turned").string() + model + " --registered-pose", &log), 2) << log;
  EXPECT_NE(log.find("--registered-pose needs reference.camera_from_object"), std::string::npos) << log;
}

TEST_F(CliTest, InspectWritesPreviewsAndExportsClouds) {
  std::ofstream(dir_ / "render.yaml") << "workdir: work\nobjects: {source: procedural, kinds: [mug], segments: 16}\n"
                                         "stages:\n  ingest: {}\n  render: {clouds_per_object: 2, points: 300}\n";
  std::string log;
  ASSERT_EQ(Ngdf("run " + (dir_ / "render.yaml").string(), &log), 0) << log;
  const fs::path clouds = dir_ / "work/render/procedural_mug_000.h5";
  ASSERT_EQ(Ngdf("inspect " + clouds.string() + " --png " + (dir_ / "png").string() + " --sample 1 --export " +
                     (dir_ / "cloud.pcd").string(),
                 &log),
            0)
      << log;
  EXPECT_NE(log.find("clouds       2 of 300 points"), std::string::npos) << log;
  for (const char* name : {"png/procedural_mug_000_sample1_depth.png", "png/procedural_mug_000_sample1_cloud.png"}) {
    ASSERT_TRUE(fs::exists(dir_ / name)) << name;
    EXPECT_EQ(FileBytes(dir_ / name).substr(1, 3), "PNG");
  }
  const std::string pcd = FileBytes(dir_ / "cloud.pcd");
  EXPECT_NE(pcd.find("POINTS 300\nDATA binary\n"), std::string::npos);
  EXPECT_EQ(Ngdf("inspect " + clouds.string() + " --png " + (dir_ / "png").string() + " --sample 7", &log), 2);
  EXPECT_NE(log.find("--sample 7 is out of range"), std::string::npos) << log;
}

TEST_F(CliTest, VersionHelpAndClean) {
  std::string log;
  EXPECT_EQ(Ngdf("--version", &log), 0);
  EXPECT_EQ(log.rfind("ngdf 0.", 0), 0u) << log;
  EXPECT_EQ(Ngdf("run --help", &log), 0);
  EXPECT_NE(log.find("--shard"), std::string::npos);
  EXPECT_EQ(Ngdf("stages", &log), 0);
  EXPECT_NE(log.find("require_watertight"), std::string::npos);
  ASSERT_EQ(Ngdf("run " + Recipe(), &log), 0);
  EXPECT_EQ(Ngdf("clean " + Recipe() + " ingest", &log), 0) << log;
  EXPECT_FALSE(fs::exists(dir_ / "work" / "ingest"));
}

}  // namespace
}  // namespace ngdf::testing
