#include "models/vn_layers.h"

namespace ngdf {

template <typename S>
void VnLeakyForward(const VnMatrix<S>& p, const VnMatrix<S>& d, S slope, VnMatrix<S>& y, VnMatrix<S>& dot,
                    VnMatrix<S>& norm2) {
  const int64_t channels = p.rows(), points = p.cols() / 3;
  y.resize(channels, p.cols());
  dot.resize(channels, points);
  norm2.resize(channels, points);
  for (int64_t n = 0; n < points; ++n) {
    const auto p_n = p.middleCols(3 * n, 3);
    const auto d_n = d.middleCols(3 * n, 3);
    dot.col(n) = p_n.cwiseProduct(d_n).rowwise().sum();
    norm2.col(n) = d_n.cwiseProduct(d_n).rowwise().sum();
    for (int64_t c = 0; c < channels; ++c) {
      const S pd = dot(c, n);
      const S scale = pd >= S(0) ? S(0) : pd / (norm2(c, n) + S(kVnEpsilon));
      for (int k = 0; k < 3; ++k) {
        const S kept = p(c, 3 * n + k) - scale * d(c, 3 * n + k);
        y(c, 3 * n + k) = slope * p(c, 3 * n + k) + (S(1) - slope) * kept;
      }
    }
  }
}

template <typename S>
void VnLeakyBackward(const VnMatrix<S>& p, const VnMatrix<S>& d, const VnMatrix<S>& dot, const VnMatrix<S>& norm2,
                     S slope, const VnMatrix<S>& dy, VnMatrix<S>& dp, VnMatrix<S>& dd) {
  const int64_t channels = p.rows(), points = p.cols() / 3;
  dp.resize(channels, p.cols());
  dd.resize(channels, p.cols());
  for (int64_t n = 0; n < points; ++n) {
    for (int64_t c = 0; c < channels; ++c) {
      const S pd = dot(c, n);
      if (pd >= S(0)) {
        for (int k = 0; k < 3; ++k) {
          dp(c, 3 * n + k) = dy(c, 3 * n + k);
          dd(c, 3 * n + k) = S(0);
        }
        continue;
      }
      // kept = p - a d with a = <p,d> / (|d|^2 + eps).
      const S denominator = norm2(c, n) + S(kVnEpsilon);
      const S a = pd / denominator;
      S g_dot_d = 0, g_dot_p = 0;
      S g[3];
      for (int k = 0; k < 3; ++k) {
        g[k] = (S(1) - slope) * dy(c, 3 * n + k);
        g_dot_d += g[k] * d(c, 3 * n + k);
        g_dot_p += g[k] * p(c, 3 * n + k);
      }
      (void)g_dot_p;
      for (int k = 0; k < 3; ++k) {
        const S p_k = p(c, 3 * n + k), d_k = d(c, 3 * n + k);
        // d kept / d p = I - d d^T / den ; d a / d d = p / den - 2 <p,d> d / den^2
        dp(c, 3 * n + k) = slope * dy(c, 3 * n + k) + g[k] - g_dot_d * d_k / denominator;
        dd(c, 3 * n + k) = -a * g[k] - g_dot_d * (p_k / denominator - S(2) * pd * d_k / (denominator * denominator));
      }
    }
  }
}

template <typename S>
VnMatrix<S> VnMeanOverPoints(const VnMatrix<S>& x) {
  const int64_t points = x.cols() / 3;
  VnMatrix<S> mean = VnMatrix<S>::Zero(x.rows(), 3);
  for (int64_t n = 0; n < points; ++n) mean += x.middleCols(3 * n, 3);
  return mean / S(points);
}

#define NGDF_INSTANTIATE_VN(S)                                                                                    \
  template void VnLeakyForward<S>(const VnMatrix<S>&, const VnMatrix<S>&, S, VnMatrix<S>&, VnMatrix<S>&,          \
                                  VnMatrix<S>&);                                                                  \
  template void VnLeakyBackward<S>(const VnMatrix<S>&, const VnMatrix<S>&, const VnMatrix<S>&, const VnMatrix<S>&, \
                                   S, const VnMatrix<S>&, VnMatrix<S>&, VnMatrix<S>&);                            \
  template VnMatrix<S> VnMeanOverPoints<S>(const VnMatrix<S>&);

NGDF_INSTANTIATE_VN(float)
NGDF_INSTANTIATE_VN(double)

}  // namespace ngdf
