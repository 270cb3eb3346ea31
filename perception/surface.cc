#include "perception/surface.h"

#include <Eigen/CholmodSupport>
#include <Eigen/SparseCore>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <sstream>

#include "core/error.h"
#include "core/progress.h"
#include "core/random.h"
#include "perception/flat_points.h"
#include "perception/pcl_kernels.h"

namespace ngdf {
namespace {

using Clock = std::chrono::steady_clock;
using Sparse = Eigen::SparseMatrix<double>;

// The uniform graph Laplacian's adjacency of the mesh: each vertex's distinct neighbours.
std::vector<std::vector<int32_t>> Neighbours(const TriangleMesh& mesh) {
  std::vector<std::vector<int32_t>> adjacent(size_t(mesh.num_vertices()));
  for (Eigen::Index f = 0; f < mesh.faces.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int32_t a = mesh.faces(f, k), b = mesh.faces(f, (k + 1) % 3);
      adjacent[size_t(a)].push_back(b);
      adjacent[size_t(b)].push_back(a);
    }
  for (auto& list : adjacent) {
    std::sort(list.begin(), list.end());
    list.erase(std::unique(list.begin(), list.end()), list.end());
  }
  return adjacent;
}

// Solves the SPD system by CHOLMOD's supernodal Cholesky, three right-hand sides.
Eigen::MatrixXd CholmodSolve(const Sparse& matrix, const Eigen::MatrixXd& rhs, const std::string& what) {
  Eigen::CholmodSupernodalLLT<Sparse> solver;
  solver.compute(matrix);
  NGDF_CHECK(solver.info() == Eigen::Success, what << ": CHOLMOD could not factor the system");
  Eigen::MatrixXd x = solver.solve(rhs);
  NGDF_CHECK(solver.info() == Eigen::Success, what << ": CHOLMOD could not solve the system");
  return x;
}

// The unsupported vertices moved to the membrane spanning the supported ones: L_uu x_u = A_us x_s
// (uniform Laplacian, a 1e-6 pull to the old position so a component without a supported
// neighbour stays where it is).
void FillMembrane(TriangleMesh& mesh, const std::vector<bool>& unsupported) {
  const auto adjacent = Neighbours(mesh);
  std::vector<int32_t> slot(adjacent.size(), -1);
  int32_t n = 0;
  for (size_t v = 0; v < adjacent.size(); ++v)
    if (unsupported[v]) slot[v] = n++;
  if (n == 0) return;
  std::vector<Eigen::Triplet<double>> entries;
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(n, 3);
  constexpr double kPull = 1e-6;
  for (size_t v = 0; v < adjacent.size(); ++v) {
    if (slot[v] < 0) continue;
    entries.emplace_back(slot[v], slot[v], double(adjacent[v].size()) + kPull);
    rhs.row(slot[v]) = kPull * mesh.vertices.row(Eigen::Index(v));
    for (const int32_t w : adjacent[v])
      if (slot[size_t(w)] >= 0)
        entries.emplace_back(slot[v], slot[size_t(w)], -1.0);
      else
        rhs.row(slot[v]) += mesh.vertices.row(w);
  }
  Sparse matrix(n, n);
  matrix.setFromTriplets(entries.begin(), entries.end());
  const Eigen::MatrixXd x = CholmodSolve(matrix, rhs, "membrane fill");
  for (size_t v = 0; v < adjacent.size(); ++v)
    if (slot[v] >= 0) mesh.vertices.row(Eigen::Index(v)) = x.row(slot[v]);
}

// (I + lambda L) x = x0 over every vertex (uniform Laplacian).
void Fair(TriangleMesh& mesh, double lambda) {
  const auto adjacent = Neighbours(mesh);
  const Eigen::Index n = mesh.num_vertices();
  std::vector<Eigen::Triplet<double>> entries;
  for (size_t v = 0; v < adjacent.size(); ++v) {
    entries.emplace_back(int(v), int(v), 1.0 + lambda * double(adjacent[v].size()));
    for (const int32_t w : adjacent[v]) entries.emplace_back(int(v), w, -lambda);
  }
  Sparse matrix(n, n);
  matrix.setFromTriplets(entries.begin(), entries.end());
  mesh.vertices = CholmodSolve(matrix, mesh.vertices, "fairing");
}

void Trim(TriangleMesh& mesh, const std::vector<bool>& unsupported, SurfaceSummary* summary) {
  Faces kept(mesh.faces.rows(), 3);
  Eigen::Index k = 0;
  for (Eigen::Index f = 0; f < mesh.faces.rows(); ++f) {
    if (unsupported[size_t(mesh.faces(f, 0))] && unsupported[size_t(mesh.faces(f, 1))] &&
        unsupported[size_t(mesh.faces(f, 2))])
      continue;
    kept.row(k++) = mesh.faces.row(f);
  }
  summary->trimmed_faces = mesh.faces.rows() - k;
  mesh.faces = kept.topRows(k);
}

}  // namespace

std::string SurfaceOptions::Check(const std::string& prefix) const {
  auto bad = [&](const std::string& key, const std::string& what) { return prefix + key + " " + what; };
  if (max_points < 0) return bad("surface_max_points", "must be >= 0");
  if (normal_neighbors < 3) return bad("surface_normal_neighbors", "must be at least 3");
  if (mls_radius_m < 0) return bad("surface_mls_radius_m", "must be >= 0");
  if (poisson_depth < 4 || poisson_depth > 12) return bad("surface_poisson_depth", "must be in 4..12");
  if (samples_per_node < 1) return bad("surface_samples_per_node", "must be at least 1");
  if (!(support_m > 0)) return bad("surface_support_m", "must be > 0");
  if (fairing < 0) return bad("surface_fairing", "must be >= 0");
  return "";
}

std::string SurfaceSummary::Report() const {
  std::ostringstream out;
  out << poisson_points << " of " << input_points << " points into Poisson; " << vertices << " vertices, " << faces
      << " faces, " << unsupported_vertices << " unsupported, " << trimmed_faces << " faces trimmed (Poisson "
      << seconds_poisson << " s, fill " << seconds_fill << " s)";
  return out.str();
}

TriangleMesh ReconstructSurface(const PointsF& points, const SurfaceOptions& o, SurfaceSummary* summary,
                                const PointsF* viewpoints) {
  if (const std::string message = o.Check(); !message.empty()) throw InputError(message);
  SurfaceSummary local;
  SurfaceSummary& s = summary ? *summary : local;
  s = SurfaceSummary{};
  s.input_points = points.rows();
  NGDF_CHECK(!viewpoints || viewpoints->rows() == points.rows(), "one viewpoint per point");
  PointsF used = points, used_views = viewpoints ? *viewpoints : PointsF();
  if (o.max_points > 0 && points.rows() > o.max_points) {
    const std::vector<int32_t> picked = FarthestPointSample(points, int(o.max_points));
    used.resize(Eigen::Index(picked.size()), 3);
    for (size_t i = 0; i < picked.size(); ++i) used.row(Eigen::Index(i)) = points.row(picked[i]);
    if (viewpoints) {
      used_views.resize(Eigen::Index(picked.size()), 3);
      for (size_t i = 0; i < picked.size(); ++i) used_views.row(Eigen::Index(i)) = viewpoints->row(picked[i]);
    }
  }
  auto clock = Clock::now();
  const pcl_kernels::Surface poisson = pcl_kernels::PoissonSurface(
      FlatXyz(used), viewpoints ? FlatXyz(used_views) : std::vector<float>(), int(o.normal_neighbors), o.mls_radius_m,
      int(o.poisson_depth), int(o.samples_per_node));
  s.poisson_points = poisson.smoothed_points;
  s.seconds_poisson = SecondsSince(clock);
  NGDF_CHECK_INPUT(!poisson.faces.empty(), "Poisson reconstruction of " << used.rows() << " points gave no surface");
  TriangleMesh mesh;
  mesh.vertices.resize(Eigen::Index(poisson.vertices.size() / 3), 3);
  for (Eigen::Index i = 0; i < mesh.vertices.rows(); ++i)
    for (int k = 0; k < 3; ++k) mesh.vertices(i, k) = poisson.vertices[size_t(3 * i + k)];
  mesh.faces.resize(Eigen::Index(poisson.faces.size() / 3), 3);
  for (Eigen::Index i = 0; i < mesh.faces.rows(); ++i)
    for (int k = 0; k < 3; ++k) mesh.faces(i, k) = poisson.faces[size_t(3 * i + k)];

  MergeDuplicateVertices(mesh);  // Poisson repeats vertices where octree cells meet
  clock = Clock::now();
  const std::vector<float> distance = pcl_kernels::NearestDistances(FlatXyz(mesh.vertices), FlatXyz(points));
  std::vector<bool> unsupported(distance.size());
  for (size_t v = 0; v < distance.size(); ++v) {
    unsupported[v] = distance[v] > o.support_m;
    s.unsupported_vertices += unsupported[v];
  }
  if (o.unsupported == UnsupportedFill::kMembrane) FillMembrane(mesh, unsupported);
  if (o.fairing > 0) Fair(mesh, o.fairing);
  if (o.unsupported == UnsupportedFill::kTrim) Trim(mesh, unsupported, &s);
  s.seconds_fill = SecondsSince(clock);
  s.vertices = mesh.num_vertices();
  s.faces = mesh.num_faces();
  return mesh;
}

PointsF SampleSurface(const TriangleMesh& mesh, int64_t count, uint64_t seed) {
  std::vector<double> cumulative(size_t(mesh.num_faces()));
  double total = 0;
  for (Eigen::Index f = 0; f < mesh.faces.rows(); ++f) {
    const Eigen::Vector3d a = mesh.vertices.row(mesh.faces(f, 0)), b = mesh.vertices.row(mesh.faces(f, 1)),
                          c = mesh.vertices.row(mesh.faces(f, 2));
    total += 0.5 * (b - a).cross(c - a).norm();
    cumulative[size_t(f)] = total;
  }
  PointsF out(count, 3);
  Random random(seed);
  for (int64_t i = 0; i < count; ++i) {
    const double pick = random.Uniform() * total;
    const size_t f = size_t(std::lower_bound(cumulative.begin(), cumulative.end(), pick) - cumulative.begin());
    const Eigen::Index face = Eigen::Index(std::min(f, cumulative.size() - 1));
    double u = random.Uniform(), v = random.Uniform();
    if (u + v > 1) {
      u = 1 - u;
      v = 1 - v;
    }
    const Eigen::Vector3d a = mesh.vertices.row(mesh.faces(face, 0)), b = mesh.vertices.row(mesh.faces(face, 1)),
                          c = mesh.vertices.row(mesh.faces(face, 2));
    out.row(i) = (a + u * (b - a) + v * (c - a)).cast<float>().transpose();
  }
  return out;
}

DistanceStats NearestDistanceStats(const PointsF& queries, const PointsF& points) {
  std::vector<float> d = pcl_kernels::NearestDistances(FlatXyz(queries), FlatXyz(points));
  DistanceStats stats;
  stats.count = int64_t(d.size());
  if (d.empty()) return stats;
  stats.mean = std::accumulate(d.begin(), d.end(), 0.0) / double(d.size());
  std::sort(d.begin(), d.end());
  stats.p95 = d[std::min(d.size() - 1, size_t(0.95 * double(d.size())))];
  stats.max = d.back();
  return stats;
}

MeshRegistration RegisterMesh(const TriangleMesh& mesh, const PointsF& cloud, const Eigen::Vector4d& plane, int yaws) {
  const PointsF samples = SampleSurface(mesh, 20000, 1);
  // ICP on at most 3,000 of the cloud's points (every k-th); the rms below uses them all.
  const Eigen::Index stride = std::max<Eigen::Index>(1, (cloud.rows() + 2999) / 3000);
  PointsF thinned((cloud.rows() + stride - 1) / stride, 3);
  for (Eigen::Index i = 0; i < thinned.rows(); ++i) thinned.row(i) = cloud.row(i * stride);
  const std::vector<float> target = FlatXyz(samples), source = FlatXyz(thinned);
  const Eigen::Vector3d up = plane.head<3>().normalized();
  const Eigen::Vector3d centroid = cloud.colwise().mean().transpose().cast<double>();
  const Eigen::Vector3d foot = centroid - (up.dot(centroid) + plane[3]) * up;  // on the plane
  const double mesh_bottom = mesh.vertices.col(2).minCoeff();
  const Eigen::Vector2d mesh_centre =
      0.5 *
      (mesh.vertices.leftCols(2).colwise().minCoeff() + mesh.vertices.leftCols(2).colwise().maxCoeff()).transpose();
  Eigen::Vector3d x = up.unitOrthogonal();
  MeshRegistration best;
  best.fitness = std::numeric_limits<double>::infinity();
  for (int k = 0; k < yaws; ++k) {
    const Eigen::Matrix3d turn = Eigen::AngleAxisd(2 * M_PI * k / yaws, up).toRotationMatrix();
    Eigen::Matrix3d axes;
    axes.col(0) = turn * x;
    axes.col(2) = up;
    axes.col(1) = up.cross(axes.col(0));
    Eigen::Isometry3d camera_from_mesh = Eigen::Isometry3d::Identity();
    camera_from_mesh.linear() = axes;
    camera_from_mesh.translation() = foot - axes * Eigen::Vector3d(mesh_centre.x(), mesh_centre.y(), mesh_bottom);
    const Eigen::Matrix<double, 4, 4, Eigen::RowMajor> initial = camera_from_mesh.inverse().matrix();
    const pcl_kernels::Alignment aligned = pcl_kernels::Icp(source, target, initial.data(), 0.02, 60);
    if (aligned.fitness < best.fitness) {
      Eigen::Matrix<double, 4, 4, Eigen::RowMajor> mesh_from_camera;
      std::copy(aligned.target_from_source, aligned.target_from_source + 16, mesh_from_camera.data());
      best.camera_from_mesh = Eigen::Isometry3d(Eigen::Matrix4d(mesh_from_camera)).inverse();
      best.fitness = aligned.fitness;
      best.converged = aligned.converged;
    }
  }
  PointsF placed = samples;
  for (Eigen::Index i = 0; i < placed.rows(); ++i)
    placed.row(i) = (best.camera_from_mesh * samples.row(i).transpose().cast<double>()).cast<float>().transpose();
  const std::vector<float> d = pcl_kernels::NearestDistances(FlatXyz(cloud), FlatXyz(placed));
  double sum = 0;
  for (const float v : d) sum += double(v) * v;
  best.rms_m = std::sqrt(sum / double(std::max<size_t>(d.size(), 1)));
  return best;
}

}  // namespace ngdf
