// Schema "ngdf.labels" (version 1): the shake-test outcome of every grasp of one object,
// written by the relabel stage. Documented in docs/formats.md.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace ngdf {

inline constexpr const char* kLabelsSchema = "ngdf.labels";
inline constexpr int kLabelsSchemaVersion = 1;

struct LabelsRecord {
  std::string object_id;
  std::string object_file;              // the ingest file tested, relative to this file's folder
  std::string grasp_source = "ingest";  // whose grasps were tested: ingest or sample_grasps
  std::vector<int8_t> success;          // (N,) 1 = held through every shake
  std::vector<int8_t> phase;            // (N,) 0 success, 1 collision, 2 closing, 3 linear, 4 rotational, 5 linear2
  std::vector<float> slip_m;            // (N,) object displacement relative to the hand after closing
  std::vector<float> opening_m;         // (N,) pad distance at the end of the test
  std::vector<int8_t> done;             // (N,) in partial files: which grasps are tested
  std::vector<int8_t> source_labels;    // (N,) FleX labels copied from the object, when present
};

// Adds attributes (e.g. the fingerprint of a partial file) on the root group.
void WriteLabelsFile(const std::filesystem::path& path, const LabelsRecord& record,
                     const std::vector<std::pair<std::string, std::string>>& attributes = {});
LabelsRecord ReadLabelsFile(const std::filesystem::path& path,
                            std::vector<std::pair<std::string, std::string>>* attributes = nullptr);

const char* PhaseName(int phase);

}  // namespace ngdf
