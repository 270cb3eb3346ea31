// The ngdf Python module (pybind11): an exported grasp distance field (or an ensemble of them),
// its encoder, and distances with their pose gradients for batches of poses; a pretrained shape
// encoder with its occupancy decoder; frames, perception, planning and reading any ngdf file.
//
//   import ngdf, numpy as np
//   field = ngdf.Field("work/demo/export/ngdf_model.h5")      # or ngdf.Field([a, b, c])
//   latent = field.embed(cloud - cloud.mean(0))                # (N, 3) in the network frame
//   d = field.distances(poses, latent)                         # (n, 4, 4) wrist poses -> (n,)
//   d, g = field.distances_and_gradients(poses, latent)        # g: (n, 6), [d/dv, d/dw]
//   plan = ngdf.plan(field, cloud_in_base_frame)               # a Franka Panda reach-and-grasp
//   plan["status"], plan["trajectory"], plan["final_grasp"]    # "success" | ..., (30, 9), (4, 4)
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <filesystem>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "core/enum_names.h"
#include "core/error.h"
#include "core/version.h"
#include "field/network_frame.h"
#include "geometry/geometry.h"
#include "geometry/mesh.h"
#include "geometry/sdf_grid.h"
#include "io/hdf5_file.h"
#include "perception/capture.h"
#include "perception/depth_image.h"
#include "planner/grasp_field.h"
#include "planner/grasp_planner.h"
#include "python/read_file.h"
#include "trainer/pretrain_checkpoint.h"

namespace py = pybind11;

namespace ngdf {
namespace {

using FloatArray = py::array_t<float, py::array::c_style | py::array::forcecast>;
using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

// A rigid transform from 16 row-major values; `what` names it in the error.
Eigen::Isometry3d PoseFromRowMajor(const double* values, const std::string& what) {
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m(r, c) = values[4 * r + c];
  const std::string problem = RigidTransformProblem(m);
  NGDF_CHECK_INPUT(problem.empty(), what << " is not a rigid transform: " << problem);
  return Eigen::Isometry3d(m);
}

class PyField {
 public:
  explicit PyField(const std::vector<std::string>& paths)
      : field_(GraspField::LoadEnsemble(std::vector<std::filesystem::path>(paths.begin(), paths.end()))) {}

  py::dict Info() const {
    const GraspFieldInfo& info = field_.info();
    py::dict out;
    out["frame"] = EnumName(info.frame);
    out["cloud_axes"] = EnumName(info.cloud_axes);
    out["latent"] = EnumName(info.latent);
    out["latent_dim"] = info.latent_dim;
    out["rotation_encoding"] = EnumName(info.rotation_encoding);
    out["tip_offset_m"] = info.tip_offset_m;
    out["members"] = field_.members();
    out["trained_steps"] = info.trained_steps;
    out["validation_l1"] = info.validation_l1;
    out["objects"] = info.objects;
    out["has_encoder"] = field_.has_encoder();
    return out;
  }

  py::array_t<float> Embed(const FloatArray& points) const {
    NGDF_CHECK_INPUT(points.ndim() == 2 && points.shape(1) == 3, "embed: points must be an (N, 3) array");
    NGDF_CHECK_INPUT(points.shape(0) > 0, "embed: the cloud is empty; give at least one point");
    for (py::ssize_t i = 0; i < points.size(); ++i)
      NGDF_CHECK_INPUT(std::isfinite(points.data()[i]),
                       "embed: point " << i / 3 << " is not finite (NaN or infinite); drop such points first");
    const std::vector<float> latent = field_.Embed(points.data(), points.shape(0));
    py::array_t<float> out(static_cast<py::ssize_t>(latent.size()));
    std::copy(latent.begin(), latent.end(), out.mutable_data());
    return out;
  }

