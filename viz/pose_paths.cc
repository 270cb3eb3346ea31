#include "viz/pose_paths.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/atomic_file.h"
#include "core/error.h"

namespace ngdf {
namespace {

// Outline of the Franka hand in its own frame (metres): stem, palm bar, two fingers.
const std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>>& HandSegments() {
  static const std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> segments = {
      {{0, 0, 0}, {0, 0, 0.066}},
      {{-0.041, 0, 0.066}, {0.041, 0, 0.066}},
      {{-0.041, 0, 0.066}, {-0.041, 0, 0.112}},
      {{0.041, 0, 0.066}, {0.041, 0, 0.112}}};
  return segments;
}

struct View {
  int horizontal, vertical, depth;  // axes of the object frame
  const char* name;
  bool close_up;  // scaled to the mesh (with a hand's length around it) instead of the whole paths
};

}  // namespace

void WritePosePathsPng(const std::filesystem::path& path, const std::string& title, const TriangleMesh& mesh,
                       const std::vector<PosePath>& paths) {
  const int panel = 460, margin = 20, header = 56;
  const View views[3] = {{0, 2, 1, "front (x right, z up)", false},
                         {0, 1, 2, "top (x right, y up)", false},
                         {0, 2, 1, "front, close-up of the ends", true}};
  // One scale for both panels: the mesh and every path fit.
  Eigen::Vector3d low = Eigen::Vector3d::Constant(INFINITY), high = Eigen::Vector3d::Constant(-INFINITY);
  for (int64_t v = 0; v < mesh.num_vertices(); ++v) {
    low = low.cwiseMin(mesh.vertices.row(v).transpose());
    high = high.cwiseMax(mesh.vertices.row(v).transpose());
  }
  const Eigen::Vector3d mesh_low = low.allFinite() ? low : Eigen::Vector3d::Constant(-0.1);
  const Eigen::Vector3d mesh_high = high.allFinite() ? high : Eigen::Vector3d::Constant(0.1);
  for (const auto& p : paths)
    for (const auto& pose : p.object_from_wrist) {
      low = low.cwiseMin(pose.translation());
      high = high.cwiseMax(pose.translation());
    }
  if (!low.allFinite()) low.setConstant(-0.1), high.setConstant(0.1);
  cv::Mat image(panel + header, 3 * panel, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::putText(image, title, {10, 22}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(image, "path: blue; hand at the start: grey, at the end: green (holds) or red (fails)", {10, 44},
              cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(90, 90, 90), 1, cv::LINE_AA);
  for (int view_index = 0; view_index < 3; ++view_index) {
    const View& view = views[view_index];
    const int x0 = view_index * panel;
    const Eigen::Vector3d centre =
        view.close_up ? Eigen::Vector3d(0.5 * (mesh_low + mesh_high)) : Eigen::Vector3d(0.5 * (low + high));
    const double extent =
        view.close_up ? (mesh_high - mesh_low).maxCoeff() + 0.25 : std::max(0.05, (high - low).maxCoeff() * 1.15 + 0.1);
    const double pixels_per_m = (panel - 2 * margin) / extent;
    auto project = [&](const Eigen::Vector3d& p) {
      return cv::Point(panel / 2 + int(std::lround((p[view.horizontal] - centre[view.horizontal]) * pixels_per_m)),
                       panel / 2 - int(std::lround((p[view.vertical] - centre[view.vertical]) * pixels_per_m)));
    };
    // Each view draws into its own panel, so lines leaving it are clipped there.
    cv::Mat canvas = image(cv::Rect(x0, header, panel, panel));
    cv::putText(canvas, view.name, {10, 18}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(90, 90, 90), 1, cv::LINE_AA);
    // Faces far to near, shaded by how much they face the viewer.
    auto vertex = [&](int64_t f, int k) { return Eigen::Vector3d(mesh.vertices.row(mesh.faces(f, k)).transpose()); };
    std::vector<double> depth(size_t(mesh.num_faces()));
    for (int64_t f = 0; f < mesh.num_faces(); ++f)
      depth[size_t(f)] = vertex(f, 0)[view.depth] + vertex(f, 1)[view.depth] + vertex(f, 2)[view.depth];
    std::vector<int64_t> order(size_t(mesh.num_faces()));
    std::iota(order.begin(), order.end(), 0);
    // The viewer looks along -y for the front view (sees +y last) and along -z from above.
    std::sort(order.begin(), order.end(), [&](int64_t a, int64_t b) {
      return view.depth == 1 ? depth[size_t(a)] > depth[size_t(b)] : depth[size_t(a)] < depth[size_t(b)];
    });
    for (int64_t f : order) {
      const Eigen::Vector3d a = vertex(f, 0), b = vertex(f, 1), c = vertex(f, 2);
      const Eigen::Vector3d normal = (b - a).cross(c - a).normalized();
      const double facing = std::abs(normal[view.depth]);
      const int shade = 235 - int(70 * facing);
      const cv::Point triangle[3] = {project(a), project(b), project(c)};
      cv::fillConvexPoly(canvas, triangle, 3, cv::Scalar(shade, shade, shade), cv::LINE_AA);
    }
    for (const auto& p : paths) {
      if (p.object_from_wrist.empty()) continue;
      std::vector<cv::Point> line;
      for (const auto& pose : p.object_from_wrist) line.push_back(project(pose.translation()));
      cv::polylines(canvas, line, false, cv::Scalar(200, 120, 40), 1, cv::LINE_AA);
      auto draw_hand = [&](const Eigen::Isometry3d& pose, const cv::Scalar& color, int thickness) {
        for (const auto& [from, to] : HandSegments())
          cv::line(canvas, project(pose * from), project(pose * to), color, thickness, cv::LINE_AA);
      };
      if (!view.close_up) draw_hand(p.object_from_wrist.front(), cv::Scalar(160, 160, 160), 1);
      draw_hand(p.object_from_wrist.back(), p.success ? cv::Scalar(40, 160, 40) : cv::Scalar(40, 40, 220), 2);
    }
  }
  for (int k = 1; k < 3; ++k)
    cv::line(image, {k * panel, header}, {k * panel, header + panel}, cv::Scalar(200, 200, 200), 1);
  std::vector<uchar> png;
  NGDF_CHECK(cv::imencode(".png", image, png), "PNG encoding failed for " << path);
  WriteFileAtomic(path, std::string(png.begin(), png.end()));
}

}  // namespace ngdf
