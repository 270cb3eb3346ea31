#include "stages/occupancy/occupancy.h"

#include <cmath>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/hash.h"
#include "core/random.h"
#include "core/thread_pool.h"
#include "io/object_file.h"

namespace ngdf {

std::string OccupancyOptions::Check() const {
  std::ostringstream problem;
  if (points < 1 || points > 100'000'000)
    problem << "points must be in [1, 100000000] per object, got " << points;
  else if (!(padding >= 0) || !(padding <= 100))
    problem << "padding must be in [0, 100], got " << padding;
  else if (sampling != "uniform" && sampling != "jittered_grid")
    problem << "sampling must be uniform or jittered_grid, got '" << sampling << "'";
  return problem.str();
}

int64_t JitteredGridResolution(int64_t points) {
  int64_t r = std::max<int64_t>(1, int64_t(std::cbrt(double(points))));
  while (r * r * r < points) ++r;
  return r;
}

double WindingNumber(const TriangleMesh& mesh, const Eigen::Vector3d& point) {
  // Sum of the signed solid angles of the triangles seen from the point (van Oosterom and
  // Strackee), over 4 pi.
  double total = 0;
  for (int64_t f = 0; f < mesh.num_faces(); ++f) {
    const Eigen::Vector3d a = mesh.vertices.row(mesh.faces(f, 0)).transpose() - point;
    const Eigen::Vector3d b = mesh.vertices.row(mesh.faces(f, 1)).transpose() - point;
    const Eigen::Vector3d c = mesh.vertices.row(mesh.faces(f, 2)).transpose() - point;
    const double la = a.norm(), lb = b.norm(), lc = c.norm();
    const double numerator = a.dot(b.cross(c));
    const double denominator = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
    total += 2.0 * std::atan2(numerator, denominator);
  }
  return total / (4.0 * M_PI);
}

OccupancyRecord MakeOccupancy(const std::string& object_id, const TriangleMesh& mesh, const OccupancyOptions& options,
                              uint64_t seed, ThreadPool* pool, const CancellationToken* cancel) {
  NGDF_CHECK_INPUT(mesh.num_faces() > 0, object_id << ": the mesh has no faces to label occupancy against");
  const Eigen::Vector3d low = mesh.vertices.colwise().minCoeff().transpose();
  const Eigen::Vector3d high = mesh.vertices.colwise().maxCoeff().transpose();
  const Eigen::Vector3d pad = (high - low) * options.padding;
  OccupancyRecord record;
  record.object_id = object_id;
  const bool grid = options.sampling == "jittered_grid";
  const int64_t r = grid ? JitteredGridResolution(options.points) : 0;
  const size_t n = grid ? size_t(r * r * r) : static_cast<size_t>(options.points);
  record.points.resize(3 * n);
  record.inside.resize(n);
  record.winding_number.resize(n);
  Random random(MixSeed(seed, 0x6f6363));
  if (grid) {
    // Cells in a seeded random order, so the first k points (validation_points) cover the box.
    const std::vector<int64_t> order = ShuffledIndices(n, random);
    for (size_t i = 0; i < n; ++i) {
      const int64_t cell[3] = {order[i] % r, (order[i] / r) % r, order[i] / (r * r)};
      for (int k = 0; k < 3; ++k) {
        const double size = (high[k] - low[k] + 2 * pad[k]) / double(r);
        record.points[3 * i + size_t(k)] =
            static_cast<float>(low[k] - pad[k] + size * (double(cell[k]) + random.Uniform()));
      }
    }
  } else {
    for (size_t i = 0; i < n; ++i)
      for (int k = 0; k < 3; ++k)
        record.points[3 * i + size_t(k)] = static_cast<float>(random.Uniform(low[k] - pad[k], high[k] + pad[k]));
  }
  auto label = [&](int64_t i, int) {
    const size_t r = static_cast<size_t>(i);
    const Eigen::Vector3d p(record.points[3 * r], record.points[3 * r + 1], record.points[3 * r + 2]);
    const double w = WindingNumber(mesh, p);
    record.winding_number[r] = static_cast<float>(w);
    record.inside[r] = w >= 0.5;
  };
  if (pool)
    pool->ParallelFor(int64_t(n), label, cancel);
  else
    for (int64_t i = 0; i < int64_t(n); ++i) label(i, 0);
  return record;
}

nlohmann::json OccupancyStage::RunItem(const StageContext& context, const StageItem& item) {
  const ObjectRecord object = ReadObjectFile(context.UpstreamItemPath("ingest", item.id));
  const OccupancyRecord record =
      MakeOccupancy(item.id, object.mesh, options_, MixSeed(context.seed, Hasher().Add(item.id).Digest()), context.pool,
                    context.cancel);
  CommitFileAtomic(context.ItemPath(item.id),
                   [&](const std::filesystem::path& temporary) { WriteOccupancyFile(temporary, record); });
  int64_t inside = 0;
  for (int8_t v : record.inside) inside += v;
  return {{"points", record.count()},
          {"inside_fraction", std::round(1e4 * double(inside) / double(record.count())) / 1e4}};
}

std::unique_ptr<Stage> MakeOccupancyStage() { return std::make_unique<OccupancyStage>(); }

}  // namespace ngdf