  py::array_t<double> Distances(const DoubleArray& poses, const py::object& latent) const {
    return Run(poses, latent, false).first;
  }
  py::tuple DistancesAndGradients(const DoubleArray& poses, const py::object& latent) const {
    auto [distances, gradients] = Run(poses, latent, true);
    return py::make_tuple(distances, gradients);
  }

 private:
  // Mean distances (n) and, with gradients, the (n, 6) twist gradients of (n, 4, 4) wrist poses.
  std::pair<py::array_t<double>, py::array_t<double>> Run(const DoubleArray& poses, const py::object& latent_object,
                                                          bool gradients) const {
    NGDF_CHECK_INPUT(poses.ndim() == 3 && poses.shape(1) == 4 && poses.shape(2) == 4,
                     "poses must be an (n, 4, 4) array of wrist poses in the field's frame");
    const int64_t dim = field_.info().latent_dim;
    std::vector<float> latent(size_t(dim), 0.0f);
    if (!latent_object.is_none()) {
      const FloatArray given = latent_object.cast<FloatArray>();
      NGDF_CHECK_INPUT(given.size() == dim, "the latent has " << given.size() << " values, the field takes " << dim);
      std::copy(given.data(), given.data() + dim, latent.begin());
      for (int64_t i = 0; i < dim; ++i)
        NGDF_CHECK_INPUT(std::isfinite(latent[size_t(i)]), "the latent's value " << i << " is not finite");
    }
    GraspFieldEvaluator evaluator(field_);
    evaluator.SetLatent(latent.data());
    const py::ssize_t n = poses.shape(0);
    py::array_t<double> distances(n), twist(std::vector<py::ssize_t>{n, 6});
    const double* p = poses.data();
    for (py::ssize_t i = 0; i < n; ++i) {
      const Eigen::Isometry3d wrist = PoseFromRowMajor(p + 16 * i, "pose " + std::to_string(i));
      Eigen::Matrix<double, 6, 1> g;
      distances.mutable_data()[i] = evaluator.MeanDistanceWithWristGradient(wrist, gradients ? &g : nullptr);
      if (gradients)
        for (int k = 0; k < 6; ++k) twist.mutable_data()[6 * i + k] = g[k];
    }
    return {distances, twist};
  }

  friend py::dict Plan(const PyField&, const DoubleArray&, const py::object&, const py::object&, const std::string&,
                       const py::object&, const py::object&, const py::object&, uint64_t);
  friend py::dict FrameOf(const PyField&, const DoubleArray&, const py::object&);
  GraspField field_;
};

Eigen::Isometry3d PoseFromArray(const DoubleArray& array, const std::string& what) {
  NGDF_CHECK_INPUT(array.ndim() == 2 && array.shape(0) == 4 && array.shape(1) == 4, what << " must be a (4, 4) array");
  return PoseFromRowMajor(array.data(), what);
}

// The planner's options from a dict with the recipe's key names (stages.plan.KEY); unknown keys
// and values of the wrong type name the key.
class DictOptionReader {
 public:
  explicit DictOptionReader(const py::dict& dict) : dict_(dict) {}
  template <class T>
  void operator()(const char* key, T& value, const char* /*doc*/) {
    known_.insert(key);
    if (!dict_.contains(key)) return;
    const py::handle item = dict_[key];
    if constexpr (NamedEnum<T>) {
      NGDF_CHECK_INPUT(py::isinstance<py::str>(item), "options['" << key << "'] must be a string");
      value = ParseEnum<T>(item.cast<std::string>(), std::string("options['") + key + "']");
      return;
    } else if constexpr (std::is_same_v<T, std::vector<double>>) {
      NGDF_CHECK_INPUT(py::isinstance<py::sequence>(item) && !py::isinstance<py::str>(item),
                       "options['" << key << "'] must be a list of numbers");
    } else if constexpr (std::is_same_v<T, bool>) {
      NGDF_CHECK_INPUT(py::isinstance<py::bool_>(item), "options['" << key << "'] must be True or False");
    } else if constexpr (std::is_integral_v<T>) {
      NGDF_CHECK_INPUT(py::isinstance<py::int_>(item) && !py::isinstance<py::bool_>(item),
                       "options['" << key << "'] must be an integer");
    } else {
      NGDF_CHECK_INPUT(py::isinstance<py::float_>(item) || py::isinstance<py::int_>(item),
                       "options['" << key << "'] must be a number");
    }
    try {
      value = item.cast<T>();
    } catch (const py::cast_error&) {
      throw InputError(std::string("options['") + key + "'] is out of range");
    }
  }
  void Finish() const {
    for (const auto& [key, unused] : dict_) {
      const std::string name = py::str(key);
      if (known_.count(name)) continue;
      std::string keys;
      for (const std::string& k : known_) keys += (keys.empty() ? "" : ", ") + k;
      throw InputError("options: unknown key '" + name + "'; the planner's keys are " + keys);
    }
  }

