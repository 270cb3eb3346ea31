#include "models/vn_layers.h"

namespace ngdf {

namespace {

// Coordinate k of every (channel, point) of a (C x 3N) feature matrix, as a C x N array view.
template <typename S>
using CoordinateView = Eigen::Map<Eigen::Array<S, Eigen::Dynamic, Eigen::Dynamic>, 0, Eigen::OuterStride<>>;
template <typename S>
using ConstCoordinateView = Eigen::Map<const Eigen::Array<S, Eigen::Dynamic, Eigen::Dynamic>, 0, Eigen::OuterStride<>>;

template <typename S>
ConstCoordinateView<S> Coordinate(const VnMatrix<S>& x, int k) {
  return ConstCoordinateView<S>(x.data() + k * x.rows(), x.rows(), x.cols() / 3, Eigen::OuterStride<>(3 * x.rows()));
}
template <typename S>
CoordinateView<S> Coordinate(VnMatrix<S>& x, int k) {
  return CoordinateView<S>(x.data() + k * x.rows(), x.rows(), x.cols() / 3, Eigen::OuterStride<>(3 * x.rows()));
}

}  // namespace

template <typename S>
void VnLeakyForward(const VnMatrix<S>& p, const VnMatrix<S>& d, S slope, VnMatrix<S>& y, VnMatrix<S>& dot,
                    VnMatrix<S>& norm2) {
  const int64_t channels = p.rows(), points = p.cols() / 3;
  y.resize(channels, p.cols());
  dot.resize(channels, points);
  norm2.resize(channels, points);
  const S keep = S(1) - slope;
  Eigen::Array<S, Eigen::Dynamic, 1> scale(channels);
  // One pass per point over its 3 columns (all channels at once): read p and d once, write y.
  for (int64_t n = 0; n < points; ++n) {
    const auto p0 = p.col(3 * n).array(), p1 = p.col(3 * n + 1).array(), p2 = p.col(3 * n + 2).array();
    const auto d0 = d.col(3 * n).array(), d1 = d.col(3 * n + 1).array(), d2 = d.col(3 * n + 2).array();
    auto dot_n = dot.col(n).array();
    auto norm_n = norm2.col(n).array();
    dot_n = p0 * d0 + p1 * d1 + p2 * d2;
    norm_n = d0 * d0 + d1 * d1 + d2 * d2;
    // Where <p,d> < 0 the component along d is removed: kept = p - (<p,d> / (|d|^2 + eps)) d.
    scale = keep * (dot_n >= S(0)).select(S(0), dot_n / (norm_n + S(kVnEpsilon)));
    y.col(3 * n).array() = p0 - scale * d0;
    y.col(3 * n + 1).array() = p1 - scale * d1;
    y.col(3 * n + 2).array() = p2 - scale * d2;
  }
}

template <typename S>
void VnLeakyBackward(const VnMatrix<S>& p, const VnMatrix<S>& d, const VnMatrix<S>& dot, const VnMatrix<S>& norm2,
                     S slope, const VnMatrix<S>& dy, VnMatrix<S>& dp, VnMatrix<S>& dd) {
  const int64_t channels = p.rows();
  dp.resize(channels, p.cols());
  dd.resize(channels, p.cols());
  const auto dot_a = dot.array();
  const auto denominator = norm2.array() + S(kVnEpsilon);
  const auto active = (dot_a < S(0)).template cast<S>();  // 1 where the projection was removed
  const S one_minus_slope = S(1) - slope;
  // g = (1 - slope) dy on the removed branch; kept = p - a d with a = <p,d> / den.
  //   d/dp = g - (g.d) d / den ;  d/dd = -a g - (g.d) (p / den - 2 <p,d> d / den^2)
  const auto g_dot_d = one_minus_slope * active *
                       (Coordinate(dy, 0) * Coordinate(d, 0) + Coordinate(dy, 1) * Coordinate(d, 1) +
                        Coordinate(dy, 2) * Coordinate(d, 2));
  const Eigen::Array<S, Eigen::Dynamic, Eigen::Dynamic> gd = g_dot_d;
  const Eigen::Array<S, Eigen::Dynamic, Eigen::Dynamic> inverse = S(1) / denominator;
  const Eigen::Array<S, Eigen::Dynamic, Eigen::Dynamic> a = active * dot_a * inverse;
  for (int k = 0; k < 3; ++k) {
    const auto dy_k = Coordinate(dy, k);
    const auto d_k = Coordinate(d, k);
    const auto p_k = Coordinate(p, k);
    Coordinate(dp, k) = dy_k - gd * d_k * inverse;
    Coordinate(dd, k) = -a * one_minus_slope * dy_k - gd * (p_k * inverse - S(2) * dot_a * d_k * inverse * inverse);
  }
}

template <typename S>
VnMatrix<S> VnMeanOverPoints(const VnMatrix<S>& x) {
  const int64_t points = x.cols() / 3;
  VnMatrix<S> mean = VnMatrix<S>::Zero(x.rows(), 3);
  for (int64_t n = 0; n < points; ++n) mean += x.middleCols(3 * n, 3);
  return mean / S(points);
}

#define NGDF_INSTANTIATE_VN(S)                                                                                        \
  template void VnLeakyForward<S>(const VnMatrix<S>&, const VnMatrix<S>&, S, VnMatrix<S>&, VnMatrix<S>&,              \
                                  VnMatrix<S>&);                                                                      \
  template void VnLeakyBackward<S>(const VnMatrix<S>&, const VnMatrix<S>&, const VnMatrix<S>&, const VnMatrix<S>&, S, \
                                   const VnMatrix<S>&, VnMatrix<S>&, VnMatrix<S>&);                                   \
  template VnMatrix<S> VnMeanOverPoints<S>(const VnMatrix<S>&);

NGDF_INSTANTIATE_VN(float)
NGDF_INSTANTIATE_VN(double)

}  // namespace ngdf
