// Schema "ngdf.queries" (version 1): query poses of one object with their nearest positive
// grasp and the 6 control-point distances to it. Written by the queries stage, read by the
// trainer. Documented in docs/formats.md.
#pragma once

#include <Eigen/Geometry>
#include <filesystem>
#include <string>
#include <vector>

namespace ngdf {

inline constexpr const char* kQueriesSchema = "ngdf.queries";
inline constexpr int kQueriesSchemaVersion = 1;

struct QueriesRecord {
  std::string object_id;
  bool symmetric = true;
  double radius_m = 0.5;
  int64_t near_rows =
      0;  // the first near_rows rows were drawn near positives, the other queries uniformly (-1: not recorded)
  // The positives labelled against (object frame, wrist poses), and their index in the source.
  std::vector<Eigen::Isometry3d> positives;
  std::vector<int32_t> positive_source_index;
  // Rows: queries first, then (when included) the positives themselves at distance 0.
  std::vector<float> positions;         // (N, 3) object frame, wrist (hand base) position
  std::vector<float> quaternions;       // (N, 4) w, x, y, z, unit, w >= 0
  std::vector<int32_t> nearest;         // (N,) index into positives
  std::vector<int8_t> flipped;          // (N,) nearest is the half-turned positive
  std::vector<float> distances;         // (N, 6) per-point L1 distances (m)
  std::vector<int8_t> is_positive;      // (N,)
  std::vector<int8_t> validation;       // (N,) 1 = validation split
  std::vector<double> histogram_edges;  // mean-distance histogram of the non-positive rows
  std::vector<int64_t> histogram_counts;

  int64_t rows() const { return static_cast<int64_t>(nearest.size()); }
  // Appends row `row` of `from` (every per-row field).
  void AppendRow(const QueriesRecord& from, int64_t row);
  // Bytes one row takes in memory.
  static constexpr int64_t kRowBytes = 4 * (3 + 4 + 1 + 6) + 3;
  Eigen::Isometry3d Pose(int64_t row) const;  // as labelled (from the stored float values)
};

void WriteQueriesFile(const std::filesystem::path& path, const QueriesRecord& record);
QueriesRecord ReadQueriesFile(const std::filesystem::path& path);
// Streaming a file larger than a training run's memory budget: the header, positives and
// histogram without any row; and rows [first, first + rows) alone (row 0 of the record is row
// `first` of the file; the header fields are left empty).
QueriesRecord ReadQueriesHeader(const std::filesystem::path& path);
QueriesRecord ReadQueriesRows(const std::filesystem::path& path, int64_t first, int64_t rows);
int64_t QueriesFileRows(const std::filesystem::path& path);
// The queries/validation column alone (1 byte per row).
std::vector<int8_t> ReadQueriesValidation(const std::filesystem::path& path);

}  // namespace ngdf
