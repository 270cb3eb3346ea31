#include "io/point_cloud_io.h"

#include <string>

#include "core/atomic_file.h"
#include "core/error.h"

namespace ngdf {

namespace {
std::string Body(const PointsF& points) {
  return std::string(reinterpret_cast<const char*>(points.data()), sizeof(float) * size_t(points.size()));
}
}  // namespace

void SavePcd(const PointsF& points, const std::filesystem::path& path) {
  const std::string n = std::to_string(points.rows());
  WriteFileAtomic(path,
                  "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\n"
                  "TYPE F F F\nCOUNT 1 1 1\nWIDTH " +
                      n + "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " + n + "\nDATA binary\n" + Body(points));
}

void SavePly(const PointsF& points, const std::filesystem::path& path) {
  WriteFileAtomic(path, "ply\nformat binary_little_endian 1.0\nelement vertex " + std::to_string(points.rows()) +
                            "\nproperty float x\nproperty float y\nproperty float z\nend_header\n" + Body(points));
}

void SavePointCloud(const PointsF& points, const std::filesystem::path& path) {
  const std::string extension = path.extension().string();
  if (extension == ".pcd") return SavePcd(points, path);
  if (extension == ".ply") return SavePly(points, path);
  throw InputError(path.string() + ": point cloud export needs a .pcd or .ply name");
}

}  // namespace ngdf
