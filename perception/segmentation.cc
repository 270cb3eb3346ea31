#include "perception/segmentation.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>

#include "core/error.h"
#include "core/progress.h"
#include "perception/flat_points.h"
#include "perception/pcl_kernels.h"

namespace ngdf {
namespace {

using Clock = std::chrono::steady_clock;

std::string ThreeVector(const std::vector<double>& v) {
  std::ostringstream out;
  out << "[" << v[0] << ", " << v[1] << ", " << v[2] << "]";
  return out.str();
}

// The plane (n toward the camera at the origin) fitted by RANSAC on a voxel-grid copy of `xyz`.
Eigen::Vector4d FitPlane(const std::vector<float>& xyz, const SegmentOptions& o, const std::string& source,
                         SegmentSummary* summary) {
  Eigen::Vector3d axis = Eigen::Vector3d::Zero();
  if (!o.plane_axis.empty()) axis = Eigen::Vector3d(o.plane_axis[0], o.plane_axis[1], o.plane_axis[2]).normalized();
  const pcl_kernels::PlaneFit fit =
      pcl_kernels::FitPlane(xyz, o.voxel_m, o.plane_distance_m, int(o.plane_iterations),
                            o.plane_axis.empty() ? nullptr : axis.data(), o.plane_axis_tolerance_deg * M_PI / 180);
  summary->voxel_points = fit.fitted_points;
  summary->plane_inliers = fit.inliers;
  if (summary->plane_inliers < o.min_plane_points)
    throw InputError(source + ": no supporting plane found: RANSAC found " + std::to_string(summary->plane_inliers) +
                     " of " + std::to_string(fit.fitted_points) +
                     " points within plane_distance_m = " + std::to_string(o.plane_distance_m) + " m" +
                     (o.plane_axis.empty() ? "" : " of a plane normal to " + ThreeVector(o.plane_axis)) +
                     ", fewer than min_plane_points = " + std::to_string(o.min_plane_points) +
                     " (is a table in view? widen plane_distance_m or max_depth_m, or clear plane_axis)");
  Eigen::Vector4d plane(fit.coefficients[0], fit.coefficients[1], fit.coefficients[2], fit.coefficients[3]);
  plane /= plane.head<3>().norm();
  if (plane[3] < 0) plane = -plane;  // the camera (the origin) on the positive side
  return plane;
}

// Euclidean clusters of the rows `rows` of `points` (each a sorted list of input rows, largest
// first, each of at least min_cluster_points points). With cluster_voxel_m > 0 the clustering
// runs on the centroids of a voxel grid of that leaf and every point takes its voxel's cluster:
// the neighbour searches of a dense capture (hundreds of points within 2 cm) cost most of the
// time otherwise.
std::vector<std::vector<int32_t>> Clusters(const PointsF& points, const std::vector<int32_t>& rows,
                                           const SegmentOptions& o) {
  std::vector<std::vector<int32_t>> members;  // voxel -> its rows
  std::vector<float> centroids;
  if (o.cluster_voxel_m > 0) {
    std::map<std::array<int64_t, 3>, int> voxel_of;
    for (const int32_t row : rows) {
      std::array<int64_t, 3> key{};
      for (int k = 0; k < 3; ++k) key[size_t(k)] = int64_t(std::floor(points(row, k) / o.cluster_voxel_m));
      const auto [it, inserted] = voxel_of.emplace(key, int(members.size()));
      if (inserted) members.emplace_back();
      members[size_t(it->second)].push_back(row);
    }
    for (const auto& voxel : members) {
      Eigen::Vector3f sum = Eigen::Vector3f::Zero();
      for (const int32_t row : voxel) sum += points.row(row).transpose();
      sum /= float(voxel.size());
      centroids.insert(centroids.end(), {sum.x(), sum.y(), sum.z()});
    }
  } else {
    centroids = FlatXyz(points, &rows);
    for (const int32_t row : rows) members.push_back({row});
  }
  std::vector<std::vector<int32_t>> clusters;
  for (const auto& voxels : pcl_kernels::EuclideanClusters(centroids, o.cluster_tolerance_m)) {
    std::vector<int32_t> cluster;
    for (const int32_t v : voxels) cluster.insert(cluster.end(), members[size_t(v)].begin(), members[size_t(v)].end());
    if (int64_t(cluster.size()) < o.min_cluster_points) continue;
    std::sort(cluster.begin(), cluster.end());
    clusters.push_back(std::move(cluster));
  }
  std::stable_sort(clusters.begin(), clusters.end(), [](const auto& a, const auto& b) { return a.size() > b.size(); });
  return clusters;
}

// The cluster nearest `object_point`, or the one whose centroid is nearest the optical axis.
int ChooseCluster(const PointsF& points, const std::vector<std::vector<int32_t>>& clusters, const SegmentOptions& o) {
  int best = -1;
  double best_score = std::numeric_limits<double>::infinity();
  for (size_t c = 0; c < clusters.size(); ++c) {
    double score = std::numeric_limits<double>::infinity();
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (const int32_t row : clusters[c]) {
      const Eigen::Vector3d p = points.row(row).transpose().cast<double>();
      centroid += p;
      if (!o.object_point.empty())
        score = std::min(score, (p - Eigen::Vector3d(o.object_point[0], o.object_point[1], o.object_point[2])).norm());
    }
    centroid /= double(clusters[c].size());
    if (o.object_point.empty()) score = centroid.head<2>().norm() / std::max(centroid.z(), 1e-9);
    if (score < best_score) {
      best_score = score;
      best = int(c);
    }
  }
  return best;
}

// The rows within the depth range.
std::vector<int32_t> Crop(const PointsF& points, const SegmentOptions& o, const std::string& source) {
  std::vector<int32_t> cropped;
  for (int32_t i = 0; i < int32_t(points.rows()); ++i) {
    const float z = points(i, 2);
    if (std::isfinite(points(i, 0)) && std::isfinite(points(i, 1)) && z >= o.min_depth_m && z <= o.max_depth_m)
      cropped.push_back(i);
  }
  if (cropped.empty())
    throw InputError(source + ": no points between min_depth_m = " + std::to_string(o.min_depth_m) +
                     " and max_depth_m = " + std::to_string(o.max_depth_m) + " (of " + std::to_string(points.rows()) +
                     " valid pixels; is the depth empty or in other units?)");
  return cropped;
}

// The rows above the plane (farther than plane_distance_m on the camera's side); the others are
// marked as plane or below it.
std::vector<int32_t> AbovePlane(const PointsF& points, const std::vector<int32_t>& rows, const Eigen::Vector4d& plane,
                                double distance_m, std::vector<PointFate>* fate) {
  std::vector<int32_t> above;
  for (const int32_t row : rows) {
    const double distance = plane.head<3>().dot(points.row(row).transpose().cast<double>()) + plane[3];
    if (distance > distance_m)
      above.push_back(row);
    else
      (*fate)[size_t(row)] = distance < -distance_m ? PointFate::kBelowPlane : PointFate::kPlane;
  }
  return above;
}

// Plane-band points that lie inside the object's outline as the camera sees it: the object's
// points projected through the camera centre (x / z, y / z) onto a grid of `cell` at the object's
// median depth, the grid closed (one cell of dilation, the outside flood-filled from the border,
// one cell of erosion, so holes such as a bowl's floor seen through its opening are inside), then
// one more cell of erosion so that the table seen at the object's outline stays out. (Projected
// onto the plane instead, the outline of a flared bowl's rim took in the table under its
// overhang: precision fell to 0.65 on synthetic scenes.) Returns the band points inside, in
// input order.
std::vector<int32_t> EnclosedBandPoints(const PointsF& points, const std::vector<int32_t>& object,
                                        const std::vector<PointFate>& fate, double cell_m) {
  if (object.empty()) return {};
  std::vector<float> depths;
  for (const int32_t row : object) depths.push_back(points(row, 2));
  std::nth_element(depths.begin(), depths.begin() + ptrdiff_t(depths.size() / 2), depths.end());
  const double median_z = depths[depths.size() / 2];
  if (!(median_z > 0)) return {};
  const double cell = cell_m / median_z;  // the grid's cell in x / z and y / z
  auto project = [&](int32_t row) {
    const double z = points(row, 2);
    return z > 0 ? Eigen::Vector2d(points(row, 0) / z, points(row, 1) / z)
                 : Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  };
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (const int32_t row : object) {
    const Eigen::Vector2d q = project(row);
    if (!q.allFinite()) continue;
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  if (!lo.allFinite() || !hi.allFinite()) return {};
  lo.array() -= 3 * cell;
  hi.array() += 3 * cell;
  const int w = int(std::ceil((hi.x() - lo.x()) / cell)), h = int(std::ceil((hi.y() - lo.y()) / cell));
  if (w <= 0 || h <= 0 || int64_t(w) * h > (int64_t(1) << 24)) return {};  // a footprint past 16M cells: skip
  auto index = [&](const Eigen::Vector2d& q, int& x, int& y) {
    if (!q.allFinite()) return false;
    x = int((q.x() - lo.x()) / cell);
    y = int((q.y() - lo.y()) / cell);
    return x >= 0 && y >= 0 && x < w && y < h;
  };
  std::vector<uint8_t> occupied(size_t(w) * size_t(h), 0);
  for (const int32_t row : object) {
    int x = 0, y = 0;
    if (index(project(row), x, y)) occupied[size_t(y) * size_t(w) + size_t(x)] = 1;
  }
  auto erode_or_dilate = [&](const std::vector<uint8_t>& in, bool dilate) {
    std::vector<uint8_t> out(in.size(), 0);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        bool any = false, all = true;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int u = x + dx, v = y + dy;
            const bool set = u >= 0 && v >= 0 && u < w && v < h && in[size_t(v) * size_t(w) + size_t(u)];
            any = any || set;
            all = all && set;
          }
        out[size_t(y) * size_t(w) + size_t(x)] = uint8_t(dilate ? any : all);
      }
    return out;
  };
  std::vector<uint8_t> inside = erode_or_dilate(occupied, true);
  // The outside: every free cell the border reaches.
  std::vector<uint8_t> outside(inside.size(), 0);
  std::vector<int> stack;
  for (int x = 0; x < w; ++x) stack.insert(stack.end(), {x, x + (h - 1) * w});
  for (int y = 0; y < h; ++y) stack.insert(stack.end(), {y * w, y * w + w - 1});
  while (!stack.empty()) {
    const int c = stack.back();
    stack.pop_back();
    if (inside[size_t(c)] || outside[size_t(c)]) continue;
    outside[size_t(c)] = 1;
    const int x = c % w, y = c / w;
    if (x > 0) stack.push_back(c - 1);
    if (x + 1 < w) stack.push_back(c + 1);
    if (y > 0) stack.push_back(c - w);
    if (y + 1 < h) stack.push_back(c + w);
  }
  for (size_t c = 0; c < inside.size(); ++c) inside[c] = uint8_t(!outside[c]);
  inside = erode_or_dilate(erode_or_dilate(inside, false), false);
  std::vector<int32_t> enclosed;
  for (int32_t row = 0; row < int32_t(points.rows()); ++row) {
    if (fate[size_t(row)] != PointFate::kPlane) continue;
    int x = 0, y = 0;
    if (index(project(row), x, y) && inside[size_t(y) * size_t(w) + size_t(x)]) enclosed.push_back(row);
  }
  return enclosed;
}

}  // namespace

