// The `ngdf` binary end to end, as a user runs it: kill and resume, shards, MPI, a forced rerun,
// fresh stages skipped, bad input, version, help and clean. Checked through files, manifests,
// the status table and exit codes.
#include <gtest/gtest.h>

#include <fstream>
#include <map>

#include <nlohmann/json.hpp>
#include "core/strings.h"
#include "io/object_file.h"
#include "tests/integration/cli_fixture.h"
#include "tests/test_util.h"

namespace ngdf::testing {
namespace {

namespace fs = std::filesystem;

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
  EXPECT_EQ(Ngdf("status " + Recipe() + killed, &status), 3);
  EXPECT_EQ(StageRow(status, "ingest").state, "incomplete") << status;
  EXPECT_EQ(StageRow(status, "ingest").done, 2) << status;

  ASSERT_EQ(Ngdf("run " + Recipe() + killed, &log), 0) << log;
  const auto clean_files = Outputs(dir_ / "clean" / "ingest");
  ASSERT_EQ(clean_files.size(), 8u);
  ASSERT_EQ(Outputs(dir_ / "killed" / "ingest"), clean_files);
  for (const auto& name : clean_files)
    EXPECT_EQ(FileBytes(dir_ / "clean" / "ingest" / name), FileBytes(dir_ / "killed" / "ingest" / name)) << name;
  for (const auto& e : fs::directory_iterator(dir_ / "killed" / "ingest"))
    EXPECT_EQ(e.path().string().find(".tmp."), std::string::npos) << e.path();
}

// A sharded build of 6 objects (ingest, grasps, relabel, filter, render,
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
  }
}

// `ngdf run --only train` under `mpirun -np 2` writes the model and loss log of one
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
  EXPECT_EQ(ReadManifestJson(dir_ / "mpi" / "train")["items"]["model"]["summary"]["ranks"], 2);
  EXPECT_EQ(ReadManifestJson(dir_ / "mpi" / "pretrain")["items"]["encoder"]["summary"]["ranks"], 2);
  // Killed at the train stage's second checkpoint (pretraining wrote 2 before it).
  EXPECT_NE(RunCommand("NGDF_FAULT_KILL_AT=checkpoint:4 " + mpirun + "2" + ngdf + (dir_ / "killed").string(), &log), 0);
  ASSERT_TRUE(fs::exists(dir_ / "killed" / "train" / "checkpoints" / "step_000000008.h5")) << log;
  ASSERT_FALSE(fs::exists(dir_ / "killed" / "train" / "model.h5")) << log;
  ASSERT_EQ(Ngdf(run + " --only pretrain,train --workdir " + (dir_ / "killed").string(), &log), 0) << log;
  const nlohmann::json resumed = ReadManifestJson(dir_ / "killed" / "train")["items"]["model"]["summary"];
  EXPECT_EQ(resumed["resumed_from"], "step_000000008.h5") << resumed;
  EXPECT_EQ(resumed["ranks"], 1) << resumed;
  // The Slurm script, with the launcher it would get from the allocation given here.
  ASSERT_EQ(RunCommand(mpi_environment + "SLURM_CPUS_PER_TASK=1 MPIRUN='mpirun --oversubscribe -np 2' NGDF=" +
                           NgdfBinary().string() + " " + std::string(NGDF_SOURCE_DIR) + "/scripts/slurm/train.sbatch " +
                           recipe.string() + " pretrain,train --workdir " + (dir_ / "sbatch").string(),
                       &log),
            0)
      << log;
  EXPECT_EQ(ReadManifestJson(dir_ / "sbatch" / "train")["items"]["model"]["summary"]["ranks"], 2);
  for (const std::string copy : {"mpi", "killed", "sbatch"}) {
    for (const std::string file : {"train/model.h5", "train/log.csv", "pretrain/encoder.h5", "pretrain/log.csv"})
      EXPECT_EQ(FileBytes(dir_ / "single" / file), FileBytes(dir_ / copy / file)) << copy << "/" << file;
    EXPECT_EQ(Ngdf("status " + recipe.string() + " --verify --workdir " + (dir_ / copy).string(), &out), 0) << out;
  }
  EXPECT_EQ(RunCommand(mpirun + "4" + ngdf + (dir_ / "mpi").string() + " --force", &log), 1) << log;
  EXPECT_NE(log.find("micro_batches"), std::string::npos) << log;
}

