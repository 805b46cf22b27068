// Elementwise kernels: add with rescaling, multiply (with row broadcast for FiLM), ReLU/clamp.
#include "dpga/dpga.h"
#include "dpga_shared/fixed_point.h"
#include "requant_internal.h"

namespace dpga {
namespace kernels {
namespace {
inline int32_t clamp(int32_t v, int32_t lo, int32_t hi) { return v < lo ? lo : (v > hi ? hi : v); }
}  // namespace

void add_s8(const int8_t* in1, const int8_t* in2, int32_t count, const AddParams& p, int8_t* out) {
  // Parameters in locals: stores through int8_t* may alias p, which would reload them per element.
  const detail::Rescale r1 = detail::make_rescale(p.multiplier1, p.shift1);
  const detail::Rescale r2 = detail::make_rescale(p.multiplier2, p.shift2);
  const detail::Rescale ro = detail::make_rescale(p.out_multiplier, p.out_shift);
  const int32_t zp1 = p.zero_point1, zp2 = p.zero_point2, left = p.left_shift, zpo = p.out_zero_point;
  const int32_t lo = p.act_min, hi = p.act_max;
  // Each input's rescaled value depends on its int8 alone: with enough elements, two 256-entry
  // tables (2 KiB of stack) replace two of the three requantizations per element.
  constexpr int32_t kTableMinCount = 512;
  if (count >= kTableMinCount) {
    int32_t table1[256], table2[256];
    // |v - zp| <= 383 < 2^9 and left <= 22 keep (v - zp) << left below 2^31: no saturation, so the
    // shifted inputs step by 2^left, and plain rescales need no left shift either.
    const bool unsaturated = zp1 >= -255 && zp1 <= 255 && zp2 >= -255 && zp2 <= 255 && left >= 0 && left <= 22;
    if (unsaturated && left <= 21 && detail::fast_scale_applies(p.multiplier1, p.shift1) &&
        detail::fast_scale_applies(p.multiplier2, p.shift2)) {
      // left <= 21: |v - zp| 2^left <= 383 2^21 < 2^30, so rescale_fast.
      const detail::FastScale f1 = detail::make_fast_scale(p.multiplier1, p.shift1);
      const detail::FastScale f2 = detail::make_fast_scale(p.multiplier2, p.shift2);
      const uint32_t step = uint32_t{1} << left;
      uint32_t x1 = static_cast<uint32_t>(-128 - zp1) << left, x2 = static_cast<uint32_t>(-128 - zp2) << left;
      for (int32_t i = 0; i < 256; ++i, x1 += step, x2 += step) {
        table1[i] = detail::rescale_fast(f1, static_cast<int32_t>(x1));
        table2[i] = detail::rescale_fast(f2, static_cast<int32_t>(x2));
      }
    } else if (unsaturated && detail::rescale_is_plain(r1) && detail::rescale_is_plain(r2)) {
      const uint32_t step = uint32_t{1} << left;
      uint32_t x1 = static_cast<uint32_t>(-128 - zp1) << left, x2 = static_cast<uint32_t>(-128 - zp2) << left;
      for (int32_t i = 0; i < 256; ++i, x1 += step, x2 += step) {
        table1[i] = detail::rescale_plain(r1, static_cast<int32_t>(x1));
        table2[i] = detail::rescale_plain(r2, static_cast<int32_t>(x2));
      }
    } else {
      for (int32_t v = -128; v < 128; ++v) {
        table1[v + 128] = detail::rescale(r1, detail::saturating_left_shift(v - zp1, left));
        table2[v + 128] = detail::rescale(r2, detail::saturating_left_shift(v - zp2, left));
      }
    }
    const int32_t* t1 = table1 + 128;
    const int32_t* t2 = table2 + 128;
    // Both tables' largest |entry| summing below 2^30: the sum needs no saturation and the output
    // takes rescale_fast (the output shift permitting).
    uint32_t max1 = 0, max2 = 0;
    for (int32_t i = 0; i < 256; ++i) {
      const uint32_t a1 = table1[i] < 0 ? 0u - static_cast<uint32_t>(table1[i]) : static_cast<uint32_t>(table1[i]);
      const uint32_t a2 = table2[i] < 0 ? 0u - static_cast<uint32_t>(table2[i]) : static_cast<uint32_t>(table2[i]);
      max1 = a1 > max1 ? a1 : max1;
      max2 = a2 > max2 ? a2 : max2;
    }
    if (lo == -128 && hi == 127 && detail::fast_scale_applies(p.out_multiplier, p.out_shift) && max1 < (1u << 30) &&
        max2 <= static_cast<uint32_t>(detail::kFastScaleBound) - max1) {
      const detail::FastScale f = detail::make_fast_scale(p.out_multiplier, p.out_shift);
      for (int32_t i = 0; i < count; ++i)
        out[i] = static_cast<int8_t>(detail::add_zero_point_sat8(detail::rescale_fast(f, t1[in1[i]] + t2[in2[i]]), zpo));
      return;
    }
    if (detail::rescale_is_plain(ro) && lo == -128 && hi == 127) {  // the usual parameters
      for (int32_t i = 0; i < count; ++i) {
#if defined(__ARM_FEATURE_DSP)
        const int32_t sum = __builtin_arm_qadd(t1[in1[i]], t2[in2[i]]);  // == saturate_to_int32 of the sum
#else
        const int32_t sum = fx::saturate_to_int32(static_cast<int64_t>(t1[in1[i]]) + t2[in2[i]]);
#endif
        out[i] = static_cast<int8_t>(detail::add_zero_point_sat8(detail::rescale_plain(ro, sum), zpo));
      }
      return;
    }
    for (int32_t i = 0; i < count; ++i) {
      const int32_t sum = fx::saturate_to_int32(static_cast<int64_t>(t1[in1[i]]) + t2[in2[i]]);
      const int32_t v = detail::rescale(ro, sum);
      out[i] = static_cast<int8_t>(clamp(fx::saturate_to_int32(static_cast<int64_t>(v) + zpo), lo, hi));
    }
    return;
  }
  for (int32_t i = 0; i < count; ++i) {
    const int32_t x1 = detail::rescale(r1, detail::saturating_left_shift(in1[i] - zp1, left));
    const int32_t x2 = detail::rescale(r2, detail::saturating_left_shift(in2[i] - zp2, left));
    const int32_t sum = fx::saturate_to_int32(static_cast<int64_t>(x1) + x2);
    const int32_t v = detail::rescale(ro, sum);
    out[i] = static_cast<int8_t>(clamp(fx::saturate_to_int32(static_cast<int64_t>(v) + zpo), lo, hi));
  }
}

void mul_s8(const int8_t* in1, int32_t zero_point1, const int8_t* in2, int32_t zero_point2, int32_t rows,
            int32_t cols, int32_t in2_row_stride, int32_t multiplier, int32_t shift, int32_t out_zero_point,
            int32_t act_min, int32_t act_max, int8_t* out) {
  const detail::Rescale rs = detail::make_rescale(multiplier, shift);
  for (int32_t r = 0; r < rows; ++r) {
    const int8_t* a = in1 + r * cols;
    const int8_t* b = in2 + r * in2_row_stride;
    int8_t* o = out + r * cols;
    for (int32_t c = 0; c < cols; ++c) {
      const int32_t prod = (a[c] - zero_point1) * (b[c] - zero_point2);
      const int64_t v = static_cast<int64_t>(detail::rescale(rs, prod)) + out_zero_point;
      o[c] = static_cast<int8_t>(clamp(fx::saturate_to_int32(v), act_min, act_max));
    }
  }
}

void relu_s8(const int8_t* in, int32_t count, int32_t zero_point, int32_t act_max, int8_t* out) {
  const int32_t lo = zero_point > -128 ? zero_point : -128;
  for (int32_t i = 0; i < count; ++i) out[i] = static_cast<int8_t>(clamp(in[i], lo, act_max));
}

}  // namespace kernels
}  // namespace dpga
