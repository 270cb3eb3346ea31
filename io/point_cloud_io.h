// Point clouds to and from PCD and PLY files. Writing: PCD binary and PLY binary little-endian.
// Reading: PCD ascii, binary and binary_compressed (x, y, z of TYPE F, any other fields skipped),
// PLY ascii and binary of either byte order (the vertex element's x, y, z; other elements and
// properties skipped). Points with a non-finite coordinate (an organized cloud's holes) are
// dropped and counted.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

#include "geometry/farthest_point_sampling.h"

namespace ngdf {

void SavePcd(const PointsF& points, const std::filesystem::path& path);
void SavePly(const PointsF& points, const std::filesystem::path& path);
// Either of the above by the file's extension (.pcd or .ply).
void SavePointCloud(const PointsF& points, const std::filesystem::path& path);

inline constexpr int64_t kMaxCloudFilePoints = 100'000'000;
inline constexpr uint64_t kMaxCloudFileBytes = uint64_t{8} << 30;

struct LoadedCloud {
  PointsF points;          // metres as stored, in file order
  int64_t non_finite = 0;  // points dropped for a NaN or infinite coordinate
};

enum class CloudFileFormat { kPcd, kPly };

// Reads a .pcd or .ply file; InputError naming the file for anything malformed or too large.
LoadedCloud LoadPointCloud(const std::filesystem::path& path);
// The same from bytes in memory; `name` goes into the messages.
LoadedCloud ParsePointCloud(std::string_view bytes, CloudFileFormat format, const std::string& name);

}  // namespace ngdf
