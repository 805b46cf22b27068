// Group / layer normalisation in integers (docs/fixed-point.md, "Normalisation"):
//   per group: n elements x' = x - zp, S1 = sum x', S2 = sum x'^2 (int64),
//   V = n S2 - S1^2 + epsilon_n2  (= n^2 (var + eps) in input units),
//   q = largest even-count shift with V << 2q < 2^62, r = isqrt(V << 2q)  (= sqrt(V) 2^q),
//   inv = floor((2^(30 + q) + r / 2) / r)  (= 2^30 / sqrt(V)),
//   z = sat16(round_half_away((n x' - S1) * inv / 2^19))  (Q11 normalised value),
//   out = clamp(zp_out + requantize(z * gamma[c] + beta[c], m[c], s[c])).
#include "dpga/dpga.h"
#include "dpga_shared/fixed_point.h"
#include "dot_internal.h"  // DPGA_KERNELS_SIMD32 and the ACLE intrinsics
#include "norm_internal.h"
#include "wide.h"  // group_norm_s16
#include "requant_internal.h"

namespace dpga {
namespace kernels {
namespace {

// sat16(sat32(rounding_divide_by_pot64(v, 19))) for v = centred * inv. With |v| < 2^49 the
// quotient and its rounding stay below 2^30 in int32; beyond, the result saturates by sign.
inline int32_t normalised_q11(int64_t v) {
  const int32_t hi = static_cast<int32_t>(v >> 32);
  if (hi < -(1 << 17) || hi >= (1 << 17)) return hi < 0 ? -32768 : 32767;
  const uint32_t lo = static_cast<uint32_t>(v);
  int32_t q = static_cast<int32_t>((lo >> 19) | (static_cast<uint32_t>(hi) << 13));
  const int32_t remainder = static_cast<int32_t>(lo & 0x7FFFFu);
  q += remainder > 0x3FFFF + (hi < 0 ? 1 : 0) ? 1 : 0;
#if defined(DPGA_KERNELS_SIMD32)
  return __ssat(q, 16);
#else
  return q > 32767 ? 32767 : (q < -32768 ? -32768 : q);
#endif
}

// normalised_q11(centred * inv) for inv >= 1 (the narrow forms; inv >= 1 always). On Arm the
// rounding nudge 2^18 - [centred < 0] (half away from zero: the sign of v is that of centred) goes
// in with the product (SMLAL), the high word is saturated to 18 bits (beyond them the quotient's
// magnitude is at least 2^30 - 2^13, which SSAT maps to normalised_q11's saturation by sign), then
// the quotient and SSAT: 7 instructions, no branch. test_kernels checks the norms on every core.
inline int32_t normalised_q11_narrow(int32_t centred, int32_t inv) {
#if defined(DPGA_KERNELS_SIMD32)
  uint32_t lo = 0x40000u + static_cast<uint32_t>(centred >> 31);
  int32_t hi;  // zeroed in the asm: an immediate, not a register held at 0 across a loop
  __asm__("movs %[hi], #0\n\tsmlal %[lo], %[hi], %[a], %[b]"
          : [lo] "+r"(lo), [hi] "=&r"(hi)
          : [a] "r"(centred), [b] "r"(inv)
          : "cc");
  hi = __ssat(hi, 18);
  return __ssat(static_cast<int32_t>((lo >> 19) | (static_cast<uint32_t>(hi) << 13)), 16);
#else
  return normalised_q11(static_cast<int64_t>(centred) * inv);
#endif
}

// z gamma + beta saturated to int32 (|z gamma| <= 2^30, so this is fx::saturate_to_int32 of the
// int64 sum).
inline int32_t sat_add(int32_t a, int32_t b) {
#if defined(DPGA_KERNELS_SIMD32)
  return __qadd(a, b);
#else
  return fx::saturate_to_int32(static_cast<int64_t>(a) + b);
#endif
}

// v + zp saturated to Out's range (int8 or int16).
template <typename Out>
inline int32_t saturate_out(int32_t v, int32_t zp);
template <>
inline int32_t saturate_out<int8_t>(int32_t v, int32_t zp) {
  return detail::add_zero_point_sat8(v, zp);
}
template <>
inline int32_t saturate_out<int16_t>(int32_t v, int32_t zp) {
#if defined(DPGA_KERNELS_SIMD32)
  return __ssat(__qadd(v, zp), 16);
#else
  const int64_t s = static_cast<int64_t>(v) + zp;
  return s < -32768 ? -32768 : (s > 32767 ? 32767 : static_cast<int32_t>(s));
#endif
}

// One group's sums and inverse standard deviation: S1 and inv = 2^30 / sqrt(V) of the header,
// over `len` rows of `per_group` channels from c0 (row stride `channels`).
struct GroupStats {
  int64_t s1, inv;
};

#if defined(DPGA_KERNELS_SIMD32)
// An int16 group's sums with zp = 0 (len rows of `count` values from x, row stride `channels`),
// two values per word through the dual 16-bit MACs: S1 by SMLAD in int32 (every partial sum below
// n 2^15 < 2^31 for n < 2^16), S2 by SMLALD in int64; the same integers as group_stats' scalar
// loop (exact sums in any order). The int8 forms keep their loop (docs/target.md §4: SIMD sums
// there cost more flash than the shipped model can spare for what they save).
inline void group_sums_simd(const int16_t* x, int32_t len, int32_t channels, int32_t count, int64_t* s1_out,
                            int64_t* s2_out) {
  int32_t s1 = 0;
  int64_t s2 = 0;
  for (int32_t t = 0; t < len; ++t, x += channels) {
    int32_t i = 0;
    for (; i + 2 <= count; i += 2) {
      uint32_t xv;
      memcpy(&xv, x + i, 4);
      s1 = __smlad(xv, 0x00010001, s1);
      s2 = __smlald(xv, xv, s2);
    }
    if (i < count) {
      s1 += x[i];
      s2 += int32_t{x[i]} * x[i];
    }
  }
  *s1_out = s1;
  *s2_out = s2;
}
#endif

// `narrow` (int8 input only): |x - zp| <= 383, so n <= 14000 keeps both sums in int32.
template <typename In>
inline GroupStats group_stats(const In* in, int32_t len, int32_t channels, int32_t c0, int32_t per_group, int32_t zp,
                       bool narrow, int64_t epsilon_n2) {
  const int64_t n = static_cast<int64_t>(len) * per_group;
  int64_t s1 = 0, s2 = 0;
  if (sizeof(In) == 1 && narrow && n <= 14000) {  // 14000 * 383^2 < 2^31: both sums exact in int32
    int32_t a1 = 0, a2 = 0;
    for (int32_t t = 0; t < len; ++t)
      for (int32_t c = c0; c < c0 + per_group; ++c) {
        const int32_t v = in[t * channels + c] - zp;
        a1 += v;
        a2 += v * v;
      }
    s1 = a1;
    s2 = a2;
#if defined(DPGA_KERNELS_SIMD32)
  } else if (sizeof(In) == 2 && zp == 0 && n < (int64_t{1} << 16)) {
    if constexpr (sizeof(In) == 2) group_sums_simd(in + c0, len, channels, per_group, &s1, &s2);
#endif
  } else {
    for (int32_t t = 0; t < len; ++t)
      for (int32_t c = c0; c < c0 + per_group; ++c) {
        const int32_t v = in[t * channels + c] - zp;
        s1 += v;
        s2 += int64_t{v} * v;  // int16 input with a zero point: |v| up to 65535
      }
  }
  int64_t var_n2 = n * s2 - s1 * s1 + epsilon_n2;
  if (var_n2 < 1) var_n2 = 1;
  // The specified loop "++q while q < 30 and V << (2q + 2) < 2^62", in closed form where no bit
  // is shifted out on the way (bitlen(V) <= 62): it stops at the first q with bitlen(V) + 2q +
  // 2 > 62, or at 30. Larger V (whose shifts wrap) take the loop itself.
  const int bits = fx::bit_length_u64(static_cast<uint64_t>(var_n2));
  int q = 0;
  if (bits <= 62) {
    q = bits > 60 ? 0 : (60 - bits) / 2 + 1;
    if (q > 30) q = 30;
  } else {
    while (q < 30 && (static_cast<uint64_t>(var_n2) << (2 * q + 2)) < (uint64_t{1} << 62)) ++q;
  }
  const uint64_t r = detail::isqrt_u64_split(static_cast<uint64_t>(var_n2) << (2 * q));
  const uint64_t numerator = uint64_t{1} << (30 + q);
  const uint64_t rounded = numerator + r / 2;
  // r >= 2^30 (V << 2q >= 2^60 or q = 0 with V >= 2^61), so the high word (<= 2^28) is below r.
  const int64_t inv = static_cast<int64_t>(
      (rounded >> 32) < r ? detail::divide_u64_u32(static_cast<uint32_t>(rounded >> 32), static_cast<uint32_t>(rounded),
                                                   static_cast<uint32_t>(r))
                          : rounded / r);
  return GroupStats{s1, inv};
}

// Channel c's rescale_fast parameters when the group norm's sum z gamma + beta (|z| <= 2^15) can
// skip its saturation and take rescale_fast: |gamma| 2^15 + |beta| < 2^30, the shift permitting.
inline bool norm_fast_scale(const NormParams& p, const Requant& rq, int32_t c, detail::FastScale* f) {
  const int32_t i = c * rq.channel_stride, gamma = p.gamma[c], beta = p.beta[c];
  const uint32_t abs_gamma = static_cast<uint32_t>(gamma < 0 ? -gamma : gamma);
  const uint32_t abs_beta = beta < 0 ? 0u - static_cast<uint32_t>(beta) : static_cast<uint32_t>(beta);
  if (!detail::fast_scale_applies(rq.multiplier[i], rq.shift[i]) || abs_beta >= (1u << 30) ||
      (abs_gamma << 15) > static_cast<uint32_t>(detail::kFastScaleBound) - abs_beta)
    return false;
  *f = detail::make_fast_scale(rq.multiplier[i], rq.shift[i]);
  return true;
}

// The channels [c, c_end) of one group of the int16 U-Net's norms (int16 in and out, zero points
// 0, the whole int16 range) on the fast path, up to the first channel that norm_fast_scale
// refuses; returns that channel (c_end when all took it) for group_norm's general loop. The same
// integers as group_norm's fast loop. Why a function of its own: its channels have 5.6 values
// on average in the U-Net (docs/quantization.md §1), so the per-channel set-up weighs as much as
// the values, and inside group_norm the loop's constants did not fit the registers (five stack
// reloads per value there, two here).
#if defined(__GNUC__) && !defined(__clang__)
// GCC's -O3 would add a copy of the loop for channels == 1 (flash; the U-Net has none).
#define DPGA_NORM_ONE_LOOP __attribute__((noinline, optimize("no-version-loops-for-strides")))
#else
#define DPGA_NORM_ONE_LOOP __attribute__((noinline))
#endif
DPGA_NORM_ONE_LOOP int32_t norm_channels_s16_fast(const int16_t* in, int32_t len, int32_t channels, int32_t c,
                                                  int32_t c_end, int32_t n, int32_t s1, int32_t inv,
                                                  const NormParams& p, const Requant& rq, int16_t* out) {
  const int32_t span = len * channels;
  for (; c < c_end; ++c) {
    detail::FastScale f;
    if (!norm_fast_scale(p, rq, c, &f)) break;
    const int32_t gamma = p.gamma[c], beta = p.beta[c];
    int16_t* o = out + c;
    for (const int16_t *x = in + c, *end = in + c + span; x != end; x += channels, o += channels) {
      const int32_t z = normalised_q11_narrow(n * *x - s1, inv);
      const int32_t v = detail::rescale_fast(f, z * gamma + beta);  // saturate_out<int16_t>(v, 0):
#if defined(DPGA_KERNELS_SIMD32)
      *o = static_cast<int16_t>(__ssat(v, 16));  // |v| < 2^29, so the zero point's QADD is void
#else
      *o = static_cast<int16_t>(v < -32768 ? -32768 : (v > 32767 ? 32767 : v));
#endif
    }
  }
  return c;
}
#undef DPGA_NORM_ONE_LOOP

// Neither inlined nor cloned: group_norm_s8 and layer_norm_rows_s8's fallback share one copy (flash).
template <typename In, typename Out>
__attribute__((noinline, noclone)) void group_norm(const In* in, int32_t len, int32_t channels,
                                                   const NormParams& p, const Requant& rq, Out* out) {
  const int32_t per_group = channels / p.groups;
  const int64_t n = static_cast<int64_t>(len) * per_group;
  const int32_t zp = p.in_zero_point;
  // int8: |x - zp| <= 383 and n < 2^21 keep n (x - zp) - S1 in int32 (int16: zp 0 and n < 2^15)
  // and inv <= 2^30 always fits, so the per-element product is one 32 x 32 -> 64 multiply;
  // otherwise the int64 form as specified.
  const bool narrow = sizeof(In) == 1 ? zp >= -255 && zp <= 255 && n < (int64_t{1} << 21) : zp == 0 && n < (int64_t{1} << 15);
  const int32_t out_zp = rq.out_zero_point, lo = rq.act_min, hi = rq.act_max;
  constexpr int32_t kOutMin = sizeof(Out) == 1 ? -128 : -32768, kOutMax = sizeof(Out) == 1 ? 127 : 32767;
  for (int32_t g = 0; g < p.groups; ++g) {
    const int32_t c0 = g * per_group;
    const GroupStats st = group_stats(in, len, channels, c0, per_group, zp, narrow, p.epsilon_n2);
    const int64_t s1 = st.s1, inv = st.inv;
    int32_t c = c0;
    if constexpr (sizeof(In) == 2 && sizeof(Out) == 2) {
      if (narrow && out_zp == 0 && lo == kOutMin && hi == kOutMax)  // narrow int16 input has zp 0
        c = norm_channels_s16_fast(in, len, channels, c, c0 + per_group, static_cast<int32_t>(n),
                                   static_cast<int32_t>(s1), static_cast<int32_t>(inv), p, rq, out);
    }
    // Channel-outer order (same values): one rescale, gamma and beta per channel.
    for (; c < c0 + per_group; ++c) {
      const int32_t i = c * rq.channel_stride;
      const detail::Rescale rs = detail::make_rescale(rq.multiplier[i], rq.shift[i]);
      const int32_t gamma = p.gamma[c], beta = p.beta[c];
      const In* x = in + c;
      Out* o = out + c;
      const int32_t n32 = static_cast<int32_t>(n), s1_32 = static_cast<int32_t>(s1), inv32 = static_cast<int32_t>(inv);
      detail::FastScale f;
      if (narrow && lo == kOutMin && hi == kOutMax && norm_fast_scale(p, rq, c, &f)) {
        for (int32_t t = 0; t < len; ++t, x += channels, o += channels) {
          const int32_t centred = n32 * (*x - zp) - s1_32;
          const int32_t z = normalised_q11_narrow(centred, inv32);
          *o = static_cast<Out>(saturate_out<Out>(detail::rescale_fast(f, z * gamma + beta), out_zp));
        }
        continue;
      }
      if (narrow && detail::rescale_is_plain(rs) && lo == kOutMin && hi == kOutMax) {
        // The usual parameters: int32 product, no left shift, the output type's whole range.
        for (int32_t t = 0; t < len; ++t, x += channels, o += channels) {
          const int32_t centred = n32 * (*x - zp) - s1_32;
          const int32_t z = normalised_q11_narrow(centred, inv32);
          *o = static_cast<Out>(saturate_out<Out>(detail::rescale_plain(rs, sat_add(z * gamma, beta)), out_zp));
        }
        continue;
      }
      for (int32_t t = 0; t < len; ++t, x += channels, o += channels) {
        int32_t z;
        if (narrow) {
          const int32_t centred = static_cast<int32_t>(n) * (*x - zp) - static_cast<int32_t>(s1);
          z = normalised_q11_narrow(centred, static_cast<int32_t>(inv));
        } else {
          const int64_t centred = n * (*x - zp) - s1;
          z = normalised_q11(centred * inv);
        }
        *o = static_cast<Out>(detail::add_zero_point_clamp(detail::rescale(rs, sat_add(z * gamma, beta)), out_zp, lo, hi));
      }
    }
  }
}

}  // namespace

void group_norm_s8(const int8_t* in, int32_t len, int32_t channels, const NormParams& p, const Requant& rq,
                   int8_t* out) {
  group_norm<int8_t, int8_t>(in, len, channels, p, rq, out);
}

void group_norm_s8_s16(const int8_t* in, int32_t len, int32_t channels, const NormParams& p, const Requant& rq,
                       int16_t* out) {
  group_norm<int8_t, int16_t>(in, len, channels, p, rq, out);
}

void group_norm_s16(const int16_t* in, int32_t len, int32_t channels, const NormParams& p, const Requant& rq,
                    int16_t* out) {
  group_norm<int16_t, int16_t>(in, len, channels, p, rq, out);
}

void layer_norm_rows_s8(const int8_t* in, int32_t rows, int32_t e, const NormParams& p, const Requant& rq,
                        int8_t* out) {
  constexpr int32_t kMaxRows = 256;
  const int32_t zp = p.in_zero_point;
  const bool narrow = zp >= -255 && zp <= 255 && e < (1 << 21);  // as group_norm with n = e
  if (!narrow || rows > kMaxRows || p.groups != 1) {
    for (int32_t r = 0; r < rows; ++r) group_norm<int8_t, int8_t>(in + r * e, 1, e, p, rq, out + r * e);
    return;
  }
  int32_t s1[kMaxRows], inv[kMaxRows];  // narrow: |S1| <= 383 e and inv <= 2^30 fit int32
  for (int32_t r = 0; r < rows; ++r) {
    const GroupStats st = group_stats(in + r * e, 1, e, 0, e, zp, true, p.epsilon_n2);
    s1[r] = static_cast<int32_t>(st.s1);
    inv[r] = static_cast<int32_t>(st.inv);
  }
  const int32_t out_zp = rq.out_zero_point, lo = rq.act_min, hi = rq.act_max;
  for (int32_t c = 0; c < e; ++c) {
    const int32_t gamma = p.gamma[c], beta = p.beta[c];
    const int8_t* x = in + c;
    int8_t* o = out + c;
    detail::FastScale f;
    if (lo == -128 && hi == 127 && norm_fast_scale(p, rq, c, &f)) {
      for (int32_t r = 0; r < rows; ++r, x += e, o += e) {
        const int32_t z = normalised_q11_narrow(e * (*x - zp) - s1[r], inv[r]);
        *o = static_cast<int8_t>(detail::add_zero_point_sat8(detail::rescale_fast(f, z * gamma + beta), out_zp));
      }
      continue;
    }
    const int32_t i = c * rq.channel_stride;
    const detail::Rescale rs = detail::make_rescale(rq.multiplier[i], rq.shift[i]);
    for (int32_t r = 0; r < rows; ++r, x += e, o += e) {
      const int32_t z = normalised_q11_narrow(e * (*x - zp) - s1[r], inv[r]);
      *o = static_cast<int8_t>(detail::add_zero_point_clamp(detail::rescale(rs, sat_add(z * gamma, beta)), out_zp, lo, hi));
    }
  }
}

}  // namespace kernels
}  // namespace dpga
