// Matrix products with bfloat16 inputs and float accumulation (AVX512-BF16 vdpbf16ps): C = W X
// for a float weight matrix W packed once, and float activations X converted on each call. Inputs
// are rounded to bfloat16 (8 significant bits), products are summed in float: results agree with
// float products to about 2e-3 of the result's largest entry (bench/bf16_gemm_bench).
//
// Bf16ProductsAvailable() says whether this build and CPU have the instructions; without them
// Bf16Product falls back to the same arithmetic in scalar code (bfloat16 inputs, float sums), so
// results are the same numbers either way and tests run everywhere.
#pragma once

#include <cstdint>
#include <vector>

namespace ngdf {

bool Bf16ProductsAvailable();

// W (rows x cols) or its transpose, taken from a row-major float matrix with a row stride, as
// bfloat16 pairs: per block of 32 rows and per pair of columns, the 32 rows' two entries side by
// side. Rows are padded to a multiple of 32 and columns to an even count with zeros.
class Bf16PackedMatrix {
 public:
  // `transpose`: pack the transpose of the (source_rows x source_cols) matrix instead.
  void Pack(const float* source, int64_t source_rows, int64_t source_cols, int64_t row_stride, bool transpose);
  int64_t rows() const { return rows_; }
  int64_t cols() const { return cols_; }
  int64_t pairs() const { return (cols_ + 1) / 2; }
  const uint16_t* block(int64_t first_row) const { return data_.data() + first_row * pairs() * 2; }

 private:
  int64_t rows_ = 0, cols_ = 0;
  std::vector<uint16_t> data_;
};

// C (w.rows() x n, column stride c_stride) = W X, or += when `accumulate`; X holds n columns of
// w.cols() floats with column stride x_stride. `scratch` holds X in bfloat16 between calls.
void Bf16Product(const Bf16PackedMatrix& w, const float* x, int64_t x_stride, int64_t n, float* c, int64_t c_stride,
                 bool accumulate, std::vector<uint16_t>& scratch);

}  // namespace ngdf
