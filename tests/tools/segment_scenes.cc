// Segmentation (perception/segmentation.h, default options) on synthetic tabletop scenes with a
// depth camera's errors, against the rendered truth: each object stands upright on a 0.8 m table
// and is seen by one camera in three kinds of scene,
//   near:    0.45-0.60 m away, looking down 50-65 deg;
//   far:     0.75-0.95 m away, looking down 20-35 deg;
//   clutter: 0.50-0.80 m, 30-55 deg, with 2-3 boxes (3-8 cm) 0.22-0.35 m from the object;
// the camera's yaw uniform, the object turned about its vertical at random. The depth errors: 1 mm
// plus 0.0019 z^2 Gaussian noise (a Kinect's, Nguyen et al. 2012), 1% dropout, loss rising to 50%
// from 60 deg incidence to grazing, inverse depth quantised at 0.0027 / m (a RealSense D435).
// Prints one CSV row per scene (kind, object, points, object points, kept, precision, recall, the
// object's points lost per step of the segmentation, the error if it failed) and then the mean, the minimum and the
// count of scenes with both at least 0.95, per kind and over all. Usage: segment_scenes SEED OBJECT.h5|MESH.obj ...
// (meshes other than ngdf.object files in metres)
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/random.h"
#include "geometry/depth_render.h"
#include "io/mesh_io.h"
#include "io/object_file.h"
#include "perception/segmentation.h"
#include "tests/test_util.h"

