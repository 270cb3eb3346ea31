#include "viz/plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/atomic_file.h"
#include "core/error.h"

namespace ngdf {

void WriteLogPlotPng(const std::filesystem::path& path, const std::string& title, const std::string& x_label,
                     const std::vector<PlotSeries>& series) {
  const int width = 900, height = 560, left = 90, right = 30, top = 50, bottom = 70;
  cv::Mat image(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  double x_min = INFINITY, x_max = -INFINITY, y_min = INFINITY, y_max = -INFINITY;
  for (const auto& s : series)
    for (size_t i = 0; i < s.x.size(); ++i) {
      if (!(s.y[i] > 0) || !std::isfinite(s.y[i])) continue;
      x_min = std::min(x_min, s.x[i]);
      x_max = std::max(x_max, s.x[i]);
      y_min = std::min(y_min, std::log10(s.y[i]));
      y_max = std::max(y_max, std::log10(s.y[i]));
    }
  if (!(x_max > x_min)) x_max = x_min + 1, x_min = std::isfinite(x_min) ? x_min : 0;
  y_min = std::floor(std::isfinite(y_min) ? y_min : -3);
  y_max = std::ceil(std::isfinite(y_max) ? y_max : 0);
  if (y_max <= y_min) y_max = y_min + 1;
  auto px = [&](double x) { return left + static_cast<int>((x - x_min) / (x_max - x_min) * (width - left - right)); };
  auto py = [&](double log_y) {
    return top + static_cast<int>((y_max - log_y) / (y_max - y_min) * (height - top - bottom));
  };
  const cv::Scalar black(0, 0, 0), grey(220, 220, 220);
  for (double d = y_min; d <= y_max + 1e-9; d += 1) {
    cv::line(image, {left, py(d)}, {width - right, py(d)}, grey, 1);
    char text[32];
    std::snprintf(text, sizeof(text), "1e%d", static_cast<int>(d));
    cv::putText(image, text, {10, py(d) + 5}, cv::FONT_HERSHEY_SIMPLEX, 0.5, black, 1, cv::LINE_AA);
  }
  for (int k = 0; k <= 4; ++k) {
    const double x = x_min + (x_max - x_min) * k / 4.0;
    char text[32];
    std::snprintf(text, sizeof(text), "%.0f", x);
    int baseline = 0;
    const int text_width = cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, 0.5, 1, &baseline).width;
    const int x_text = std::clamp(px(x) - text_width / 2, left - text_width / 2, width - text_width - 4);
    cv::putText(image, text, {x_text, height - bottom + 22}, cv::FONT_HERSHEY_SIMPLEX, 0.5, black, 1, cv::LINE_AA);
  }
  cv::rectangle(image, {left, top}, {width - right, height - bottom}, black, 1);
  cv::putText(image, title, {left, 30}, cv::FONT_HERSHEY_SIMPLEX, 0.7, black, 1, cv::LINE_AA);
  cv::putText(image, x_label, {width / 2 - 20, height - 20}, cv::FONT_HERSHEY_SIMPLEX, 0.55, black, 1, cv::LINE_AA);
  const cv::Scalar colors[] = {{200, 90, 30}, {30, 30, 220}, {40, 160, 40}, {150, 40, 150}};
  for (size_t s = 0; s < series.size(); ++s) {
    const cv::Scalar color = colors[s % 4];
    std::vector<cv::Point> points;
    for (size_t i = 0; i < series[s].x.size(); ++i)
      if (series[s].y[i] > 0 && std::isfinite(series[s].y[i]))
        points.emplace_back(px(series[s].x[i]), py(std::log10(series[s].y[i])));
    if (points.size() > 1) cv::polylines(image, points, false, color, 2, cv::LINE_AA);
    for (const auto& p : points)
      if (points.size() < 60) cv::circle(image, p, 3, color, cv::FILLED, cv::LINE_AA);
    cv::line(image, {width - right - 170, top + 20 + 22 * static_cast<int>(s)},
             {width - right - 140, top + 20 + 22 * static_cast<int>(s)}, color, 2);
    cv::putText(image, series[s].label, {width - right - 132, top + 25 + 22 * static_cast<int>(s)},
                cv::FONT_HERSHEY_SIMPLEX, 0.5, black, 1, cv::LINE_AA);
  }
  std::vector<uchar> png;
  NGDF_CHECK(cv::imencode(".png", image, png), "PNG encoding failed for " << path);
  WriteFileAtomic(path, std::string(png.begin(), png.end()));
}

}  // namespace ngdf
