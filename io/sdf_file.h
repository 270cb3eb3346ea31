// Schema "ngdf.sdf" (version 1, docs/formats.md): a signed distance grid (geometry/sdf_grid.h)
// as min_corner (3), delta, cells (3, x y z) and values (cells z, y, x: x fastest), float32, in the
// frame of the mesh it was built from.
#pragma once

#include <filesystem>

#include "geometry/sdf_grid.h"

namespace ngdf {

inline constexpr const char* kSdfSchema = "ngdf.sdf";
void WriteSdfFile(const std::filesystem::path& path, const SdfGrid& grid);
SdfGrid ReadSdfFile(const std::filesystem::path& path);

}  // namespace ngdf