 private:
  const py::dict& dict_;
  std::set<std::string> known_;
};

// Options (any struct with a Visit list) set from a dict of its keys; None leaves the defaults.
template <class Options>
void ReadOptionsDict(const py::object& options_object, const char* not_a_dict, Options& options) {
  if (options_object.is_none()) return;
  NGDF_CHECK_INPUT(py::isinstance<py::dict>(options_object), not_a_dict);
  const py::dict dict = options_object.cast<py::dict>();
  DictOptionReader reader(dict);
  options.Visit(reader);
  reader.Finish();
}

py::array_t<double> MatrixToArray(const Eigen::MatrixXd& m) {
  py::array_t<double> out(std::vector<py::ssize_t>{py::ssize_t(m.rows()), py::ssize_t(m.cols())});
  for (int64_t r = 0; r < m.rows(); ++r)
    for (int64_t c = 0; c < m.cols(); ++c) out.mutable_data()[r * m.cols() + c] = m(r, c);
  return out;
}

// The points of an (N, 3) cloud in the robot's base frame; `what` names the call in messages.
std::vector<Eigen::Vector3d> BasePoints(const DoubleArray& cloud_array, const std::string& what) {
  NGDF_CHECK_INPUT(cloud_array.ndim() == 2 && cloud_array.shape(1) == 3 && cloud_array.shape(0) > 0,
                   what << ": cloud must be an (N, 3) array of points in the robot's base frame");
  std::vector<Eigen::Vector3d> points;
  for (py::ssize_t i = 0; i < cloud_array.shape(0); ++i) {
    points.emplace_back(cloud_array.data()[3 * i], cloud_array.data()[3 * i + 1], cloud_array.data()[3 * i + 2]);
    NGDF_CHECK_INPUT(points.back().allFinite(), what << ": cloud point " << i << " is not finite");
  }
  return points;
}

// The network frame a field reads from a cloud, as the planner observes it (ObserveForPlanning):
// network_from_base (4, 4) and the latent. A field in the object's axes needs base_from_object.
py::dict FrameOf(const PyField& py_field, const DoubleArray& cloud_array, const py::object& pose_object) {
  std::optional<Eigen::Isometry3d> base_from_object;
  if (!pose_object.is_none()) base_from_object = PoseFromArray(pose_object.cast<DoubleArray>(), "base_from_object");
  const CloudSample cloud =
      ObservedCloud(BasePoints(cloud_array, "frame_of"), base_from_object.value_or(Eigen::Isometry3d::Identity()));
  NGDF_CHECK_INPUT(!FieldNeedsObjectPose(py_field.field_) || base_from_object,
                   "frame_of: this field is in the object's axes (cloud_axes "
                       << EnumName(py_field.field_.info().cloud_axes) << "); give base_from_object");
  const FieldView view = ObserveForPlanning(py_field.field_, cloud, base_from_object);
  py::dict out;
  out["network_from_base"] = MatrixToArray(view.network_from_base.matrix());
  py::array_t<float> latent(static_cast<py::ssize_t>(view.latent.size()));
  std::copy(view.latent.begin(), view.latent.end(), latent.mutable_data());
  out["latent"] = latent;
  return out;
}

// cloud_axes: revolution (field/network_frame.h) of an (N, 3) cloud, centred on its mean as the
// planner centres an observed cloud: a (3, 3) rotation, columns x, y, z in the cloud's axes.
py::array_t<double> RevolutionAxesOf(const DoubleArray& cloud_array) {
  const CloudSample cloud = ObservedCloud(BasePoints(cloud_array, "revolution_axes"));
  return MatrixToArray(RevolutionAxes(cloud.points));
}

// A depth image (rows, cols) in metres (0 or not finite: no reading) with its camera's
// intrinsics through the perception pipeline of `ngdf perceive` (perception/capture.h): the
// object segmented off the table, farthest-point sampled, its surface reconstructed. Returns a
// dict: cloud (P, 3, the sampled cloud in the robot's base frame, for plan and frame_of),
// object_points (the kept points, camera frame), base_from_camera (4, 4), surface_vertices
// (V, 3, camera frame) and surface_faces (F, 3): mesh=(surface_vertices, surface_faces),
// base_from_object=base_from_camera places it for plan.
py::dict PerceiveDepth(const DoubleArray& depth, const DoubleArray& intrinsics, const py::object& pose_object,
                       const py::object& options_object) {
  NGDF_CHECK_INPUT(depth.ndim() == 2 && depth.shape(0) > 0 && depth.shape(1) > 0,
                   "perceive: depth must be a (rows, cols) array of metres");
  NGDF_CHECK_INPUT(intrinsics.ndim() == 2 && intrinsics.shape(0) == 3 && intrinsics.shape(1) == 3,
                   "perceive: intrinsics must be the (3, 3) camera matrix [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]");
  const double* k = intrinsics.data();
  CameraIntrinsics camera;
  camera.fx = k[0];
  camera.cx = k[2];
  camera.fy = k[4];
  camera.cy = k[5];
  camera.rows = int(depth.shape(0));
  camera.cols = int(depth.shape(1));
  NGDF_CHECK_INPUT(std::isfinite(camera.fx) && std::isfinite(camera.fy) && camera.fx > 0 && camera.fy > 0 &&
                       std::isfinite(camera.cx) && std::isfinite(camera.cy),
                   "perceive: intrinsics need finite, positive focal lengths and a finite principal point");
  PerceiveOptions options;
  ReadOptionsDict(options_object, "perceive: options must be a dict of perceive's keys", options);
  if (!pose_object.is_none()) {
    const Eigen::Isometry3d base_from_camera = PoseFromArray(pose_object.cast<DoubleArray>(), "base_from_camera");
    options.base_from_camera.clear();
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) options.base_from_camera.push_back(base_from_camera.matrix()(r, c));
  }
  if (const std::string message = options.Check("options."); !message.empty()) throw InputError(message);
  CapturedDepth captured;
  captured.rows = camera.rows;
  captured.cols = camera.cols;
  captured.metres.assign(depth.data(), depth.data() + depth.size());
  Capture capture;
  capture.source = "the depth array";
  capture.has_image = true;
  capture.camera = camera;
  capture.camera_points = BackProject(captured, camera, &capture.pixels);
  Perception perception;
  {
    py::gil_scoped_release release;
    perception = ngdf::Perceive(capture, options);
  }
  const CloudSample& sample = perception.sample;
  Eigen::MatrixXd cloud = sample.points.cast<double>();
  cloud.rowwise() += sample.cloud_mean.transpose();
  py::dict out;
  out["cloud"] = MatrixToArray(cloud);
  out["object_points"] = MatrixToArray(perception.segmentation.object.cast<double>());
  out["base_from_camera"] = MatrixToArray(perception.base_from_camera.matrix());
  out["surface_vertices"] = MatrixToArray(perception.surface.vertices);
  py::array_t<int64_t> faces(std::vector<py::ssize_t>{py::ssize_t(perception.surface.num_faces()), 3});
  for (int64_t f = 0; f < perception.surface.num_faces(); ++f)
    for (int c = 0; c < 3; ++c) faces.mutable_data()[3 * f + c] = perception.surface.faces(f, c);
  out["surface_faces"] = faces;
  return out;
}

py::dict Plan(const PyField& py_field, const DoubleArray& cloud_array, const py::object& start_object,
              const py::object& options_object, const std::string& planner_name, const py::object& mesh_object,
              const py::object& pose_object, const py::object& grasps_object, uint64_t seed) {
  const std::vector<Eigen::Vector3d> points = BasePoints(cloud_array, "plan");
  GraspPlannerOptions options;
  ReadOptionsDict(options_object, "plan: options must be a dict of the planner's keys", options);
  if (const std::string message = options.Check("options."); !message.empty()) throw InputError(message);
  std::optional<Eigen::Isometry3d> base_from_object;
  if (!pose_object.is_none()) base_from_object = PoseFromArray(pose_object.cast<DoubleArray>(), "base_from_object");
  const CloudSample cloud = ObservedCloud(points, base_from_object.value_or(Eigen::Isometry3d::Identity()));
  GraspPlanningProblem problem;
  problem.start.resize(9);
  problem.start << 0, -1.285, 0, -2.356, 0, 1.571, 0.785, 0.04, 0.04;
  if (!start_object.is_none()) {
    const DoubleArray start = start_object.cast<DoubleArray>();
    NGDF_CHECK_INPUT(start.ndim() == 1 && start.shape(0) == 9, "plan: start must be 9 joint values (7 arm, 2 fingers)");
    for (int i = 0; i < 9; ++i) problem.start[i] = start.data()[i];
  }
  problem.cloud = &cloud;
  problem.base_from_object = base_from_object;
  problem.seed = seed;
  // The obstacle: the object's mesh (vertices, faces) in its own frame, placed at base_from_object.
  SdfGrid sdf;
  Obstacle obstacle;
  if (!mesh_object.is_none()) {
    NGDF_CHECK_INPUT(base_from_object, "plan: a mesh needs base_from_object, the pose it sits at");
    const py::tuple pair = mesh_object.cast<py::tuple>();
    NGDF_CHECK_INPUT(pair.size() == 2, "plan: mesh must be (vertices (V, 3), faces (F, 3))");
    const DoubleArray vertices = pair[0].cast<DoubleArray>();
    const py::array_t<int64_t, py::array::c_style | py::array::forcecast> faces =
        pair[1].cast<py::array_t<int64_t, py::array::c_style | py::array::forcecast>>();
    NGDF_CHECK_INPUT(vertices.ndim() == 2 && vertices.shape(1) == 3 && vertices.shape(0) >= 4,
                     "plan: mesh vertices must be a (V, 3) array, V >= 4");
    NGDF_CHECK_INPUT(faces.ndim() == 2 && faces.shape(1) == 3 && faces.shape(0) >= 4,
                     "plan: mesh faces must be an (F, 3) array, F >= 4");
    TriangleMesh mesh;
    mesh.vertices.resize(vertices.shape(0), 3);
    for (py::ssize_t i = 0; i < vertices.size(); ++i) {
      NGDF_CHECK_INPUT(std::isfinite(vertices.data()[i]), "plan: mesh vertex " << i / 3 << " is not finite");
      mesh.vertices(i / 3, i % 3) = vertices.data()[i];
    }
    mesh.faces.resize(faces.shape(0), 3);
    for (py::ssize_t i = 0; i < faces.size(); ++i) {
      const int64_t v = faces.data()[i];
      NGDF_CHECK_INPUT(v >= 0 && v < vertices.shape(0),
                       "plan: mesh face " << i / 3 << " names vertex " << v << " of " << vertices.shape(0));
      mesh.faces(i / 3, i % 3) = int(v);
    }
    sdf = BuildSdf(mesh);
    obstacle.sdf = &sdf;
    obstacle.object_from_base = base_from_object->inverse();
    problem.obstacle = &obstacle;
  }
  if (!grasps_object.is_none()) {
    const DoubleArray grasps = grasps_object.cast<DoubleArray>();
    NGDF_CHECK_INPUT(grasps.ndim() == 3 && grasps.shape(1) == 4 && grasps.shape(2) == 4,
                     "plan: known_grasps must be an (n, 4, 4) array of hand poses in the base frame");
    for (py::ssize_t g = 0; g < grasps.shape(0); ++g)
      problem.known_grasps.push_back(
          PoseFromRowMajor(grasps.data() + 16 * g, "known_grasps[" + std::to_string(g) + "]"));
  }
  PlanSummary summary;
  {
    py::gil_scoped_release release;
    summary = MakeGraspPlanner(planner_name, &py_field.field_, options)
                  ->Plan(problem, Termination::WithBudget(options.time_budget_s, nullptr));
  }
  py::dict out;
  out["status"] = EnumName(summary.status);
  out["ok"] = summary.ok();
  out["message"] = summary.message;
  out["planner"] = summary.planner;
  out["trajectory"] = MatrixToArray(summary.trajectory);
  out["final_grasp"] = MatrixToArray(summary.base_from_hand.matrix());
  out["ik_ok"] = summary.ik_ok;
  out["field_distance"] = summary.field_distance;
  out["min_clearance"] = summary.min_clearance;
  out["within_limits"] = summary.within_limits;
  out["iterations"] = summary.iterations;
  out["restarts"] = summary.restarts;
  py::dict timings;
  timings["observe"] = summary.timings.observe_s;
  timings["ik"] = summary.timings.ik_s;
  timings["optimize"] = summary.timings.optimize_s;
  timings["approach"] = summary.timings.approach_s;
  timings["check"] = summary.timings.check_s;
  timings["total"] = summary.timings.total_s;
  out["seconds"] = timings;
  out["report"] = summary.BriefReport();
  return out;
}

// A pretrained shape encoder (pretrain/encoder.h5): latents of clouds and the occupancy its
// decoder predicts at points, both in the cloud's network frame (centred on the cloud's mean).
class PyEncoder {
 public:
  explicit PyEncoder(const std::string& path)
      : file_(ReadUntrustedHdf5(path, [&] { return ReadEncoderFile(path, false); })),
        encoder_(file_.encoder),
        decoder_(file_.decoder) {}

