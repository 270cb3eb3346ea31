// Point clouds to PCD (binary) and PLY (binary little-endian) for other tools.
#pragma once

#include <filesystem>

#include "core/farthest_point_sampling.h"

namespace ngdf {

void SavePcd(const PointsF& points, const std::filesystem::path& path);
void SavePly(const PointsF& points, const std::filesystem::path& path);
// Either of the above by the file's extension (.pcd or .ply).
void SavePointCloud(const PointsF& points, const std::filesystem::path& path);

}  // namespace ngdf
