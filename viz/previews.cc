#include "viz/previews.h"

#include <algorithm>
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

const cv::Scalar kCameraColours[] = {{60, 60, 230}, {60, 200, 60}, {230, 120, 40}, {40, 200, 230},
                                     {200, 60, 200}, {200, 200, 60}};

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

void WriteCloudPreview(const PointsF& points, const std::vector<int8_t>& camera_index, const std::filesystem::path& png) {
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

}  // namespace ngdf
