#include "io/sdf_file.h"

#include <cmath>
#include <string>
#include <vector>

#include "core/error.h"
#include "io/hdf5_file.h"
#include "io/object_file.h"

namespace ngdf {

void WriteSdfFile(const std::filesystem::path& path, const SdfGrid& grid) {
  H5File file = CreateSchemaFile(path, kSdfSchema, 1);
  file.Write("min_corner", grid.min_corner.data(), {3});
  file.WriteScalar("delta", grid.delta);
  const std::vector<int32_t> cells{grid.cells.x(), grid.cells.y(), grid.cells.z()};
  file.Write("cells", cells, {3});
  file.Write("values", grid.values, {size_t(grid.cells.z()), size_t(grid.cells.y()), size_t(grid.cells.x())});
}

SdfGrid ReadSdfFile(const std::filesystem::path& path) {
  H5File file = OpenSchemaFile(path, kSdfSchema, 1);
  SdfGrid grid;
  const std::vector<double> corner = file.Read<double>("min_corner");
  const std::vector<int32_t> cells = file.Read<int32_t>("cells");
  NGDF_CHECK_INPUT(corner.size() == 3 && cells.size() == 3, path.string()
                                                                << ": min_corner and cells must hold 3 values");
  grid.min_corner = Eigen::Vector3d(corner[0], corner[1], corner[2]);
  grid.delta = file.ReadScalar<double>("delta");
  grid.cells = Eigen::Vector3i(cells[0], cells[1], cells[2]);
  NGDF_CHECK_INPUT(grid.min_corner.allFinite() && std::isfinite(grid.delta) && grid.delta > 0,
                   path.string() << ": min_corner must be finite and delta finite and > 0");
  NGDF_CHECK_INPUT(grid.cells.minCoeff() >= 2, path.string() << ": cells must be >= 2 along every axis, got "
                                                             << cells[0] << " x " << cells[1] << " x " << cells[2]);
  const uint64_t count = SaturatingProduct({uint64_t(cells[0]), uint64_t(cells[1]), uint64_t(cells[2])});
  const Shape values_shape = file.DatasetShape("values");
  uint64_t stored = 1;
  for (uint64_t d : values_shape) stored = SaturatingProduct({stored, d});
  NGDF_CHECK_INPUT(count != 0 && stored == count, path.string() << ": values must hold cells x * y * z = " << cells[0]
                                                                << " x " << cells[1] << " x " << cells[2]
                                                                << " entries, it holds " << stored);
  grid.values = file.Read<float>("values");
  return grid;
}

}  // namespace ngdf
