#include "perception/capture.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <nlohmann/json.hpp>
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/progress.h"
#include "core/random.h"
#include "core/strings.h"
#include "geometry/geometry.h"
#include "geometry/sdf_grid.h"
#include "io/mesh_io.h"
#include "io/point_cloud_io.h"
#include "io/sdf_file.h"

namespace ngdf {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// The default placement: the table's normal up, the camera's horizontal viewing direction that
// of a render camera of `yaw`, the cloud mean at `position`.
Eigen::Isometry3d PlaceCamera(const Eigen::Vector4d& plane, const Eigen::Vector3d& camera_mean, double yaw,
                              const Eigen::Vector3d& position) {
  const Eigen::Vector3d up = plane.head<3>().normalized();
  Eigen::Vector3d ahead = Eigen::Vector3d::UnitZ() - up.z() * up;
  if (ahead.norm() < 1e-6) ahead = up.unitOrthogonal();  // looking straight down
  ahead.normalize();
  Eigen::Matrix3d camera_axes, base_axes;
  camera_axes << ahead, up.cross(ahead), up;
  const Eigen::Vector3d base_ahead(-std::sin(yaw), std::cos(yaw), 0);
  base_axes << base_ahead, Eigen::Vector3d::UnitZ().cross(base_ahead), Eigen::Vector3d::UnitZ();
  Eigen::Isometry3d base_from_camera = Eigen::Isometry3d::Identity();
  base_from_camera.linear() = base_axes * camera_axes.transpose();
  base_from_camera.translation() = position - base_from_camera.linear() * camera_mean;
  return base_from_camera;
}

CloudSample SampleCloud(const PointsF& camera_object, const Eigen::Isometry3d& base_from_camera, int points,
                        uint64_t seed) {
  PointsF world(camera_object.rows(), 3);
  for (Eigen::Index i = 0; i < world.rows(); ++i)
    world.row(i) = (base_from_camera * camera_object.row(i).transpose().cast<double>()).cast<float>().transpose();
  Random random(seed);
  const auto start = int32_t(random.Uniform() * double(world.rows()));
  const std::vector<int32_t> picked = FarthestPointSample(world, points, std::min(start, int32_t(world.rows() - 1)));
  CloudSample sample;
  sample.points.resize(points, 3);
  for (int i = 0; i < points; ++i) sample.points.row(i) = world.row(picked[size_t(i)]);
  const Eigen::RowVector3f mean = sample.points.colwise().mean();
  sample.points.rowwise() -= mean;
  sample.cloud_mean = mean.transpose().cast<double>();
  sample.camera_index.assign(size_t(points), 0);
  sample.world_from_object = base_from_camera;
  sample.merged_points = int(world.rows());
  sample.full_cloud = std::move(world);
  return sample;
}

cv::Vec3b FateColour(PointFate fate) {
  switch (fate) {  // BGR
    case PointFate::kPlane:
      return {200, 120, 40};
    case PointFate::kBelowPlane:
      return {110, 60, 20};
    case PointFate::kOutlier:
      return {40, 40, 230};
    case PointFate::kOtherCluster:
      return {40, 210, 230};
    case PointFate::kSmallCluster:
      return {40, 140, 255};
    case PointFate::kObject:
      return {60, 200, 60};
    default:
      return {70, 70, 70};
  }
}

// Three panels: the depth, each point's fate, the sampled cloud over the dimmed depth.
void DrawSteps(const fs::path& path, const Capture& capture, const Perception& p) {
  const int rows = capture.camera.rows, cols = capture.camera.cols;
  const auto [lo, hi] = std::minmax_element(capture.camera_points.col(2).data(),
                                            capture.camera_points.col(2).data() + capture.camera_points.rows());
  cv::Mat depth(rows, cols, CV_8UC3, cv::Scalar(0, 0, 0)), fate = depth.clone(), sampled = depth.clone();
  for (Eigen::Index i = 0; i < capture.camera_points.rows(); ++i) {
    const int64_t pixel = capture.pixels[size_t(i)];
    if (pixel < 0) continue;  // another view's point
    const int r = int(pixel / cols), c = int(pixel % cols);
    const auto grey = uchar(255 - 205 * (capture.camera_points(i, 2) - *lo) / std::max(*hi - *lo, 1e-6f));
    depth.at<cv::Vec3b>(r, c) = cv::Vec3b(grey, grey, grey);
    sampled.at<cv::Vec3b>(r, c) = cv::Vec3b(grey / 3, grey / 3, grey / 3);
    fate.at<cv::Vec3b>(r, c) = FateColour(p.segmentation.fate[size_t(i)]);
  }
  const Eigen::Isometry3d camera_from_base = p.base_from_camera.inverse();
  for (Eigen::Index i = 0; i < p.sample.points.rows(); ++i) {
    const Eigen::Vector3d x =
        camera_from_base * (p.sample.points.row(i).transpose().cast<double>() + p.sample.cloud_mean);
    const cv::Point at(int(std::lround(capture.camera.fx * x.x() / x.z() + capture.camera.cx)),
                       int(std::lround(capture.camera.fy * x.y() / x.z() + capture.camera.cy)));
    cv::circle(sampled, at, 1, cv::Scalar(60, 230, 60), cv::FILLED);
  }
  auto label = [](cv::Mat& image, const std::string& text) {
    cv::putText(image, text, cv::Point(10, 25), cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(255, 255, 255), 1,
                cv::LINE_AA);
  };
  label(depth, "depth");
  label(fate, "plane blue, outliers red, other clusters yellow, object green");
  label(sampled, std::to_string(p.sample.points.rows()) + " sampled of " +
                     std::to_string(p.segmentation.object.rows()) + " object points");
  cv::Mat out;
  cv::hconcat(std::vector<cv::Mat>{depth, fate, sampled}, out);
  std::vector<uchar> png;
  NGDF_CHECK(cv::imencode(".png", out, png), "cannot encode " << path);
  CommitFileAtomic(path, [&](const fs::path& temporary) {
    std::ofstream file(temporary, std::ios::binary);
    file.write(reinterpret_cast<const char*>(png.data()), std::streamsize(png.size()));
    NGDF_CHECK(file.good(), "cannot write " << temporary);
  });
}

}  // namespace

