// Kernels for the U-Net's int16 activation tensors (kernels/wide.h; docs/fixed-point.md §7,
// "int16 activations"). Portable loops; the only Arm-specific forms are saturating adds (QADD),
// which give the same int32 as the int64 sums they replace, and the transposed conv's output
// channels tiled by 4 (dot4_s16_s8, the same sums as the reference loop).
#include "wide.h"

#include "dpga_shared/fixed_point.h"
#include "dot_internal.h"  // dot_s16_s8
#include "requant_internal.h"

namespace dpga {
namespace kernels {
namespace {

// t[i] + round_half_away((t[i+1] - t[i]) f / 128) at u = x + 32768 = 128 i + f (lut_s16's
// definition), addressed from the table's middle: u and x differ by 2^15, a multiple of 128, so
// i - 256 = x >> 7 and f = x & 127. |d f| < 2^23, so the rounding is (p + 64 - [p < 0]) >> 7 (the
// identity of requant_internal.h's rescale_fast). The result lies between t[i] and t[i+1]: int16.
inline int32_t interpolate513(const int16_t* table, int32_t x) {
  const int16_t* t = table + 256 + (x >> 7);
  const int32_t base = t[0];
  const int32_t p = (t[1] - base) * (x & 127);
  return base + ((p + 64 + (p >> 31)) >> 7);
}

inline int32_t sat_add32(int32_t a, int32_t b) {
#if defined(__ARM_FEATURE_DSP)
  return __builtin_arm_qadd(a, b);
#else
  return fx::saturate_to_int32(static_cast<int64_t>(a) + b);
#endif
}

inline int8_t out8(int32_t requantized, int32_t zp) {
  return fx::saturate_to_int8(sat_add32(requantized, zp));
}

}  // namespace

void lut_s16(const int16_t* in, int32_t count, const int16_t* table513, int16_t* out) {
  for (int32_t i = 0; i < count; ++i) out[i] = static_cast<int16_t>(interpolate513(table513, in[i]));
}

void lut_s16_s8(const int16_t* in, int32_t count, const int16_t* table513, int8_t* out) {
  for (int32_t i = 0; i < count; ++i) out[i] = fx::saturate_to_int8(interpolate513(table513, in[i]));
}

void lut_s8_s16(const int8_t* in, int32_t count, const int16_t* table256, int16_t* out) {
  const int16_t* centre = table256 + 128;
  for (int32_t i = 0; i < count; ++i) out[i] = centre[in[i]];
}

void film_s16_s8(const int16_t* h, int32_t len, int32_t channels, const int16_t* scale, const int32_t* bias,
                 int32_t multiplier, int32_t shift, int32_t out_zero_point, int8_t* out) {
  const detail::Rescale rs = detail::make_rescale(multiplier, shift);
  for (int32_t t = 0; t < len; ++t)
    for (int32_t c = 0; c < channels; ++c) {
      // |Sc h| <= 2^30: the int32 product is exact and the saturated int64 sum is a saturating add.
      const int32_t pre = sat_add32(scale[c] * h[t * channels + c], bias[c]);
      out[t * channels + c] = out8(detail::rescale(rs, pre), out_zero_point);
    }
}

void add_s16_s8(const int16_t* in1, const int8_t* in2, int32_t count, const AddParams& p, int8_t* out) {
  const detail::Rescale r1 = detail::make_rescale(p.multiplier1, p.shift1);
  const detail::Rescale r2 = detail::make_rescale(p.multiplier2, p.shift2);
  const detail::Rescale ro = detail::make_rescale(p.out_multiplier, p.out_shift);
  const int32_t zp1 = p.zero_point1, zp2 = p.zero_point2, left = p.left_shift, zpo = p.out_zero_point;
  const int32_t lo = p.act_min, hi = p.act_max;
  // The int8 input's rescaled value depends on its byte alone: one 256-entry table.
  int32_t table2[256];
  for (int32_t v = -128; v < 128; ++v) table2[v + 128] = detail::rescale(r2, detail::saturating_left_shift(v - zp2, left));
  const int32_t* t2 = table2 + 128;
  for (int32_t i = 0; i < count; ++i) {
    // in1 - zp1 stays within int32 for |zp1| < 2^31 - 2^15 (the loader keeps zp1 in int16).
    const int32_t x1 = detail::rescale(r1, detail::saturating_left_shift(in1[i] - zp1, left));
    const int32_t sum = sat_add32(x1, t2[in2[i]]);
    const int32_t v = detail::rescale(ro, sum);
    int32_t s = sat_add32(v, zpo);
    s = s < lo ? lo : (s > hi ? hi : s);
    out[i] = static_cast<int8_t>(s);
  }
}

void film_s16_s16(const int16_t* h, int32_t len, int32_t channels, const int16_t* scale, const int32_t* bias,
                  int32_t multiplier, int32_t shift, int16_t* out) {
  const detail::Rescale rs = detail::make_rescale(multiplier, shift);
  for (int32_t t = 0; t < len; ++t)
    for (int32_t c = 0; c < channels; ++c) {
      const int32_t pre = sat_add32(scale[c] * h[t * channels + c], bias[c]);  // as film_s16_s8
      out[t * channels + c] = fx::saturate_to_int16(detail::rescale(rs, pre));
    }
}

void add_s16_s16(const int16_t* in1, const int16_t* in2, int32_t count, const AddParams& p, int16_t* out) {
  const detail::Rescale r1 = detail::make_rescale(p.multiplier1, p.shift1);
  const detail::Rescale r2 = detail::make_rescale(p.multiplier2, p.shift2);
  const detail::Rescale ro = detail::make_rescale(p.out_multiplier, p.out_shift);
  const int32_t zp1 = p.zero_point1, zp2 = p.zero_point2, left = p.left_shift, zpo = p.out_zero_point;
  const int32_t lo = p.act_min, hi = p.act_max;
  // The quantizer's parameters (zero points in int16, left shift 15, input scales <= 1/2): then
  // |x - zp| <= 65535 and 65535 2^15 < 2^31, so the saturating left shift is a plain one, and the
  // input rescales have no left shift (rescale_plain). The same integers in about half the
  // instructions of the general loop below (the int16 U-Net's residual adds).
  const bool zps16 = zp1 >= -32768 && zp1 <= 32767 && zp2 >= -32768 && zp2 <= 32767;
  if (zps16 && left >= 0 && left <= 15 && detail::rescale_is_plain(r1) && detail::rescale_is_plain(r2)) {
    const int32_t scale = int32_t{1} << left;
    const bool out_plain = detail::rescale_is_plain(ro);
    for (int32_t i = 0; i < count; ++i) {
      const int32_t x1 = detail::rescale_plain(r1, (in1[i] - zp1) * scale);
      const int32_t x2 = detail::rescale_plain(r2, (in2[i] - zp2) * scale);
      const int32_t sum = sat_add32(x1, x2);
      int32_t s = sat_add32(out_plain ? detail::rescale_plain(ro, sum) : detail::rescale(ro, sum), zpo);
      s = s < lo ? lo : (s > hi ? hi : s);
      out[i] = static_cast<int16_t>(s);
    }
    return;
  }
  for (int32_t i = 0; i < count; ++i) {
    const int32_t x1 = detail::rescale(r1, detail::saturating_left_shift(in1[i] - zp1, left));
    const int32_t x2 = detail::rescale(r2, detail::saturating_left_shift(in2[i] - zp2, left));
    int32_t s = sat_add32(detail::rescale(ro, sat_add32(x1, x2)), zpo);
    s = s < lo ? lo : (s > hi ? hi : s);
    out[i] = static_cast<int16_t>(s);
  }
}

void concat_s16(const int16_t* a, int32_t m_a, int32_t s_a, int32_t ca, const int16_t* b, int32_t m_b, int32_t s_b,
                int32_t cb, int32_t len, int16_t* out) {
  const int32_t c_out = ca + cb;
  const detail::Rescale ra = detail::make_rescale(m_a, s_a), rb = detail::make_rescale(m_b, s_b);
  for (int32_t t = 0; t < len; ++t) {
    for (int32_t c = 0; c < ca; ++c) out[t * c_out + c] = fx::saturate_to_int16(detail::rescale(ra, a[t * ca + c]));
    for (int32_t c = 0; c < cb; ++c) out[t * c_out + ca + c] = fx::saturate_to_int16(detail::rescale(rb, b[t * cb + c]));
  }
}

namespace {
// conv_transpose1d_s16's reference loop: one exact dot over in_c per (output, channel, tap).
void transpose_s16_reference(const int16_t* in, int32_t in_len, int32_t in_c, const int8_t* weights,
                             const int64_t* bias, int32_t out_len, int32_t out_c, int32_t k, int32_t stride,
                             int32_t pad, const Requant& rq, int16_t* out) {
  for (int32_t t = 0; t < out_len; ++t)
    for (int32_t oc = 0; oc < out_c; ++oc) {
      int64_t acc = bias != nullptr ? bias[oc] : 0;
      for (int32_t j = 0; j < k; ++j) {
        const int32_t num = t + pad - j;  // = i stride
        if (num < 0 || num % stride != 0 || num / stride >= in_len) continue;
        acc += detail::dot_s16_s8(in + (num / stride) * in_c, weights + (oc * k + j) * in_c, in_c);
      }
      out[t * out_c + oc] = static_cast<int16_t>(detail::output_stage64(acc, rq, oc));
    }
}

// The same sums with the output channels tiled by 4 (the Arm path, as conv1d_s16's):
// per (output, tap) one input row against 4 channels' weight rows (detail::dot4_s16_s8, the same
// chunks as dot_s16_s8 over in_c), the last out_c % 4 channels one by one.
void transpose_s16_tiled(const int16_t* in, int32_t in_len, int32_t in_c, const int8_t* weights,
                         const int64_t* bias, int32_t out_len, int32_t out_c, int32_t k, int32_t stride,
                         int32_t pad, const Requant& rq, int16_t* out) {
  const int32_t w_row = k * in_c;
  for (int32_t t = 0; t < out_len; ++t) {
    int16_t* o = out + t * out_c;
    int32_t oc = 0;
    for (; oc + 4 <= out_c; oc += 4) {
      int64_t acc[4];
      for (int32_t r = 0; r < 4; ++r) acc[r] = bias != nullptr ? bias[oc + r] : 0;
      for (int32_t j = 0; j < k; ++j) {
        const int32_t num = t + pad - j;  // = i stride
        if (num < 0 || num % stride != 0 || num / stride >= in_len) continue;
        detail::dot4_s16_s8(in + (num / stride) * in_c, weights + (oc * k + j) * in_c, w_row, in_c, acc);
      }
      for (int32_t r = 0; r < 4; ++r) o[oc + r] = static_cast<int16_t>(detail::output_stage64(acc[r], rq, oc + r));
    }
    for (; oc < out_c; ++oc) {
      int64_t acc = bias != nullptr ? bias[oc] : 0;
      for (int32_t j = 0; j < k; ++j) {
        const int32_t num = t + pad - j;
        if (num < 0 || num % stride != 0 || num / stride >= in_len) continue;
        acc += detail::dot_s16_s8(in + (num / stride) * in_c, weights + (oc * k + j) * in_c, in_c);
      }
      o[oc] = static_cast<int16_t>(detail::output_stage64(acc, rq, oc));
    }
  }
}
}  // namespace

void conv_transpose1d_s16(const int16_t* in, int32_t in_len, int32_t in_c, const int8_t* weights, const int64_t* bias,
                          int32_t out_len, int32_t out_c, int32_t k, int32_t stride, int32_t pad, const Requant& rq,
                          int16_t* out) {
#if defined(DPGA_KERNELS_SIMD32)
  transpose_s16_tiled(in, in_len, in_c, weights, bias, out_len, out_c, k, stride, pad, rq, out);
#else
  transpose_s16_reference(in, in_len, in_c, weights, bias, out_len, out_c, k, stride, pad, rq, out);
#endif
}

namespace detail {
void conv_transpose1d_s16_reference(const int16_t* in, int32_t in_len, int32_t in_c, const int8_t* weights,
                                    const int64_t* bias, int32_t out_len, int32_t out_c, int32_t k, int32_t stride,
                                    int32_t pad, const Requant& rq, int16_t* out) {
  transpose_s16_reference(in, in_len, in_c, weights, bias, out_len, out_c, k, stride, pad, rq, out);
}
void conv_transpose1d_s16_tiled(const int16_t* in, int32_t in_len, int32_t in_c, const int8_t* weights,
                                const int64_t* bias, int32_t out_len, int32_t out_c, int32_t k, int32_t stride,
                                int32_t pad, const Requant& rq, int16_t* out) {
  transpose_s16_tiled(in, in_len, in_c, weights, bias, out_len, out_c, k, stride, pad, rq, out);
}
}  // namespace detail

}  // namespace kernels
}  // namespace dpga
