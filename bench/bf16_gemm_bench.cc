// bfloat16 dot products (models/bf16_products.h: AVX512-BF16 vdpbf16ps, float accumulation)
// against Eigen's float32 product at the VN encoder's block shapes: W (out x in, row-major
// weights) times X (in x 288, one chunk of 96 points x 3 coordinates), one thread. The bf16 path
// packs W once (as the encoder does per cloud) and converts X on every call (in its time). Prints
// GFLOP/s of both and the largest error of each against a double product, relative to the
// largest entry of the result.
//   build/bench/bf16_gemm_bench
#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <vector>

#include "bench/bench_util.h"
#include "models/bf16_products.h"

namespace {
using RowMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using Matrix = Eigen::MatrixXf;

double RelativeError(const Matrix& c, const Eigen::MatrixXd& exact) {
  return (c.cast<double>() - exact).cwiseAbs().maxCoeff() / exact.cwiseAbs().maxCoeff();
}
}  // namespace

int main() {
  // (out, in): the block products of NDF's encoder (hidden 128): actvn_0 dir, fc_0, actvn_1 / fc_1.
  const int shapes[][2] = {{256, 256}, {128, 256}, {128, 128}};
  const int columns = 288;
  for (const auto& shape : shapes) {
    const int out = shape[0], in = shape[1];
    const RowMatrix w = RowMatrix::Random(out, in) / std::sqrt(float(in));
    const Matrix x = Matrix::Random(in, columns);
    const Eigen::MatrixXd exact = w.cast<double>() * x.cast<double>();
    Matrix c(out, columns);
    const double flop = 2.0 * out * in * columns;
    const double eigen_s = ngdf::bench::SecondsPerCall([&] { c.noalias() = w * x; });
    std::printf("INFO %dx%d x %dx%d eigen float32: %.1f GFLOP/s, error %.2e\n", out, in, in, columns,
                flop / eigen_s / 1e9, RelativeError(c, exact));
    std::printf("RESULT gemm_%dx%dx%d_eigen_fp32 %.4g GFLOP/s\n", out, in, columns, flop / eigen_s / 1e9);
    ngdf::Bf16PackedMatrix packed;
    packed.Pack(w.data(), out, in, in, false);
    std::vector<uint16_t> scratch;
    const double bf16_s = ngdf::bench::SecondsPerCall(
        [&] { ngdf::Bf16Product(packed, x.data(), in, columns, c.data(), out, false, scratch); });
    std::printf("INFO %dx%d x %dx%d bf16 dot products%s: %.1f GFLOP/s (%.2fx), error %.2e\n", out, in, in, columns,
                ngdf::Bf16ProductsAvailable() ? "" : " (scalar fallback: no AVX512-BF16)", flop / bf16_s / 1e9,
                eigen_s / bf16_s, RelativeError(c, exact));
    std::printf("RESULT gemm_%dx%dx%d_bf16 %.4g GFLOP/s\n", out, in, columns, flop / bf16_s / 1e9);
  }
  return 0;
}
