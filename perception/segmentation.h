// The object of a captured cloud (camera frame, metres): a crop to a depth range, the supporting
// plane by RANSAC (PCL's SACSegmentation on a voxel-grid copy, optionally constrained to an axis)
// and every point on it or behind it removed (ExtractIndices), statistical outlier removal,
// Euclidean clustering, and the cluster nearest the image centre (or a given point) kept. PCL
// stays inside segmentation.cc: this header names none of its types.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "geometry/farthest_point_sampling.h"

namespace ngdf {

struct SegmentOptions {
  double min_depth_m = 0.1;  // crop: camera-z range kept
  double max_depth_m = 1.5;
  double voxel_m = 0.005;                // leaf of the voxel-grid copy the plane is fitted on (0 = every point)
  double plane_distance_m = 0.008;       // RANSAC inlier distance; points nearer the plane than this are removed
  int64_t plane_iterations = 500;        // RANSAC iterations
  std::vector<double> plane_axis;        // [x, y, z] camera frame: the plane's normal near it; empty = any
  double plane_axis_tolerance_deg = 30;  // how far the normal may be from plane_axis
  int64_t min_plane_points = 2000;       // fewer inliers (of the voxel copy): "no plane found"
  int64_t outlier_neighbors = 20;        // StatisticalOutlierRemoval: mean distance to this many neighbours
  double outlier_stddev = 2.0;           // ... removed beyond the mean plus this many standard deviations
  double cluster_tolerance_m = 0.02;     // EuclideanClusterExtraction: neighbour distance
  double cluster_voxel_m = 0.004;        // clustering runs on voxel centroids of this leaf (0 = points)
  double enclosed_cell_m = 0.008;        // plane-band points inside the object's outline rejoin it (0 = off)
  int64_t min_cluster_points = 200;      // smaller clusters are dropped
  std::vector<double> object_point;      // [x, y, z] camera frame: keep the cluster nearest it; empty = nearest
                                         // the optical axis (the image centre)
  int64_t sample_points = 1500;          // the encoder's points: a smaller object cluster is an error

  template <class V>
  void Visit(V& v) {
    v("min_depth_m", min_depth_m, "crop: nearest camera depth kept (m)");
    v("max_depth_m", max_depth_m, "crop: farthest camera depth kept (m)");
    v("voxel_m", voxel_m, "voxel-grid leaf of the copy the plane is fitted on (m; 0 = every point)");
    v("plane_distance_m", plane_distance_m,
      "RANSAC inlier distance of the supporting plane; points this near it or behind it are removed (m)");
    v("plane_iterations", plane_iterations, "RANSAC iterations of the plane fit");
    v("plane_axis", plane_axis, "the plane's normal lies near this camera-frame axis [x, y, z]; [] = any plane");
    v("plane_axis_tolerance_deg", plane_axis_tolerance_deg, "how far the normal may lean from plane_axis (deg)");
    v("min_plane_points", min_plane_points, "fewest plane inliers (of the voxel copy) that count as a plane");
    v("outlier_neighbors", outlier_neighbors, "statistical outlier removal: neighbours of the mean distance");
    v("outlier_stddev", outlier_stddev, "statistical outlier removal: standard deviations beyond the mean");
    v("cluster_tolerance_m", cluster_tolerance_m, "Euclidean clustering: neighbour distance (m)");
    v("cluster_voxel_m", cluster_voxel_m,
      "clustering runs on the centroids of a voxel grid of this leaf, each point taking its voxel's cluster (m; 0 = "
      "every point)");
    v("min_cluster_points", min_cluster_points, "Euclidean clustering: smallest cluster kept");
    v("enclosed_cell_m", enclosed_cell_m,
      "points within plane_distance_m of the plane that lie inside the kept object's outline as the camera sees it "
      "(on a grid of this cell at the object's depth, holes filled, one cell in from the outline) rejoin the "
      "object: a bowl's or a mug's floor, seen through its opening (m; 0 = off)");
    v("object_point", object_point,
      "keep the cluster nearest this camera-frame point [x, y, z]; [] = the cluster nearest the optical axis");
    v("sample_points", sample_points, "points the encoder samples; the object cluster needs at least this many");
  }
  // "" or a message naming the bad key (prefixed with `prefix`, e.g. "stages.perceive.").
  std::string Check(const std::string& prefix = "") const;
};

// What happened to each input point.
enum class PointFate : int8_t {
  kCropped = 0,
  kPlane = 1,
  kBelowPlane = 2,
  kOutlier = 3,
  kOtherCluster = 4,
  kSmallCluster = 5,
  kObject = 6
};

struct SegmentSummary {
  int64_t input_points = 0, cropped_points = 0, voxel_points = 0, plane_inliers = 0, above_plane = 0, outliers = 0,
          object_points = 0;
  int64_t enclosed_points = 0;                      // of object_points: plane-band points inside the object's outline
  Eigen::Vector4d plane = Eigen::Vector4d::Zero();  // n.x n.y n.z d (n . p + d = 0), n toward the camera
  std::vector<int64_t> cluster_sizes;               // largest first
  int kept_cluster = -1;                            // index into cluster_sizes
  double seconds_crop = 0, seconds_plane = 0, seconds_outliers = 0, seconds_clusters = 0;
  std::string Report() const;
};

struct Segmentation {
  PointsF object;                       // the kept cluster's points, camera frame, input order
  std::vector<int32_t> object_indices;  // their indices in the input
  std::vector<PointFate> fate;          // per input point
  std::vector<int32_t> cluster;         // per input point: its cluster (index into cluster_sizes) or -1
  SegmentSummary summary;
};

// `source` names the capture in errors. Throws InputError for: no points in the depth range, no
// plane found, nothing above the plane, no cluster, and a kept cluster smaller than
// sample_points (with its count and what to change).
Segmentation SegmentObject(const PointsF& camera_points, const SegmentOptions& options, const std::string& source);

// How two clouds agree: the fraction of `found` within `radius` of a point of `reference`
// (precision) and of `reference` within `radius` of a point of `found` (recall).
struct PointAgreement {
  double precision = 0, recall = 0;
};
PointAgreement ComparePoints(const PointsF& found, const PointsF& reference, double radius);

}  // namespace ngdf