std::string SegmentOptions::Check(const std::string& prefix) const {
  auto bad = [&](const std::string& key, const std::string& what) { return prefix + key + " " + what; };
  if (!(min_depth_m >= 0 && max_depth_m > min_depth_m)) return bad("max_depth_m", "must exceed min_depth_m >= 0");
  if (voxel_m < 0) return bad("voxel_m", "must be >= 0");
  if (!(plane_distance_m > 0)) return bad("plane_distance_m", "must be > 0");
  if (plane_iterations < 1) return bad("plane_iterations", "must be at least 1");
  if (!plane_axis.empty() && (plane_axis.size() != 3 || Eigen::Vector3d(plane_axis.data()).norm() == 0))
    return bad("plane_axis", "must be [] or a non-zero [x, y, z]");
  if (!(plane_axis_tolerance_deg > 0 && plane_axis_tolerance_deg < 90))
    return bad("plane_axis_tolerance_deg", "must be in (0, 90)");
  if (min_plane_points < 3) return bad("min_plane_points", "must be at least 3");
  if (outlier_neighbors < 0) return bad("outlier_neighbors", "must be >= 0 (0 = no outlier removal)");
  if (!(outlier_stddev > 0)) return bad("outlier_stddev", "must be > 0");
  if (!(cluster_tolerance_m > 0)) return bad("cluster_tolerance_m", "must be > 0");
  if (!(cluster_voxel_m >= 0 && cluster_voxel_m < cluster_tolerance_m))
    return bad("cluster_voxel_m", "must be >= 0 and below cluster_tolerance_m");
  if (min_cluster_points < 1) return bad("min_cluster_points", "must be at least 1");
  if (!(enclosed_cell_m >= 0 && std::isfinite(enclosed_cell_m))) return bad("enclosed_cell_m", "must be >= 0");
  if (!object_point.empty() && object_point.size() != 3) return bad("object_point", "must be [] or [x, y, z]");
  if (sample_points < 1) return bad("sample_points", "must be at least 1");
  return "";
}

