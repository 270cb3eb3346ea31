#include "perception/pcl_kernels.h"

#include <pcl/filters/statistical_outlier_removal.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>
#include <pcl/segmentation/sac_segmentation.h>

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

}  // namespace ngdf::pcl_kernels
