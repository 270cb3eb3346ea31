// Segments captures (NAME_depth.npy, NAME_camera.json, NAME_object.pcd in DIR) with the default
// options, or numeric KEY=VALUE overrides of them, and prints precision and recall of the kept
// points against NAME_object.pcd (5 mm).
#include <chrono>
#include <iostream>

#include "io/point_cloud_io.h"
#include "perception/depth_image.h"
#include "perception/segmentation.h"

int main(int argc, char** argv) {
  using namespace ngdf;
  if (argc < 3) {
    std::cerr << "usage: capture_probe DIR NAME...\n";
    return 2;
  }
  const std::filesystem::path dir = argv[1];
  SegmentOptions options;
  std::vector<std::string> names;
  for (int a = 2; a < argc; ++a) {
    const std::string arg = argv[a];
    const auto eq = arg.find('=');
    if (eq == std::string::npos) {
      names.push_back(arg);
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
    } visitor{set};
    options.Visit(visitor);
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
    std::cout << name << ": " << s.summary.Report() << "\n  precision " << agreement.precision << " recall "
              << agreement.recall << " (" << reference.rows() << " reference points), " << seconds << " s (crop "
              << s.summary.seconds_crop << ", plane " << s.summary.seconds_plane << ", outliers "
              << s.summary.seconds_outliers << ", clusters " << s.summary.seconds_clusters << ")\n";
  }
  return 0;
}
