#include "models/vn_layers.h"

namespace ngdf {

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
  const int64_t channels = p.rows(), points = p.cols() / 3;
  dp.resize(channels, p.cols());
  dd.resize(channels, p.cols());
  const S keep = S(1) - slope;
  // On the removed branch (<p,d> < 0) y = p - a d with a = (1 - slope) <p,d> / den, den = |d|^2 + eps:
  //   dp = dy - gi d,  dd = -a dy - gi p + 2 <p,d> gi / den d,  with gi = (1 - slope) <dy,d> / den.
  Eigen::Array<S, Eigen::Dynamic, 1> inverse(channels), branch(channels), gi(channels), a(channels), b(channels);
  for (int64_t n = 0; n < points; ++n) {
    const auto dot_n = dot.col(n).array();
    inverse = S(1) / (norm2.col(n).array() + S(kVnEpsilon));
    branch = keep * (dot_n < S(0)).template cast<S>();
    const auto d0 = d.col(3 * n).array(), d1 = d.col(3 * n + 1).array(), d2 = d.col(3 * n + 2).array();
    const auto g0 = dy.col(3 * n).array(), g1 = dy.col(3 * n + 1).array(), g2 = dy.col(3 * n + 2).array();
    gi = branch * (g0 * d0 + g1 * d1 + g2 * d2) * inverse;
    a = branch * dot_n * inverse;
    b = S(2) * dot_n * inverse * gi;
    for (int k = 0; k < 3; ++k) {
      const auto d_k = d.col(3 * n + k).array(), g_k = dy.col(3 * n + k).array(), p_k = p.col(3 * n + k).array();
      dp.col(3 * n + k).array() = g_k - gi * d_k;
      dd.col(3 * n + k).array() = b * d_k - a * g_k - gi * p_k;
    }
  }
}

#define NGDF_INSTANTIATE_VN(S)                                                                                        \
  template void VnLeakyForward<S>(const VnMatrix<S>&, const VnMatrix<S>&, S, VnMatrix<S>&, VnMatrix<S>&,              \
                                  VnMatrix<S>&);                                                                      \
  template void VnLeakyBackward<S>(const VnMatrix<S>&, const VnMatrix<S>&, const VnMatrix<S>&, const VnMatrix<S>&, S, \
                                   const VnMatrix<S>&, VnMatrix<S>&, VnMatrix<S>&);

NGDF_INSTANTIATE_VN(float)
NGDF_INSTANTIATE_VN(double)

}  // namespace ngdf