namespace {

using namespace ngdf;

struct SceneResult {
  std::string kind, object, error;
  int64_t points = 0, object_points = 0, kept = 0;
  double precision = 0, recall = 0;
  int64_t lost[7] = {0, 0, 0, 0, 0, 0, 0};  // the object's points not kept, by PointFate
};

// The object standing on z = 0, centred on the z axis, turned by `turn` about it.
TriangleMesh Upright(TriangleMesh mesh, double turn) {
  const Eigen::Vector3d lo = mesh.vertices.colwise().minCoeff(), hi = mesh.vertices.colwise().maxCoeff();
  const Eigen::Vector3d shift(-(lo.x() + hi.x()) / 2, -(lo.y() + hi.y()) / 2, -lo.z());
  const Eigen::Matrix3d rotation = Eigen::AngleAxisd(turn, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  for (Eigen::Index i = 0; i < mesh.vertices.rows(); ++i)
    mesh.vertices.row(i) = (rotation * (Eigen::Vector3d(mesh.vertices.row(i)) + shift)).transpose();
  return mesh;
}

SceneResult RunScene(const std::string& kind, const std::string& name, const TriangleMesh& object_mesh,
                     Random& random) {
  SceneResult result;
  result.kind = kind;
  result.object = name;
  const TriangleMesh object = Upright(object_mesh, random.Uniform(0, 2 * M_PI));
  const double height = object.vertices.col(2).maxCoeff();
  TriangleMesh scene = object;
  const int64_t object_faces = scene.faces.rows();
  testing::AppendMesh(scene, testing::BoxMesh(Eigen::Vector3d(0.4, 0.4, 0.01)), {0, 0, -0.01});
  double distance = 0, pitch_deg = 0;
  if (kind == "near") {
    distance = random.Uniform(0.45, 0.60);
    pitch_deg = -random.Uniform(50, 65);
  } else if (kind == "far") {
    distance = random.Uniform(0.75, 0.95);
    pitch_deg = -random.Uniform(20, 35);
  } else {
    distance = random.Uniform(0.50, 0.80);
    pitch_deg = -random.Uniform(30, 55);
    const int boxes = 2 + int(random.UniformInt(2));
    for (int b = 0; b < boxes; ++b) {
      const Eigen::Vector3d half(random.Uniform(0.015, 0.04), random.Uniform(0.015, 0.04), random.Uniform(0.015, 0.04));
      const double angle = random.Uniform(0, 2 * M_PI), radius = random.Uniform(0.22, 0.35);
      testing::AppendMesh(scene, testing::BoxMesh(half),
                          {radius * std::cos(angle), radius * std::sin(angle), half.z()});
    }
  }
  CameraModel camera;
  camera.fx = camera.fy = 616;
  camera.cx = 320;
  camera.cy = 240;
  camera.near_m = 0.1;
  camera.world_from_camera =
      LookAtCamera(Eigen::Vector3d(0, 0, height / 2), distance, random.Uniform(0, 2 * M_PI), pitch_deg * M_PI / 180);
  DepthImage image = RenderDepth(scene, camera);
  SensorEffects effects;
  effects.depth_noise_m = 0.001;
  effects.depth_noise_per_m2 = 0.0019;
  effects.dropout = 0.01;
  effects.grazing_dropout = 0.5;
  effects.grazing_start_deg = 60;
  effects.depth_quantization_per_m2 = 0.0027;
  const std::vector<float> incidence = IncidenceCosines(image, scene, camera.world_from_camera.inverse(), camera);
  ApplySensorEffects(image, effects, random, &incidence);
  std::vector<Eigen::Vector3f> points;
  std::vector<bool> on_object;
  for (int v = image.v0; v < image.v0 + image.window_h; ++v)
    for (int u = image.u0; u < image.u0 + image.window_w; ++u) {
      const float z = image.at(u, v);
      if (z <= 0) continue;
      points.emplace_back(float((u - camera.cx) * z / camera.fx), float((v - camera.cy) * z / camera.fy), z);
      on_object.push_back(image.face_at(u, v) < object_faces);
    }
  PointsF cloud(int64_t(points.size()), 3);
  for (size_t i = 0; i < points.size(); ++i) cloud.row(int64_t(i)) = points[i].transpose();
  result.points = int64_t(points.size());
  result.object_points = std::count(on_object.begin(), on_object.end(), true);
  try {
    const Segmentation segmentation = SegmentObject(cloud, SegmentOptions{}, kind + ":" + name);
    int64_t right = 0;
    for (int32_t i : segmentation.object_indices) right += on_object[size_t(i)] ? 1 : 0;
    for (size_t i = 0; i < on_object.size(); ++i)
      if (on_object[i] && segmentation.fate[i] != PointFate::kObject) ++result.lost[int(segmentation.fate[i])];
    result.kept = int64_t(segmentation.object_indices.size());
    result.precision = result.kept ? double(right) / double(result.kept) : 0;
    result.recall = result.object_points ? double(right) / double(result.object_points) : 0;
  } catch (const InputError& error) {
    result.error = error.what();
  }
  return result;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::cerr << "usage: segment_scenes SEED OBJECT.h5|MESH.obj ...\n";
    return 2;
  }
  try {
    Random random(std::stoull(argv[1]), 0x5e9);
    std::vector<SceneResult> results;
    std::cout << "kind,object,points,object_points,kept,precision,recall,lost_cropped,lost_plane,lost_below_plane,"
                 "lost_outlier,lost_other_cluster,lost_small_cluster,error\n"
              << std::setprecision(4);
    for (int a = 2; a < argc; ++a) {
      const std::filesystem::path path = argv[a];
      const TriangleMesh mesh = path.extension() == ".h5" ? ReadObjectFile(path).mesh : LoadMesh(path).mesh;
      const std::string name =
          path.extension() == ".h5" ? path.stem().string() : path.parent_path().filename().string();
      for (const char* kind : {"near", "far", "clutter"}) {
        results.push_back(RunScene(kind, name.substr(0, 40), mesh, random));
        const SceneResult& r = results.back();
        std::string error = r.error;
        std::replace(error.begin(), error.end(), ',', ';');
        std::cout << r.kind << ',' << r.object << ',' << r.points << ',' << r.object_points << ',' << r.kept << ','
                  << r.precision << ',' << r.recall << ',';
        for (int f = 0; f < 6; ++f) std::cout << r.lost[f] << ',';
        std::cout << error << '\n';
      }
    }
    std::map<std::string, std::vector<const SceneResult*>> by_kind;
    for (const SceneResult& r : results) {
      by_kind[r.kind].push_back(&r);
      by_kind["all"].push_back(&r);
    }
    std::cout << "\n| scenes | count | precision mean / min | recall mean / min | both >= 0.95 | failed "
                 "|\n|---|---|---|---|---|---|\n";
    for (const auto& [kind, list] : by_kind) {
      double p = 0, r = 0, p_min = 1, r_min = 1;
      int good = 0, failed = 0;
      for (const SceneResult* s : list) {
        p += s->precision;
        r += s->recall;
        p_min = std::min(p_min, s->precision);
        r_min = std::min(r_min, s->recall);
        good += s->precision >= 0.95 && s->recall >= 0.95;
        failed += !s->error.empty();
      }
      std::cout << "| " << kind << " | " << list.size() << " | " << p / double(list.size()) << " / " << p_min << " | "
                << r / double(list.size()) << " / " << r_min << " | " << good << " | " << failed << " |\n";
    }
  } catch (const std::exception& e) {
    std::cerr << "segment_scenes: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
