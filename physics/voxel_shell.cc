#include "physics/voxel_shell.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <tuple>

#include "core/error.h"

namespace ngdf {

std::vector<ShellBox> VoxelShell(const TriangleMesh& mesh, double voxel_m) {
  NGDF_CHECK(voxel_m > 0, "voxel size must be > 0");
  NGDF_CHECK(mesh.num_faces() > 0, "cannot build a shell of an empty mesh");
  const Eigen::Vector3d origin = mesh.vertices.colwise().minCoeff().transpose() - Eigen::Vector3d::Constant(voxel_m);
  // Voxels hit by sample points spread over each triangle at a third of the voxel size.
  std::set<std::tuple<int, int, int>> voxels;  // (y, z, x): rows along x are contiguous
  auto mark = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d cell = ((p - origin) / voxel_m).array().floor();
    voxels.emplace(int(cell.y()), int(cell.z()), int(cell.x()));
  };
  const double spacing = voxel_m / 3.0;
  for (int64_t f = 0; f < mesh.num_faces(); ++f) {
    const Eigen::Vector3d a = mesh.vertices.row(mesh.faces(f, 0)), b = mesh.vertices.row(mesh.faces(f, 1)),
                          c = mesh.vertices.row(mesh.faces(f, 2));
    const double longest = std::max({(b - a).norm(), (c - a).norm(), (c - b).norm()});
    const int steps = std::max(1, int(std::ceil(longest / spacing)));
    for (int i = 0; i <= steps; ++i)
      for (int j = 0; i + j <= steps; ++j) {
        const double u = double(i) / steps, v = double(j) / steps;
        mark(a + u * (b - a) + v * (c - a));
      }
  }
  // Greedy merge: runs along x, then equal runs stacked along y, then equal slabs along z.
  struct Run {
    int x0, x1, y0, y1, z0, z1;
  };
  std::vector<Run> runs;
  auto it = voxels.begin();
  while (it != voxels.end()) {
    const auto [y, z, x0] = *it;
    int x1 = x0;
    auto next = std::next(it);
    while (next != voxels.end() && std::get<0>(*next) == y && std::get<1>(*next) == z && std::get<2>(*next) == x1 + 1) {
      ++x1;
      ++next;
    }
    runs.push_back(Run{x0, x1, y, y, z, z});
    it = next;
  }
  auto merge = [](std::vector<Run> items, bool along_y) {
    // Key everything but the merged axis; items sorted so that neighbours along it are adjacent.
    auto key = [&](const Run& r) {
      return along_y ? std::make_tuple(r.z0, r.z1, r.x0, r.x1, r.y0) : std::make_tuple(r.y0, r.y1, r.x0, r.x1, r.z0);
    };
    std::sort(items.begin(), items.end(), [&](const Run& a, const Run& b) { return key(a) < key(b); });
    std::vector<Run> merged;
    for (const Run& r : items) {
      if (!merged.empty()) {
        Run& last = merged.back();
        const bool same =
            along_y ? (last.z0 == r.z0 && last.z1 == r.z1 && last.x0 == r.x0 && last.x1 == r.x1 && last.y1 + 1 == r.y0)
                    : (last.y0 == r.y0 && last.y1 == r.y1 && last.x0 == r.x0 && last.x1 == r.x1 && last.z1 + 1 == r.z0);
        if (same) {
          (along_y ? last.y1 : last.z1) = along_y ? r.y1 : r.z1;
          continue;
        }
      }
      merged.push_back(r);
    }
    return merged;
  };
  runs = merge(merge(runs, true), false);
  std::vector<ShellBox> boxes;
  for (const Run& r : runs) {
    const Eigen::Vector3d low = origin + voxel_m * Eigen::Vector3d(r.x0, r.y0, r.z0);
    const Eigen::Vector3d high = origin + voxel_m * Eigen::Vector3d(r.x1 + 1, r.y1 + 1, r.z1 + 1);
    boxes.push_back(ShellBox{0.5 * (low + high), 0.5 * (high - low)});
  }
  // A stable order independent of the merge's sorting.
  std::sort(boxes.begin(), boxes.end(), [](const ShellBox& a, const ShellBox& b) {
    return std::make_tuple(a.center.z(), a.center.y(), a.center.x()) <
           std::make_tuple(b.center.z(), b.center.y(), b.center.x());
  });
  return boxes;
}

}  // namespace ngdf
