// Line plots for logs (training curves), drawn with OpenCV (private to this module).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace ngdf {

struct PlotSeries {
  std::string label;
  std::vector<double> x, y;  // points with y <= 0 are skipped (log scale)
};

// A PNG with the series against a shared x axis and a logarithmic y axis.
void WriteLogPlotPng(const std::filesystem::path& path, const std::string& title, const std::string& x_label,
                     const std::vector<PlotSeries>& series);

}  // namespace ngdf