// A forced rerun that is killed leaves the stage incomplete (its old records dropped
// before any item ran), so the next plain run finishes the redo, with the same bytes.
TEST_F(CliTest, AKilledForcedRunLeavesTheRedoToTheNextRun) {
  std::string log;
  ASSERT_EQ(Ngdf("run " + Recipe(), &log), 0) << log;
  const auto names = Outputs(dir_ / "work" / "ingest");
  std::map<fs::path, std::string> before;
  for (const auto& name : names) before[name] = FileBytes(dir_ / "work" / "ingest" / name);
  EXPECT_EQ(Ngdf("run " + Recipe() + " --force", &log, "NGDF_FAULT_KILL_AT=item_done:2"), 128 + 9) << log;
  std::string status;
  EXPECT_EQ(Ngdf("status " + Recipe(), &status), 3);
  EXPECT_EQ(StageRow(status, "ingest").state, "incomplete") << status;
  EXPECT_EQ(StageRow(status, "ingest").done, 1) << status;
  const auto killed = WriteTimes(dir_ / "work" / "ingest");
  ASSERT_EQ(Ngdf("run " + Recipe(), &log), 0) << log;
  EXPECT_EQ(Unchanged(killed, WriteTimes(dir_ / "work" / "ingest")), 1) << "the one item the forced run recorded";
  for (const auto& name : names) EXPECT_EQ(FileBytes(dir_ / "work" / "ingest" / name), before[name]) << name;
  EXPECT_EQ(Ngdf("status " + Recipe() + " --verify", &status), 0) << status;
}

TEST_F(CliTest, SecondRunDoesNoWorkAndAChangedOptionRerunsIngest) {
  std::string log;
  const fs::path ingest = dir_ / "work" / "ingest";
  ASSERT_EQ(Ngdf("run " + Recipe(), &log), 0) << log;
  const std::string manifest = FileBytes(ingest / "manifest.json");
  const auto first = WriteTimes(ingest);
  ASSERT_EQ(first.size(), 8u);
  ASSERT_EQ(Ngdf("run " + Recipe(), &log), 0) << log;
  EXPECT_EQ(FileBytes(ingest / "manifest.json"), manifest);
  EXPECT_EQ(Unchanged(first, WriteTimes(ingest)), 8) << "a second run rewrote an item";
  EXPECT_EQ(Ngdf("status " + Recipe(), &log), 0) << log;
  EXPECT_EQ(StageRow(log, "ingest").state, "fresh") << log;
  EXPECT_EQ(StageRow(log, "ingest").done, 8) << log;
  ASSERT_EQ(Ngdf("run " + Recipe() + " --set stages.ingest.max_grasps=5", &log), 0) << log;
  const auto changed = WriteTimes(ingest);
  EXPECT_EQ(Unchanged(first, changed), 0) << "a changed option reruns every item";
  EXPECT_NE(ReadManifestJson(ingest)["fingerprint"], nlohmann::json::parse(manifest)["fingerprint"]);
  ASSERT_EQ(Ngdf("run " + Recipe() + " --force --set stages.ingest.max_grasps=5", &log), 0) << log;
  EXPECT_EQ(Unchanged(changed, WriteTimes(ingest)), 0) << "--force reruns every item";
  const ObjectRecord object = ReadObjectFile(ingest / "Mug_fake1_0.001.h5");
  EXPECT_EQ(object.object_from_grasp.size(), 5u);
  ASSERT_EQ(object.source_labels.size(), 5u);
  EXPECT_EQ(std::count(object.source_labels.begin(), object.source_labels.end(), 1), 3);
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
  EXPECT_NE(log.find("Mug_nan_0.001"), std::string::npos) << log;
  EXPECT_EQ(Outputs(dir_ / "work" / "ingest").size(), 8u);
  const nlohmann::json manifest = ReadManifestJson(dir_ / "work" / "ingest");
  EXPECT_EQ(manifest["counts"]["failed"], 1) << manifest;
  EXPECT_EQ(manifest["items"]["Mug_nan_0.001"]["status"], "failed") << manifest;
  EXPECT_EQ(manifest["items"]["Mug_nan_0.001"]["error"].get<std::string>().find('\n'), std::string::npos);
  EXPECT_EQ(Ngdf("status " + Recipe(), &log), 3);
  EXPECT_EQ(StageRow(log, "ingest").failed, 1) << log;

  EXPECT_EQ(Ngdf("run " + (dir_ / "absent.yaml").string(), &log), 2);
  EXPECT_NE(log.find((dir_ / "absent.yaml").string()), std::string::npos) << log;
  EXPECT_EQ(Ngdf("frobnicate", &log), 2);
  EXPECT_NE(log.find("frobnicate"), std::string::npos) << log;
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
