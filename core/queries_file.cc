#include "core/queries_file.h"

#include "core/error.h"
#include "core/geometry.h"
#include "core/hdf5_file.h"
#include "core/object_file.h"

namespace ngdf {

Eigen::Isometry3d QueriesRecord::Pose(int64_t row) const {
  const size_t r = static_cast<size_t>(row);
  const Eigen::Quaterniond q(quaternions[4 * r], quaternions[4 * r + 1], quaternions[4 * r + 2],
                             quaternions[4 * r + 3]);
  return MakeIsometry(MatrixFromQuaternion(q),
                      Eigen::Vector3d(positions[3 * r], positions[3 * r + 1], positions[3 * r + 2]));
}

void WriteQueriesFile(const std::filesystem::path& path, const QueriesRecord& r) {
  H5File file(path, H5File::Mode::kCreate);
  file.SetAttribute("", "schema", std::string(kQueriesSchema));
  file.SetAttribute("", "schema_version", int64_t{kQueriesSchemaVersion});
  file.SetAttribute("", "object_id", r.object_id);
  file.SetAttribute("", "symmetric", int64_t{r.symmetric});
  file.SetAttribute("", "radius_m", r.radius_m);
  file.SetAttribute("", "near_rows", r.near_rows);
  std::vector<double> positives(16 * r.positives.size());
  for (size_t g = 0; g < r.positives.size(); ++g) IsometryToRowMajor(r.positives[g], &positives[16 * g]);
  file.Write("positives/object_from_grasp", positives, {r.positives.size(), 4, 4});
  file.Write("positives/source_index", r.positive_source_index, {r.positive_source_index.size()});
  const uint64_t n = static_cast<uint64_t>(r.rows());
  file.Write("queries/positions", r.positions, {n, 3});
  file.Write("queries/quaternions", r.quaternions, {n, 4});
  file.Write("queries/nearest", r.nearest, {n});
  file.Write("queries/flipped", r.flipped, {n});
  file.Write("queries/distances", r.distances, {n, 6});
  file.Write("queries/is_positive", r.is_positive, {n});
  file.Write("queries/validation", r.validation, {n});
  file.Write("histogram/edges", r.histogram_edges, {r.histogram_edges.size()});
  file.Write("histogram/counts", r.histogram_counts, {r.histogram_counts.size()});
  file.Close();
}

QueriesRecord ReadQueriesFile(const std::filesystem::path& path) {
  H5File file(path, H5File::Mode::kRead);
  CheckSchema(file, kQueriesSchema, kQueriesSchemaVersion);
  QueriesRecord r;
  r.object_id = file.GetStringAttribute("", "object_id");
  r.symmetric = file.GetIntAttribute("", "symmetric") != 0;
  r.radius_m = file.GetDoubleAttribute("", "radius_m");
  r.near_rows =
      file.HasAttribute("", "near_rows") ? file.GetIntAttribute("", "near_rows") : -1;  // older files: unknown
  Shape shape;
  const auto positives = file.Read<double>("positives/object_from_grasp", &shape);
  for (size_t g = 0; g < shape.at(0); ++g) r.positives.push_back(IsometryFromRowMajor(&positives[16 * g]));
  r.positive_source_index = file.Read<int32_t>("positives/source_index");
  r.positions = file.Read<float>("queries/positions");
  r.quaternions = file.Read<float>("queries/quaternions");
  r.nearest = file.Read<int32_t>("queries/nearest");
  r.flipped = file.Read<int8_t>("queries/flipped");
  r.distances = file.Read<float>("queries/distances");
  r.is_positive = file.Read<int8_t>("queries/is_positive");
  r.validation = file.Read<int8_t>("queries/validation");
  r.histogram_edges = file.Read<double>("histogram/edges");
  r.histogram_counts = file.Read<int64_t>("histogram/counts");
  const size_t n = r.nearest.size();
  if (r.positions.size() != 3 * n || r.quaternions.size() != 4 * n || r.distances.size() != 6 * n ||
      r.flipped.size() != n || r.is_positive.size() != n || r.validation.size() != n)
    throw InputError(path.string() + ": the queries/* datasets disagree on the number of rows");
  return r;
}

}  // namespace ngdf
