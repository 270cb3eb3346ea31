#include "physics/grasp_filter.h"

#include <cmath>
#include <memory>

#include "core/error.h"
#include "core/hash.h"
#include "core/random.h"
#include "core/thread_pool.h"
#include "geometry/geometry.h"
#include "geometry/gripper.h"
#include "physics/mesh_queries.h"
#include "physics/shake.h"

namespace ngdf {

std::string FilterOptions::Check() const {
  if (max_cosine < -1 || max_cosine > 1) return "'max_cosine' must be in [-1, 1]";
  if (pad_rays < 1 || pad_rays > 15) return "'pad_rays' must be in 1..15";
  if (pad_half_y_m < 0 || pad_half_z_m < 0) return "pad grid extents must be >= 0";
  if (robust_offsets < 0) return "'robust_offsets' must be >= 0";
  if (!(robust_position_sigma_m >= 0) || !(robust_rotation_sigma_rad >= 0)) return "robust_*_sigma values must be >= 0";
  if (!(robust_min_held >= 0 && robust_min_held <= 1)) return "'robust_min_held' must be in [0, 1]";
  return "";
}

ContactCheck CheckContacts(const MeshQueries& mesh, const Eigen::Isometry3d& g, const FilterOptions& options) {
  const FrankaHand& hand = DefaultFrankaHand();
  ContactCheck check;
  const Eigen::Vector3d x = g.linear().col(0);
  for (int side = 0; side < 2; ++side) {
    const double sign = side == 0 ? 1.0 : -1.0;
    double nearest = hand.max_opening + 1;
    for (int i = 0; i < options.pad_rays; ++i) {
      for (int j = 0; j < options.pad_rays; ++j) {
        const double fy = options.pad_rays == 1 ? 0.0 : -1.0 + 2.0 * i / (options.pad_rays - 1);
        const double fz = options.pad_rays == 1 ? 0.0 : -1.0 + 2.0 * j / (options.pad_rays - 1);
        const Eigen::Vector3d on_pad(sign * 0.5 * hand.max_opening, fy * options.pad_half_y_m,
                                     hand.pad_box_center_z + fz * options.pad_half_z_m);
        // The pad moves toward the centre: along -sign x.
        const RayHit hit = mesh.Cast(g * on_pad, -sign * x, hand.max_opening);
        if (hit.hit && hit.distance < nearest) {
          nearest = hit.distance;
          check.points[side] = hit.point;
          check.normals[side] = hit.normal;
        }
      }
    }
    if (nearest > hand.max_opening) return check;
  }
  check.contact = true;
  check.cosine = check.normals[0].dot(check.normals[1]);
  return check;
}

Eigen::Isometry3d OffsetGrasp(const Eigen::Isometry3d& object_from_grasp, const FilterOptions& options, uint64_t seed,
                              int64_t grasp_index, int trial) {
  Random random(MixSeed(MixSeed(seed, 0x726f627573740000ULL + static_cast<uint64_t>(grasp_index)), uint64_t(trial)));
  Eigen::Vector3d rotation_vector, shift;
  for (int k = 0; k < 3; ++k) rotation_vector[k] = options.robust_rotation_sigma_rad * random.Normal();
  for (int k = 0; k < 3; ++k) shift[k] = options.robust_position_sigma_m * random.Normal();
  const double angle = rotation_vector.norm();
  const Eigen::Matrix3d turn =
      angle > 0 ? Eigen::AngleAxisd(angle, rotation_vector / angle).toRotationMatrix() : Eigen::Matrix3d::Identity();
  // The turn is about the grasp's own origin, in its own axes.
  return MakeIsometry(object_from_grasp.linear() * turn, object_from_grasp.translation() + shift);
}

std::vector<int32_t> CountOffsetsHeld(const TriangleMesh& mesh, const std::vector<Eigen::Isometry3d>& object_from_grasp,
                                      const std::vector<int32_t>& grasp_index, const FilterOptions& options,
                                      const ShakeTestOptions& shake, uint64_t seed, ThreadPool& pool,
                                      const CancellationToken* cancel) {
  NGDF_CHECK(object_from_grasp.size() == grasp_index.size(), "one grasp index per grasp");
  const int64_t grasps = static_cast<int64_t>(object_from_grasp.size());
  const int trials = options.robust_offsets;
  std::vector<uint8_t> held(size_t(grasps * trials), 0);
  std::vector<std::unique_ptr<ShakeTester>> testers(static_cast<size_t>(pool.size()));
  pool.ParallelFor(
      grasps * trials,
      [&](int64_t index, int worker) {
        auto& tester = testers[size_t(worker)];
        if (!tester) tester = std::make_unique<ShakeTester>(mesh, DefaultFrankaHand(), shake);
        const int64_t g = index / trials;
        const Eigen::Isometry3d moved =
            OffsetGrasp(object_from_grasp[size_t(g)], options, seed, grasp_index[size_t(g)], int(index % trials));
        held[size_t(index)] = tester->Test(moved).success() ? 1 : 0;
      },
      cancel);
  std::vector<int32_t> counts(size_t(grasps), 0);
  for (int64_t i = 0; i < grasps * trials; ++i) counts[size_t(i / trials)] += held[size_t(i)];
  return counts;
}

}  // namespace ngdf
