#include "perception/depth_image.h"

#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <functional>
#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "io/point_cloud_io.h"
#include "tests/test_util.h"

namespace ngdf {
namespace {

namespace fs = std::filesystem;

// A .npy file as numpy writes it (format 1.0, header padded to a multiple of 64 bytes).
void WriteNpy(const fs::path& path, const std::string& descr, const std::string& shape, bool fortran, const void* data,
              size_t bytes) {
  std::string header =
      "{'descr': '" + descr + "', 'fortran_order': " + (fortran ? "True" : "False") + ", 'shape': " + shape + ", }";
  while ((10 + header.size() + 1) % 64 != 0) header += ' ';
  header += '\n';
  std::ofstream out(path, std::ios::binary);
  out.write("\x93NUMPY\x01\x00", 8);
  const uint16_t length = uint16_t(header.size());
  out.write(reinterpret_cast<const char*>(&length), 2);
  out << header;
  out.write(static_cast<const char*>(data), std::streamsize(bytes));
}

std::string ErrorOf(const std::function<void()>& f) { return testing::InputErrorOf(f); }

TEST(DepthImageTest, ReadsNpyInBothOrdersAndScaledIntegers) {
  testing::ScratchDir dir("depth");
  const float c_order[6] = {0.5f, 0.f, 1.f, 2.f, NAN, 3.f};  // 2 x 3
  WriteNpy(dir / "c.npy", "<f4", "(2, 3)", false, c_order, sizeof c_order);
  const CapturedDepth c = LoadDepthImage(dir / "c.npy");
  ASSERT_EQ(c.rows, 2);
  ASSERT_EQ(c.cols, 3);
  EXPECT_EQ(c.at(0, 0), 0.5f);
  EXPECT_EQ(c.at(1, 2), 3.f);
  EXPECT_EQ(c.ValidPixels(), 4);
  const double fortran[6] = {1, 4, 2, 5, 3, 6};  // the 2 x 3 array [[1, 2, 3], [4, 5, 6]], column by column
  WriteNpy(dir / "f.npy", "<f8", "(2, 3)", true, fortran, sizeof fortran);
  const CapturedDepth f = LoadDepthImage(dir / "f.npy");
  EXPECT_EQ(f.at(0, 1), 2.f);
  EXPECT_EQ(f.at(1, 0), 4.f);
  const uint16_t millimetres[4] = {0, 1000, 250, 65535};
  WriteNpy(dir / "u.npy", "<u2", "(2, 2)", false, millimetres, sizeof millimetres);
  const CapturedDepth u = LoadDepthImage(dir / "u.npy", 1e-3);
  EXPECT_FLOAT_EQ(u.at(0, 1), 1.0f);
  EXPECT_FLOAT_EQ(u.at(1, 0), 0.25f);
  EXPECT_EQ(u.ValidPixels(), 3);
  // A 16-bit PNG in millimetres reads the same as the uint16 array.
  cv::Mat png(2, 2, CV_16UC1);
  std::memcpy(png.data, millimetres, sizeof millimetres);
  ASSERT_TRUE(cv::imwrite((dir / "d.png").string(), png));
  EXPECT_EQ(LoadDepthImage(dir / "d.png", 1e-3).metres, u.metres);
}

TEST(DepthImageTest, BadDepthAndCameraFilesGiveOneClearErrorEach) {
  testing::ScratchDir dir("depth_bad");
  const float values[4] = {1, 1, 1, 1};
  WriteNpy(dir / "big.npy", ">f4", "(2, 2)", false, values, sizeof values);
  EXPECT_NE(ErrorOf([&] { LoadDepthImage(dir / "big.npy"); }).find("little-endian"), std::string::npos);
  WriteNpy(dir / "short.npy", "<f4", "(2, 3)", false, values, sizeof values);
  EXPECT_NE(ErrorOf([&] { LoadDepthImage(dir / "short.npy"); }).find("needs 24 bytes of data, the file has 16"),
            std::string::npos);
  WriteNpy(dir / "cube.npy", "<f4", "(1, 2, 2)", false, values, sizeof values);
  EXPECT_NE(ErrorOf([&] { LoadDepthImage(dir / "cube.npy"); }).find("must be a 2-D array"), std::string::npos);
  const float zeros[4] = {0, 0, NAN, 0};
  WriteNpy(dir / "empty.npy", "<f4", "(2, 2)", false, zeros, sizeof zeros);
  const std::string empty = ErrorOf([&] { LoadDepthImage(dir / "empty.npy"); });
  EXPECT_NE(empty.find("empty.npy: the depth image has no valid pixel"), std::string::npos) << empty;
  std::ofstream(dir / "camera.json") << R"({"intrinsics_matrix": [[500, 0, 1], [0, 500, 1], [0, 0, 1]],
                                           "depth_shape": [4, 4], "depth_units": "metres"})";
  WriteNpy(dir / "ok.npy", "<f4", "(2, 2)", false, values, sizeof values);
  const std::string mismatch = ErrorOf([&] { LoadDepthImage(dir / "ok.npy", ReadCameraFile(dir / "camera.json")); });
  EXPECT_NE(mismatch.find("the depth image is 2 x 2 (rows x cols) but its camera file says 4 x 4"), std::string::npos)
      << mismatch;
  std::ofstream(dir / "no_k.json") << R"({"depth_shape": [4, 4]})";
  EXPECT_NE(ErrorOf([&] { ReadCameraFile(dir / "no_k.json"); }).find("'intrinsics_matrix' must be"), std::string::npos);
  std::ofstream(dir / "units.json") << R"({"intrinsics_matrix": [[1, 0, 1], [0, 1, 1], [0, 0, 1]],
                                          "depth_shape": [4, 4], "depth_units": "feet"})";
  EXPECT_NE(ErrorOf([&] { ReadCameraFile(dir / "units.json"); }).find("'depth_units' must be"), std::string::npos);
}

