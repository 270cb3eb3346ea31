#include "perception/depth_image.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "core/atomic_file.h"
#include "core/error.h"

namespace ngdf {
namespace {

namespace fs = std::filesystem;

double Number(const nlohmann::json& value, const fs::path& path, const std::string& key) {
  NGDF_CHECK_INPUT(value.is_number() && std::isfinite(value.get<double>()),
                   path.string() << ": '" << key << "' must be a finite number, not " << value.dump());
  return value.get<double>();
}

// The value of `key` in a .npy header dict ({'descr': '<f4', 'fortran_order': False, 'shape': (480, 640), }).
std::string HeaderValue(const std::string& header, const std::string& key, const fs::path& path) {
  const size_t at = header.find("'" + key + "'");
  NGDF_CHECK_INPUT(at != std::string::npos, path.string() << ": the .npy header has no '" << key << "': " << header);
  size_t begin = header.find(':', at);
  NGDF_CHECK_INPUT(begin != std::string::npos, path.string() << ": the .npy header is not a dict: " << header);
  ++begin;
  while (begin < header.size() && header[begin] == ' ') ++begin;
  const size_t end = header[begin] == '(' ? header.find(')', begin) + 1 : header.find_first_of(",}", begin);
  NGDF_CHECK_INPUT(end != std::string::npos && end > begin, path.string()
                                                                << ": cannot read '" << key << "' of " << header);
  return header.substr(begin, end - begin);
}

std::vector<int64_t> ParseShape(const std::string& text, const fs::path& path) {
  std::vector<int64_t> shape;
  NGDF_CHECK_INPUT(!text.empty() && text[0] == '(',
                   path.string() << ": the .npy header's shape must be a tuple (rows, cols), not " << text);
  for (size_t i = 1; i < text.size();) {
    while (i < text.size() && (text[i] == ' ' || text[i] == ',')) ++i;
    if (i >= text.size() || text[i] == ')') break;
    int64_t value = 0;
    const auto [next, error] = std::from_chars(text.data() + i, text.data() + text.size(), value);
    NGDF_CHECK_INPUT(error == std::errc() && shape.size() < 8,
                     path.string() << ": the .npy header's shape " << text << " is not a tuple of integers");
    shape.push_back(value);
    i = size_t(next - text.data());
  }
  NGDF_CHECK_INPUT(shape.size() == 2 && shape[0] > 0 && shape[1] > 0 && shape[0] <= 100000 && shape[1] <= 100000,
                   path.string() << ": a depth image must be a 2-D array (rows, cols), not shape " << text);
  return shape;
}

template <typename T>
void Convert(const char* data, int64_t rows, int64_t cols, bool fortran, double scale, CapturedDepth* image) {
  for (int64_t r = 0; r < rows; ++r)
    for (int64_t c = 0; c < cols; ++c) {
      T value;
      std::memcpy(&value, data + sizeof(T) * size_t(fortran ? c * rows + r : r * cols + c), sizeof(T));
      image->metres[size_t(r * cols + c)] = static_cast<float>(static_cast<double>(value) * scale);
    }
}

CapturedDepth LoadNpy(const fs::path& path, double integer_scale) {
  const std::string bytes = ReadFileToString(path);
  NGDF_CHECK_INPUT(bytes.size() >= 10 && bytes.compare(0, 6, "\x93NUMPY") == 0,
                   path.string() << ": not a .npy file (no \\x93NUMPY magic)");
  const int major = static_cast<unsigned char>(bytes[6]);
  const size_t length_bytes = major == 1 ? 2 : 4;
  NGDF_CHECK_INPUT(major >= 1 && major <= 3 && bytes.size() >= 8 + length_bytes,
                   path.string() << ": .npy version " << major << " is not 1, 2 or 3");
  size_t header_length = 0;
  for (size_t i = 0; i < length_bytes; ++i)
    header_length |= size_t(static_cast<unsigned char>(bytes[8 + i])) << (8 * i);
  const size_t data_offset = 8 + length_bytes + header_length;
  NGDF_CHECK_INPUT(data_offset <= bytes.size(), path.string() << ": the .npy header runs past the end of the file");
  const std::string header = bytes.substr(8 + length_bytes, header_length);
  std::string descr = HeaderValue(header, "descr", path);
  descr.erase(std::remove(descr.begin(), descr.end(), '\''), descr.end());
  const bool fortran = HeaderValue(header, "fortran_order", path) == "True";
  const std::vector<int64_t> shape = ParseShape(HeaderValue(header, "shape", path), path);
  const size_t item = descr == "<f4" ? 4 : descr == "<f8" ? 8 : descr == "<u2" ? 2 : 0;
  NGDF_CHECK_INPUT(item > 0, path.string() << ": depth must be float32, float64 (metres) or uint16 (scaled), "
                                              "little-endian ('<f4', '<f8', '<u2'), not '"
                                           << descr << "'");
  const size_t expected = size_t(shape[0] * shape[1]) * item;
  NGDF_CHECK_INPUT(bytes.size() - data_offset == expected,
                   path.string() << ": shape (" << shape[0] << ", " << shape[1] << ") of " << descr << " needs "
                                 << expected << " bytes of data, the file has " << bytes.size() - data_offset);
  CapturedDepth image;
  image.rows = int(shape[0]);
  image.cols = int(shape[1]);
  image.metres.resize(size_t(shape[0] * shape[1]));
  const char* data = bytes.data() + data_offset;
  if (descr == "<f4") Convert<float>(data, shape[0], shape[1], fortran, 1.0, &image);
  if (descr == "<f8") Convert<double>(data, shape[0], shape[1], fortran, 1.0, &image);
  if (descr == "<u2") Convert<uint16_t>(data, shape[0], shape[1], fortran, integer_scale, &image);
  return image;
}

CapturedDepth LoadPng(const fs::path& path, double integer_scale) {
  const cv::Mat png = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  NGDF_CHECK_INPUT(!png.empty(), path.string() << ": cannot read it as an image");
  NGDF_CHECK_INPUT(png.type() == CV_16UC1, path.string() << ": a depth PNG must be 16-bit single channel (millimetres "
                                                            "times the scale), this one has "
                                                         << png.channels() << " channel(s) of "
                                                         << (png.depth() == CV_8U ? "8" : "other") << " bits");
  CapturedDepth image;
  image.rows = png.rows;
  image.cols = png.cols;
  image.metres.resize(size_t(png.rows) * size_t(png.cols));
  for (int r = 0; r < png.rows; ++r)
    for (int c = 0; c < png.cols; ++c)
      image.metres[size_t(r) * size_t(png.cols) + size_t(c)] =
          static_cast<float>(double(png.at<uint16_t>(r, c)) * integer_scale);
  return image;
}

}  // namespace

CameraIntrinsics ReadCameraFile(const fs::path& path) {
  nlohmann::json json;
  try {
    json = nlohmann::json::parse(ReadFileToString(path));
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path.string() + ": not valid JSON (" + e.what() + ")");
  }
  NGDF_CHECK_INPUT(json.is_object(), path.string() << ": a camera file is a JSON object");
  const nlohmann::json& k = json.value("intrinsics_matrix", nlohmann::json());
  NGDF_CHECK_INPUT(
      k.is_array() && k.size() == 3 && k[0].is_array() && k[0].size() == 3 && k[1].is_array() && k[1].size() == 3,
      path.string() << ": 'intrinsics_matrix' must be [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]");
  CameraIntrinsics camera;
  camera.fx = Number(k[0][0], path, "intrinsics_matrix[0][0]");
  camera.cx = Number(k[0][2], path, "intrinsics_matrix[0][2]");
  camera.fy = Number(k[1][1], path, "intrinsics_matrix[1][1]");
  camera.cy = Number(k[1][2], path, "intrinsics_matrix[1][2]");
  NGDF_CHECK_INPUT(camera.fx > 0 && camera.fy > 0, path.string() << ": the focal lengths fx, fy must be > 0");
  const nlohmann::json& shape = json.value("depth_shape", nlohmann::json());
  NGDF_CHECK_INPUT(shape.is_array() && shape.size() == 2 && shape[0].is_number_integer() &&
                       shape[1].is_number_integer() && shape[0].get<int64_t>() > 0 && shape[1].get<int64_t>() > 0,
                   path.string() << ": 'depth_shape' must be [rows, cols]");
  camera.rows = shape[0].get<int>();
  camera.cols = shape[1].get<int>();
  const std::string units = json.value("depth_units", std::string("metres"));
  NGDF_CHECK_INPUT(units == "metres" || units == "millimetres",
                   path.string() << ": 'depth_units' must be \"metres\" or \"millimetres\", not \"" << units << "\"");
  camera.depth_scale = units == "millimetres" ? 1e-3 : 1.0;
  if (json.contains("depth_scale")) camera.depth_scale = Number(json["depth_scale"], path, "depth_scale");
  NGDF_CHECK_INPUT(camera.depth_scale > 0, path.string() << ": 'depth_scale' must be > 0");
  camera.frame = json.value("frame", std::string());
  return camera;
}

