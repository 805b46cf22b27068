// The DP-GA graph's own integer operations (attention P x V, FiLM, concatenation, keypoint head,
// override merge, conversions, DDIM step, actions), exactly as docs/quantization.md section 2 and
// docs/model-format.md section 3.5 define them.
#include <string.h>

#include "dpga/dpga.h"
#include "dot_internal.h"  // DPGA_KERNELS_SIMD32 and the ACLE intrinsics
#include "dpga_shared/fixed_point.h"
#include "requant_internal.h"

namespace dpga {
namespace kernels {
namespace {

inline int8_t out8(int32_t requantized, int32_t zp) {
#if defined(__ARM_FEATURE_DSP)
  return static_cast<int8_t>(__builtin_arm_ssat(__builtin_arm_qadd(requantized, zp), 8));
#else
  return fx::saturate_to_int8(fx::saturate_to_int32(static_cast<int64_t>(requantized) + zp));
#endif
}

// a + b on int64, saturating instead of overflowing.
inline int64_t add_sat64(int64_t a, int64_t b) {
  const int64_t kMax = 0x7FFFFFFFFFFFFFFFll, kMin = -kMax - 1;
  if (b > 0 && a > kMax - b) return kMax;
  if (b < 0 && a < kMin - b) return kMin;
  return a + b;
}

}  // namespace

void pv_s16_s8(const int16_t* p, const int8_t* v, int32_t v_zero_point, int32_t lq, int32_t lk, int32_t e,
               int32_t head, int32_t head_dim, int32_t multiplier, int32_t shift, int32_t out_zero_point, int8_t* out) {
  const int32_t c0 = head * head_dim;
  const detail::Rescale rs = detail::make_rescale(multiplier, shift);
#if defined(DPGA_KERNELS_SIMD32)
  // Arm DSP path: the head's V columns transposed into int16 pairs (v_k - zp, v_k+1 - zp) once,
  // so each output is lk / 2 SMLAD against the probability row read two at a time; same sums.
  constexpr int32_t kMaxPackedV = 1024;  // words
  if (lk % 2 == 0 && head_dim * (lk / 2) <= kMaxPackedV) {
    uint32_t vt[kMaxPackedV];
    const int32_t words = lk / 2;
    for (int32_t n = 0; n < head_dim; ++n)
      for (int32_t w = 0; w < words; ++w) {
        const int32_t lo = v[(2 * w) * e + c0 + n] - v_zero_point, hi = v[(2 * w + 1) * e + c0 + n] - v_zero_point;
        vt[n * words + w] = (static_cast<uint32_t>(lo) & 0xFFFFu) | (static_cast<uint32_t>(hi) << 16);
      }
    // |acc| <= lk 2^15 (128 + |zp|) below 2^30: rescale_fast.
    const uint64_t v_max = 128u + static_cast<uint64_t>(v_zero_point < 0 ? -static_cast<int64_t>(v_zero_point) : v_zero_point);
    const bool fast = detail::fast_scale_applies(multiplier, shift) &&
                      static_cast<uint64_t>(lk) * 32768u * v_max <= detail::kFastScaleBound;
    const detail::FastScale f = fast ? detail::make_fast_scale(multiplier, shift) : detail::FastScale{0, 0, 0};
    for (int32_t m = 0; m < lq; ++m) {
      const int16_t* pr = p + m * lk;
      for (int32_t n = 0; n < head_dim; ++n) {
        const uint32_t* q = vt + n * words;
        int32_t acc = 0;
        for (int32_t w = 0; w < words; ++w) {
          uint32_t pp;
          memcpy(&pp, pr + 2 * w, 4);  // (p_2w, p_2w+1), little-endian halves
          acc = __smlad(pp, q[w], acc);
        }
        out[m * e + c0 + n] = out8(fast ? detail::rescale_fast(f, acc) : detail::rescale(rs, acc), out_zero_point);
      }
    }
    return;
  }
#endif
  for (int32_t m = 0; m < lq; ++m)
    for (int32_t n = 0; n < head_dim; ++n) {
      int32_t acc = 0;  // lk <= 256: 256 * 32767 * 255 < 2^31
      for (int32_t k = 0; k < lk; ++k) acc += p[m * lk + k] * (v[k * e + c0 + n] - v_zero_point);
      out[m * e + c0 + n] = out8(detail::rescale(rs, acc), out_zero_point);
    }
}

void film_s8(const int8_t* h, int32_t h_zero_point, int32_t len, int32_t channels, const int16_t* scale,
             const int32_t* bias, int32_t multiplier, int32_t shift, int32_t out_zero_point, int8_t* out) {
  const detail::Rescale rs = detail::make_rescale(multiplier, shift);
#if defined(DPGA_KERNELS_SIMD32)
  // With |zp| <= 32767 the product scale (h - zp) fits int32 (< 2^15 * 32895), so the saturated
  // int64 sum is QADD of it and the bias.
  if (h_zero_point >= -32767 && h_zero_point <= 32767 && detail::rescale_is_plain(rs)) {
    // |scale (h - zp)| <= 2^15 (128 + |zp|): with every |bias| adding below 2^30 the sum needs no
    // saturation and takes rescale_fast.
    const uint32_t product_max = (128u + static_cast<uint32_t>(h_zero_point < 0 ? -h_zero_point : h_zero_point)) << 15;
    uint32_t bias_max = 0;
    for (int32_t c = 0; c < channels; ++c) {
      const uint32_t b = bias[c] < 0 ? 0u - static_cast<uint32_t>(bias[c]) : static_cast<uint32_t>(bias[c]);
      bias_max = b > bias_max ? b : bias_max;
    }
    if (detail::fast_scale_applies(multiplier, shift) && product_max < (1u << 30) &&
        bias_max <= static_cast<uint32_t>(detail::kFastScaleBound) - product_max) {
      const detail::FastScale f = detail::make_fast_scale(multiplier, shift);
      for (int32_t t = 0; t < len; ++t)
        for (int32_t c = 0; c < channels; ++c)
          out[t * channels + c] =
              out8(detail::rescale_fast(f, scale[c] * (h[t * channels + c] - h_zero_point) + bias[c]), out_zero_point);
      return;
    }
    for (int32_t t = 0; t < len; ++t)
      for (int32_t c = 0; c < channels; ++c) {
        const int32_t pre = __qadd(scale[c] * (h[t * channels + c] - h_zero_point), bias[c]);
        out[t * channels + c] = out8(detail::rescale_plain(rs, pre), out_zero_point);
      }
    return;
  }
#endif
  for (int32_t t = 0; t < len; ++t)
    for (int32_t c = 0; c < channels; ++c) {
      const int64_t pre = static_cast<int64_t>(scale[c]) * (h[t * channels + c] - h_zero_point) + bias[c];
      out[t * channels + c] = out8(detail::rescale(rs, fx::saturate_to_int32(pre)), out_zero_point);
    }
}

void concat_s8(const int8_t* a, int32_t zp_a, int32_t m_a, int32_t s_a, int32_t ca, const int8_t* b, int32_t zp_b,
               int32_t m_b, int32_t s_b, int32_t cb, int32_t len, int32_t out_zero_point, int8_t* out) {
  const int32_t c_out = ca + cb;
  const detail::Rescale ra = detail::make_rescale(m_a, s_a), rb = detail::make_rescale(m_b, s_b);
  // |x - zp| <= 128 + |zp| below 2^30 for both inputs: rescale_fast.
  const bool small_zp = zp_a > -(1 << 29) && zp_a < (1 << 29) && zp_b > -(1 << 29) && zp_b < (1 << 29);
  if (small_zp && detail::fast_scale_applies(m_a, s_a) && detail::fast_scale_applies(m_b, s_b)) {
    const detail::FastScale fa = detail::make_fast_scale(m_a, s_a), fb = detail::make_fast_scale(m_b, s_b);
    for (int32_t t = 0; t < len; ++t) {
      for (int32_t c = 0; c < ca; ++c)
        out[t * c_out + c] = out8(detail::rescale_fast(fa, a[t * ca + c] - zp_a), out_zero_point);
      for (int32_t c = 0; c < cb; ++c)
        out[t * c_out + ca + c] = out8(detail::rescale_fast(fb, b[t * cb + c] - zp_b), out_zero_point);
    }
    return;
  }
  for (int32_t t = 0; t < len; ++t) {
    for (int32_t c = 0; c < ca; ++c)
      out[t * c_out + c] = out8(detail::rescale(ra, a[t * ca + c] - zp_a), out_zero_point);
    for (int32_t c = 0; c < cb; ++c)
      out[t * c_out + ca + c] = out8(detail::rescale(rb, b[t * cb + c] - zp_b), out_zero_point);
  }
}

void head_q16(const int8_t* f, int32_t in_zero_point, int32_t e, const int8_t* weights, const int32_t* bias,
              const int32_t* multiplier, const int32_t* shift, int32_t outputs, int32_t* out) {
  for (int32_t j = 0; j < outputs; ++j) {
    int32_t acc = bias[j];
    for (int32_t i = 0; i < e; ++i) acc += (f[i] - in_zero_point) * weights[j * e + i];
    out[j] = detail::requantize(acc, multiplier[j], shift[j]);
  }
}

void override_s8(const int32_t* p, const int32_t* pinv, const int32_t* b, int32_t j_count, int32_t e,
                 int32_t zero_point, int8_t* out) {
  for (int32_t i = 0; i < e; ++i) {
    int64_t sum = 0;
    for (int32_t j = 0; j < j_count; ++j)  // |Ap| < 2^31, |p - b| < 2^32: each product fits int64
      sum = add_sat64(sum, static_cast<int64_t>(pinv[i * j_count + j]) * (static_cast<int64_t>(p[j]) - b[j]));
    const int32_t z = fx::saturate_to_int32(fx::rounding_divide_by_pot64(sum, 30));
    out[i] = fx::saturate_to_int8(fx::saturate_to_int32(static_cast<int64_t>(z) + zero_point));
  }
}

void convert_q16_s8(const int32_t* v, int32_t count, int32_t multiplier, int32_t shift, int32_t zero_point,
                    int8_t* out) {
  const detail::Rescale rs = detail::make_rescale(multiplier, shift);
  for (int32_t i = 0; i < count; ++i) out[i] = out8(detail::rescale(rs, v[i]), zero_point);
}

void normalize_q16(const int32_t* s, const int32_t* mid, const int32_t* inv_half, int32_t count, int32_t* out) {
  for (int32_t i = 0; i < count; ++i)
    out[i] = fx::saturate_to_int32(
        fx::rounding_divide_by_pot64((static_cast<int64_t>(s[i]) - mid[i]) * inv_half[i], 16));
}

void ddim_step_s16(const int16_t* x, const int16_t* eps, const int16_t* z, int32_t count, int64_t a, int64_t b,
                   int64_t c, int64_t d, int64_t s, int16_t* out) {
  for (int32_t i = 0; i < count; ++i) {
    int64_t x0 = fx::rounding_divide_by_pot64(a * x[i] - b * eps[i], 32);
    x0 = x0 < -4096 ? -4096 : (x0 > 4096 ? 4096 : x0);  // clip_sample to [-1, 1] in Q12
    // |c x0|, |d eps|, |s z| < 2^61 each: the sum fits int64.
    const int64_t noise = z != nullptr ? s * z[i] : 0;
    const int64_t next = fx::rounding_divide_by_pot64(c * x0 + d * eps[i] + noise, 32);
    out[i] = fx::saturate_to_int16(fx::saturate_to_int32(next));
  }
}

void actions_q16(const int16_t* x, int32_t steps, int32_t dims, const int32_t* amid, const int32_t* ahalf,
                 int32_t* out) {
  for (int32_t t = 0; t < steps; ++t)
    for (int32_t i = 0; i < dims; ++i)
      out[t * dims + i] = fx::saturate_to_int32(
          static_cast<int64_t>(amid[i]) +
          fx::rounding_divide_by_pot64(static_cast<int64_t>(x[t * dims + i]) * ahalf[i], 12));
}

}  // namespace kernels
}  // namespace dpga
