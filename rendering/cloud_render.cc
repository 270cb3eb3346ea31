#include "rendering/cloud_render.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/error.h"
#include "core/hash.h"
#include "geometry/geometry.h"

namespace ngdf {

namespace {
double Pick(const std::vector<double>& values, size_t i) { return values.size() == 1 ? values[0] : values[i]; }
double Radians(double degrees) { return degrees * M_PI / 180.0; }
}  // namespace

std::string RenderOptions::Check() const {
  if (clouds_per_object < 1 || clouds_per_object > 100'000) return "'clouds_per_object' must be in [1, 100000]";
  if (points < 1 || points > 1'000'000) return "'points' must be in [1, 1000000]";
  // Stored as floats, 3 per point: 12 bytes per point per cloud.
  if (int64_t(clouds_per_object) * points > 500'000'000)
    return "clouds_per_object x points must be <= 5e8 (got " + std::to_string(int64_t(clouds_per_object) * points) +
           " points: about " + std::to_string(int64_t(clouds_per_object) * points * 12 / 1'000'000'000) +
           " GB per object)";
  if (object_position.size() != 3) return "'object_position' must be [x, y, z]";
  if (camera_yaws_deg.empty()) return "'camera_yaws_deg' needs at least one camera";
  const size_t n = camera_yaws_deg.size();
  if (camera_pitches_deg.size() != 1 && camera_pitches_deg.size() != n)
    return "'camera_pitches_deg' must have one value or one per camera (" + std::to_string(n) + ")";
  if (camera_distances_m.size() != 1 && camera_distances_m.size() != n)
    return "'camera_distances_m' must have one value or one per camera (" + std::to_string(n) + ")";
  if (n > 127) return "'camera_yaws_deg': at most 127 cameras";
  for (double d : camera_distances_m)
    if (!(d > 0)) return "'camera_distances_m' must be > 0";
  if (width < 1 || height < 1) return "'width' and 'height' must be >= 1";
  if (!(fx > 0) || !(fy > 0)) return "'fx' and 'fy' must be > 0";
  if (!(near_m > 0) || !(far_m > near_m)) return "need 0 < 'near_m' < 'far_m'";
  if (depth_noise_m < 0 || flying_pixel_m < 0) return "'depth_noise_m' and 'flying_pixel_m' must be >= 0";
  if (dropout < 0 || dropout >= 1) return "'dropout' must be in [0, 1)";
  if (!(depth_noise_per_m2 >= 0) || !(depth_quantization_per_m2 >= 0) || !std::isfinite(depth_noise_per_m2) ||
      !std::isfinite(depth_quantization_per_m2))
    return "'depth_noise_per_m2' and 'depth_quantization_per_m2' must be finite and >= 0";
  if (!(grazing_dropout >= 0 && grazing_dropout <= 1)) return "'grazing_dropout' must be in [0, 1]";
  if (!(grazing_start_deg >= 0 && grazing_start_deg < 90)) return "'grazing_start_deg' must be in [0, 90)";
  if (max_attempts < 1) return "'max_attempts' must be >= 1";
  if (views_per_cloud.size() != 2 || views_per_cloud[0] != std::floor(views_per_cloud[0]) ||
      views_per_cloud[1] != std::floor(views_per_cloud[1]))
    return "'views_per_cloud' must be [lo, hi], two whole numbers";
  if (!(views_per_cloud[0] == 0 && views_per_cloud[1] == 0) &&
      !(views_per_cloud[0] >= 1 && views_per_cloud[0] <= views_per_cloud[1] && views_per_cloud[1] <= double(n)))
    return "'views_per_cloud' must be [0, 0] (every camera) or [lo, hi] with 1 <= lo <= hi <= the cameras (" +
           std::to_string(n) + ")";
  if (camera_rig != "fixed" && camera_rig != "uniform")
    return "'camera_rig' must be fixed or uniform, got '" + camera_rig + "'";
  if (object_scale_range.size() != 2 || !(object_scale_range[0] > 0) ||
      !(object_scale_range[1] >= object_scale_range[0]) || !(object_scale_range[1] <= 100))
    return "'object_scale_range' must be [lo, hi] with 0 < lo <= hi <= 100";
  return "";
}

std::vector<CameraModel> RenderOptions::Cameras() const {
  std::vector<CameraModel> cameras;
  const Eigen::Vector3d target(object_position[0], object_position[1], object_position[2]);
  for (size_t i = 0; i < camera_yaws_deg.size(); ++i) {
    CameraModel cam;
    cam.width = width;
    cam.height = height;
    cam.fx = fx;
    cam.fy = fy;
    cam.cx = cx;
    cam.cy = cy;
    cam.near_m = near_m;
    cam.far_m = far_m;
    cam.world_from_camera = LookAtCamera(target, Pick(camera_distances_m, i), Radians(camera_yaws_deg[i]),
                                         Radians(Pick(camera_pitches_deg, i)));
    cameras.push_back(cam);
  }
  return cameras;
}

VisibilityCue MeasureVisibilityCue(const CloudsRecord& record) {
  VisibilityCue cue;
  if (record.samples.empty()) return cue;
  for (const auto& sample : record.samples) {
    // The object's origin is its surface centroid (ingest), so the offset of the cloud's mean
    // from it is what the views' visibility adds.
    const double up = (sample.cloud_mean - sample.world_from_object.translation()).z();
    cue.mean_up_m += up;
    cue.fraction_up += up > 0 ? 1.0 : 0.0;
  }
  cue.mean_up_m /= double(record.samples.size());
  cue.fraction_up /= double(record.samples.size());
  return cue;
}

uint64_t SampleSeed(uint64_t recipe_seed, const std::string& object_id, int sample) {
  return MixSeed(MixSeed(recipe_seed, HashBytes(object_id)), static_cast<uint64_t>(sample));
}

std::vector<DepthImage> RenderViews(const TriangleMesh& object_mesh, const Eigen::Isometry3d& world_from_object,
                                    const std::vector<CameraModel>& cameras) {
  TriangleMesh world_mesh = object_mesh;
  TransformMesh(world_mesh, world_from_object);
  std::vector<DepthImage> views;
  for (const auto& camera : cameras) views.push_back(RenderDepth(world_mesh, camera));
  return views;
}

CloudSample RenderCloudSample(const ObjectRecord& object, const RenderOptions& options,
                              const std::vector<CameraModel>& cameras, uint64_t sample_seed) {
  const Eigen::Vector3d position(options.object_position[0], options.object_position[1], options.object_position[2]);
  int best_count = 0;
  for (int attempt = 0; attempt < options.max_attempts; ++attempt) {
    Random random(sample_seed, static_cast<uint64_t>(attempt));
    const Eigen::Matrix3d rotation = options.random_rotation ? UniformRotation(random) : Eigen::Matrix3d::Identity();
    CloudSample sample;
    sample.world_from_object = MakeIsometry(rotation, position);
    // The augmentations draw from a stream of their own, so renders without them keep their bytes.
    Random augmentation(sample_seed, 0x61756700ULL + static_cast<uint64_t>(attempt));
    for (int a = 0; a < 3; ++a)
      sample.object_scale[a] = options.object_scale_range[0] == options.object_scale_range[1]
                                   ? options.object_scale_range[0]
                                   : augmentation.Uniform(options.object_scale_range[0], options.object_scale_range[1]);
    if (options.camera_rig == "uniform") sample.world_from_rig = UniformRotation(augmentation);
    // Turning the rig by R about the object is rendering the object turned by R^T before the
    // fixed rig and turning what it sees by R.
    const Eigen::Isometry3d rig = MakeIsometry(sample.world_from_rig, position - sample.world_from_rig * position);
    TriangleMesh mesh = object.mesh;
    if (sample.object_scale != Eigen::Vector3d::Ones())
      for (int64_t v = 0; v < mesh.vertices.rows(); ++v)
        mesh.vertices.row(v) = mesh.vertices.row(v).cwiseProduct(sample.object_scale.transpose());
    // The rig's cameras this sample sees through (index into `cameras`): all, or a random subset.
    std::vector<int> seen(cameras.size());
    std::iota(seen.begin(), seen.end(), 0);
    if (options.views_per_cloud[1] > 0) {
      const int lo = int(options.views_per_cloud[0]), hi = int(options.views_per_cloud[1]);
      const int count = lo + int(augmentation.UniformInt(uint64_t(hi - lo + 1)));
      for (size_t i = 0; i + 1 < seen.size(); ++i)  // Fisher-Yates, the first `count` kept
        std::swap(seen[i], seen[i + augmentation.UniformInt(uint64_t(seen.size() - i))]);
      seen.resize(size_t(count));
      std::sort(seen.begin(), seen.end());
    }
    std::vector<CameraModel> seen_cameras;
    for (int c : seen) seen_cameras.push_back(cameras[size_t(c)]);
    std::vector<DepthImage> views = RenderViews(mesh, rig.inverse() * sample.world_from_object, seen_cameras);
    std::vector<PointsF> clouds;
    int64_t total = 0;
    const SensorEffects effects = options.Effects();
    for (auto& view : views) {
      const CameraModel& camera = seen_cameras[clouds.size()];
      std::vector<float> incidence;
      if (effects.grazing_dropout > 0)
        incidence = IncidenceCosines(
            view, mesh, camera.world_from_camera.inverse() * rig.inverse() * sample.world_from_object, camera);
      ApplySensorEffects(view, effects, random, effects.grazing_dropout > 0 ? &incidence : nullptr);
      clouds.push_back(BackProject(view, camera));
      if (!sample.world_from_rig.isIdentity(0)) {
        const Eigen::Matrix3f turn = sample.world_from_rig.cast<float>();
        const Eigen::RowVector3f shift = (position - sample.world_from_rig * position).cast<float>().transpose();
        PointsF turned = (clouds.back() * turn.transpose()).rowwise() + shift;
        clouds.back() = std::move(turned);
      }
      total += clouds.back().rows();
    }
    best_count = std::max(best_count, int(total));
    if (total < options.points) continue;  // never pad: draw another orientation
    PointsF merged(total, 3);
    std::vector<int8_t> camera_of(static_cast<size_t>(total));
    int64_t row = 0;
    for (size_t c = 0; c < clouds.size(); ++c) {
      merged.middleRows(row, clouds[c].rows()) = clouds[c];
      std::fill(camera_of.begin() + row, camera_of.begin() + row + clouds[c].rows(), int8_t(seen[c]));
      row += clouds[c].rows();
    }
    const auto start = static_cast<int32_t>(random.UniformInt(static_cast<uint64_t>(total)));
    const std::vector<int32_t> chosen = FarthestPointSample(merged, options.points, start);
    PointsF sampled(options.points, 3);
    sample.camera_index.resize(chosen.size());
    for (size_t i = 0; i < chosen.size(); ++i) {
      sampled.row(long(i)) = merged.row(chosen[i]);
      sample.camera_index[i] = camera_of[size_t(chosen[i])];
    }
    sample.cloud_mean = sampled.cast<double>().colwise().mean().transpose();
    sample.points = (sampled.cast<double>().rowwise() - sample.cloud_mean.transpose()).cast<float>();
    sample.attempts = attempt + 1;
    sample.merged_points = static_cast<int>(total);
    if (options.keep_full_cloud) sample.full_cloud = std::move(merged);
    return sample;
  }
  throw InputError(object.object_id + ": the cameras saw at most " + std::to_string(best_count) + " points in " +
                   std::to_string(options.max_attempts) + " draws, fewer than stages.render.points = " +
                   std::to_string(options.points) + " (object too small or cameras too far?)");
}

}  // namespace ngdf
