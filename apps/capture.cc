#include "apps/capture.h"

#include <yaml-cpp/yaml.h>

#include <array>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/hash.h"
#include "core/progress.h"
#include "geometry/geometry.h"
#include "geometry/mesh.h"
#include "geometry/sdf_grid.h"
#include "io/clouds_file.h"
#include "io/hdf5_file.h"
#include "io/mesh_io.h"
#include "io/sdf_file.h"
#include "perception/capture.h"
#include "physics/shake.h"
#include "pipeline/options.h"
#include "pipeline/recipe.h"
#include "planner/grasp_planner.h"
#include "viz/reach_picture.h"

namespace ngdf {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// KEY=VALUE pairs (VALUE as YAML) with the given prefix, read strictly into `options`.
template <class Options>
void ReadSetOptions(const std::vector<std::string>& set, const std::string& prefix, const std::string& section,
                    Options& options) {
  YAML::Node node(YAML::NodeType::Map);
  PathContext paths;
  paths.recipe_dir = fs::current_path();
  for (const std::string& pair : set) {
    const auto eq = pair.find('=');
    NGDF_CHECK_INPUT(eq != std::string::npos, "--set needs KEY=VALUE, got '" << pair << "'");
    std::string key = pair.substr(0, eq);
    if (!prefix.empty()) {
      NGDF_CHECK_INPUT(key.rfind(prefix, 0) == 0, "--set " << key << ": expected a key " << prefix << "KEY");
      key = key.substr(prefix.size());
    }
    node[key] = ParseSetValue(pair, pair.substr(eq + 1));
    paths.command_line_keys.insert(section + "." + key);
  }
  ReadOptions(node, section, paths, options);
}

void WriteJson(const fs::path& path, const nlohmann::json& json) {
  CommitFileAtomic(path, [&](const fs::path& t) { std::ofstream(t) << std::setw(2) << json << "\n"; });
}

nlohmann::json Stats(const DistanceStats& d) { return {{"mean_m", d.mean}, {"p95_m", d.p95}, {"max_m", d.max}}; }

// The trajectory's last waypoint (9 joint values; empty without a plan).
nlohmann::json FinalWaypoint(const Eigen::MatrixXd& trajectory) {
  nlohmann::json q = nlohmann::json::array();
  if (trajectory.rows() > 0)
    for (Eigen::Index j = 0; j < trajectory.cols(); ++j) q.push_back(trajectory(trajectory.rows() - 1, j));
  return q;
}

// The object's pose that `ngdf perceive --reference-mesh` registered (DIR/perceive.json), in the
// capture's base frame.
Eigen::Isometry3d RegisteredWorldFromObject(const fs::path& dir, const CloudSample& cloud) {
  const fs::path path = dir / "perceive.json";
  NGDF_CHECK_INPUT(fs::exists(path), path.string() << " is missing: run ngdf perceive first");
  nlohmann::json report;
  try {
    std::ifstream(path) >> report;
  } catch (const std::exception& e) {
    throw InputError(path.string() + ": not JSON (" + e.what() + ")");
  }
  const nlohmann::json* rows = nullptr;
  if (report.contains("reference") && report["reference"].contains("camera_from_object"))
    rows = &report["reference"]["camera_from_object"];
  NGDF_CHECK_INPUT(rows != nullptr && rows->is_array() && rows->size() == 16,
                   path.string() << ": --registered-pose needs reference.camera_from_object (16 numbers): run "
                                    "ngdf perceive CAPTURE --out "
                                 << dir.string() << " --reference-mesh MESH");
  const std::vector<double> sixteen = rows->get<std::vector<double>>();
  return cloud.world_from_object * IsometryFromRowMajor(sixteen.data());  // a capture's object frame is its camera's
}

// The reference mesh registered to the kept points: written as DIR/reference.obj (camera frame),
// the surface's distances to it in `report`.
void Register(const fs::path& mesh_path, const Perception& p, const fs::path& dir, nlohmann::json& report) {
  const auto clock = Clock::now();
  TriangleMesh truth = LoadMesh(mesh_path).mesh;
  const MeshRegistration r = RegisterMesh(truth, p.segmentation.object, p.segmentation.summary.plane);
  // The ingest stage's object frame of this mesh: its area-weighted surface centroid, its axes.
  const Eigen::Isometry3d camera_from_object =
      r.camera_from_mesh * Eigen::Translation3d(ComputeProperties(truth).surface_centroid);
  std::array<double, 16> camera_from_object_rows{};
  IsometryToRowMajor(camera_from_object, camera_from_object_rows.data());
  for (Eigen::Index i = 0; i < truth.vertices.rows(); ++i)
    truth.vertices.row(i) = (r.camera_from_mesh * Eigen::Vector3d(truth.vertices.row(i))).transpose();
  CommitFileAtomic(dir / "reference.obj", [&](const fs::path& t) { SaveMeshObj(truth, t); });
  const PointsF surface = SampleSurface(p.surface, 20000, 2), reference = SampleSurface(truth, 20000, 3);
  const DistanceStats accuracy = NearestDistanceStats(surface, reference),
                      completeness = NearestDistanceStats(reference, surface);
  report["reference"] = {{"mesh", fs::absolute(mesh_path).string()},
                         {"icp_rms_m", r.rms_m},
                         {"icp_fitness_m2", r.fitness},
                         {"camera_from_object", camera_from_object_rows},
                         {"surface_to_reference", Stats(accuracy)},
                         {"reference_to_surface", Stats(completeness)},
                         {"seconds", SecondsSince(clock)}};
  std::cout << "reference mesh registered by ICP: cloud rms " << r.rms_m * 1000 << " mm; surface to reference mean "
            << accuracy.mean * 1000 << " mm, 95% " << accuracy.p95 * 1000 << " mm; reference to surface mean "
            << completeness.mean * 1000 << " mm, 95% " << completeness.p95 * 1000 << " mm (the unseen side)\n";
}

}  // namespace

