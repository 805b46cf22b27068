// Elementwise kernels: add with rescaling, multiply (with row broadcast for FiLM), ReLU/clamp.
#include "dpga/dpga.h"
#include "dpga_shared/fixed_point.h"

namespace dpga {
namespace kernels {
namespace {
inline int32_t clamp(int32_t v, int32_t lo, int32_t hi) { return v < lo ? lo : (v > hi ? hi : v); }
}  // namespace

void add_s8(const int8_t* in1, const int8_t* in2, int32_t count, const AddParams& p, int8_t* out) {
  for (int32_t i = 0; i < count; ++i) {
    const int32_t x1 = fx::requantize(fx::saturating_left_shift(in1[i] - p.zero_point1, p.left_shift), p.multiplier1, p.shift1);
    const int32_t x2 = fx::requantize(fx::saturating_left_shift(in2[i] - p.zero_point2, p.left_shift), p.multiplier2, p.shift2);
    const int32_t sum = fx::saturate_to_int32(static_cast<int64_t>(x1) + x2);
    const int64_t v = static_cast<int64_t>(fx::requantize(sum, p.out_multiplier, p.out_shift)) + p.out_zero_point;
    out[i] = static_cast<int8_t>(clamp(static_cast<int32_t>(fx::saturate_to_int32(v)), p.act_min, p.act_max));
  }
}

void mul_s8(const int8_t* in1, int32_t zero_point1, const int8_t* in2, int32_t zero_point2, int32_t rows,
            int32_t cols, int32_t in2_row_stride, int32_t multiplier, int32_t shift, int32_t out_zero_point,
            int32_t act_min, int32_t act_max, int8_t* out) {
  for (int32_t r = 0; r < rows; ++r) {
    const int8_t* a = in1 + r * cols;
    const int8_t* b = in2 + r * in2_row_stride;
    int8_t* o = out + r * cols;
    for (int32_t c = 0; c < cols; ++c) {
      const int32_t prod = (a[c] - zero_point1) * (b[c] - zero_point2);
      const int64_t v = static_cast<int64_t>(fx::requantize(prod, multiplier, shift)) + out_zero_point;
      o[c] = static_cast<int8_t>(clamp(static_cast<int32_t>(fx::saturate_to_int32(v)), act_min, act_max));
    }
  }
}

void relu_s8(const int8_t* in, int32_t count, int32_t zero_point, int32_t act_max, int8_t* out) {
  const int32_t lo = zero_point > -128 ? zero_point : -128;
  for (int32_t i = 0; i < count; ++i) out[i] = static_cast<int8_t>(clamp(in[i], lo, act_max));
}

}  // namespace kernels
}  // namespace dpga
