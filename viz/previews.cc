#include "viz/previews.h"

#include <algorithm>
#include <array>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/atomic_file.h"
#include "core/error.h"

namespace ngdf {

namespace {

void WritePng(const cv::Mat& image, const std::filesystem::path& png) {
  std::vector<uchar> bytes;
  if (!cv::imencode(".png", image, bytes)) throw Error("cannot encode " + png.string());
  WriteFileAtomic(png, std::string(bytes.begin(), bytes.end()));
}

const cv::Scalar kCameraColours[] = {{60, 60, 230},  {60, 200, 60},  {230, 120, 40},
                                     {40, 200, 230}, {200, 60, 200}, {200, 200, 60}};

}  // namespace

void WriteDepthPreview(const std::vector<DepthImage>& views, const std::filesystem::path& png) {
  std::vector<cv::Mat> tiles;
  for (const auto& view : views) {
    float lo = 1e9f, hi = 0.0f;
    for (float d : view.depth)
      if (d > 0) lo = std::min(lo, d), hi = std::max(hi, d);
    cv::Mat gray(view.height, view.width, CV_8UC1, cv::Scalar(0));
    for (int v = view.v0; v < view.v0 + view.window_h; ++v)
      for (int u = view.u0; u < view.u0 + view.window_w; ++u) {
        const float d = view.at(u, v);
        if (d > 0) gray.at<uchar>(v, u) = static_cast<uchar>(255 - 200 * (d - lo) / std::max(1e-6f, hi - lo));
      }
    cv::Mat colour;
    cv::applyColorMap(gray, colour, cv::COLORMAP_VIRIDIS);
    colour.setTo(cv::Scalar(0, 0, 0), gray == 0);
    cv::rectangle(colour, cv::Rect(0, 0, view.width, view.height), cv::Scalar(90, 90, 90));
    tiles.push_back(colour);
  }
  cv::Mat row;
  cv::hconcat(tiles, row);
  WritePng(row, png);
}

void WriteCloudPreview(const PointsF& points, const std::vector<int8_t>& camera_index,
                       const std::filesystem::path& png) {
  const int size = 400;
  const float extent = std::max(1e-3f, points.cwiseAbs().maxCoeff()) * 1.1f;
  const int axes[3][2] = {{0, 1}, {0, 2}, {1, 2}};
  std::vector<cv::Mat> tiles;
  for (const auto& axis : axes) {
    cv::Mat tile(size, size, CV_8UC3, cv::Scalar(255, 255, 255));
    for (int64_t i = 0; i < points.rows(); ++i) {
      const int u = int((points(i, axis[0]) / extent * 0.5f + 0.5f) * (size - 1));
      const int v = int((0.5f - points(i, axis[1]) / extent * 0.5f) * (size - 1));
      const int camera = camera_index.empty() ? 0 : camera_index[size_t(i)] % 6;
      cv::circle(tile, cv::Point(u, v), 1, kCameraColours[camera], cv::FILLED);
    }
    cv::rectangle(tile, cv::Rect(0, 0, size, size), cv::Scalar(150, 150, 150));
    tiles.push_back(tile);
  }
  cv::Mat row;
  cv::hconcat(tiles, row);
  WritePng(row, png);
}

void WriteGraspPreview(const TriangleMesh& mesh, const std::vector<Eigen::Isometry3d>& object_from_grasp,
                       const std::vector<int8_t>& success, const std::filesystem::path& png) {
  const int size = 500;
  const FrankaHand& hand = DefaultFrankaHand();
  // Fit the mesh and every hand corner.
  double extent = mesh.vertices.cwiseAbs().maxCoeff();
  std::vector<std::array<Eigen::Vector3d, 8>> boxes;
  std::vector<cv::Scalar> colours;
  for (size_t g = 0; g < object_from_grasp.size(); ++g) {
    const cv::Scalar colour =
        success.empty() ? cv::Scalar(120, 120, 120) : (success[g] ? cv::Scalar(40, 170, 40) : cv::Scalar(40, 40, 220));
    for (const Box& box : hand.CollisionBoxes(hand.max_opening)) {
      std::array<Eigen::Vector3d, 8> corners;
      for (int c = 0; c < 8; ++c) {
        const Eigen::Vector3d sign((c & 1) ? 1 : -1, (c & 2) ? 1 : -1, (c & 4) ? 1 : -1);
        corners[size_t(c)] = object_from_grasp[g] * (box.center + sign.cwiseProduct(box.half_extents));
        extent = std::max(extent, corners[size_t(c)].cwiseAbs().maxCoeff());
      }
      boxes.push_back(corners);
      colours.push_back(colour);
    }
  }
  extent *= 1.05;
  const int axes[3][3] = {{0, 1, 2}, {0, 2, 1}, {1, 2, 0}};  // image u, image v, depth
  std::vector<cv::Mat> tiles;
  for (const auto& axis : axes) {
    cv::Mat tile(size, size, CV_8UC3, cv::Scalar(255, 255, 255));
    auto project = [&](const Eigen::Vector3d& p) {
      return cv::Point(int((p[axis[0]] / extent * 0.5 + 0.5) * (size - 1)),
                       int((0.5 - p[axis[1]] / extent * 0.5) * (size - 1)));
    };
    // Faces back to front, shaded by how much they face the viewer.
    std::vector<std::pair<double, int64_t>> order;
    for (int64_t f = 0; f < mesh.num_faces(); ++f) {
      double depth = 0;
      for (int k = 0; k < 3; ++k) depth += mesh.vertices(mesh.faces(f, k), axis[2]);
      order.emplace_back(depth, f);
    }
    std::sort(order.begin(), order.end());
    const Vertices normals = FaceNormals(mesh);
    for (const auto& [depth, f] : order) {
      cv::Point points[3];
      for (int k = 0; k < 3; ++k) points[k] = project(mesh.vertices.row(mesh.faces(f, k)).transpose());
      const int shade = int(140 + 100 * std::abs(normals(f, axis[2])));
      cv::fillConvexPoly(tile, points, 3, cv::Scalar(shade, shade, shade), cv::LINE_AA);
    }
    static const int edges[12][2] = {{0, 1}, {2, 3}, {4, 5}, {6, 7}, {0, 2}, {1, 3},
                                     {4, 6}, {5, 7}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
    for (size_t b = 0; b < boxes.size(); ++b)
      for (const auto& e : edges)
        cv::line(tile, project(boxes[b][size_t(e[0])]), project(boxes[b][size_t(e[1])]), colours[b], 1, cv::LINE_AA);
    cv::rectangle(tile, cv::Rect(0, 0, size, size), cv::Scalar(150, 150, 150));
    tiles.push_back(tile);
  }
  cv::Mat row;
  cv::hconcat(tiles, row);
  WritePng(row, png);
}

}  // namespace ngdf
