#include "io/queries_file.h"

#include "core/error.h"
#include "geometry/geometry.h"
#include "io/hdf5_file.h"
#include "io/object_file.h"

namespace ngdf {

Eigen::Isometry3d QueriesRecord::Pose(int64_t row) const {
  const size_t r = static_cast<size_t>(row);
  const Eigen::Quaterniond q(quaternions[4 * r], quaternions[4 * r + 1], quaternions[4 * r + 2],
                             quaternions[4 * r + 3]);
  return MakeIsometry(MatrixFromQuaternion(q),
                      Eigen::Vector3d(positions[3 * r], positions[3 * r + 1], positions[3 * r + 2]));
}

void QueriesRecord::AppendRow(const QueriesRecord& from, int64_t row) {
  const auto r = static_cast<ptrdiff_t>(row);
  positions.insert(positions.end(), from.positions.begin() + 3 * r, from.positions.begin() + 3 * r + 3);
  quaternions.insert(quaternions.end(), from.quaternions.begin() + 4 * r, from.quaternions.begin() + 4 * r + 4);
  distances.insert(distances.end(), from.distances.begin() + 6 * r, from.distances.begin() + 6 * r + 6);
  nearest.push_back(from.nearest[size_t(r)]);
  flipped.push_back(from.flipped[size_t(r)]);
  is_positive.push_back(from.is_positive[size_t(r)]);
  validation.push_back(from.validation[size_t(r)]);
}

void WriteQueriesFile(const std::filesystem::path& path, const QueriesRecord& r) {
  H5File file = CreateSchemaFile(path, kQueriesSchema, kQueriesSchemaVersion);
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

namespace {

H5File OpenQueriesFile(const std::filesystem::path& path, QueriesRecord* r) {
  H5File file = OpenSchemaFile(path, kQueriesSchema, kQueriesSchemaVersion);
  r->object_id = file.GetStringAttribute("", "object_id");
  r->symmetric = file.GetIntAttribute("", "symmetric") != 0;
  r->radius_m = file.GetDoubleAttribute("", "radius_m");
  r->near_rows =
      file.HasAttribute("", "near_rows") ? file.GetIntAttribute("", "near_rows") : -1;  // older files: unknown
  Shape shape;
  const auto positives = file.Read<double>("positives/object_from_grasp", &shape);
  for (size_t g = 0; g < shape.at(0); ++g) r->positives.push_back(IsometryFromRowMajor(&positives[16 * g]));
  r->positive_source_index = file.Read<int32_t>("positives/source_index");
  r->histogram_edges = file.Read<double>("histogram/edges");
  r->histogram_counts = file.Read<int64_t>("histogram/counts");
  return file;
}

void CheckRows(const std::filesystem::path& path, const QueriesRecord& r) {
  const size_t n = r.nearest.size();
  if (r.positions.size() != 3 * n || r.quaternions.size() != 4 * n || r.distances.size() != 6 * n ||
      r.flipped.size() != n || r.is_positive.size() != n || r.validation.size() != n)
    throw InputError(path.string() + ": the queries/* datasets disagree on the number of rows");
}

}  // namespace

QueriesRecord ReadQueriesFile(const std::filesystem::path& path) {
  QueriesRecord r;
  const H5File file = OpenQueriesFile(path, &r);
  r.positions = file.Read<float>("queries/positions");
  r.quaternions = file.Read<float>("queries/quaternions");
  r.nearest = file.Read<int32_t>("queries/nearest");
  r.flipped = file.Read<int8_t>("queries/flipped");
  r.distances = file.Read<float>("queries/distances");
  r.is_positive = file.Read<int8_t>("queries/is_positive");
  r.validation = file.Read<int8_t>("queries/validation");
  CheckRows(path, r);
  return r;
}

QueriesRecord ReadQueriesHeader(const std::filesystem::path& path) {
  QueriesRecord r;
  OpenQueriesFile(path, &r);
  return r;
}

QueriesRecord ReadQueriesRows(const std::filesystem::path& path, int64_t first, int64_t rows) {
  H5File file = OpenSchemaFile(path, kQueriesSchema, kQueriesSchemaVersion);
  const Shape shape = file.DatasetShape("queries/nearest");
  if (first < 0 || rows < 0 || shape.size() != 1 || uint64_t(first + rows) > shape[0])
    throw InputError(path.string() + ": rows " + std::to_string(first) + ".." + std::to_string(first + rows) +
                     " are not all in its " + (shape.empty() ? "0" : std::to_string(shape[0])) + " query rows");
  const uint64_t begin = uint64_t(first), count = uint64_t(rows);
  QueriesRecord r;
  r.positions = file.ReadRows<float>("queries/positions", begin, count);
  r.quaternions = file.ReadRows<float>("queries/quaternions", begin, count);
  r.nearest = file.ReadRows<int32_t>("queries/nearest", begin, count);
  r.flipped = file.ReadRows<int8_t>("queries/flipped", begin, count);
  r.distances = file.ReadRows<float>("queries/distances", begin, count);
  r.is_positive = file.ReadRows<int8_t>("queries/is_positive", begin, count);
  r.validation = file.ReadRows<int8_t>("queries/validation", begin, count);
  CheckRows(path, r);
  return r;
}

std::vector<int8_t> ReadQueriesValidation(const std::filesystem::path& path) {
  H5File file = OpenSchemaFile(path, kQueriesSchema, kQueriesSchemaVersion);
  return file.Read<int8_t>("queries/validation");
}

int64_t QueriesFileRows(const std::filesystem::path& path) {
  H5File file = OpenSchemaFile(path, kQueriesSchema, kQueriesSchemaVersion);
  const Shape shape = file.DatasetShape("queries/nearest");
  if (shape.size() != 1) throw InputError(path.string() + ": queries/nearest is not one-dimensional");
  return int64_t(shape[0]);
}

}  // namespace ngdf