  py::dict Info() const {
    py::dict out;
    out["latent_dim"] = encoder_.config().latent_dim();
    out["hidden"] = file_.encoder.hidden;
    out["blocks"] = file_.encoder.blocks;
    out["step"] = file_.state.step;
    out["total_steps"] = file_.total_steps;
    out["train_objects"] = file_.train_objects;
    out["held_out_objects"] = file_.held_out_objects;
    out["frame_head"] = file_.frame_head;
    out["frame_turn_categories"] = file_.frame_turn_categories;
    return out;
  }

  py::array_t<float> Embed(const FloatArray& points) {
    CheckCloud(points, "embed");
    std::vector<float> latent(size_t(encoder_.config().latent_dim()));
    VnEncodeInference(encoder_, file_.state.params.data(), points.data(), points.shape(0), encoder_ws_, latent.data());
    py::array_t<float> out(static_cast<py::ssize_t>(latent.size()));
    std::copy(latent.begin(), latent.end(), out.mutable_data());
    return out;
  }

  // Occupancy logits (> 0: inside) of (M, 3) points for a latent.
  py::array_t<float> Occupancy(const FloatArray& latent, const FloatArray& points) {
    NGDF_CHECK_INPUT(latent.size() == encoder_.config().latent_dim(),
                     "occupancy: the latent has " << latent.size() << " values, the encoder's have "
                                                  << encoder_.config().latent_dim());
    for (py::ssize_t i = 0; i < latent.size(); ++i)
      NGDF_CHECK_INPUT(std::isfinite(latent.data()[i]), "occupancy: the latent's value " << i << " is not finite");
    CheckCloud(points, "occupancy");
    py::array_t<float> logits(points.shape(0));
    OccupancyForward(decoder_, file_.state.params.data() + encoder_.parameter_count(), latent.data(), points.data(),
                     points.shape(0), decoder_ws_, logits.mutable_data());
    return logits;
  }