int64_t CapturedDepth::ValidPixels() const {
  int64_t valid = 0;
  for (float d : metres) valid += std::isfinite(d) && d > 0;
  return valid;
}

CapturedDepth LoadDepthImage(const fs::path& path, double integer_scale) {
  NGDF_CHECK_INPUT(fs::exists(path), path.string() << ": no such depth image");
  CheckNotSpecialFile(path, "a depth image");
  const std::string extension = path.extension().string();
  CapturedDepth image;
  if (extension == ".npy")
    image = LoadNpy(path, integer_scale);
  else if (extension == ".png")
    image = LoadPng(path, integer_scale);
  else
    throw InputError(path.string() + ": a depth image is .npy or 16-bit .png, not '" + extension + "'");
  NGDF_CHECK_INPUT(image.ValidPixels() > 0,
                   path.string() << ": the depth image has no valid pixel (every value is 0 or not finite)");
  return image;
}

CapturedDepth LoadDepthImage(const fs::path& path, const CameraIntrinsics& camera) {
  CapturedDepth image = LoadDepthImage(path, camera.depth_scale);
  NGDF_CHECK_INPUT(image.rows == camera.rows && image.cols == camera.cols,
                   path.string() << ": the depth image is " << image.rows << " x " << image.cols
                                 << " (rows x cols) but its camera file says " << camera.rows << " x " << camera.cols);
  return image;
}

PointsF BackProject(const CapturedDepth& depth, const CameraIntrinsics& camera, std::vector<int64_t>* pixels) {
  PointsF points(depth.ValidPixels(), 3);
  if (pixels) pixels->clear();
  int64_t n = 0;
  for (int r = 0; r < depth.rows; ++r)
    for (int c = 0; c < depth.cols; ++c) {
      const double z = depth.at(r, c);
      if (!(std::isfinite(z) && z > 0)) continue;
      points(n, 0) = static_cast<float>((c - camera.cx) * z / camera.fx);
      points(n, 1) = static_cast<float>((r - camera.cy) * z / camera.fy);
      points(n, 2) = static_cast<float>(z);
      ++n;
      if (pixels) pixels->push_back(int64_t(r) * depth.cols + c);
    }
  return points;
}

}  // namespace ngdf
