#include "geometry/farthest_point_sampling.h"

#include <limits>

#include "core/error.h"

namespace ngdf {

std::vector<int32_t> FarthestPointSample(const PointsF& points, int k, int32_t start) {
  const int64_t n = points.rows();
  NGDF_CHECK(k >= 0 && k <= n, "cannot sample " << k << " of " << n << " points");
  NGDF_CHECK(n == 0 || (start >= 0 && start < n), "start index out of range");
  std::vector<int32_t> chosen;
  chosen.reserve(static_cast<size_t>(k));
  if (k == 0) return chosen;
  // Structure of arrays so the inner loop vectorises.
  std::vector<float> xs(static_cast<size_t>(n)), ys(static_cast<size_t>(n)), zs(static_cast<size_t>(n));
  for (int64_t i = 0; i < n; ++i) {
    xs[size_t(i)] = points(i, 0);
    ys[size_t(i)] = points(i, 1);
    zs[size_t(i)] = points(i, 2);
  }
  std::vector<float> nearest(static_cast<size_t>(n), std::numeric_limits<float>::infinity());
  int32_t current = start;
  for (int s = 0; s < k; ++s) {
    chosen.push_back(current);
    const float cx = xs[size_t(current)], cy = ys[size_t(current)], cz = zs[size_t(current)];
    float* __restrict d = nearest.data();
    const float* __restrict x = xs.data();
    const float* __restrict y = ys.data();
    const float* __restrict z = zs.data();
    for (int64_t i = 0; i < n; ++i) {
      const float dx = x[i] - cx, dy = y[i] - cy, dz = z[i] - cz;
      const float dist = dx * dx + dy * dy + dz * dz;
      d[i] = dist < d[i] ? dist : d[i];
    }
    // First index of the maximum (numpy's argmax).
    float best = -1.0f;
    int32_t best_index = 0;
    for (int64_t i = 0; i < n; ++i) {
      if (d[i] > best) {
        best = d[i];
        best_index = static_cast<int32_t>(i);
      }
    }
    current = best_index;
  }
  return chosen;
}

}  // namespace ngdf