  // The object's axes the frame head reads from a cloud: a (3, 3) rotation whose columns are x, y
  // and z in the cloud's frame (z from the head's first direction, x its second made orthogonal).
  py::array_t<double> Frame(const FloatArray& points) {
    NGDF_CHECK_INPUT(file_.frame_head,
                     "frame: this encoder was trained without a frame head "
                     "(stages.pretrain.frame_loss_weight = 0)");
    const py::array_t<float> latent = Embed(points);
    const float* head = file_.state.params.data() + encoder_.parameter_count() + decoder_.parameter_count();
    const auto [z, x] = FrameHeadDirections(head, file_.encoder.latent_channels, latent.data());
    NGDF_CHECK_INPUT(z.norm() > 0, "frame: the frame head reads no direction from this cloud");
    // The axes as the fields' network frame takes them (cloud_axes: frame_head).
    const Eigen::Matrix3d axes =
        FrameHeadAxes(latent.data(), encoder_.config().latent_dim(),
                      std::vector<double>(head, head + FrameHeadParameterCount(file_.encoder)));
    py::array_t<double> out(std::vector<py::ssize_t>{3, 3});
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) out.mutable_data()[3 * r + c] = axes(r, c);
    return out;
  }

 private:
  static void CheckCloud(const FloatArray& points, const char* what) {
    NGDF_CHECK_INPUT(points.ndim() == 2 && points.shape(1) == 3, what << ": points must be an (N, 3) array");
    NGDF_CHECK_INPUT(points.shape(0) > 0, what << ": no points; give at least one");
    for (py::ssize_t i = 0; i < points.size(); ++i)
      NGDF_CHECK_INPUT(std::isfinite(points.data()[i]), what << ": point " << i / 3 << " is not finite");
  }

