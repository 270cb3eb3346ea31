#include "geometry/nearest_grasp.h"

// Vector types cross the boundary of the target clones; all clones are built from this file.
#pragma GCC diagnostic ignored "-Wpsabi"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>

#include "core/error.h"
#include "core/thread_pool.h"

// Runtime dispatch to AVX-512 / AVX2 / baseline clones. ifunc resolvers run before the thread
// sanitizer's runtime is up and crash it, so sanitizer builds use the baseline code only.
#if defined(NGDF_NO_TARGET_CLONES)
#define NGDF_SIMD_CLONES
#else
#define NGDF_SIMD_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#endif

namespace ngdf {

namespace {

constexpr int kLanes = 16;
constexpr int kCoordinates = 15;  // points 0 and 1 are both the wrist origin: stored once, weighted 2
constexpr int64_t kTile = 512;    // candidates per tile: 15 x 512 floats stay in L1
// Float rounding of coordinates up to ~1 m and sums of 15 terms stays far below this (on the sum
// of the 6 distances); closer calls are decided in double.
constexpr float kTieTolerance = 5e-5f;

typedef float Vec16 __attribute__((vector_size(64)));
typedef int32_t Int16 __attribute__((vector_size(64)));

// The 15 coordinates of the distinct control points of a pose (origin, then points 2..5).
void DistinctPoints(const Eigen::Isometry3d& pose, bool turned, double* out) {
  const ControlPoints points = TransformControlPoints(pose);
  static const int direct[5] = {0, 2, 3, 4, 5}, swapped[5] = {0, 3, 2, 5, 4};
  const int* order = turned ? swapped : direct;
  for (int p = 0; p < 5; ++p)
    for (int d = 0; d < 3; ++d) out[3 * p + d] = points(order[p], d);
}

struct TileBest {
  float best, second;
  int32_t index;
};

// min and second-min of sum_k w_k |c_k[g] - q_k| over candidates [begin, end) (multiples of 16).
NGDF_SIMD_CLONES
TileBest ScanCandidates(const float* coordinates, int64_t stride, const float* query, int64_t begin, int64_t end) {
  const float inf = std::numeric_limits<float>::infinity();
  Vec16 best_v, second_v;
  Int16 index_v, lane;
  for (int l = 0; l < kLanes; ++l) {
    best_v[l] = inf;
    second_v[l] = inf;
    index_v[l] = -1;
    lane[l] = l;
  }
  Vec16 q[kCoordinates];
  for (int k = 0; k < kCoordinates; ++k)
    for (int l = 0; l < kLanes; ++l) q[k][l] = query[k];
  const Int16 abs_mask = {0x7fffffff, 0x7fffffff, 0x7fffffff, 0x7fffffff, 0x7fffffff, 0x7fffffff,
                          0x7fffffff, 0x7fffffff, 0x7fffffff, 0x7fffffff, 0x7fffffff, 0x7fffffff,
                          0x7fffffff, 0x7fffffff, 0x7fffffff, 0x7fffffff};
  auto absdiff = [&](int64_t g, int k) {
    Vec16 c;
    __builtin_memcpy(&c, coordinates + k * stride + g, sizeof(c));
    const Vec16 diff = c - q[k];
    return (Vec16)((Int16)diff & abs_mask);
  };
  for (int64_t g = begin; g < end; g += kLanes) {
    Vec16 origin = absdiff(g, 0) + absdiff(g, 1) + absdiff(g, 2);
    Vec16 rest = absdiff(g, 3) + absdiff(g, 4) + absdiff(g, 5);
    rest += absdiff(g, 6) + absdiff(g, 7) + absdiff(g, 8);
    rest += absdiff(g, 9) + absdiff(g, 10) + absdiff(g, 11);
    rest += absdiff(g, 12) + absdiff(g, 13) + absdiff(g, 14);
    const Vec16 d = origin + origin + rest;
    const Int16 better = d < best_v;
    // second = min(second, max(best, d)); best = min(best, d)
    const Vec16 larger = better ? best_v : d;
    second_v = larger < second_v ? larger : second_v;
    best_v = better ? d : best_v;
    Int16 candidate = lane + (int32_t)g;
    index_v = better ? candidate : index_v;
  }
  TileBest out{inf, inf, -1};
  for (int l = 0; l < kLanes; ++l) {
    // Lanes are merged in index order so ties go to the lowest index, as a brute force would.
    const float b = best_v[l];
    if (b < out.best || (b == out.best && index_v[l] < out.index)) {
      out.second = std::min(out.best, out.second);
      out.best = b;
      out.index = index_v[l];
    } else {
      out.second = std::min(out.second, b);
    }
    out.second = std::min(out.second, second_v[l]);
  }
  return out;
}

// Appends to `out` every candidate in [begin, end) whose float distance is <= threshold.
NGDF_SIMD_CLONES
void CollectBelow(const float* coordinates, int64_t stride, const float* query, int64_t begin, int64_t end,
                  float threshold, std::vector<int64_t>& out) {
  Vec16 q[kCoordinates];
  for (int k = 0; k < kCoordinates; ++k)
    for (int l = 0; l < kLanes; ++l) q[k][l] = query[k];
  Int16 abs_mask;
  for (int l = 0; l < kLanes; ++l) abs_mask[l] = 0x7fffffff;
  for (int64_t g = begin; g < end; g += kLanes) {
    Vec16 sum[2];
    for (int part = 0; part < 2; ++part) {
      Vec16 acc = {};
      for (int k = part == 0 ? 0 : 3; k < (part == 0 ? 3 : kCoordinates); ++k) {
        Vec16 c;
        __builtin_memcpy(&c, coordinates + k * stride + g, sizeof(c));
        const Vec16 diff = c - q[k];
        acc += (Vec16)((Int16)diff & abs_mask);
      }
      sum[part] = acc;
    }
    const Vec16 d = sum[0] + sum[0] + sum[1];
    const Int16 below = d <= threshold;
    bool any = false;
    for (int l = 0; l < kLanes; ++l) any = any || below[l];
    if (!any) continue;
    for (int l = 0; l < kLanes; ++l)
      if (below[l]) out.push_back(g + l);
  }
}

}  // namespace

NearestGraspIndex::NearestGraspIndex(const std::vector<Eigen::Isometry3d>& grasps, bool symmetric)
    : grasps_(grasps), num_grasps_(static_cast<int64_t>(grasps.size())), symmetric_(symmetric) {
  NGDF_CHECK(!grasps.empty(), "the nearest-grasp index needs at least one grasp");
  candidates_ = symmetric ? 2 * num_grasps_ : num_grasps_;
  padded_ = (candidates_ + kTile - 1) / kTile * kTile;
  // Padding candidates sit far away so they never win.
  coordinates_.assign(size_t(kCoordinates * padded_), 1e6f);
  double point[kCoordinates];
  for (int64_t c = 0; c < candidates_; ++c) {
    DistinctPoints(grasps_[size_t(c % num_grasps_)], c >= num_grasps_, point);
    for (int k = 0; k < kCoordinates; ++k) coordinates_[size_t(k * padded_ + c)] = float(point[k]);
  }
}

NearestGrasp NearestGraspIndex::Finish(const Eigen::Isometry3d& query, int64_t candidate) const {
  NearestGrasp result;
  result.index = static_cast<int32_t>(candidate % num_grasps_);
  result.flipped = candidate >= num_grasps_;
  Eigen::Isometry3d grasp = grasps_[size_t(result.index)];
  if (result.flipped) grasp.linear() = grasp.linear() * Eigen::Vector3d(-1, -1, 1).asDiagonal();
  result.distances = ControlPointDistances(query, grasp);
  return result;
}

NearestGrasp NearestGraspIndex::Exact(const Eigen::Isometry3d& query, const float* query_points,
                                      float threshold) const {
  std::vector<int64_t> close;
  CollectBelow(coordinates_.data(), padded_, query_points, 0, padded_, threshold, close);
  NGDF_CHECK(!close.empty(), "the float winner must be among the close candidates");
  // Decide in double. Ties go to the lowest grasp index, the direct grasp before its half turn,
  // as a loop over grasps taking min(direct, turned) with a strict < would.
  std::sort(close.begin(), close.end(), [&](int64_t a, int64_t b) {
    return std::make_pair(a % num_grasps_, a >= num_grasps_) < std::make_pair(b % num_grasps_, b >= num_grasps_);
  });
  double best = std::numeric_limits<double>::infinity();
  int64_t winner = close.front();
  for (int64_t c : close) {
    Eigen::Isometry3d grasp = grasps_[size_t(c % num_grasps_)];
    if (c >= num_grasps_) grasp.linear() = grasp.linear() * Eigen::Vector3d(-1, -1, 1).asDiagonal();
    const double d = ControlPointDistances(query, grasp).mean();
    if (d < best) {
      best = d;
      winner = c;
    }
  }
  return Finish(query, winner);
}

void NearestGraspIndex::FindBlock(const Eigen::Isometry3d* queries, int64_t count, NearestGrasp* results) const {
  constexpr int64_t kBlock = 64;
  double point[kCoordinates];
  float block_points[kBlock][kCoordinates];
  TileBest best[kBlock];
  int64_t rechecks = 0;
  for (int64_t start = 0; start < count; start += kBlock) {
    const int64_t n = std::min(kBlock, count - start);
    for (int64_t i = 0; i < n; ++i) {
      DistinctPoints(queries[start + i], false, point);
      for (int k = 0; k < kCoordinates; ++k) block_points[i][k] = float(point[k]);
      best[i] = TileBest{std::numeric_limits<float>::infinity(), std::numeric_limits<float>::infinity(), -1};
    }
    for (int64_t tile = 0; tile < padded_; tile += kTile) {
      for (int64_t i = 0; i < n; ++i) {
        const TileBest t = ScanCandidates(coordinates_.data(), padded_, block_points[i], tile, tile + kTile);
        TileBest& b = best[i];
        if (t.best < b.best) {
          b.second = std::min(b.best, t.second);
          b.best = t.best;
          b.index = t.index;
        } else {
          b.second = std::min({b.second, t.best});
        }
      }
    }
    for (int64_t i = 0; i < n; ++i) {
      if (best[i].second - best[i].best <= kTieTolerance) {
        results[start + i] = Exact(queries[start + i], block_points[i], best[i].best + kTieTolerance);
        ++rechecks;
      } else {
        results[start + i] = Finish(queries[start + i], best[i].index);
      }
    }
  }
  static_assert(kTile % kLanes == 0);
  __atomic_fetch_add(&exact_rechecks_, rechecks, __ATOMIC_RELAXED);
}

NearestGrasp NearestGraspIndex::Find(const Eigen::Isometry3d& query) const {
  NearestGrasp result;
  FindBlock(&query, 1, &result);
  return result;
}

void NearestGraspIndex::FindAll(const std::vector<Eigen::Isometry3d>& queries, std::vector<NearestGrasp>& results,
                                ThreadPool* pool, const CancellationToken* cancel) const {
  NGDF_CHECK(results.size() == queries.size(), "one result slot per query");
  constexpr int64_t kChunk = 4096;
  const int64_t chunks = (static_cast<int64_t>(queries.size()) + kChunk - 1) / kChunk;
  auto run = [&](int64_t chunk, int) {
    const int64_t begin = chunk * kChunk;
    const int64_t n = std::min<int64_t>(kChunk, static_cast<int64_t>(queries.size()) - begin);
    FindBlock(queries.data() + begin, n, results.data() + begin);
  };
  if (pool)
    pool->ParallelFor(chunks, run, cancel);
  else
    for (int64_t c = 0; c < chunks; ++c) {
      if (cancel && cancel->IsCancelled()) throw Cancelled();
      run(c, 0);
    }
}

}  // namespace ngdf