std::string PerceiveOptions::Check(const std::string& prefix) const {
  if (std::string m = segment.Check(prefix); !m.empty()) return m;
  if (std::string m = surface.Check(prefix); !m.empty()) return m;
  if (!base_from_camera.empty() && base_from_camera.size() != 16)
    return prefix + "base_from_camera must be [] or 16 numbers (a row-major 4 x 4)";
  if (base_from_camera.size() == 16) {
    Eigen::Matrix4d m;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) m(r, c) = base_from_camera[size_t(4 * r + c)];
    const std::string problem = RigidTransformProblem(m);
    if (!problem.empty()) return prefix + "base_from_camera must be a rigid transform: " + problem;
  }
  if (object_position.size() != 3) return prefix + "object_position must be [x, y, z]";
  return "";
}

// Several views merged in the first one's camera frame (LoadCapture's .json layout).
namespace {

Capture LoadViews(const fs::path& input) {
  CheckNotSpecialFile(input, "a capture's .json");
  std::ifstream file(input);
  nlohmann::json json;
  try {
    json = nlohmann::json::parse(file);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(input.string() + ": not JSON: " + e.what());
  }
  NGDF_CHECK_INPUT(json.contains("views") && json["views"].is_array() && !json["views"].empty(),
                   input.string() << ": expected {\"views\": [{\"depth\": ..., \"camera\": ...}, ...]}");
  Capture merged;
  merged.source = input.string();
  std::vector<Eigen::Vector3f> points, viewpoints;
  for (size_t k = 0; k < json["views"].size(); ++k) {
    const nlohmann::json& view = json["views"][k];
    const std::string where = input.string() + ": views[" + std::to_string(k) + "]";
    NGDF_CHECK_INPUT(view.contains("depth") != view.contains("cloud"), where << " needs one of 'depth' or 'cloud'");
    const fs::path data = input.parent_path() / view.value(view.contains("depth") ? "depth" : "cloud", "");
    const fs::path camera =
        view.contains("camera") ? input.parent_path() / view["camera"].get<std::string>() : fs::path();
    const Capture one = LoadCapture(data, camera);
    Eigen::Isometry3d first_from_camera = Eigen::Isometry3d::Identity();
    if (view.contains("first_from_camera")) {
      const auto& m = view["first_from_camera"];
      NGDF_CHECK_INPUT(m.is_array() && m.size() == 16, where << ": first_from_camera must be 16 numbers (row-major)");
      std::vector<double> sixteen;
      for (const auto& x : m) sixteen.push_back(x.get<double>());
      first_from_camera = IsometryFromRowMajor(sixteen.data());
    }
    if (k == 0) {
      merged.camera = one.camera;
      merged.has_image = one.has_image;
    }
    for (Eigen::Index i = 0; i < one.camera_points.rows(); ++i) {
      points.push_back((first_from_camera * one.camera_points.row(i).transpose().cast<double>()).cast<float>());
      viewpoints.push_back(first_from_camera.translation().cast<float>());
      merged.pixels.push_back(k == 0 && one.has_image ? one.pixels[size_t(i)] : -1);
    }
  }
  merged.views = int(json["views"].size());
  merged.camera_points.resize(Eigen::Index(points.size()), 3);
  merged.viewpoints.resize(Eigen::Index(points.size()), 3);
  for (size_t i = 0; i < points.size(); ++i) {
    merged.camera_points.row(Eigen::Index(i)) = points[i].transpose();
    merged.viewpoints.row(Eigen::Index(i)) = viewpoints[i].transpose();
  }
  return merged;
}

}  // namespace

