// The `ngdf` binary from a capture or a field to a plan: perceive, plan, plan --capture, inspect.
#include <gtest/gtest.h>

#include <array>
#include <fstream>
#include <map>
#include <numeric>

#include <nlohmann/json.hpp>
#include "core/strings.h"
#include "geometry/geometry.h"
#include "geometry/sdf_grid.h"
#include "io/clouds_file.h"
#include "io/hdf5_file.h"
#include "io/mesh_io.h"
#include "io/object_file.h"
#include "io/point_cloud_io.h"
#include "io/sdf_file.h"
#include "robot/robot_model.h"
#include "tests/integration/cli_fixture.h"
#include "tests/test_util.h"

namespace ngdf::testing {
namespace {

namespace fs = std::filesystem;

// ngdf perceive on a shared capture writes the object's files, each readable and consistent with
// perceive.json; bad captures and a plan without perceive's files give one clear error each.
TEST_F(CliTest, PerceiveWritesACapturesFilesAndBadCapturesFailClearly) {
  std::string log;
  EXPECT_EQ(Ngdf("perceive " + (dir_ / "none.npy").string() + " --out " + (dir_ / "p").string(), &log), 2);
  EXPECT_NE(log.find((dir_ / "none.npy").string()), std::string::npos) << log;
  std::ofstream(dir_ / "lonely_depth.npy") << "x";
  EXPECT_EQ(Ngdf("perceive " + (dir_ / "lonely_depth.npy").string() + " --out " + (dir_ / "p").string(), &log), 2);
  EXPECT_NE(log.find("--intrinsics"), std::string::npos) << log;
  EXPECT_EQ(Ngdf("plan --capture " + (dir_ / "p").string() + " --model m.h5", &log), 2);
  EXPECT_NE(log.find((dir_ / "p" / "cloud.h5").string()), std::string::npos) << log;
  const fs::path captures = SharedDataDir() / "real-captures";
  if (!fs::exists(captures)) GTEST_SKIP() << captures << " is not here";
  const fs::path out = dir_ / "mustard";
  EXPECT_EQ(Ngdf("perceive " + (captures / "mustard_depth.npy").string() + " --out " + out.string() +
                     " --set cluster_voxel_m=0.05",
                 &log),
            2);
  EXPECT_NE(log.find("cluster_voxel_m"), std::string::npos) << log;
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
  EXPECT_NE(log.find("stages.plan.restarts"), std::string::npos) << log;
  // A bad variant names the key and the choices.
  EXPECT_EQ(Ngdf("plan " + recipe + " --variants ngdf,o2", &log), 2) << log;
  EXPECT_NE(log.find("stages.plan.variants"), std::string::npos) << log;
  EXPECT_NE(log.find("o2"), std::string::npos) << log;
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
  EXPECT_NE(log.find("--registered-pose"), std::string::npos) << log;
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
  EXPECT_NE(log.find("reference.camera_from_object"), std::string::npos) << log;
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
  EXPECT_NE(log.find("--sample"), std::string::npos) << log;
}

}  // namespace
}  // namespace ngdf::testing
