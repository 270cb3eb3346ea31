// Segments captures (NAME_depth.npy, NAME_camera.json, NAME_object.pcd in DIR) with the default
// options and prints precision and recall of the kept points against NAME_object.pcd (5 mm).
#include <chrono>
#include <iostream>

#include "core/mesh_io.h"
#include "core/point_cloud_io.h"
#include "perception/depth_image.h"
#include "perception/segmentation.h"
#include "perception/surface.h"

int main(int argc, char** argv) {
  using namespace ngdf;
  if (argc < 3) {
    std::cerr << "usage: capture_probe DIR NAME...\n";
    return 2;
  }
  const std::filesystem::path dir = argv[1];
  SegmentOptions options;
  SurfaceOptions surface;
  std::string ycb;
  std::vector<std::string> names;
  for (int a = 2; a < argc; ++a) {
    const std::string arg = argv[a];
    const auto eq = arg.find('=');
    if (eq == std::string::npos) {
      names.push_back(arg);
      continue;
    }
    if (arg.rfind("fill=", 0) == 0) {
      surface.unsupported = *FindEnum<UnsupportedFill>(arg.substr(5));
      continue;
    }
    if (arg.rfind("ycb=", 0) == 0) {
      ycb = arg.substr(4);
      continue;
    }
    const std::string key = arg.substr(0, eq);
    const double value = std::stod(arg.substr(eq + 1));
    bool known = false;
    auto set = [&](const char* k, auto& field, const char*) {
      if (key == k) {
        field = static_cast<std::decay_t<decltype(field)>>(value);
        known = true;
      }
    };
    struct Visitor {
      decltype(set)& f;
      void operator()(const char* k, double& v, const char* d) { f(k, v, d); }
      void operator()(const char* k, int64_t& v, const char* d) { f(k, v, d); }
      void operator()(const char*, std::vector<double>&, const char*) {}
      void operator()(const char*, UnsupportedFill&, const char*) {}
    } visitor{set};
    options.Visit(visitor);
    if (!known) surface.Visit(visitor);
    if (!known) {
      std::cerr << "unknown key " << key << "\n";
      return 2;
    }
  }
  for (const std::string& name : names) {
    const CameraIntrinsics camera = ReadCameraFile(dir / (name + "_camera.json"));
    const CapturedDepth depth = LoadDepthImage(dir / (name + "_depth.npy"), camera);
    const PointsF points = BackProject(depth, camera);
    const auto start = std::chrono::steady_clock::now();
    const Segmentation s = SegmentObject(points, options, name);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const PointsF reference = LoadPointCloud(dir / (name + "_object.pcd")).points;
    const PointAgreement agreement = ComparePoints(s.object, reference, 0.005);
    for (auto c : s.summary.cluster_sizes) std::cout << c << " ";
    std::cout << name << ": " << s.summary.Report() << "\n  precision " << agreement.precision << " recall "
              << agreement.recall << " (" << reference.rows() << " reference points), " << seconds << " s (crop "
              << s.summary.seconds_crop << ", plane " << s.summary.seconds_plane << ", outliers "
              << s.summary.seconds_outliers << ", clusters " << s.summary.seconds_clusters << ")\n";
    SurfaceSummary summary;
    const auto t0 = std::chrono::steady_clock::now();
    const TriangleMesh mesh = ReconstructSurface(s.object, surface, &summary);
    std::cout << "  surface: " << summary.Report() << " total "
              << std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() << " s\n";
    if (!ycb.empty() && name == "mustard") {
      TriangleMesh truth = LoadMesh(ycb).mesh;
      const MeshRegistration r = RegisterMesh(truth, s.object, s.summary.plane);
      std::cout << "  registration rms " << r.rms_m << " fitness " << r.fitness << "\n";
      for (Eigen::Index i = 0; i < truth.vertices.rows(); ++i)
        truth.vertices.row(i) = (r.camera_from_mesh * truth.vertices.row(i).transpose()).transpose();
      const PointsF recon = SampleSurface(mesh, 20000, 2), real = SampleSurface(truth, 20000, 3);
      const DistanceStats a = NearestDistanceStats(recon, real), b = NearestDistanceStats(real, recon);
      std::cout << "  reconstruction -> ycb mean " << a.mean << " p95 " << a.p95 << "; ycb -> reconstruction mean "
                << b.mean << " p95 " << b.p95 << "\n";
    }
  }
  return 0;
}