int RunPerceive(const CaptureArguments& args) {
  NGDF_CHECK_INPUT(!args.out.empty(), "ngdf perceive: --out DIR is required");
  PerceiveOptions options;
  ReadSetOptions(args.set, "", "perceive", options);
  const fs::path dir = args.out;
  const auto clock = Clock::now();
  const Capture capture = LoadCapture(args.input, args.intrinsics);
  const double load_seconds = SecondsSince(clock);
  Perception p;
  nlohmann::json report = PerceiveInto(dir, capture, options, OptionsToJson(options), true, &p);
  report["seconds"]["load"] = load_seconds;
  const nlohmann::json& t = report["seconds"];
  std::cout << capture.source << ": " << p.segmentation.summary.Report() << "\nsurface: " << p.surface_summary.Report()
            << "\nseconds: load " << load_seconds << ", segment " << t["segment"] << ", sample " << t["sample"]
            << ", surface " << t["surface"] << ", sdf " << t["sdf"] << ", write " << t["write"] << "\n";
  if (!args.reference_mesh.empty()) Register(args.reference_mesh, p, dir, report);
  WriteJson(dir / "perceive.json", report);
  std::cout << "wrote " << (dir / "object.pcd").string() << ", cloud.h5, surface.obj, sdf.h5"
            << (capture.has_image ? ", perceive.png" : "") << ", perceive.json\n";
  return 0;
}

// Fewer points fix no frame (the revolution axes need 24) and no surface worth planning on.
constexpr int64_t kMinPlanCloudPoints = 24;

// The keys of `ngdf plan --capture ... --set stages.plan.KEY=VALUE`: the robot's start, the
// planner's own keys and the execution check's (the plan stage's names).
struct CapturePlanOptions {
  std::vector<double> start{0, -1.285, 0, -2.356, 0, 1.571, 0.785, 0.04, 0.04};
  GraspPlannerOptions planner;
  ExecutionCheckOptions execution;
  template <class V>
  void Visit(V& v) {
    v("start", start, "the robot's start configuration (7 arm joints, 2 fingers)");
    planner.Visit(v);
    execution.Visit(v);
  }
  std::string Check() const {
    if (start.size() != 9) return "stages.plan.start must have 9 values (7 arm joints, 2 fingers)";
    if (const std::string message = planner.Check("stages.plan."); !message.empty()) return message;
    return execution.Check("stages.plan.");
  }
};

