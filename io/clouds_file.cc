#include "io/clouds_file.h"

#include <cmath>

#include "core/error.h"
#include "geometry/geometry.h"
#include "io/hdf5_file.h"
#include "io/object_file.h"

namespace ngdf {

void WriteCloudsFile(const std::filesystem::path& path, const CloudsRecord& r) {
  H5File file = CreateSchemaFile(path, kCloudsSchema, kCloudsSchemaVersion);
  file.SetAttribute("", "object_id", r.object_id);
  file.SetAttribute("", "object_file", r.object_file);
  if (!r.source.empty()) file.SetAttribute("", "source", r.source);

  const size_t c = r.cameras.size();
  std::vector<double> poses(16 * c), intrinsics(4 * c), clip(2 * c);
  std::vector<int32_t> sizes(2 * c);
  for (size_t i = 0; i < c; ++i) {
    const CameraModel& cam = r.cameras[i];
    IsometryToRowMajor(cam.world_from_camera, &poses[16 * i]);
    intrinsics[4 * i + 0] = cam.fx;
    intrinsics[4 * i + 1] = cam.fy;
    intrinsics[4 * i + 2] = cam.cx;
    intrinsics[4 * i + 3] = cam.cy;
    clip[2 * i] = cam.near_m;
    clip[2 * i + 1] = cam.far_m;
    sizes[2 * i] = cam.width;
    sizes[2 * i + 1] = cam.height;
  }
  file.Write("cameras/world_from_camera", poses, {c, 4, 4});
  file.Write("cameras/intrinsics", intrinsics, {c, 4});
  file.Write("cameras/near_far", clip, {c, 2});
  file.Write("cameras/size", sizes, {c, 2});

  const size_t k = r.samples.size();
  const size_t p = k > 0 ? size_t(r.samples[0].points.rows()) : 0;
  std::vector<float> points(k * p * 3);
  std::vector<int8_t> camera_index(k * p);
  std::vector<double> world_from_object(16 * k), means(3 * k);
  std::vector<int32_t> attempts(k), merged(k);
  std::vector<float> full;
  std::vector<int64_t> offsets{0};
  for (size_t s = 0; s < k; ++s) {
    const CloudSample& sample = r.samples[s];
    NGDF_CHECK(size_t(sample.points.rows()) == p, "every cloud must have the same number of points");
    std::copy(sample.points.data(), sample.points.data() + 3 * p, points.begin() + long(3 * p * s));
    std::copy(sample.camera_index.begin(), sample.camera_index.end(), camera_index.begin() + long(p * s));
    IsometryToRowMajor(sample.world_from_object, &world_from_object[16 * s]);
    for (int d = 0; d < 3; ++d) means[3 * s + size_t(d)] = sample.cloud_mean[d];
    attempts[s] = sample.attempts;
    merged[s] = sample.merged_points;
    full.insert(full.end(), sample.full_cloud.data(), sample.full_cloud.data() + sample.full_cloud.size());
    offsets.push_back(offsets.back() + sample.full_cloud.rows());
  }
  file.Write("clouds/points", points, {k, p, 3});
  file.Write("clouds/camera_index", camera_index, {k, p});
  file.Write("clouds/world_from_object", world_from_object, {k, 4, 4});
  file.Write("clouds/cloud_mean", means, {k, 3});
  file.Write("clouds/attempts", attempts, {k});
  file.Write("clouds/merged_points", merged, {k});
  bool augmented = false;
  for (const auto& sample : r.samples) augmented = augmented || sample.Augmented();
  if (augmented) {  // only then, so the files of unaugmented renders keep their bytes
    std::vector<double> scales(3 * k), rigs(9 * k);
    for (size_t s = 0; s < k; ++s)
      for (int a = 0; a < 3; ++a) {
        scales[3 * s + size_t(a)] = r.samples[s].object_scale[a];
        for (int b = 0; b < 3; ++b) rigs[9 * s + size_t(3 * a + b)] = r.samples[s].world_from_rig(a, b);
      }
    file.Write("clouds/object_scale", scales, {k, 3});
    file.Write("clouds/world_from_rig", rigs, {k, 3, 3});
  }
  if (offsets.back() > 0) {
    file.Write("clouds/full_points", full, {uint64_t(offsets.back()), 3});
    file.Write("clouds/full_offsets", offsets, {k + 1});
  }
  file.Close();
}

CloudsRecord ReadCloudsFile(const std::filesystem::path& path) {
  H5File file = OpenSchemaFile(path, kCloudsSchema, kCloudsSchemaVersion);
  CloudsRecord r;
  r.object_id = file.GetStringAttribute("", "object_id");
  r.object_file = file.GetStringAttribute("", "object_file");
  if (file.HasAttribute("", "source")) r.source = file.GetStringAttribute("", "source");
  Shape shape;
  const auto poses = file.Read<double>("cameras/world_from_camera", &shape);
  const auto intrinsics = file.Read<double>("cameras/intrinsics");
  const auto clip = file.Read<double>("cameras/near_far");
  const auto sizes = file.Read<int32_t>("cameras/size");
  const size_t cameras = shape.empty() ? 0 : shape[0];
  NGDF_CHECK_INPUT(poses.size() == 16 * cameras && intrinsics.size() == 4 * cameras && clip.size() == 2 * cameras &&
                       sizes.size() == 2 * cameras,
                   path.string() << ": the cameras/ datasets must hold 16, 4, 2 and 2 values per camera (" << cameras
                                 << " cameras)");
  for (size_t i = 0; i < cameras; ++i) {
    CameraModel cam;
    cam.world_from_camera = IsometryFromRowMajor(&poses[16 * i]);
    cam.fx = intrinsics[4 * i];
    cam.fy = intrinsics[4 * i + 1];
    cam.cx = intrinsics[4 * i + 2];
    cam.cy = intrinsics[4 * i + 3];
    cam.near_m = clip[2 * i];
    cam.far_m = clip[2 * i + 1];
    cam.width = sizes[2 * i];
    cam.height = sizes[2 * i + 1];
    r.cameras.push_back(cam);
  }
  const auto points = file.Read<float>("clouds/points", &shape);
  const size_t k = shape.at(0), p = shape.at(1);
  const auto camera_index = file.Read<int8_t>("clouds/camera_index");
  const auto world_from_object = file.Read<double>("clouds/world_from_object");
  const auto means = file.Read<double>("clouds/cloud_mean");
  const auto attempts = file.Read<int32_t>("clouds/attempts");
  const auto merged = file.Read<int32_t>("clouds/merged_points");
  std::vector<double> scales, rigs;
  if (file.Exists("clouds/object_scale")) {
    Shape scale_shape, rig_shape;
    scales = file.Read<double>("clouds/object_scale", &scale_shape);
    rigs = file.Read<double>("clouds/world_from_rig", &rig_shape);
    NGDF_CHECK_INPUT(scale_shape == Shape({k, 3}) && rig_shape == Shape({k, 3, 3}),
                     path.string() << ": clouds/object_scale must be (" << k << ", 3) and clouds/world_from_rig (" << k
                                   << ", 3, 3)");
  }
  std::vector<float> full;
  std::vector<int64_t> offsets;
  if (file.Exists("clouds/full_points")) {
    full = file.Read<float>("clouds/full_points");
    offsets = file.Read<int64_t>("clouds/full_offsets");
  }
  NGDF_CHECK_INPUT(shape.size() == 3 && shape[2] == 3, path.string() << ": clouds/points must be (K, P, 3)");
  NGDF_CHECK_INPUT(k == 0 || p > 0, path.string() << ": clouds/points holds clouds of no points");
  NGDF_CHECK_INPUT(
      camera_index.size() == k * p && world_from_object.size() == 16 * k && means.size() == 3 * k &&
          attempts.size() == k && merged.size() == k,
      path.string() << ": the clouds/ datasets disagree on the number of clouds (" << k << ") or points (" << p << ")");
  for (size_t i = 0; i < points.size(); ++i)
    NGDF_CHECK_INPUT(std::isfinite(points[i]), path.string() << ": clouds/points holds a value that is not finite "
                                                             << "(cloud " << i / (3 * p) << ")");
  for (size_t s = 0; s < k; ++s) {
    CloudSample sample;
    sample.points = Eigen::Map<const PointsF>(&points[3 * p * s], long(p), 3);
    sample.camera_index.assign(camera_index.begin() + long(p * s), camera_index.begin() + long(p * (s + 1)));
    Eigen::Matrix4d placement;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) placement(r, c) = world_from_object[16 * s + size_t(4 * r + c)];
    const std::string problem = RigidTransformProblem(placement);
    NGDF_CHECK_INPUT(problem.empty(),
                     path.string() << ": clouds/world_from_object of cloud " << s << " is not rigid: " << problem);
    sample.world_from_object = IsometryFromRowMajor(&world_from_object[16 * s]);
    sample.cloud_mean = Eigen::Vector3d(means[3 * s], means[3 * s + 1], means[3 * s + 2]);
    NGDF_CHECK_INPUT(sample.cloud_mean.allFinite(), path.string()
                                                        << ": clouds/cloud_mean of cloud " << s << " is not finite");
    sample.attempts = attempts[s];
    sample.merged_points = merged[s];
    if (!scales.empty()) {
      sample.object_scale = Eigen::Vector3d(scales[3 * s], scales[3 * s + 1], scales[3 * s + 2]);
      sample.world_from_rig = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(&rigs[9 * s]);
      NGDF_CHECK_INPUT(sample.object_scale.allFinite() && sample.object_scale.minCoeff() > 0,
                       path.string() << ": clouds/object_scale of sample " << s << " must be finite and > 0");
    }
    if (!offsets.empty()) {
      const int64_t begin = offsets[s], end = offsets[s + 1];
      sample.full_cloud = Eigen::Map<const PointsF>(full.data() + 3 * begin, long(end - begin), 3);
    }
    r.samples.push_back(std::move(sample));
  }
  return r;
}

void CheckUnscaledClouds(const CloudsRecord& record, const std::filesystem::path& path) {
  for (size_t s = 0; s < record.samples.size(); ++s)
    NGDF_CHECK_INPUT(record.samples[s].object_scale == Eigen::Vector3d::Ones(),
                     path.string() << ": sample " << s << " was rendered with a scaled mesh (stages.render."
                                   << "object_scale_range); grasp fields need clouds of the unscaled object");
}

}  // namespace ngdf
