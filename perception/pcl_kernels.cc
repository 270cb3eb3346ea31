#include "perception/pcl_kernels.h"

#include <pcl/common/io.h>
#include <pcl/conversions.h>
#include <pcl/features/normal_3d.h>
#include <pcl/filters/statistical_outlier_removal.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/icp.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>
#include <pcl/segmentation/sac_segmentation.h>
#include <pcl/surface/mls.h>
#include <pcl/surface/poisson.h>

#include <cmath>
#include <limits>

namespace ngdf::pcl_kernels {
namespace {

using Cloud = pcl::PointCloud<pcl::PointXYZ>;

Cloud::Ptr ToPcl(const std::vector<float>& xyz) {
  auto cloud = std::make_shared<Cloud>();
  cloud->resize(xyz.size() / 3);
  for (size_t i = 0; i < cloud->size(); ++i) (*cloud)[i] = pcl::PointXYZ(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
  return cloud;
}

}  // namespace

PlaneFit FitPlane(const std::vector<float>& xyz, double voxel, double distance, int iterations, const double* axis,
                  double eps_rad) {
  Cloud::Ptr fitted = ToPcl(xyz);
  if (voxel > 0) {
    auto grid_copy = std::make_shared<Cloud>();
    pcl::VoxelGrid<pcl::PointXYZ> grid;
    grid.setInputCloud(fitted);
    grid.setLeafSize(float(voxel), float(voxel), float(voxel));
    grid.filter(*grid_copy);
    fitted = grid_copy;
  }
  pcl::SACSegmentation<pcl::PointXYZ> sac;
  sac.setOptimizeCoefficients(true);
  sac.setMethodType(pcl::SAC_RANSAC);
  sac.setDistanceThreshold(distance);
  sac.setMaxIterations(iterations);
  if (axis == nullptr) {
    sac.setModelType(pcl::SACMODEL_PLANE);
  } else {
    sac.setModelType(pcl::SACMODEL_PERPENDICULAR_PLANE);
    sac.setAxis(Eigen::Vector3f(float(axis[0]), float(axis[1]), float(axis[2])));
    sac.setEpsAngle(eps_rad);
  }
  sac.setInputCloud(fitted);
  pcl::PointIndices inliers;
  pcl::ModelCoefficients coefficients;
  sac.segment(inliers, coefficients);
  PlaneFit fit;
  fit.fitted_points = int64_t(fitted->size());
  fit.inliers = int64_t(inliers.indices.size());
  if (coefficients.values.size() == 4)
    for (int i = 0; i < 4; ++i) fit.coefficients[i] = coefficients.values[size_t(i)];
  else
    fit.inliers = 0;
  return fit;
}

std::vector<int32_t> StatisticalInliers(const std::vector<float>& xyz, int neighbors, double stddev) {
  pcl::StatisticalOutlierRemoval<pcl::PointXYZ> sor;
  sor.setInputCloud(ToPcl(xyz));
  sor.setMeanK(neighbors);
  sor.setStddevMulThresh(stddev);
  pcl::Indices kept;
  sor.filter(kept);
  return std::vector<int32_t>(kept.begin(), kept.end());
}

std::vector<std::vector<int32_t>> EuclideanClusters(const std::vector<float>& xyz, double tolerance) {
  const Cloud::Ptr cloud = ToPcl(xyz);
  auto tree = std::make_shared<pcl::search::KdTree<pcl::PointXYZ>>();
  tree->setInputCloud(cloud);
  pcl::EuclideanClusterExtraction<pcl::PointXYZ> clustering;
  clustering.setClusterTolerance(tolerance);
  clustering.setMinClusterSize(1);
  clustering.setMaxClusterSize(std::numeric_limits<int>::max());
  clustering.setSearchMethod(tree);
  clustering.setInputCloud(cloud);
  std::vector<pcl::PointIndices> clusters;
  clustering.extract(clusters);
  std::vector<std::vector<int32_t>> out;
  for (const auto& c : clusters) out.emplace_back(c.indices.begin(), c.indices.end());
  return out;
}

int64_t CountWithin(const std::vector<float>& queries, const std::vector<float>& points, double radius) {
  if (queries.empty() || points.empty()) return 0;
  pcl::search::KdTree<pcl::PointXYZ> tree;
  tree.setInputCloud(ToPcl(points));
  pcl::Indices index(1);
  std::vector<float> squared(1);
  int64_t near = 0;
  for (size_t i = 0; i < queries.size() / 3; ++i) {
    const pcl::PointXYZ q(queries[3 * i], queries[3 * i + 1], queries[3 * i + 2]);
    if (tree.nearestKSearch(q, 1, index, squared) == 1 && squared[0] <= radius * radius) ++near;
  }
  return near;
}

std::vector<float> NearestDistances(const std::vector<float>& queries, const std::vector<float>& points) {
  std::vector<float> distances(queries.size() / 3, std::numeric_limits<float>::infinity());
  if (points.empty()) return distances;
  pcl::search::KdTree<pcl::PointXYZ> tree;
  tree.setInputCloud(ToPcl(points));
  pcl::Indices index(1);
  std::vector<float> squared(1);
  for (size_t i = 0; i < distances.size(); ++i) {
    const pcl::PointXYZ q(queries[3 * i], queries[3 * i + 1], queries[3 * i + 2]);
    if (tree.nearestKSearch(q, 1, index, squared) == 1) distances[i] = std::sqrt(squared[0]);
  }
  return distances;
}

Surface PoissonSurface(const std::vector<float>& xyz, const std::vector<float>& viewpoints, int normal_neighbors,
                       double mls_radius, int depth, int samples_per_node) {
  const Cloud::Ptr cloud = ToPcl(xyz);
  auto tree = std::make_shared<pcl::search::KdTree<pcl::PointXYZ>>();
  auto oriented = std::make_shared<pcl::PointCloud<pcl::PointNormal>>();
  Surface surface;
  std::vector<int> source(xyz.size() / 3);  // each oriented point's input point
  for (size_t i = 0; i < source.size(); ++i) source[i] = int(i);
  if (mls_radius > 0) {
    pcl::MovingLeastSquares<pcl::PointXYZ, pcl::PointNormal> mls;
    mls.setInputCloud(cloud);
    mls.setSearchMethod(tree);
    mls.setSearchRadius(mls_radius);
    mls.setPolynomialOrder(2);
    mls.setComputeNormals(true);
    mls.process(*oriented);
    const auto corresponding = mls.getCorrespondingIndices();
    if (corresponding && corresponding->indices.size() == oriented->size())
      source.assign(corresponding->indices.begin(), corresponding->indices.end());
  } else {
    pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> estimation;
    estimation.setInputCloud(cloud);
    estimation.setSearchMethod(tree);
    estimation.setKSearch(normal_neighbors);
    pcl::PointCloud<pcl::Normal> normals;
    estimation.compute(normals);
    pcl::concatenateFields(*cloud, normals, *oriented);
  }
  // Toward the point's camera, and without the points whose normal is undefined.
  auto kept = std::make_shared<pcl::PointCloud<pcl::PointNormal>>();
  for (size_t i = 0; i < oriented->size(); ++i) {
    pcl::PointNormal p = (*oriented)[i];
    if (!std::isfinite(p.normal_x) || !std::isfinite(p.normal_y) || !std::isfinite(p.normal_z)) continue;
    float vx = 0, vy = 0, vz = 0;
    if (!viewpoints.empty() && i < source.size()) {
      const size_t k = 3 * size_t(source[i]);
      vx = viewpoints[k];
      vy = viewpoints[k + 1];
      vz = viewpoints[k + 2];
    }
    if (p.normal_x * (p.x - vx) + p.normal_y * (p.y - vy) + p.normal_z * (p.z - vz) > 0) {
      p.normal_x = -p.normal_x;
      p.normal_y = -p.normal_y;
      p.normal_z = -p.normal_z;
    }
    kept->push_back(p);
  }
  surface.smoothed_points = int64_t(kept->size());
  pcl::Poisson<pcl::PointNormal> poisson;
  poisson.setDepth(depth);
  poisson.setSamplesPerNode(float(samples_per_node));
  poisson.setInputCloud(kept);
  pcl::PolygonMesh mesh;
  poisson.reconstruct(mesh);
  pcl::PointCloud<pcl::PointXYZ> vertices;
  pcl::fromPCLPointCloud2(mesh.cloud, vertices);
  for (const auto& v : vertices)
    surface.vertices.insert(surface.vertices.end(), {double(v.x), double(v.y), double(v.z)});
  for (const auto& polygon : mesh.polygons) {
    if (polygon.vertices.size() != 3) continue;
    for (const auto index : polygon.vertices) surface.faces.push_back(int32_t(index));
  }
  return surface;
}

Alignment Icp(const std::vector<float>& source, const std::vector<float>& target, const double* initial,
              double max_correspondence, int iterations) {
  pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> icp;
  icp.setInputSource(ToPcl(source));
  icp.setInputTarget(ToPcl(target));
  icp.setMaxCorrespondenceDistance(max_correspondence);
  icp.setMaximumIterations(iterations);
  icp.setTransformationEpsilon(1e-10);
  icp.setEuclideanFitnessEpsilon(1e-12);
  Eigen::Matrix4f guess;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) guess(r, c) = float(initial[4 * r + c]);
  Cloud aligned;
  icp.align(aligned, guess);
  const Eigen::Matrix4f result = icp.getFinalTransformation();
  Alignment alignment;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) alignment.target_from_source[4 * r + c] = double(result(r, c));
  alignment.fitness = icp.getFitnessScore(max_correspondence);
  alignment.converged = icp.hasConverged();
  return alignment;
}

}  // namespace ngdf::pcl_kernels
