#include "viz/reach_picture.h"

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/atomic_file.h"
#include "core/error.h"

namespace ngdf {

ReachPicture ReachPictureOf(const std::string& title, const TriangleMesh& object_mesh, const CloudSample& cloud,
                            std::vector<std::vector<Eigen::Vector4d>> spheres, bool success) {
  ReachPicture picture;
  picture.title = title;
  picture.mesh = object_mesh;
  for (int64_t i = 0; i < picture.mesh.num_vertices(); ++i)
    picture.mesh.vertices.row(i) =
        (cloud.world_from_object * Eigen::Vector3d(picture.mesh.vertices.row(i))).transpose();
  for (int64_t i = 0; i < cloud.points.rows(); ++i)
    picture.cloud.push_back(cloud.cloud_mean + cloud.points.row(i).cast<double>().transpose());
  picture.spheres = std::move(spheres);
  picture.success = success;
  return picture;
}

void WriteReachPicturePng(const std::filesystem::path& path, const ReachPicture& picture) {
  const int panel = 420, header = 50;
  cv::Mat image(panel + header, 2 * panel, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::putText(image, picture.title, {10, 20}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(image, "arm spheres: early light, late dark, last green (holds) / red; cloud: blue; object: grey",
              {10, 40}, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(90, 90, 90), 1, cv::LINE_AA);
  // One scale for both views: the robot's reach around (0.35, 0, 0.45).
  const Eigen::Vector3d centre(0.35, 0.0, 0.45);
  const double pixels_per_m = panel / 1.1;
  struct View {
    const char* name;
    int horizontal, vertical;
  };
  const View views[2] = {{"front (x right, z up)", 0, 2}, {"top (x right, y up)", 0, 1}};
  for (int k = 0; k < 2; ++k) {
    const View& view = views[k];
    cv::Mat canvas = image(cv::Rect(k * panel, header, panel, panel));
    auto project = [&](const Eigen::Vector3d& p) {
      return cv::Point(panel / 2 + int(std::lround((p[view.horizontal] - centre[view.horizontal]) * pixels_per_m)),
                       panel / 2 - int(std::lround((p[view.vertical] - centre[view.vertical]) * pixels_per_m)));
    };
    cv::putText(canvas, view.name, {10, 18}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(90, 90, 90), 1, cv::LINE_AA);
    for (int64_t f = 0; f < picture.mesh.num_faces(); ++f) {
      cv::Point triangle[3];
      for (int c = 0; c < 3; ++c) triangle[c] = project(picture.mesh.vertices.row(picture.mesh.faces(f, c)));
      cv::fillConvexPoly(canvas, triangle, 3, cv::Scalar(170, 170, 170), cv::LINE_AA);
    }
    for (const Eigen::Vector3d& p : picture.cloud) cv::circle(canvas, project(p), 1, cv::Scalar(200, 110, 30), -1);
    const size_t n = picture.spheres.size();
    for (size_t w = 0; w < n; ++w) {
      const int shade = n > 1 ? int(210 - 150 * double(w) / double(n - 1)) : 60;
      cv::Scalar color(shade, shade, shade);
      if (w + 1 == n) color = picture.success ? cv::Scalar(40, 160, 40) : cv::Scalar(40, 40, 220);
      for (const Eigen::Vector4d& s : picture.spheres[w])
        cv::circle(canvas, project(s.head<3>()), std::max(1, int(std::lround(s[3] * pixels_per_m))), color, 1,
                   cv::LINE_AA);
    }
    if (k > 0) cv::line(image, {panel, header}, {panel, header + panel}, cv::Scalar(200, 200, 200), 1);
  }
  std::vector<uchar> png;
  NGDF_CHECK(cv::imencode(".png", image, png), "PNG encoding failed for " << path);
  WriteFileAtomic(path, std::string(png.begin(), png.end()));
}

}  // namespace ngdf
