// Vector-neuron layers (Deng et al. 2021, as NDF uses them): features are C channels of 3-vectors
// per point, stored (C x 3N) column-major with column 3n + k holding coordinate k of point n.
// Every layer mixes channels only, never coordinates, which makes it SO(3)-equivariant:
// rotating every 3-vector of the input rotates every 3-vector of the output.
//
// Each layer is a forward/backward pair; backward accumulates (+=) weight gradients and writes
// (=) input gradients. Weights are row-major (out x in), PyTorch's nn.Linear(in, out, bias=False).
#pragma once

#include <Eigen/Core>
#include <cstdint>

namespace ngdf {

template <typename S>
using VnMatrix = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;
template <typename S>
using VnWeights = Eigen::Map<const Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>;
template <typename S>
using VnWeightGrads = Eigen::Map<Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>;

inline constexpr double kVnEpsilon = 1e-6;

// dW += dy x^T; dx = W^T dy (when dx is not null).
template <typename S, typename In, typename Grad>
void VnLinearBackward(const VnWeights<S>& weight, const In& x, const Grad& dy, VnWeightGrads<S>* dweight,
                      VnMatrix<S>* dx) {
  if (dweight) dweight->noalias() += dy * x.transpose();
  if (dx) dx->noalias() = weight.transpose() * dy;
}

// The VN leaky ReLU on features p with directions d (both C x 3N): where <p, d> >= 0 keep p,
// else remove p's component along d; out = slope p + (1 - slope) (that). Stores <p,d> and |d|^2
// (C x N) for the backward pass.
template <typename S>
void VnLeakyForward(const VnMatrix<S>& p, const VnMatrix<S>& d, S slope, VnMatrix<S>& y, VnMatrix<S>& dot,
                    VnMatrix<S>& norm2);
// Gradients of the above with respect to p and d (written, not accumulated).
template <typename S>
void VnLeakyBackward(const VnMatrix<S>& p, const VnMatrix<S>& d, const VnMatrix<S>& dot, const VnMatrix<S>& norm2,
                     S slope, const VnMatrix<S>& dy, VnMatrix<S>& dp, VnMatrix<S>& dd);

}  // namespace ngdf
