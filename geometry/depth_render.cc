#include "geometry/depth_render.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace ngdf {

Eigen::Isometry3d LookAtCamera(const Eigen::Vector3d& target, double distance, double yaw_rad, double pitch_rad) {
  const Eigen::Matrix3d turn =
      (Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch_rad, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  const Eigen::Vector3d eye = target + turn * Eigen::Vector3d(0, -distance, 0);
  const Eigen::Vector3d up = turn * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d forward = (target - eye).normalized();
  const Eigen::Vector3d right = forward.cross(up).normalized();
  const Eigen::Vector3d down = forward.cross(right);
  Eigen::Isometry3d world_from_camera = Eigen::Isometry3d::Identity();
  world_from_camera.linear().col(0) = right;
  world_from_camera.linear().col(1) = down;
  world_from_camera.linear().col(2) = forward;
  world_from_camera.translation() = eye;
  return world_from_camera;
}

DepthImage RenderDepth(const TriangleMesh& mesh, const CameraModel& cam) {
  DepthImage image;
  image.width = cam.width;
  image.height = cam.height;
  const Eigen::Isometry3d camera_from_world = cam.world_from_camera.inverse();
  const int64_t nv = mesh.num_vertices();
  std::vector<Eigen::Vector3d> projected(static_cast<size_t>(nv));  // (u, v, 1/z)
  std::vector<char> usable(static_cast<size_t>(nv));
  double umin = cam.width, umax = -1, vmin = cam.height, vmax = -1;
  for (int64_t i = 0; i < nv; ++i) {
    const Eigen::Vector3d p = camera_from_world * mesh.vertices.row(i).transpose();
    usable[size_t(i)] = p.z() > cam.near_m;
    const double inv_z = 1.0 / p.z();
    projected[size_t(i)] = Eigen::Vector3d(cam.fx * p.x() * inv_z + cam.cx, cam.fy * p.y() * inv_z + cam.cy, inv_z);
    if (usable[size_t(i)]) {
      umin = std::min(umin, projected[size_t(i)].x());
      umax = std::max(umax, projected[size_t(i)].x());
      vmin = std::min(vmin, projected[size_t(i)].y());
      vmax = std::max(vmax, projected[size_t(i)].y());
    }
  }
  image.u0 = std::max(0, int(std::ceil(umin)));
  image.v0 = std::max(0, int(std::ceil(vmin)));
  image.window_w = std::max(0, std::min(cam.width - 1, int(std::floor(umax))) - image.u0 + 1);
  image.window_h = std::max(0, std::min(cam.height - 1, int(std::floor(vmax))) - image.v0 + 1);
  const size_t pixels = size_t(image.window_w) * size_t(image.window_h);
  std::vector<double> inverse_depth(pixels, 0.0);  // 1/z, 0 = empty; larger = nearer
  image.face.assign(pixels, -1);
  const double min_inv = 1.0 / cam.far_m;
  const int u_last = image.u0 + image.window_w - 1, v_last = image.v0 + image.window_h - 1;
  for (int64_t f = 0; f < mesh.num_faces() && pixels > 0; ++f) {
    const int32_t i0 = mesh.faces(f, 0), i1 = mesh.faces(f, 1), i2 = mesh.faces(f, 2);
    if (!usable[size_t(i0)] || !usable[size_t(i1)] || !usable[size_t(i2)]) continue;
    const Eigen::Vector3d& a = projected[size_t(i0)];
    const Eigen::Vector3d& b = projected[size_t(i1)];
    const Eigen::Vector3d& c = projected[size_t(i2)];
    const double area = (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
    if (area == 0.0) continue;
    const int u0 = std::max(image.u0, int(std::ceil(std::min({a.x(), b.x(), c.x()}))));
    const int u1 = std::min(u_last, int(std::floor(std::max({a.x(), b.x(), c.x()}))));
    const int v0 = std::max(image.v0, int(std::ceil(std::min({a.y(), b.y(), c.y()}))));
    const int v1 = std::min(v_last, int(std::floor(std::max({a.y(), b.y(), c.y()}))));
    const double inv_area = 1.0 / area;
    for (int v = v0; v <= v1; ++v) {
      for (int u = u0; u <= u1; ++u) {
        // Barycentric weights from edge functions; both windings accepted.
        const double w0 = ((b.x() - u) * (c.y() - v) - (b.y() - v) * (c.x() - u)) * inv_area;
        const double w1 = ((c.x() - u) * (a.y() - v) - (c.y() - v) * (a.x() - u)) * inv_area;
        const double w2 = 1.0 - w0 - w1;
        if (w0 < 0 || w1 < 0 || w2 < 0) continue;
        // 1/z is affine in the image for a planar triangle: exact perspective-correct depth.
        const double inv_z = w0 * a.z() + w1 * b.z() + w2 * c.z();
        const size_t index = image.Index(u, v);
        if (inv_z > inverse_depth[index] && inv_z >= min_inv) {
          inverse_depth[index] = inv_z;
          image.face[index] = static_cast<int32_t>(f);
        }
      }
    }
  }
  image.depth.resize(pixels);
  for (size_t i = 0; i < pixels; ++i) image.depth[i] = inverse_depth[i] > 0 ? float(1.0 / inverse_depth[i]) : 0.0f;
  return image;
}

void ApplySensorEffects(DepthImage& image, const SensorEffects& effects, Random& random,
                        const std::vector<float>* incidence) {
  if (effects.flying_pixel_m > 0) {
    const std::vector<float> original = image.depth;
    for (int v = image.v0; v < image.v0 + image.window_h; ++v) {
      for (int u = image.u0; u < image.u0 + image.window_w; ++u) {
        const size_t index = image.Index(u, v);
        if (original[index] <= 0) continue;
        const int du[4] = {1, -1, 0, 0}, dv[4] = {0, 0, 1, -1};
        for (int n = 0; n < 4; ++n) {
          const int uu = u + du[n], vv = v + dv[n];
          if (!image.InWindow(uu, vv)) continue;
          const float other = original[image.Index(uu, vv)];
          if (other > 0 && std::abs(other - original[index]) > effects.flying_pixel_m) {
            image.depth[index] = 0;
            image.face[index] = -1;
            break;
          }
        }
      }
    }
  }
  const bool grazing = effects.grazing_dropout > 0;
  NGDF_CHECK(!grazing || (incidence && incidence->size() == image.depth.size()),
             "ApplySensorEffects: grazing_dropout needs the pixels' incidence cosines");
  if (effects.depth_noise_m <= 0 && effects.dropout <= 0 && effects.depth_noise_per_m2 <= 0 && !grazing &&
      effects.depth_quantization_per_m2 <= 0)
    return;
  const double start = effects.grazing_start_deg * M_PI / 180;
  for (size_t i = 0; i < image.depth.size(); ++i) {
    if (image.depth[i] <= 0) continue;
    // Fixed draws per valid pixel, so changing one effect does not reshuffle the other.
    const double noise = random.Normal(), drop = random.Uniform();
    const double grazing_draw = grazing ? random.Uniform() : 1.0;
    double lost = effects.dropout;
    if (grazing) {
      const double angle = std::acos(std::clamp(double((*incidence)[i]), 0.0, 1.0));
      const double rise = start < M_PI / 2 ? std::clamp((angle - start) / (M_PI / 2 - start), 0.0, 1.0) : 0.0;
      if (grazing_draw < effects.grazing_dropout * rise) lost = 1.0;
    }
    if (drop < lost) {
      image.depth[i] = 0;
      image.face[i] = -1;
      continue;
    }
    if (effects.depth_noise_per_m2 <= 0 && effects.depth_quantization_per_m2 <= 0) {
      // The constant sigma alone, in float as before the depth-dependent terms.
      image.depth[i] = std::max(0.0f, image.depth[i] + float(effects.depth_noise_m * noise));
      continue;
    }
    const double z = image.depth[i];
    double noisy = z + (effects.depth_noise_m + effects.depth_noise_per_m2 * z * z) * noise;
    if (effects.depth_quantization_per_m2 > 0 && noisy > 0) {
      // Disparity steps: 1/z rounded to multiples of c, so depth levels lie about c z^2 apart.
      const double c = effects.depth_quantization_per_m2;
      const double levels = std::round(1.0 / (noisy * c));
      noisy = levels > 0 ? 1.0 / (levels * c) : 0.0;
    }
    image.depth[i] = std::max(0.0f, float(noisy));
  }
}

bool SensorEffects::any() const {
  return depth_noise_m > 0 || dropout > 0 || flying_pixel_m > 0 || depth_noise_per_m2 > 0 || grazing_dropout > 0 ||
         depth_quantization_per_m2 > 0;
}

std::vector<float> IncidenceCosines(const DepthImage& image, const TriangleMesh& mesh,
                                    const Eigen::Isometry3d& camera_from_mesh, const CameraModel& camera) {
  std::vector<float> cosines(image.depth.size(), 0.0f);
  for (int v = image.v0; v < image.v0 + image.window_h; ++v)
    for (int u = image.u0; u < image.u0 + image.window_w; ++u) {
      const size_t index = image.Index(u, v);
      const int32_t f = image.face[index];
      if (f < 0 || f >= mesh.num_faces()) continue;
      const Eigen::Vector3d a = mesh.vertices.row(mesh.faces(f, 0)), b = mesh.vertices.row(mesh.faces(f, 1)),
                            c = mesh.vertices.row(mesh.faces(f, 2));
      const Eigen::Vector3d normal = camera_from_mesh.linear() * (b - a).cross(c - a);
      const Eigen::Vector3d ray((u - camera.cx) / camera.fx, (v - camera.cy) / camera.fy, 1.0);
      const double norms = normal.norm() * ray.norm();
      if (norms > 0) cosines[index] = float(std::abs(normal.dot(ray)) / norms);
    }
  return cosines;
}

PointsF BackProject(const DepthImage& image, const CameraModel& cam) {
  int64_t valid = 0;
  for (float d : image.depth) valid += d > 0;
  PointsF points(valid, 3);
  int64_t row = 0;
  for (int v = image.v0; v < image.v0 + image.window_h; ++v) {
    for (int u = image.u0; u < image.u0 + image.window_w; ++u) {
      const double d = image.depth[image.Index(u, v)];
      if (d <= 0) continue;
      const Eigen::Vector3d camera_point((u - cam.cx) * d / cam.fx, (v - cam.cy) * d / cam.fy, d);
      points.row(row++) = (cam.world_from_camera * camera_point).cast<float>().transpose();
    }
  }
  return points;
}

}  // namespace ngdf
