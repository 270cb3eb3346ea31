#include "core/clouds_file.h"

#include "core/error.h"
#include "core/geometry.h"
#include "core/hdf5_file.h"
#include "core/object_file.h"

namespace ngdf {

void WriteCloudsFile(const std::filesystem::path& path, const CloudsRecord& r) {
  H5File file(path, H5File::Mode::kCreate);
  file.SetAttribute("", "schema", std::string(kCloudsSchema));
  file.SetAttribute("", "schema_version", int64_t{kCloudsSchemaVersion});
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
  if (offsets.back() > 0) {
    file.Write("clouds/full_points", full, {uint64_t(offsets.back()), 3});
    file.Write("clouds/full_offsets", offsets, {k + 1});
  }
  file.Close();
}

CloudsRecord ReadCloudsFile(const std::filesystem::path& path) {
  H5File file(path, H5File::Mode::kRead);
  CheckSchema(file, kCloudsSchema, kCloudsSchemaVersion);
  CloudsRecord r;
  r.object_id = file.GetStringAttribute("", "object_id");
  r.object_file = file.GetStringAttribute("", "object_file");
  if (file.HasAttribute("", "source")) r.source = file.GetStringAttribute("", "source");
  Shape shape;
  const auto poses = file.Read<double>("cameras/world_from_camera", &shape);
  const auto intrinsics = file.Read<double>("cameras/intrinsics");
  const auto clip = file.Read<double>("cameras/near_far");
  const auto sizes = file.Read<int32_t>("cameras/size");
  for (size_t i = 0; i < shape.at(0); ++i) {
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
  std::vector<float> full;
  std::vector<int64_t> offsets;
  if (file.Exists("clouds/full_points")) {
    full = file.Read<float>("clouds/full_points");
    offsets = file.Read<int64_t>("clouds/full_offsets");
  }
  for (size_t s = 0; s < k; ++s) {
    CloudSample sample;
    sample.points = Eigen::Map<const PointsF>(&points[3 * p * s], long(p), 3);
    sample.camera_index.assign(camera_index.begin() + long(p * s), camera_index.begin() + long(p * (s + 1)));
    sample.world_from_object = IsometryFromRowMajor(&world_from_object[16 * s]);
    sample.cloud_mean = Eigen::Vector3d(means[3 * s], means[3 * s + 1], means[3 * s + 2]);
    sample.attempts = attempts[s];
    sample.merged_points = merged[s];
    if (!offsets.empty()) {
      const int64_t begin = offsets[s], end = offsets[s + 1];
      sample.full_cloud = Eigen::Map<const PointsF>(full.data() + 3 * begin, long(end - begin), 3);
    }
    r.samples.push_back(std::move(sample));
  }
  return r;
}

}  // namespace ngdf