std::string CaptureName(const fs::path& input) {
  std::string stem = input.stem().string();
  if (stem.size() > 6 && stem.substr(stem.size() - 6) == "_depth") stem.resize(stem.size() - 6);
  NGDF_CHECK_INPUT(IsPlainFileName(stem), input.string() << ": the capture's name '" << stem
                                                         << "' cannot name its output files (empty, '.', '..' or a "
                                                            "path); rename the file");
  return stem;
}

fs::path CameraFileBeside(const fs::path& input) {
  const std::string extension = input.extension().string();
  if (extension == ".pcd" || extension == ".ply" || extension == ".json") return {};
  return input.parent_path() / (CaptureName(input) + "_camera.json");
}

Capture LoadCapture(const fs::path& input, const fs::path& camera_file) {
  NGDF_CHECK_INPUT(fs::exists(input), input.string() << ": no such capture");
  if (input.extension() == ".json") return LoadViews(input);
  Capture capture;
  capture.source = input.string();
  const std::string extension = input.extension().string();
  if (extension == ".pcd" || extension == ".ply") {
    capture.camera_points = LoadPointCloud(input).points;
    NGDF_CHECK_INPUT(capture.camera_points.rows() > 0, input.string() << ": the cloud has no points");
    return capture;
  }
  fs::path camera = camera_file;
  if (camera.empty()) {
    camera = CameraFileBeside(input);
    NGDF_CHECK_INPUT(fs::exists(camera), input.string() << ": a depth image needs its intrinsics: pass --intrinsics "
                                                           "CAMERA.json (none at "
                                                        << camera.string() << ")");
  }
  capture.camera = ReadCameraFile(camera);
  const CapturedDepth depth = LoadDepthImage(input, capture.camera);
  capture.camera_points = BackProject(depth, capture.camera, &capture.pixels);
  capture.has_image = true;
  return capture;
}

Perception Perceive(const Capture& capture, const PerceiveOptions& o) {
  if (const std::string m = o.Check(); !m.empty()) throw InputError(capture.source + ": " + m);
  Perception p;
  auto clock = Clock::now();
  p.segmentation = SegmentObject(capture.camera_points, o.segment, capture.source);
  p.seconds_segment = SecondsSince(clock);
  clock = Clock::now();
  if (o.base_from_camera.empty()) {
    const Eigen::Vector3d mean = p.segmentation.object.colwise().mean().transpose().cast<double>();
    p.base_from_camera = PlaceCamera(p.segmentation.summary.plane, mean, o.camera_yaw_deg * M_PI / 180,
                                     Eigen::Vector3d(o.object_position.data()));
  } else {
    p.base_from_camera = IsometryFromRowMajor(o.base_from_camera.data());
  }
  p.sample = SampleCloud(p.segmentation.object, p.base_from_camera, int(o.segment.sample_points), uint64_t(o.seed));
  p.seconds_sample = SecondsSince(clock);
  clock = Clock::now();
  PointsF viewpoints;
  if (capture.viewpoints.rows() > 0) {
    viewpoints.resize(p.segmentation.object.rows(), 3);
    for (size_t i = 0; i < p.segmentation.object_indices.size(); ++i)
      viewpoints.row(Eigen::Index(i)) = capture.viewpoints.row(p.segmentation.object_indices[i]);
  }
  p.surface = ReconstructSurface(p.segmentation.object, o.surface, &p.surface_summary,
                                 viewpoints.rows() > 0 ? &viewpoints : nullptr);
  p.seconds_surface = SecondsSince(clock);
  return p;
}

