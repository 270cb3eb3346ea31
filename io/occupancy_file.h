// Schema "ngdf.occupancy" (version 1): labelled points around one object for occupancy
// pretraining, written by the occupancy stage. Documented in docs/formats.md.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace ngdf {

inline constexpr const char* kOccupancySchema = "ngdf.occupancy";
inline constexpr int kOccupancySchemaVersion = 1;

struct OccupancyRecord {
  std::string object_id;
  std::vector<float> points;          // (P, 3) object frame (m)
  std::vector<int8_t> inside;         // (P,) 1 = inside the mesh
  std::vector<float> winding_number;  // (P,) generalised winding number (inside when >= 0.5)
  int64_t count() const { return static_cast<int64_t>(inside.size()); }
};

void WriteOccupancyFile(const std::filesystem::path& path, const OccupancyRecord& record);
OccupancyRecord ReadOccupancyFile(const std::filesystem::path& path);

}  // namespace ngdf
