// float32 GEMM at the decoder's layer shapes, one thread: Eigen (this build's flags) against
// OpenBLAS's cblas_sgemm when Debian's libopenblas-dev is installed. The numbers behind keeping
// Eigen's products in models/ (docs/experiments/trainer.md, "Trainer").
//   build/bench/gemm_shapes_bench
#include <Eigen/Core>
#include <chrono>
#include <cstdio>
#ifdef NGDF_HAVE_OPENBLAS
#include <cblas.h>
#endif

#include "bench/bench_util.h"

namespace {
using RowMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using Matrix = Eigen::MatrixXf;

}  // namespace

int main() {
#ifdef NGDF_HAVE_OPENBLAS
  openblas_set_num_threads(1);
#endif
  // (out rows of W, in, batch): W (out x in, row-major) times X (in x batch), as MlpForward does.
  const int shapes[][3] = {{512, 775, 20}, {512, 512, 20}, {512, 775, 256}, {512, 512, 256}};
  for (const auto& shape : shapes) {
    const int out = shape[0], in = shape[1], batch = shape[2];
    const RowMatrix w = RowMatrix::Random(out, in);
    const Matrix x = Matrix::Random(in, batch);
    Matrix y(out, batch);
    const double gflop = 2.0 * out * in * batch / 1e9;
    const double eigen = gflop / ngdf::bench::SecondsPerCall([&] { y.noalias() = w * x; });
    std::printf("RESULT gemm_eigen_%dx%dx%d_t1 %.4g GFLOP/s\n", out, in, batch, eigen);
#ifdef NGDF_HAVE_OPENBLAS
    const double blas = gflop / ngdf::bench::SecondsPerCall([&] {
                          cblas_sgemm(CblasColMajor, CblasTrans, CblasNoTrans, out, batch, in, 1.0f, w.data(), in,
                                      x.data(), in, 0.0f, y.data(), out);
                        });
    std::printf("RESULT gemm_openblas_%dx%dx%d_t1 %.4g GFLOP/s\n", out, in, batch, blas);
#endif
  }
  return 0;
}