void WritePerception(const fs::path& dir, const Capture& capture, const Perception& p) {
  fs::create_directories(dir);
  CommitFileAtomic(dir / "object.pcd", [&](const fs::path& t) { SavePcd(p.segmentation.object, t); });
  CloudsRecord record;
  record.object_id = fs::path(capture.source).stem().string();
  record.source = fs::absolute(capture.source).string();
  CameraModel camera;
  camera.width = capture.camera.cols;
  camera.height = capture.camera.rows;
  camera.fx = capture.camera.fx;
  camera.fy = capture.camera.fy;
  camera.cx = capture.camera.cx;
  camera.cy = capture.camera.cy;
  camera.near_m = capture.camera_points.col(2).minCoeff();
  camera.far_m = capture.camera_points.col(2).maxCoeff();
  camera.world_from_camera = p.base_from_camera;
  record.cameras.push_back(camera);
  record.samples.push_back(p.sample);
  CommitFileAtomic(dir / "cloud.h5", [&](const fs::path& t) { WriteCloudsFile(t, record); });
  CommitFileAtomic(dir / "surface.obj", [&](const fs::path& t) { SaveMeshObj(p.surface, t); });
  if (capture.has_image) DrawSteps(dir / "perceive.png", capture, p);
}

namespace {

nlohmann::json Report(const Capture& capture, const nlohmann::json& options, const Perception& p, const SdfGrid& sdf) {
  const SegmentSummary& s = p.segmentation.summary;
  return {{"source", std::filesystem::absolute(capture.source).string()},
          {"options", options},
          {"segmentation",
           {{"input_points", s.input_points},
            {"cropped_points", s.cropped_points},
            {"plane_inliers", s.plane_inliers},
            {"voxel_points", s.voxel_points},
            {"above_plane", s.above_plane},
            {"outliers", s.outliers},
            {"cluster_sizes", s.cluster_sizes},
            {"kept_cluster", s.kept_cluster},
            {"object_points", s.object_points},
            {"plane", {s.plane[0], s.plane[1], s.plane[2], s.plane[3]}}}},
          {"surface",
           {{"vertices", p.surface_summary.vertices},
            {"faces", p.surface_summary.faces},
            {"unsupported_vertices", p.surface_summary.unsupported_vertices},
            {"sdf_cells", {sdf.cells.x(), sdf.cells.y(), sdf.cells.z()}},
            {"sdf_delta_m", sdf.delta}}}};
}

}  // namespace

nlohmann::json PerceiveInto(const std::filesystem::path& dir, const Capture& capture, const PerceiveOptions& options,
                            const nlohmann::json& options_json, bool timings_in_file, Perception* out) {
  Perception local;
  Perception& p = out ? *out : local;
  p = Perceive(capture, options);
  auto clock = Clock::now();
  const SdfGrid sdf = BuildSdf(p.surface);
  const double sdf_seconds = SecondsSince(clock);
  clock = Clock::now();
  WritePerception(dir, capture, p);
  CommitFileAtomic(dir / "sdf.h5", [&](const std::filesystem::path& t) { WriteSdfFile(t, sdf); });
  nlohmann::json report = Report(capture, options_json, p, sdf);
  const nlohmann::json seconds = {{"segment", p.seconds_segment},
                                  {"sample", p.seconds_sample},
                                  {"surface", p.seconds_surface},
                                  {"sdf", sdf_seconds},
                                  {"write", SecondsSince(clock)}};
  if (timings_in_file) report["seconds"] = seconds;
  CommitFileAtomic(dir / "perceive.json",
                   [&](const std::filesystem::path& t) { std::ofstream(t) << std::setw(2) << report << "\n"; });
  report["seconds"] = seconds;
  return report;
}

}  // namespace ngdf