  EncoderFile file_;
  VnEncoderLayout encoder_;
  OccupancyDecoderLayout decoder_;
  VnEncoderWorkspace<float> encoder_ws_;
  OccupancyDecoderWorkspace<float> decoder_ws_;
};

}  // namespace
}  // namespace ngdf

PYBIND11_MODULE(ngdf, m) {
  using ngdf::PyField;
  m.doc() = "ngdf: exported grasp distance fields (distances, pose gradients, the cloud encoder)";
  m.attr("__version__") = ngdf::VersionString();
  py::register_exception<ngdf::InputError>(m, "InputError", PyExc_ValueError);
  py::class_<PyField>(m, "Field")
      .def(py::init([](const std::string& path) { return PyField({path}); }), py::arg("path"),
           "load an exported field (export/ngdf_model.h5)")
      .def(py::init<const std::vector<std::string>&>(), py::arg("paths"),
           "load an ensemble: the mean of several fields trained on the same data and encoder")
      .def_property_readonly("info", &PyField::Info, "what the field's inputs mean (frame, latent, encoding, ...)")
      .def("embed", &PyField::Embed, py::arg("points"),
           "the latent of an (N, 3) cloud given in its network frame (centred on its mean); needs a field with "
           "an encoder (latent: cached)")
      .def("distances", &PyField::Distances, py::arg("poses"), py::arg("latent") = py::none(),
           "mean control-point distances (m) of (n, 4, 4) wrist poses in the field's frame")
      .def("distances_and_gradients", &PyField::DistancesAndGradients, py::arg("poses"), py::arg("latent") = py::none(),
           "distances (n,) and their gradients (n, 6) with respect to a left perturbation exp([v; w]) of each "
           "wrist pose: [d/dv, d/dw]")
      .def("frame_of", &ngdf::FrameOf, py::arg("cloud"), py::arg("base_from_object") = py::none(),
           "the network frame this field reads from an (N, 3) cloud in the robot's base frame, as the planner "
           "does (its cloud_axes: world, revolution, latent, latent_fit, frame_head; object needs "
           "base_from_object): a dict of network_from_base (4, 4) and latent; poses for distances() are "
           "network_from_base @ base_from_wrist");
  m.def("revolution_axes", &ngdf::RevolutionAxesOf, py::arg("cloud"),
        "cloud_axes revolution of an (N, 3) cloud (centred on its mean): a (3, 3) rotation, columns x, y, z, the "
        "axis the points' normal lines meet best as z (away from a closed end), x toward the farthest part from "
        "it (a handle)");
  m.def("perceive", &ngdf::PerceiveDepth, py::arg("depth"), py::arg("intrinsics"),
        py::arg("base_from_camera") = py::none(), py::arg("options") = py::none(),
        "ngdf perceive on a (rows, cols) depth image in metres with its (3, 3) camera matrix: the object segmented "
        "off the table, sampled and its surface reconstructed. base_from_camera (4, 4): the camera in the robot's "
        "base frame (default: placed from the table plane, as ngdf perceive does); options: perceive's keys "
        "(ngdf stages, perceive). Returns a dict: cloud (P, 3, base frame), object_points (camera frame), "
        "base_from_camera, surface_vertices (camera frame), surface_faces");
  m.def("plan", &ngdf::Plan, py::arg("field"), py::arg("cloud"), py::arg("start") = py::none(),
        py::arg("options") = py::none(), py::arg("planner") = "ngdf", py::arg("mesh") = py::none(),
        py::arg("base_from_object") = py::none(), py::arg("known_grasps") = py::none(), py::arg("seed") = 0,
        "plan a Franka Panda reach-and-grasp (planner/grasp_planner.h) for an (N, 3) cloud in the robot's base "
        "frame: start (9 joint values; default the recipes' start), options (a dict of the plan stage's planner "
        "keys), planner (ngdf, ngdf_known_axes, o1, no_adam, no_initial_ik), mesh ((V, 3) vertices, (F, 3) faces in "
        "the object's frame, the obstacle) at base_from_object (4, 4; also the pose a field in the object's axes "
        "needs), known_grasps ((n, 4, 4) hand poses, for o1). Returns a dict: status ('success' or why not), ok, "
        "message, trajectory (30, 9), final_grasp (4, 4), field_distance, min_clearance, seconds, report");
  m.def("read", &ngdf::ReadHdf5, py::arg("path"),
        "read an HDF5 file (a workspace file of any ngdf.* schema: docs/formats.md; an ACRONYM grasp file; a model) "
        "as numpy: a dict of schema (str), datasets ({path: array in its stored type, or str}), attributes "
        "({object path: {key: value}}) and skipped (what has a type ngdf does not read)");
  py::class_<ngdf::PyEncoder>(m, "Encoder")
      .def(py::init<const std::string&>(), py::arg("path"), "load a pretrained shape encoder (pretrain/encoder.h5)")
      .def_property_readonly("info", &ngdf::PyEncoder::Info, "its size, training step and object split")
      .def("embed", &ngdf::PyEncoder::Embed, py::arg("points"),
           "the latent (3C,) of an (N, 3) cloud in its network frame (centred on its mean)")
      .def("occupancy", &ngdf::PyEncoder::Occupancy, py::arg("latent"), py::arg("points"),
           "occupancy logits (M,) of (M, 3) points in the same frame (> 0: inside)")
      .def("frame", &ngdf::PyEncoder::Frame, py::arg("points"),
           "the object's axes read by the frame head: a (3, 3) rotation, columns x, y, z in the cloud's frame; "
           "ValueError for an encoder trained without one");
}
