// PCD / PLY reading: round trips of what ngdf writes, the other encodings PCL and other tools
// write, a real capture, and malformed files that must end in an InputError naming the file.
#include <gtest/gtest.h>

#include <cstring>
#include <string>

#include "core/atomic_file.h"
#include "core/error.h"
#include "io/point_cloud_io.h"
#include "tests/test_util.h"

namespace ngdf {
namespace {

PointsF ThreePoints() {
  PointsF points(3, 3);
  points << 0.1f, -0.2f, 0.3f, 1.5f, 2.5f, -3.5f, 0.0f, 0.0f, 1e-3f;
  return points;
}

std::string Bytes(const void* data, size_t size) { return std::string(static_cast<const char*>(data), size); }

std::string ExpectInputError(const std::string& bytes, CloudFileFormat format) {
  try {
    ParsePointCloud(bytes, format, "cloud.x");
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("cloud.x: "), std::string::npos) << error.what();
    return error.what();
  }
  ADD_FAILURE() << "no InputError";
  return "";
}

TEST(PointCloudRead, WhatNgdfWritesReadsBackExactly) {
  const testing::ScratchDir scratch("cloud_io");
  for (const char* name : {"a.pcd", "a.ply"}) {
    SavePointCloud(ThreePoints(), scratch.path() / name);
    const LoadedCloud cloud = LoadPointCloud(scratch.path() / name);
    EXPECT_EQ(cloud.points, ThreePoints()) << name;
    EXPECT_EQ(cloud.non_finite, 0);
  }
}

TEST(PointCloudRead, AsciiPcdWithOtherFieldsAndHolesKeepsTheFinitePoints) {
  const std::string pcd =
      "# organised, with rgb and a normal count of 3\nVERSION 0.7\nFIELDS rgb x y z normal\nSIZE 4 4 4 4 4\n"
      "TYPE U F F F F\nCOUNT 1 1 1 1 3\nWIDTH 2\nHEIGHT 2\nVIEWPOINT 0 0 0 1 0 0 0\nDATA ascii\n"
      "7 0.1 -0.2 0.3 0 0 1\n7 nan nan nan 0 0 1\n\n7 1.5 2.5 -3.5 0 0 1\n7 0 0 0.001 0 0 1\n";
  const LoadedCloud cloud = ParsePointCloud(pcd, CloudFileFormat::kPcd, "cloud.x");
  EXPECT_EQ(cloud.points, ThreePoints());
  EXPECT_EQ(cloud.non_finite, 1);
}

TEST(PointCloudRead, BinaryCompressedPcdDecodesLzf) {
  // Fields stored one after another; x as one literal run, y and z (equal) as a literal run and
  // a back reference to it.
  const float x[3] = {1, 2, 3}, yz[3] = {4, 5, 6};
  std::string lzf;
  lzf += char(12 - 1) + Bytes(x, 12);
  lzf += char(12 - 1) + Bytes(yz, 12);
  // Copy 12 bytes from 12 back: length 12 = 7 + 3 + 2 -> ctrl (7 << 5) | high offset bits, then
  // the extra length 3, then the low offset bits (12 - 1).
  lzf += char(7 << 5);
  lzf += char(3);
  lzf += char(11);
  const uint32_t compressed = uint32_t(lzf.size()), uncompressed = 36;
  const std::string pcd =
      "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 3\nHEIGHT 1\n"
      "POINTS 3\nDATA binary_compressed\n" +
      Bytes(&compressed, 4) + Bytes(&uncompressed, 4) + lzf;
  const LoadedCloud cloud = ParsePointCloud(pcd, CloudFileFormat::kPcd, "cloud.x");
  PointsF expected(3, 3);
  expected << 1, 4, 4, 2, 5, 5, 3, 6, 6;
  EXPECT_EQ(cloud.points, expected);
  // A back reference before the start of the output is refused.
  std::string bad = pcd;
  bad[bad.size() - 1] = char(40);
  EXPECT_NE(ExpectInputError(bad, CloudFileFormat::kPcd).find("not valid LZF"), std::string::npos);
}

TEST(PointCloudRead, PlyAsciiAndBigEndianSkipOtherElementsAndProperties) {
  const std::string ascii =
      "ply\nformat ascii 1.0\ncomment made by hand\nelement camera 1\nproperty float fov\nelement vertex 3\n"
      "property double x\nproperty double y\nproperty uchar red\nproperty double z\nproperty list uchar int idx\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
      "60\n0.1 -0.2 9 0.3 2 1 2\n1.5 2.5 9 -3.5 0\n0 0 9 0.001 1 7\n3 0 1 2\n";
  EXPECT_EQ(ParsePointCloud(ascii, CloudFileFormat::kPly, "cloud.x").points, ThreePoints());

  std::string big =
      "ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nend_header\n";
  const PointsF points = ThreePoints();
  for (int i = 0; i < 9; ++i) {
    std::string value = Bytes(points.data() + i, 4);
    std::swap(value[0], value[3]);
    std::swap(value[1], value[2]);
    big += value;
  }
  EXPECT_EQ(ParsePointCloud(big, CloudFileFormat::kPly, "cloud.x").points, ThreePoints());
}

TEST(PointCloudRead, ARealCapturesSegmentedCloud) {
  const auto path = testing::SharedDataDir() / "real-captures" / "mustard_object.pcd";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " is not here";
  const LoadedCloud cloud = LoadPointCloud(path);
  EXPECT_EQ(cloud.points.rows() + cloud.non_finite, 24040);
  EXPECT_NEAR(cloud.points(0, 0), 0.082048f, 1e-7f);
  EXPECT_NEAR(cloud.points(0, 2), 0.4154f, 1e-7f);
}

TEST(PointCloudRead, MalformedFilesNameTheFileAndTheProblem) {
  const std::string header = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 4\nHEIGHT 1\n";
  const PointsF points = ThreePoints();
  EXPECT_NE(ExpectInputError(header + "POINTS 4\nDATA binary\n" + Bytes(points.data(), 36), CloudFileFormat::kPcd)
                .find("need 48"),
            std::string::npos);
  EXPECT_NE(ExpectInputError(header + "DATA ascii\n1 2 3\n4 5\n", CloudFileFormat::kPcd).find("has 2 values"),
            std::string::npos);
  EXPECT_NE(ExpectInputError(header + "DATA ascii\n1 2 3\n", CloudFileFormat::kPcd).find("has 1 points"),
            std::string::npos);
  EXPECT_NE(ExpectInputError("FIELDS x y\nSIZE 4 4\nTYPE F F\nWIDTH 1\nDATA ascii\n1 2\n", CloudFileFormat::kPcd)
                .find("no 'z'"),
            std::string::npos);
  EXPECT_NE(ExpectInputError(header + "POINTS 1000000000000\nDATA ascii\n", CloudFileFormat::kPcd).find("count"),
            std::string::npos);
  EXPECT_NE(ExpectInputError("FIELDS x y z\nDATA ascii\n", CloudFileFormat::kPcd).find("neither POINTS nor WIDTH"),
            std::string::npos);
  EXPECT_NE(ExpectInputError(header, CloudFileFormat::kPcd).find("before its DATA"), std::string::npos);
  EXPECT_NE(ExpectInputError("ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty float x\n"
                             "property float y\nproperty float z\nend_header\n" +
                                 Bytes(points.data(), 12),
                             CloudFileFormat::kPly)
                .find("ends before"),
            std::string::npos);
  EXPECT_NE(ExpectInputError("ply\nformat ascii 1.0\nelement face 1\nproperty list uchar int v\nend_header\n0\n",
                             CloudFileFormat::kPly)
                .find("no vertex element"),
            std::string::npos);
  EXPECT_NE(ExpectInputError("solid ascii\n", CloudFileFormat::kPly).find("not a PLY file"), std::string::npos);
  try {
    LoadPointCloud("/nonexistent/c.pcd");
    FAIL();
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("/nonexistent/c.pcd: cannot read"), std::string::npos) << error.what();
  }
}

}  // namespace
}  // namespace ngdf
