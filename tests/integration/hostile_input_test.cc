// Hostile input, kept in the tree: each case a user or a broken disk can produce, run through the
// readers and the `ngdf` binary. Every one must end with a clear message naming the file or key
// and exit code 1 or 2 (never a signal, never a hang), or with correct output.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <chrono>
#include <fstream>

#include "core/error.h"
#include "core/strings.h"
#include "field/model_file.h"
#include "field/tensor_io.h"
#include "geometry/geometry.h"
#include "geometry/sdf_grid.h"
#include "io/clouds_file.h"
#include "io/hdf5_file.h"
#include "io/sdf_file.h"
#include "perception/capture.h"
#include "pipeline/workspace_lock.h"
#include "tests/test_util.h"

namespace ngdf::testing {
namespace {

// Bounds on time after a signal: sanitizer builds run the labelling 5-15x slower, so 4x the
// time there (the thread sanitizer's run on a loaded machine took 10.2 s after SIGTERM).
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
constexpr double kSanitizerSlowdown = 4;
#else
constexpr double kSanitizerSlowdown = 1;
#endif

namespace fs = std::filesystem;

// The message of the InputError `f` throws ("" when it throws none).
template <typename F>
std::string InputErrorOf(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

ModelRecord TinyModel() {
  ModelRecord record;
  record.info.frame = PoseFrame::kObject;
  record.info.rotation_encoding = RotationEncoding::kTwoColumn;
  record.info.tip_offset_m = 0.10527;
  record.decoder.input_dim = record.info.input_dim();
  record.decoder.hidden_width = 8;
  record.decoder.hidden_layers = 1;
  record.decoder.weight_norm_layers.clear();
  record.decoder_params = InitialMlpParams(record.decoder, 3);
  return record;
}

class HostileInputTest : public ::testing::Test {
 protected:
  void SetUp() override {
    for (int i = 0; i < 2; ++i) {
      const std::string id = "fake" + std::to_string(i);
      WriteFakeAcronymObject(dir_ / "acronym", {"Mug_" + id + "_0.001", "meshes/Mug/" + id + ".obj", 0.001, 40});
    }
  }
  int Ngdf(const std::string& args, std::string* output = nullptr, const std::string& before = "") {
    return RunCommand(before + " " + NgdfBinary().string() + " " + args, output);
  }
  fs::path WriteRecipe(const std::string& name, const std::string& workdir, const std::string& stages) {
    std::ofstream(dir_ / name) << "workdir: " << workdir
                               << "\nthreads: 1\nobjects: {source: acronym, root: acronym}\nstages:\n"
                               << stages;
    return dir_ / name;
  }

  ScratchDir dir_{"hostile"};
};

TEST_F(HostileInputTest, AScalarWhereAListBelongsIsNamedNotIndexed) {
  const fs::path path = dir_ / "model.h5";
  WriteModelFile(path, TinyModel());
  ASSERT_NO_THROW(ReadModelFile(path));
  {
    H5File file(path, H5File::Mode::kReadWrite);
    file.Unlink("decoder/config/weight_norm_layers");
    file.WriteScalar<int64_t>("decoder/config/weight_norm_layers", 1);
  }
  const std::string message = InputErrorOf([&] { ReadModelFile(path); });
  EXPECT_NE(message.find("model.h5: dataset 'decoder/config/weight_norm_layers' has shape (), expected 1 dimension"),
            std::string::npos)
      << message;
}

TEST_F(HostileInputTest, AFrameHeadFieldKeepsTwoReadoutsAndOneIsRefused) {
  ModelRecord record = TinyModel();
  record.info.frame = PoseFrame::kCloud;
  record.info.cloud_axes = CloudAxes::kFrameHead;
  record.info.latent = LatentSource::kCached;
  record.info.latent_dim = 12;
  record.decoder.input_dim = record.info.input_dim();
  record.decoder_params = InitialMlpParams(record.decoder, 3);
  record.info.axis_readout = {1, 0, 0, 0, 0, 1, 0, 0};
  WriteModelFile(dir_ / "frame.h5", record);
  EXPECT_EQ(ReadModelInfo(dir_ / "frame.h5").axis_readout, record.info.axis_readout);
  EXPECT_EQ(ReadModelFile(dir_ / "frame.h5").info.cloud_axes, CloudAxes::kFrameHead);
  record.info.axis_readout.resize(4);
  const std::string message = InputErrorOf([&] { WriteModelFile(dir_ / "frame4.h5", record); });
  EXPECT_NE(message.find("cloud_axes: frame_head needs an axis_readout dataset of 8 weights, found 4"),
            std::string::npos)
      << message;
}

TEST_F(HostileInputTest, ANonFiniteTipOffsetIsRefused) {
  const fs::path path = dir_ / "model.h5";
  WriteModelFile(path, TinyModel());
  {
    H5File file(path, H5File::Mode::kReadWrite);
    file.SetAttribute("", "tip_offset_m", std::nan(""));
  }
  const std::string message = InputErrorOf([&] { ReadModelInfo(path); });
  EXPECT_NE(message.find("attribute tip_offset_m is nan"), std::string::npos) << message;
}

TEST_F(HostileInputTest, AnSdfWhoseCellCountWrapsIsRefusedBeforeReading) {
  const fs::path path = dir_ / "sdf.h5";
  {
    H5File file(path, H5File::Mode::kCreate);
    file.SetAttribute("", "schema", std::string(kSdfSchema));
    file.SetAttribute("", "schema_version", int64_t{1});
    const double corner[3] = {0, 0, 0};
    file.Write("min_corner", corner, {3});
    file.WriteScalar("delta", 0.01);
    const std::vector<int32_t> cells{1 << 21, 1 << 21, 1 << 22};  // 2^64 cells: wraps to 0 in size_t
    file.Write("cells", cells, {3});
    file.Write("values", std::vector<float>{}, {0});
  }
  const std::string message = InputErrorOf([&] { ReadSdfFile(path); });
  EXPECT_NE(message.find("sdf.h5: values must hold cells x * y * z = 2097152 x 2097152 x 4194304 entries, it holds 0"),
            std::string::npos)
      << message;
}

TEST_F(HostileInputTest, CloudsThatAreEmptyOrNotFiniteOrNotRigidAreRefused) {
  CloudsRecord record;
  record.object_id = "capture";
  record.cameras.emplace_back();
  CloudSample sample;
  sample.points = PointsF::Zero(30, 3);
  sample.camera_index.assign(30, 0);
  record.samples.push_back(sample);
  const fs::path path = dir_ / "cloud.h5";
  WriteCloudsFile(path, record);
  EXPECT_NO_THROW(ReadCloudsFile(path));
  record.samples[0].points(4, 1) = std::nanf("");
  WriteCloudsFile(path, record);
  EXPECT_NE(
      InputErrorOf([&] { ReadCloudsFile(path); }).find("cloud.h5: clouds/points holds a value that is not finite"),
      std::string::npos);
  record.samples[0].points(4, 1) = 0;
  record.samples[0].cloud_mean = Eigen::Vector3d(0, std::nan(""), 0);
  WriteCloudsFile(path, record);
  EXPECT_NE(InputErrorOf([&] { ReadCloudsFile(path); }).find("clouds/cloud_mean of cloud 0 is not finite"),
            std::string::npos);
  record.samples[0].cloud_mean.setZero();
  record.samples[0].world_from_object.linear() *= 1000;
  WriteCloudsFile(path, record);
  EXPECT_NE(InputErrorOf([&] { ReadCloudsFile(path); }).find("clouds/world_from_object of cloud 0 is not rigid"),
            std::string::npos);
  record.samples[0].world_from_object.setIdentity();
  record.samples[0].points.resize(0, 3);
  record.samples[0].camera_index.clear();
  WriteCloudsFile(path, record);
  EXPECT_NE(InputErrorOf([&] { ReadCloudsFile(path); }).find("clouds of no points"), std::string::npos);
}

TEST_F(HostileInputTest, ACaptureNamedDotDotIsRefused) {
  EXPECT_NE(InputErrorOf([] { CaptureName("captures/...pcd"); }).find("the capture's name '..' cannot name"),
            std::string::npos);
  EXPECT_EQ(CaptureName("captures/mug_depth.npy"), "mug");
  EXPECT_FALSE(IsPlainFileName(""));
  EXPECT_FALSE(IsPlainFileName("."));
  EXPECT_FALSE(IsPlainFileName("a/b"));
  EXPECT_TRUE(IsPlainFileName("Mug_1_0.5"));
}

TEST_F(HostileInputTest, AFifoNamedLikeAGraspFileIsRefusedNotWaitedOn) {
  const fs::path fifo = dir_ / "acronym/grasps/Mug_fifo_1.0.h5";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0);
  const fs::path recipe = WriteRecipe("r.yaml", "work", "  ingest: {}\n");
  std::string log;
  // timeout exits 124 if the run blocks in open().
  EXPECT_EQ(Ngdf("run " + recipe.string(), &log, "timeout -s KILL 60"), 1) << log;
  EXPECT_NE(log.find("Mug_fifo_1.0.h5: is a FIFO, expected an HDF5 file (a regular file)"), std::string::npos) << log;
  EXPECT_TRUE(fs::exists(dir_ / "work/ingest/Mug_fake0_0.001.h5"));  // the others are done
  EXPECT_EQ(Ngdf("inspect " + fifo.string(), &log, "timeout -s KILL 60"), 2) << log;
  EXPECT_NE(log.find("is a FIFO"), std::string::npos) << log;
}

TEST_F(HostileInputTest, AFullDiskEndsWithExitCodeOneAndKeepsNothingHalfWritten) {
  const fs::path recipe =
      WriteRecipe("r.yaml", "work", "  ingest: {}\n  queries: {count: 200000, positives: source}\n");
  std::string log;
  ASSERT_EQ(Ngdf("run " + recipe.string() + " --only ingest", &log), 0) << log;
  // Files larger than 1 MB fail to write (EFBIG) as on a full disk; SIGXFSZ ignored as a shell would.
  EXPECT_EQ(Ngdf("run " + recipe.string() + " --only queries", &log, "trap '' XFSZ; ulimit -f 1024;"), 1) << log;
  EXPECT_NE(log.find("H5Dwrite failed"), std::string::npos) << log;
  for (const auto& entry : fs::directory_iterator(dir_ / "work/queries"))
    EXPECT_EQ(entry.path().extension(), ".json") << entry.path() << " was kept";
}

TEST_F(HostileInputTest, AStrayLockFileDoesNotMakeAWorkspace) {
  fs::create_directories(dir_ / "mine");
  std::ofstream(dir_ / "mine/.ngdf.lock") << "";  // empty, not ngdf's
  std::ofstream(dir_ / "mine/notes.txt") << "keep me\n";
  const fs::path recipe = WriteRecipe("r.yaml", "mine", "  ingest: {}\n");
  std::string log;
  EXPECT_EQ(Ngdf("run " + recipe.string(), &log), 2) << log;
  EXPECT_NE(log.find("holds files and is not an ngdf workspace"), std::string::npos) << log;
  EXPECT_TRUE(fs::exists(dir_ / "mine/notes.txt"));
  EXPECT_FALSE(fs::exists(dir_ / "mine/ingest"));
  // ngdf's own lock file does.
  { const WorkspaceLock lock(dir_ / "theirs", WorkspaceLock::Mode::kExclusive, "ngdf run x"); }
  EXPECT_TRUE(IsNgdfLockFile(dir_ / "theirs/.ngdf.lock"));
  EXPECT_FALSE(IsNgdfLockFile(dir_ / "mine/.ngdf.lock"));
}

TEST_F(HostileInputTest, ShardRunsJoinAWorkspaceOnlyWithTheSameResolvedRecipe) {
  const fs::path a = WriteRecipe("a.yaml", "work", "  ingest: {max_grasps: 30}\n");
  const fs::path b = WriteRecipe("b.yaml", "work", "  ingest: {max_grasps: 20}\n");
  std::string log;
  ASSERT_EQ(Ngdf("run " + a.string() + " --shard 0/2", &log), 0) << log;
  {
    // Another shard run of a.yaml is still in the workspace.
    WorkspaceLock other(dir_ / "work", WorkspaceLock::Mode::kShared, "ngdf run a.yaml --shard 0/2");
    ASSERT_TRUE(other.first_holder());
    other.Share();
    EXPECT_EQ(Ngdf("run " + b.string() + " --shard 1/2", &log), 2) << log;
    EXPECT_NE(log.find("is in use by shard runs of another resolved recipe (fingerprint "), std::string::npos) << log;
    EXPECT_EQ(Ngdf("run " + a.string() + " --shard 1/2", &log), 0) << log;
  }
  EXPECT_NE(FileBytes(dir_ / "work/recipe.resolved.yaml").find("max_grasps: 30"), std::string::npos);
  // Alone in the workspace, a shard run of another recipe goes ahead as any run would.
  EXPECT_EQ(Ngdf("run " + b.string() + " --shard 1/2", &log), 0) << log;
}

TEST_F(HostileInputTest, AWorkdirInsideTheObjectsRootIsRefused) {
  fs::create_directories(dir_ / "meshes/a");
  std::ofstream(dir_ / "meshes/a/cube.obj")
      << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
  std::ofstream(dir_ / "m.yaml") << "workdir: meshes/work\nthreads: 1\nobjects: {source: meshes, root: meshes, "
                                    "pattern: \"*\"}\nstages:\n  ingest: {}\n";
  std::string log;
  EXPECT_EQ(Ngdf("run " + (dir_ / "m.yaml").string(), &log), 2) << log;
  EXPECT_NE(log.find("lies inside objects.root"), std::string::npos) << log;
}

TEST_F(HostileInputTest, OutOfBoundsCountsAndSecondYamlDocumentsNameTheKey) {
  const fs::path recipe = WriteRecipe("r.yaml", "work", "  ingest: {}\n  train: {}\n");
  std::string log;
  EXPECT_EQ(Ngdf("run " + recipe.string() + " --set stages.train.hidden_width=2000000000", &log), 2) << log;
  EXPECT_NE(log.find("hidden_width must be in 1..65536"), std::string::npos) << log;
  EXPECT_EQ(Ngdf("run " + recipe.string() + " --set 'stages.ingest.max_grasps=3\n---\n4'", &log), 2) << log;
  EXPECT_NE(log.find("holds 2 YAML documents"), std::string::npos) << log;
  // A trial count no machine holds is refused before anything is drawn.
  const fs::path plain = WriteRecipe("p.yaml", "work", "  ingest: {}\n");
  EXPECT_EQ(Ngdf("plan " + plain.string() + " --trials 99999999999", &log), 2) << log;
  EXPECT_NE(log.find("stages.plan.trials must be in [1, 100000], got 99999999999"), std::string::npos) << log;
}

TEST_F(HostileInputTest, SigtermEndsALongItemWithinSecondsAndUnlocksTheWorkspace) {
  const fs::path shared = SharedDataDir();
  if (shared.empty()) GTEST_SKIP() << "shared data not found (set NGDF_SHARED_DATA)";
  // Three million queries of a real mug take tens of seconds in one item.
  std::ofstream(dir_ / "q.yaml") << "workdir: work\nthreads: 2\nobjects: {source: acronym, root: "
                                 << (shared / "acronym").string()
                                 << ", include: [\"Mug_10f6*\"]}\nstages:\n  ingest: {require_watertight: false}\n"
                                    "  queries: {count: 3000000, positives: source}\n";
  std::string log;
  ASSERT_EQ(Ngdf("run " + (dir_ / "q.yaml").string() + " --only ingest", &log), 0) << log;
  const auto start = std::chrono::steady_clock::now();
  const int rc =
      Ngdf("run " + (dir_ / "q.yaml").string() + " --only queries", &log, "timeout --preserve-status -s TERM 3");
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(rc, 143) << log;                                  // 128 + SIGTERM
  EXPECT_LT(seconds, 3.0 + 5.0 * kSanitizerSlowdown) << log;  // within 5 s of the signal
  EXPECT_NE(log.find("interrupted; finished items are kept"), std::string::npos) << log;
  for (const auto& entry : fs::directory_iterator(dir_ / "work/queries"))
    EXPECT_NE(entry.path().extension(), ".h5") << entry.path() << " was kept";
  EXPECT_NO_THROW(WorkspaceLock(dir_ / "work", WorkspaceLock::Mode::kExclusive, "test"));
}

// Every long stage of the demo, made long by one option, ends within seconds of SIGTERM with rc
// 143 and leaves the workspace unlocked (Slurm sends SIGTERM before SIGKILL). The demo embeds with
// the shipped encoder; here it pretrains a small one of its own, so pretrain is a long stage too.
TEST_F(HostileInputTest, SigtermEndsEveryLongStageWithinSecondsAndUnlocksTheWorkspace) {
  const std::string demo = (dir_ / "demo_pretraining.yaml").string();
  std::ofstream(demo) << "base: " << NGDF_SOURCE_DIR << "/recipes/demo.yaml\nstages:\n"
                      << "  occupancy: {points: 4000}\n"
                      << "  pretrain: {hidden: 16, latent_channels: 16, encoder_blocks: 2, decoder_width: 32, "
                         "decoder_blocks: 1, points_per_sample: 400, batch_size: 4, epochs: 3}\n"
                      << "  embed: {encoder: \"\"}\n";
  const std::string workdir = (dir_ / "demo").string();
  std::string log;
  ASSERT_EQ(Ngdf("run " + demo + " --workdir " + workdir +
                     " --threads 2 --only ingest,sample_grasps,relabel,filter,"
                     "render,queries,occupancy,pretrain,embed,train,export",
                 &log),
            0)
      << log;
  const std::vector<std::pair<std::string, std::string>> long_runs = {
      {"sample_grasps", "stages.sample_grasps.candidates=5000000"},
      {"render", "stages.render.clouds_per_object=100000"},
      {"pretrain", "stages.pretrain.epochs=100000"},
      {"train", "stages.train.epochs=1000000"},
      {"levelset", "stages.levelset.steps=100000000"},
      {"plan", "stages.plan.trials=100000"},
  };
  for (const auto& [stage, set] : long_runs) {
    const auto start = std::chrono::steady_clock::now();
    const int rc = Ngdf("run " + demo + " --workdir " + workdir + " --threads 2 --only " + stage + " --set " + set,
                        &log, "timeout --preserve-status -s TERM 4");
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    EXPECT_EQ(rc, 143) << stage << ":\n" << log;  // 128 + SIGTERM
    EXPECT_LT(seconds, 9.0) << stage << ":\n" << log;
    EXPECT_NO_THROW(WorkspaceLock(dir_ / "demo", WorkspaceLock::Mode::kExclusive, "test")) << stage;
  }
  // The interrupted stages resume: the demo's own options finish the run.
  EXPECT_EQ(Ngdf("run " + demo + " --workdir " + workdir + " --threads 2", &log), 0) << log;
}

TEST_F(HostileInputTest, ACrashInsideLibhdf5OnAnOutsideFileBecomesANamedError) {
  // Outside files (ACRONYM grasp files, inspect) are read once in a child process first; here the
  // child is killed as a libhdf5 crash would kill it.
  const fs::path grasps = dir_ / "acronym/grasps/Mug_fake0_0.001.h5";
  std::string log;
  ASSERT_EQ(Ngdf("inspect " + grasps.string(), &log), 0) << log;
  EXPECT_EQ(Ngdf("inspect " + grasps.string(), &log, "NGDF_FAULT_KILL_AT=hdf5_probe:1"), 2) << log;
  EXPECT_NE(log.find("Mug_fake0_0.001.h5: libhdf5 crashed reading this file"), std::string::npos) << log;
  const fs::path recipe = WriteRecipe("r.yaml", "work", "  ingest: {}\n");
  EXPECT_EQ(Ngdf("run " + recipe.string(), &log, "NGDF_FAULT_KILL_AT=hdf5_probe:1"), 1) << log;
  EXPECT_NE(log.find("libhdf5 crashed reading this file"), std::string::npos) << log;
  EXPECT_EQ(Ngdf("run " + recipe.string(), &log), 0) << log;  // the same files, read normally
}

// A child that never answers (assimp or libhdf5 hung on one file, made here by the child
// stopping itself) does not keep SIGTERM from ending the run: the parent polls for it while it
// waits, kills the child and exits 143 with the workspace unlocked.
TEST_F(HostileInputTest, SigtermEndsARunWhoseImportChildHangs) {
  const fs::path recipe = WriteRecipe("r.yaml", "work", "  ingest: {}\n");
  const fs::path grasps = dir_ / "acronym/grasps/Mug_fake0_0.001.h5";
  for (const std::string& site : std::vector<std::string>{"mesh_import", "hdf5_probe"}) {
    std::string log;
    const std::string hang =
        "NGDF_MESH_IMPORT_FORK=1 NGDF_HDF5_PROBE_FORK=1 NGDF_FAULT_SIGNAL=STOP NGDF_FAULT_KILL_AT=" + site +
        ":1 timeout --preserve-status -s TERM 3";
    for (const std::string& command : {"run " + recipe.string(), "inspect " + grasps.string()}) {
      if (site == "mesh_import" && command.rfind("inspect", 0) == 0)
        continue;  // inspect of a grasp file imports no mesh
      const auto start = std::chrono::steady_clock::now();
      const int rc = Ngdf(command, &log, hang);
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      EXPECT_EQ(rc, 143) << site << " " << command << ":\n" << log;
      EXPECT_LT(seconds, 3.0 + 5.0 * kSanitizerSlowdown) << site << " " << command << ":\n" << log;
    }
    EXPECT_NO_THROW(WorkspaceLock(dir_ / "work", WorkspaceLock::Mode::kExclusive, "test")) << site;
  }
  std::string log;
  EXPECT_EQ(Ngdf("run " + recipe.string(), &log), 0) << log;  // and the run resumes
}

TEST_F(HostileInputTest, ACameraPoseThatIsNotRigidIsRefusedNamingTheKey) {
  const fs::path shared = SharedDataDir();
  if (shared.empty()) GTEST_SKIP() << "shared data not found (set NGDF_SHARED_DATA)";
  const std::string capture = (shared / "real-captures/mustard_depth.npy").string();
  std::string log;
  EXPECT_EQ(Ngdf("perceive " + capture + " --out " + (dir_ / "o").string() +
                     " --set 'base_from_camera=[0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0]'",
                 &log),
            2)
      << log;
  EXPECT_NE(log.find("base_from_camera must be a rigid transform: last row is (0 0 0 0)"), std::string::npos) << log;
  EXPECT_EQ(Ngdf("perceive " + capture + " --out " + (dir_ / "o").string() +
                     " --set 'base_from_camera=[1000,0,0,0,0,1000,0,0,0,0,1000,0,0,0,0,1]'",
                 &log),
            2)
      << log;
  EXPECT_NE(log.find("rotation is not orthonormal"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(dir_ / "o/cloud.h5"));
}

TEST_F(HostileInputTest, InspectReadsAPointCloudAsOne) {
  std::ofstream(dir_ / "c.pcd")
      << "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
         "WIDTH 3\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\nDATA ascii\n0 0 0\n1 0 0\n0 2 0\n";
  std::string log;
  EXPECT_EQ(Ngdf("inspect " + (dir_ / "c.pcd").string(), &log), 0) << log;
  EXPECT_NE(log.find("c.pcd: point cloud, 3 points"), std::string::npos) << log;
}

}  // namespace
}  // namespace ngdf::testing