std::string SegmentSummary::Report() const {
  std::ostringstream out;
  out << input_points << " points, " << cropped_points << " in the depth range; plane " << plane.transpose() << " ("
      << plane_inliers << " of " << voxel_points << " voxels), " << above_plane << " above it, " << outliers
      << " outliers; " << cluster_sizes.size() << " clusters, kept " << object_points << " points";
  if (enclosed_points > 0) out << " (" << enclosed_points << " of them from the plane band, inside its outline)";
  return out.str();
}

Segmentation SegmentObject(const PointsF& points, const SegmentOptions& o, const std::string& source) {
  if (const std::string message = o.Check(); !message.empty()) throw InputError(source + ": " + message);
  Segmentation result;
  SegmentSummary& summary = result.summary;
  summary.input_points = points.rows();
  result.fate.assign(size_t(points.rows()), PointFate::kCropped);
  result.cluster.assign(size_t(points.rows()), -1);

  auto clock = Clock::now();
  const std::vector<int32_t> cropped = Crop(points, o, source);
  summary.cropped_points = int64_t(cropped.size());
  summary.seconds_crop = SecondsSince(clock);

  clock = Clock::now();
  summary.plane = FitPlane(FlatXyz(points, &cropped), o, source, &summary);
  std::vector<int32_t> rows = AbovePlane(points, cropped, summary.plane, o.plane_distance_m, &result.fate);
  summary.above_plane = int64_t(rows.size());
  summary.seconds_plane = SecondsSince(clock);
  if (rows.empty()) throw InputError(source + ": nothing stands above the supporting plane");

  clock = Clock::now();
  if (o.outlier_neighbors > 0 && int64_t(rows.size()) > o.outlier_neighbors) {
    std::vector<bool> kept(rows.size(), false);
    for (const int32_t i :
         pcl_kernels::StatisticalInliers(FlatXyz(points, &rows), int(o.outlier_neighbors), o.outlier_stddev))
      kept[size_t(i)] = true;
    std::vector<int32_t> inliers;
    for (size_t i = 0; i < rows.size(); ++i)
      if (kept[i])
        inliers.push_back(rows[i]);
      else
        result.fate[size_t(rows[i])] = PointFate::kOutlier;
    summary.outliers = int64_t(rows.size() - inliers.size());
    rows = std::move(inliers);
  }
  summary.seconds_outliers = SecondsSince(clock);

  clock = Clock::now();
  const std::vector<std::vector<int32_t>> clusters = Clusters(points, rows, o);
  for (const int32_t row : rows) result.fate[size_t(row)] = PointFate::kSmallCluster;
  for (size_t c = 0; c < clusters.size(); ++c) {
    summary.cluster_sizes.push_back(int64_t(clusters[c].size()));
    for (const int32_t row : clusters[c]) {
      result.fate[size_t(row)] = PointFate::kOtherCluster;
      result.cluster[size_t(row)] = int32_t(c);
    }
  }
  summary.seconds_clusters = SecondsSince(clock);
  if (clusters.empty())
    throw InputError(source + ": no cluster of at least min_cluster_points = " + std::to_string(o.min_cluster_points) +
                     " points above the plane (" + std::to_string(rows.size()) +
                     " points there; lower min_cluster_points or raise cluster_tolerance_m)");
  summary.kept_cluster = ChooseCluster(points, clusters, o);
  result.object_indices = clusters[size_t(summary.kept_cluster)];
  if (o.enclosed_cell_m > 0) {
    const std::vector<int32_t> enclosed =
        EnclosedBandPoints(points, result.object_indices, result.fate, o.enclosed_cell_m);
    summary.enclosed_points = int64_t(enclosed.size());
    result.object_indices.insert(result.object_indices.end(), enclosed.begin(), enclosed.end());
    std::sort(result.object_indices.begin(), result.object_indices.end());
  }
  result.object.resize(Eigen::Index(result.object_indices.size()), 3);
  for (size_t i = 0; i < result.object_indices.size(); ++i) {
    result.object.row(Eigen::Index(i)) = points.row(result.object_indices[i]);
    result.fate[size_t(result.object_indices[i])] = PointFate::kObject;
  }
  summary.object_points = int64_t(result.object_indices.size());
  if (summary.object_points < o.sample_points)
    throw InputError(source + ": the object cluster has " + std::to_string(summary.object_points) +
                     " points, fewer than the sample_points = " + std::to_string(o.sample_points) +
                     " the encoder samples (bring the camera nearer the object, or lower min_depth_m's crop and the "
                     "outlier filtering)");
  return result;
}

PointAgreement ComparePoints(const PointsF& found, const PointsF& reference, double radius) {
  const std::vector<float> a = FlatXyz(found), b = FlatXyz(reference);
  PointAgreement agreement;
  if (found.rows() > 0) agreement.precision = double(pcl_kernels::CountWithin(a, b, radius)) / double(found.rows());
  if (reference.rows() > 0)
    agreement.recall = double(pcl_kernels::CountWithin(b, a, radius)) / double(reference.rows());
  return agreement;
}

}  // namespace ngdf
