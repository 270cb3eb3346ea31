// The ngdf Python module (pybind11): an exported grasp distance field (or an ensemble of them),
// its encoder, and distances with their pose gradients for batches of poses; a pretrained shape
// encoder with its occupancy decoder.
//
//   import ngdf, numpy as np
//   field = ngdf.Field("work/demo/export/ngdf_model.h5")      # or ngdf.Field([a, b, c])
//   latent = field.embed(cloud - cloud.mean(0))                # (N, 3) in the network frame
//   d = field.distances(poses, latent)                         # (n, 4, 4) wrist poses -> (n,)
//   d, g = field.distances_and_gradients(poses, latent)        # g: (n, 6), [d/dv, d/dw]
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "core/enum_names.h"
#include "core/error.h"
#include "core/geometry.h"
#include "core/version.h"
#include "field/network_frame.h"
#include "planner/grasp_field.h"
#include "trainer/pretrain_checkpoint.h"

namespace py = pybind11;

namespace ngdf {
namespace {

using FloatArray = py::array_t<float, py::array::c_style | py::array::forcecast>;
using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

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
      Eigen::Matrix4d m;
      for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) m(r, c) = p[16 * i + 4 * r + c];
      const std::string problem = RigidTransformProblem(m);
      NGDF_CHECK_INPUT(problem.empty(), "pose " << i << " is not a rigid transform: " << problem);
      Eigen::Isometry3d wrist(m);
      Eigen::Matrix<double, 6, 1> g;
      distances.mutable_data()[i] = evaluator.MeanDistanceWithWristGradient(wrist, gradients ? &g : nullptr);
      if (gradients)
        for (int k = 0; k < 6; ++k) twist.mutable_data()[6 * i + k] = g[k];
    }
    return {distances, twist};
  }

  GraspField field_;
};

// A pretrained shape encoder (pretrain/encoder.h5): latents of clouds and the occupancy its
// decoder predicts at points, both in the cloud's network frame (centred on the cloud's mean).
class PyEncoder {
 public:
  explicit PyEncoder(const std::string& path)
      : file_(ReadEncoderFile(path, false)), encoder_(file_.encoder), decoder_(file_.decoder) {}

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
           "wrist pose: [d/dv, d/dw]");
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
