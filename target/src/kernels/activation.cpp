// Table activations (tables generated on the host and stored in the model) and softmax with an
// exp table: no transcendental function is ever evaluated on the target.
#include "dpga/dpga.h"
#include "dpga_shared/fixed_point.h"

namespace dpga {
namespace kernels {

void lut_s8(const int8_t* in, int32_t count, const int8_t* table256, int8_t* out) {
  const int8_t* centre = table256 + 128;  // indexed by the signed value directly
  for (int32_t i = 0; i < count; ++i) out[i] = centre[in[i]];
}

// lut_s16: kernels/wide.cpp, with the other int16-activation tables.

void softmax_s8_s16(const int8_t* in, int32_t rows, int32_t cols, const uint16_t* exp_table256, int16_t* out) {
  for (int32_t r = 0; r < rows; ++r) {
    const int8_t* x = in + r * cols;
    int16_t* o = out + r * cols;
    int32_t mx = -128;
    for (int32_t c = 0; c < cols; ++c) mx = x[c] > mx ? x[c] : mx;
    uint32_t sum = 0;
    for (int32_t c = 0; c < cols; ++c) sum += exp_table256[mx - x[c]];
    if (sum == 0) sum = 1;  // only with a degenerate table; keeps the division defined
    const uint32_t inv = ((1u << 30) + sum / 2u) / sum;
    for (int32_t c = 0; c < cols; ++c) {
      const uint64_t p = (static_cast<uint64_t>(exp_table256[mx - x[c]]) * inv + (1u << 14)) >> 15;
      o[c] = static_cast<int16_t>(p > 32767u ? 32767u : p);
    }
  }
}

}  // namespace kernels
}  // namespace dpga
