#include "models/bf16_products.h"

#include <algorithm>
#include <cstring>

#if defined(__AVX512BF16__) && defined(__AVX512F__)
#include <immintrin.h>
#define NGDF_HAVE_AVX512_BF16 1
#endif

namespace ngdf {
namespace {

constexpr int64_t kRows = 32;  // rows of C per tile: two vectors of 16 floats
constexpr int kCols = 8;       // columns of C per tile: 16 accumulators in all

uint16_t ToBf16(float value) {  // round to nearest even (finite values)
  uint32_t bits = 0;
  std::memcpy(&bits, &value, 4);
  bits += 0x7fffu + ((bits >> 16) & 1u);
  return uint16_t(bits >> 16);
}

float FromBf16(uint16_t value) {
  const uint32_t bits = uint32_t(value) << 16;
  float result = 0;
  std::memcpy(&result, &bits, 4);
  return result;
}

// X's n columns in bfloat16, each padded with zeros to 2 * pairs entries.
void ConvertColumns(const float* x, int64_t x_stride, int64_t rows, int64_t n, int64_t pairs,
                    std::vector<uint16_t>& out) {
  const int64_t stride = 2 * pairs;
  out.assign(size_t(stride * n), 0);
  for (int64_t j = 0; j < n; ++j) {
    const float* column = x + j * x_stride;
    uint16_t* target = out.data() + j * stride;
    int64_t k = 0;
#ifdef NGDF_HAVE_AVX512_BF16
    for (; k + 16 <= rows; k += 16) {
      const __m256bh v = _mm512_cvtneps_pbh(_mm512_loadu_ps(column + k));
      std::memcpy(target + k, &v, 32);
    }
#endif
    for (; k < rows; ++k) target[k] = ToBf16(column[k]);
  }
}

#ifdef NGDF_HAVE_AVX512_BF16
template <int Cols>
void Tile(const uint16_t* a, int64_t pairs, const uint16_t* xb, int64_t xb_stride, float* c, int64_t c_stride,
          int64_t valid_rows, bool accumulate) {
  const __mmask16 mask0 = valid_rows >= 16 ? __mmask16(0xffff) : __mmask16((1u << valid_rows) - 1);
  const __mmask16 mask1 = valid_rows >= 32  ? __mmask16(0xffff)
                          : valid_rows > 16 ? __mmask16((1u << (valid_rows - 16)) - 1)
                                            : __mmask16(0);
  __m512 acc0[Cols], acc1[Cols];
  for (int q = 0; q < Cols; ++q) {
    acc0[q] = accumulate ? _mm512_maskz_loadu_ps(mask0, c + q * c_stride) : _mm512_setzero_ps();
    acc1[q] = accumulate ? _mm512_maskz_loadu_ps(mask1, c + q * c_stride + 16) : _mm512_setzero_ps();
  }
  for (int64_t p = 0; p < pairs; ++p) {
    const __m512bh a0 = (__m512bh)_mm512_loadu_si512(a + p * 2 * kRows);
    const __m512bh a1 = (__m512bh)_mm512_loadu_si512(a + p * 2 * kRows + 32);
    for (int q = 0; q < Cols; ++q) {
      int32_t pair = 0;
      std::memcpy(&pair, xb + q * xb_stride + 2 * p, 4);
      const __m512bh b = (__m512bh)_mm512_set1_epi32(pair);
      acc0[q] = _mm512_dpbf16_ps(acc0[q], a0, b);
      acc1[q] = _mm512_dpbf16_ps(acc1[q], a1, b);
    }
  }
  for (int q = 0; q < Cols; ++q) {
    _mm512_mask_storeu_ps(c + q * c_stride, mask0, acc0[q]);
    _mm512_mask_storeu_ps(c + q * c_stride + 16, mask1, acc1[q]);
  }
}

using TileFunction = void (*)(const uint16_t*, int64_t, const uint16_t*, int64_t, float*, int64_t, int64_t, bool);
constexpr TileFunction kTiles[kCols + 1] = {nullptr, Tile<1>, Tile<2>, Tile<3>, Tile<4>,
                                            Tile<5>, Tile<6>, Tile<7>, Tile<8>};
#endif

// The same sums in scalar code: bfloat16 inputs, float products and sums.
void ScalarProduct(const Bf16PackedMatrix& w, const uint16_t* xb, int64_t xb_stride, int64_t n, float* c,
                   int64_t c_stride, bool accumulate) {
  for (int64_t j = 0; j < n; ++j)
    for (int64_t r = 0; r < w.rows(); ++r) {
      const uint16_t* a = w.block(r - r % kRows) + 2 * (r % kRows);
      float sum = accumulate ? c[j * c_stride + r] : 0.0f;
      for (int64_t p = 0; p < w.pairs(); ++p) {
        const uint16_t* pair = a + p * 2 * kRows;
        sum += FromBf16(pair[1]) * FromBf16(xb[j * xb_stride + 2 * p + 1]) +
               FromBf16(pair[0]) * FromBf16(xb[j * xb_stride + 2 * p]);
      }
      c[j * c_stride + r] = sum;
    }
}

}  // namespace

bool Bf16ProductsAvailable() {
#ifdef NGDF_HAVE_AVX512_BF16
  return __builtin_cpu_supports("avx512bf16");
#else
  return false;
#endif
}

void Bf16PackedMatrix::Pack(const float* source, int64_t source_rows, int64_t source_cols, int64_t row_stride,
                            bool transpose) {
  rows_ = transpose ? source_cols : source_rows;
  cols_ = transpose ? source_rows : source_cols;
  const int64_t padded_rows = (rows_ + kRows - 1) / kRows * kRows;
  data_.assign(size_t(padded_rows * pairs() * 2), 0);
  auto at = [&](int64_t r, int64_t c) { return transpose ? source[c * row_stride + r] : source[r * row_stride + c]; };
  for (int64_t r = 0; r < rows_; ++r) {
    uint16_t* row = data_.data() + (r - r % kRows) * pairs() * 2 + 2 * (r % kRows);
    for (int64_t c = 0; c < cols_; ++c) row[(c / 2) * 2 * kRows + c % 2] = ToBf16(at(r, c));
  }
}

void Bf16Product(const Bf16PackedMatrix& w, const float* x, int64_t x_stride, int64_t n, float* c, int64_t c_stride,
                 bool accumulate, std::vector<uint16_t>& scratch) {
  const int64_t pairs = w.pairs(), xb_stride = 2 * pairs;
  ConvertColumns(x, x_stride, w.cols(), n, pairs, scratch);
#ifdef NGDF_HAVE_AVX512_BF16
  if (Bf16ProductsAvailable()) {
    for (int64_t j0 = 0; j0 < n; j0 += kCols) {
      const int cols = int(std::min<int64_t>(kCols, n - j0));
      for (int64_t block = 0; block < w.rows(); block += kRows)
        kTiles[cols](w.block(block), pairs, scratch.data() + j0 * xb_stride, xb_stride, c + j0 * c_stride + block,
                     c_stride, std::min(kRows, w.rows() - block), accumulate);
    }
    return;
  }
#endif
  ScalarProduct(w, scratch.data(), xb_stride, n, c, c_stride, accumulate);
}

}  // namespace ngdf