int RunPlanCapture(const CaptureArguments& args) {
  const fs::path dir = args.out;
  NGDF_CHECK_INPUT(!args.model.empty(), "ngdf plan --capture: --model FILE is required (an exported field)");
  for (const char* name : {"cloud.h5", "sdf.h5", "surface.obj"})
    NGDF_CHECK_INPUT(fs::exists(dir / name), (dir / name).string() << " is missing: run ngdf perceive CAPTURE --out "
                                                                   << dir.string() << " first");
  CapturePlanOptions options;
  ReadSetOptions(args.set, "stages.plan.", "stages.plan", options);
  const CloudsRecord clouds = ReadCloudsFile(dir / "cloud.h5");
  NGDF_CHECK_INPUT(clouds.samples.size() == 1, (dir / "cloud.h5").string() << ": a capture holds one cloud");
  const CloudSample& cloud = clouds.samples[0];
  NGDF_CHECK_INPUT(cloud.points.rows() >= kMinPlanCloudPoints,
                   (dir / "cloud.h5").string() << ": the capture's cloud has " << cloud.points.rows()
                                               << " points; planning needs at least " << kMinPlanCloudPoints);
  const SdfGrid sdf = ReadUntrustedHdf5(dir / "sdf.h5", [&] { return ReadSdfFile(dir / "sdf.h5"); });
  const bool reference = fs::exists(dir / "reference.obj");
  const fs::path check = dir / (reference ? "reference.obj" : "surface.obj");
  const TriangleMesh check_mesh = LoadMesh(check).mesh;
  const std::unique_ptr<GraspField> field =
      LoadPlanningField(std::vector<fs::path>(args.model.begin(), args.model.end()), "--model");
  const bool object_axes = FieldNeedsObjectPose(*field);
  NGDF_CHECK_INPUT(!object_axes || args.registered_pose,
                   "--model: the field is in the object's axes, which a capture does not give: register the "
                   "object's mesh (ngdf perceive --reference-mesh) and plan with --registered-pose");
  NGDF_CHECK_INPUT(object_axes || !args.registered_pose,
                   "--registered-pose: the field fixes its frame from the cloud (cloud_axes: "
                       << EnumName(field->info().cloud_axes) << "); it takes no object pose");
  // The capture's object frame is the camera's: the surface's SDF and the check mesh live there.
  const Eigen::Isometry3d camera_from_base = cloud.world_from_object.inverse();
  Obstacle obstacle;
  obstacle.sdf = &sdf;
  obstacle.object_from_base = camera_from_base;
  GraspPlanningProblem problem;
  problem.start = Eigen::Map<const Eigen::VectorXd>(options.start.data(), 9);
  problem.cloud = &cloud;
  if (args.registered_pose) problem.base_from_object = RegisteredWorldFromObject(dir, cloud);
  problem.obstacle = &obstacle;
  problem.seed = HashBytes(clouds.object_id);
  FieldGraspPlanner planner(*field, options.planner);
  const PlanSummary plan = planner.Plan(problem, Termination::WithBudget(options.planner.time_budget_s, nullptr));
  // The execution check and the shake test on the check mesh, whatever the planner's status.
  std::string outcome = "not planned", shake = "not planned";
  double pushed_m = 0;
  if (plan.trajectory.size() > 0) {
    RobotData data(Panda().model);
    const SweptRobot swept = SweepMotion(problem.start, plan.trajectory, &data);
    const ExecutionPath path = ExecutionPathInObject(camera_from_base, swept.base_from_grasp, swept.arm_spheres);
    ShakeTester tester(check_mesh, DefaultFrankaHand(), ShakeTestOptions{});
    const ExecutionResult executed = tester.Execute(path, options.execution.Execution());
    outcome = ToString(executed.outcome);
    pushed_m = executed.pushed_m;
    shake = ToString(tester.Test(path.object_from_hand.back()).phase);
    WriteReachPicturePng(dir / "reach.png",
                         ReachPictureOf(clouds.object_id.substr(0, 40) + ": " + EnumName(plan.status) + ", " + outcome,
                                        check_mesh, cloud, RobotSpheresAt(plan.trajectory, {0, 10, 20, 29}, &data),
                                        plan.ok() && outcome == "success"));
  }
  const bool success = plan.ok() && outcome == "success";
  const nlohmann::json result = {{"model", args.model},
                                 {"field_axes", args.registered_pose ? "registered" : "cloud"},
                                 {"check_mesh", check.string()},
                                 {"check_mesh_is_proxy", !reference},
                                 {"planner_status", EnumName(plan.status)},
                                 {"planner_message", plan.message},
                                 {"execution", outcome},
                                 {"outcome", success     ? "success"
                                             : plan.ok() ? outcome
                                                         : EnumName(plan.status)},
                                 {"shake_test", shake},
                                 {"initial_ik", plan.ik_ok},
                                 {"field_distance_m", plan.field_distance},
                                 {"min_clearance_m", plan.min_clearance},
                                 {"collides_with_surface", plan.min_clearance < 0},
                                 {"pushed_m", pushed_m},
                                 {"final_q", FinalWaypoint(plan.trajectory)},
                                 {"seconds",
                                  {{"embed", plan.timings.observe_s},
                                   {"plan", plan.timings.total_s - plan.timings.observe_s},
                                   {"total", plan.timings.total_s}}}};
  WriteJson(dir / "plan.json", result);
  std::cout << clouds.object_id << ": " << plan.BriefReport() << "\nexecution " << outcome << " (checked on "
            << (reference ? "the registered reference mesh" : "the reconstructed surface, a proxy") << "), shake test "
            << shake << ", pushed " << pushed_m << " m\nwrote " << (dir / "plan.json").string()
            << (plan.trajectory.size() > 0 ? " and reach.png" : "") << "\n";
  return success ? 0 : 3;
}

}  // namespace ngdf