// The shared captures' object clouds were cut from these depth images: each of their points,
// projected with the camera file's intrinsics, lands on a pixel whose back-projection is that
// point (so the reader and the intrinsics convention agree with the capture's authors).
TEST(DepthImageTest, TheSharedCapturesObjectPointsAreBackProjectedPixels) {
  const fs::path root = testing::SharedDataDir() / "real-captures";
  if (!fs::exists(root)) GTEST_SKIP() << root << " is not here";
  for (const std::string capture : {"blue_mug", "green_bowl", "mustard"}) {
    const CameraIntrinsics camera = ReadCameraFile(root / (capture + "_camera.json"));
    const CapturedDepth depth = LoadDepthImage(root / (capture + "_depth.npy"), camera);
    std::vector<int64_t> pixels;
    const PointsF points = BackProject(depth, camera, &pixels);
    std::vector<int64_t> point_of_pixel(size_t(depth.rows) * size_t(depth.cols), -1);
    for (size_t i = 0; i < pixels.size(); ++i) point_of_pixel[size_t(pixels[i])] = int64_t(i);
    const PointsF object = LoadPointCloud(root / (capture + "_object.pcd")).points;
    // Each point sits on a pixel centre (the intrinsics and the pixel convention agree) and
    // nearly every one on a pixel whose depth is within 2 mm of it: the capture's object cloud
    // was cut from a depth 1-2 mm away from this one on some pixels, and from pixels this image
    // has no reading on for the rest (2026-12-16, within 2 mm: blue_mug 15,735 of 15,841,
    // green_bowl 19,501 of 19,620, mustard 23,984 of 24,040).
    int64_t centred = 0, within = 0;
    for (int64_t i = 0; i < object.rows(); ++i) {
      const Eigen::Vector3f p = object.row(i).transpose();
      const double u = camera.fx * p.x() / p.z() + camera.cx, v = camera.fy * p.y() / p.z() + camera.cy;
      const int col = int(std::lround(u)), row = int(std::lround(v));
      if (row < 0 || row >= depth.rows || col < 0 || col >= depth.cols) continue;
      centred += std::abs(u - col) < 0.01 && std::abs(v - row) < 0.01;
      const int64_t index = point_of_pixel[size_t(row) * size_t(depth.cols) + size_t(col)];
      within += index >= 0 && (points.row(index).transpose() - p).norm() < 2e-3f;
    }
    EXPECT_EQ(centred, object.rows()) << capture;
    EXPECT_GE(double(within), 0.98 * double(object.rows())) << capture << ": " << within << " of " << object.rows();
  }
}

}  // namespace
}  // namespace ngdf
