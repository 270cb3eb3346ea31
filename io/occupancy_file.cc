#include "io/occupancy_file.h"

#include "core/error.h"
#include "io/hdf5_file.h"
#include "io/schema.h"

namespace ngdf {

void WriteOccupancyFile(const std::filesystem::path& path, const OccupancyRecord& r) {
  H5File file = CreateSchemaFile(path, kOccupancySchema, kOccupancySchemaVersion);
  file.SetAttribute("", "object_id", r.object_id);
  const uint64_t n = static_cast<uint64_t>(r.count());
  file.Write<float>("occupancy/points", r.points, {n, 3});
  file.Write<int8_t>("occupancy/inside", r.inside, {n});
  file.Write<float>("occupancy/winding_number", r.winding_number, {n});
}

OccupancyRecord ReadOccupancyFile(const std::filesystem::path& path) {
  NGDF_CHECK_INPUT(std::filesystem::exists(path), path.string() << ": no such occupancy file");
  const H5File file = OpenSchemaFile(path, kOccupancySchema, kOccupancySchemaVersion);
  OccupancyRecord r;
  r.object_id = file.GetStringAttribute("", "object_id");
  Shape shape;
  r.points = file.Read<float>("occupancy/points", &shape);
  NGDF_CHECK_INPUT(shape.size() == 2 && shape[1] == 3, path.string() << ": occupancy/points must be (P, 3)");
  r.inside = file.Read<int8_t>("occupancy/inside");
  r.winding_number = file.Read<float>("occupancy/winding_number");
  NGDF_CHECK_INPUT(r.inside.size() == shape[0] && r.winding_number.size() == shape[0],
                   path.string() << ": occupancy datasets disagree in length");
  return r;
}

}  // namespace ngdf
