// Internal helper of the kernels: the per-channel output stage shared by every accumulating
// kernel (docs/fixed-point.md, "Output stage").
#ifndef DPGA_TARGET_KERNELS_REQUANT_INTERNAL_H
#define DPGA_TARGET_KERNELS_REQUANT_INTERNAL_H

#include "dpga/dpga.h"
#include "dpga_shared/fixed_point.h"

namespace dpga {
namespace kernels {
namespace detail {

// fx::saturating_left_shift by comparisons instead of an int64 product.
inline int32_t saturating_left_shift(int32_t x, int32_t shift) {
  if (shift <= 0) return x;
  const int left = shift > 31 ? 31 : shift;
  const int32_t hi = fx::kInt32Max >> left;  // ~hi = kInt32Min >> left
  return x > hi ? fx::kInt32Max : (x < ~hi ? fx::kInt32Min : static_cast<int32_t>(static_cast<uint32_t>(x) << left));
}

// fx::requantize restated for 32-bit cores, with the shift split once (a loop applies one
// Rescale to many accumulators); the same int32 for every (acc, multiplier, shift): test_kernels
// compares the two on edge and random inputs. fx's doubling high multiply "add +-2^30, divide
// truncating" is floor((a m + 2^30) / 2^31) for every product (for a m < 0 the truncating
// division of a m + 1 - 2^30 is that floor), so it is one SMLAL and two shifts instead of a 64-bit
// division helper; the rounding right shift keeps fx's remainder-versus-threshold form (half away
// from zero), which for right = 0 (mask 0) leaves the value unchanged without a branch.
struct Rescale {
  int32_t multiplier;
  int32_t left;   // saturating left shift, 0..31
  int32_t right;  // rounding right shift, 0..31
  int32_t mask;   // 2^right - 1
};

inline Rescale make_rescale(int32_t multiplier, int32_t shift) {
  Rescale r;
  r.multiplier = multiplier;
  r.left = shift > 0 ? (shift > 31 ? 31 : shift) : 0;
  r.right = shift < 0 ? (shift < -31 ? 31 : -shift) : 0;
  r.mask = static_cast<int32_t>((uint32_t{1} << r.right) - 1u);
  return r;
}

inline int32_t rescale(const Rescale& r, int32_t acc) {
  const int32_t a = saturating_left_shift(acc, r.left);
  int32_t h;
  if (a == fx::kInt32Min && r.multiplier == fx::kInt32Min) {
    h = fx::kInt32Max;
  } else {
#if defined(__ARM_FEATURE_DSP) && defined(__thumb2__)
    // GCC builds this product from three multiplies when the operand comes out of the shift's
    // branches; SMLAL onto 2^30 and the two-shift extraction are the intended 5 instructions.
    uint32_t lo = 0x40000000u;
    int32_t hi = 0;
    __asm__("smlal %[lo], %[hi], %[a], %[m]" : [lo] "+r"(lo), [hi] "+r"(hi) : [a] "r"(a), [m] "r"(r.multiplier));
    h = static_cast<int32_t>((lo >> 31) | (static_cast<uint32_t>(hi) << 1));
#else
    h = static_cast<int32_t>((static_cast<int64_t>(a) * r.multiplier + (int64_t{1} << 30)) >> 31);
#endif
  }
  const int32_t threshold = (r.mask >> 1) + static_cast<int32_t>(static_cast<uint32_t>(h) >> 31);
  return (h >> r.right) + ((h & r.mask) > threshold ? 1 : 0);
}

// The common case of rescale: shift <= 0 and multiplier != INT32_MIN (no left shift, no
// saturating product), decided once per channel instead of per output.
inline bool rescale_is_plain(const Rescale& r) { return r.left == 0 && r.multiplier != fx::kInt32Min; }

inline int32_t rescale_plain(const Rescale& r, int32_t acc) {
#if defined(__ARM_FEATURE_DSP) && defined(__thumb2__)
  uint32_t lo = 0x40000000u;
  int32_t hi = 0;
  __asm__("smlal %[lo], %[hi], %[a], %[m]" : [lo] "+r"(lo), [hi] "+r"(hi) : [a] "r"(acc), [m] "r"(r.multiplier));
  const int32_t h = static_cast<int32_t>((lo >> 31) | (static_cast<uint32_t>(hi) << 1));
#else
  const int32_t h = static_cast<int32_t>((static_cast<int64_t>(acc) * r.multiplier + (int64_t{1} << 30)) >> 31);
#endif
  const int32_t threshold = (r.mask >> 1) + static_cast<int32_t>(static_cast<uint32_t>(h) >> 31);
  return (h >> r.right) + ((h & r.mask) > threshold ? 1 : 0);
}

// rescale for |acc| < 2^30 with shift in [-31, -1] and multiplier != INT32_MIN, the common case,
// in 5 instructions instead of 12: then 2 acc fits int32, so the doubling high multiply
// floor((acc m + 2^30) / 2^31) = floor((2 acc m + 2^31) / 2^32) is one SMMULR, and with |h| < 2^30
// the rounding right shift (half away from zero: up when the remainder exceeds half, or half + 1
// below zero) is (h + half - [h < 0]) >> right, half = 2^(right - 1), without overflow. Callers
// bound |acc| once per channel or tensor (FastScale::usable); test_kernels compares it with
// fx::requantize.
struct FastScale {
  int32_t multiplier;
  int32_t half;   // 2^(right - 1)
  int32_t right;  // 1..31
};

// Whether shift and multiplier allow rescale_fast (|acc| < 2^30 is the caller's part).
inline bool fast_scale_applies(int32_t multiplier, int32_t shift) {
  return shift <= -1 && shift >= -31 && multiplier != fx::kInt32Min;
}

inline FastScale make_fast_scale(int32_t multiplier, int32_t shift) {
  FastScale f;
  f.multiplier = multiplier;
  f.right = -shift;
  f.half = static_cast<int32_t>(uint32_t{1} << (f.right - 1));
  return f;
}

constexpr int32_t kFastScaleBound = (1 << 30) - 1;  // largest |acc| for rescale_fast

inline int32_t rescale_fast(const FastScale& f, int32_t acc) {
#if defined(__ARM_FEATURE_DSP) && defined(__thumb2__)
  int32_t h;
  __asm__("smmulr %0, %1, %2" : "=r"(h) : "r"(acc * 2), "r"(f.multiplier));
#else
  const int32_t h = static_cast<int32_t>((static_cast<int64_t>(acc) * f.multiplier + (int64_t{1} << 30)) >> 31);
#endif
  return (h + f.half + (h >> 31)) >> f.right;
}

// v + zp saturated to int8: the output stage when act_min = -128 and act_max = 127.
inline int32_t add_zero_point_sat8(int32_t v, int32_t zp) {
#if defined(__ARM_FEATURE_DSP)
  return __builtin_arm_ssat(__builtin_arm_qadd(v, zp), 8);
#else
  const int64_t s = static_cast<int64_t>(v) + zp;
  return s < -128 ? -128 : (s > 127 ? 127 : static_cast<int32_t>(s));
#endif
}

// fx::isqrt_u64 (floor of the square root) by the two-bits-per-step method: the 16 steps over the
// high word keep root < 2^16 and the remainder below 2^19, so they run in 32 bits; only the 16 over
// the low word need the 64-bit remainder (< 2^34). test_kernels compares it with fx::isqrt_u64.
inline uint32_t isqrt_u64_split(uint64_t x) {
  const uint32_t high = static_cast<uint32_t>(x >> 32), low = static_cast<uint32_t>(x);
  uint32_t root = 0, rem = 0;
  for (int i = 30; i >= 0; i -= 2) {
    rem = (rem << 2) | ((high >> i) & 3u);
    const uint32_t trial = (root << 2) | 1u;
    root <<= 1;
    if (rem >= trial) {
      rem -= trial;
      root |= 1u;
    }
  }
  uint64_t rem64 = rem;
  for (int i = 30; i >= 0; i -= 2) {
    rem64 = (rem64 << 2) | ((low >> i) & 3u);
    const uint64_t trial = (static_cast<uint64_t>(root) << 2) | 1u;
    root <<= 1;
    if (rem64 >= trial) {
      rem64 -= trial;
      root |= 1u;
    }
  }
  return root;
}

// floor(((high << 32) + low) / divisor) for high < divisor (so the quotient fits 32 bits): long
// division in two 16-bit digits with the normalised divisor (Hacker's Delight, divlu), two 32-bit
// divisions instead of a 64-bit division helper. test_kernels compares it with the 64-bit division.
inline uint32_t divide_u64_u32(uint32_t high, uint32_t low, uint32_t divisor) {
  const int s = fx::count_leading_zeros_u32(divisor);  // divisor > high >= 0, so s <= 31
  const uint32_t v = divisor << s;
  const uint32_t v1 = v >> 16, v0 = v & 0xFFFFu;
  const uint32_t u32 = s == 0 ? high : (high << s) | (low >> (32 - s));
  const uint32_t u10 = low << s;
  const uint32_t u1 = u10 >> 16, u0 = u10 & 0xFFFFu;
  uint32_t q1 = u32 / v1, rhat = u32 - q1 * v1;
  while (q1 > 0xFFFFu || q1 * v0 > ((rhat << 16) | u1)) {
    --q1;
    rhat += v1;
    if (rhat > 0xFFFFu) break;
  }
  const uint32_t u21 = (u32 << 16) + u1 - q1 * v;  // the partial remainder, < v
  uint32_t q0 = u21 / v1;
  rhat = u21 - q0 * v1;
  while (q0 > 0xFFFFu || q0 * v0 > ((rhat << 16) | u0)) {
    --q0;
    rhat += v1;
    if (rhat > 0xFFFFu) break;
  }
  return (q1 << 16) + q0;
}

inline int32_t requantize(int32_t acc, int32_t multiplier, int32_t shift) {
  return rescale(make_rescale(multiplier, shift), acc);
}

// v + zp clamped to lo, then to hi (the reference's order, on the int64 sum). Saturating the sum
// to int32 first changes nothing because lo and hi are int32, so on Arm it is one QADD.
inline int32_t add_zero_point_clamp(int32_t v, int32_t zp, int32_t lo, int32_t hi) {
#if defined(__ARM_FEATURE_DSP)
  int32_t s = __builtin_arm_qadd(v, zp);
#else
  int32_t s = fx::saturate_to_int32(static_cast<int64_t>(v) + zp);
#endif
  if (s < lo) s = lo;
  if (s > hi) s = hi;
  return s;
}

// clamp(zp + requantize(acc, m[c], s[c]), act_min, act_max), in int32 (callers narrow).
inline int32_t output_stage(int32_t acc, const Requant& rq, int32_t channel) {
  const int32_t i = channel * rq.channel_stride;
  return add_zero_point_clamp(requantize(acc, rq.multiplier[i], rq.shift[i]), rq.out_zero_point, rq.act_min,
                              rq.act_max);
}

// fx::requantize64 restated with its per-channel part split off (m16 and the total shift, once
// per channel where a loop allows): the same int32 for every (acc, multiplier, shift), test_kernels
// compares the two on edge and random inputs. fx's rounding shift (remainder against threshold,
// half away from zero) is (p + 2^(e-1) - [p < 0]) >> e: with p = q 2^e + r both add 1 to q exactly
// when r >= 2^(e-1) + [p < 0]. |p| <= 2^62 (acc clamped to 2^47, |m16| <= 2^15), so the sum fits
// int64. On 32-bit cores this is an inline 64-bit shift instead of fx's mask, threshold and
// 64-bit compares.
struct Rescale64 {
  int32_t m16;    // the multiplier rounded to 16 bits (fx::requantize64's rule)
  int32_t right;  // total rounding right shift, 0..62
};

inline Rescale64 make_rescale64(int32_t multiplier, int32_t shift) {
  Rescale64 r;
  r.m16 = multiplier >= 0x7FFF0000 ? 0x7FFF : static_cast<int32_t>((static_cast<int64_t>(multiplier) + (1 << 15)) >> 16);
  const int32_t total = 15 - shift;
  r.right = total < 0 ? 0 : (total > 62 ? 62 : total);
  return r;
}

inline int32_t rescale64(const Rescale64& r, int64_t acc) {
  const int64_t limit = int64_t{1} << 47;
  if (acc > limit) acc = limit;
  if (acc < -limit) acc = -limit;
  int64_t p = acc * r.m16;
  if (r.right > 0) p = (p + (int64_t{1} << (r.right - 1)) - (p < 0 ? 1 : 0)) >> r.right;
  return fx::saturate_to_int32(p);
}

// The int64 output stage (int16-activation kernels): requantize64 instead of requantize.
inline int32_t output_stage64(int64_t acc, const Rescale64& r, const Requant& rq) {
  return add_zero_point_clamp(rescale64(r, acc), rq.out_zero_point, rq.act_min, rq.act_max);
}
inline Rescale64 rescale64_of(const Requant& rq, int32_t channel) {
  const int32_t i = channel * rq.channel_stride;
  return make_rescale64(rq.multiplier[i], rq.shift[i]);
}
inline int32_t output_stage64(int64_t acc, const Requant& rq, int32_t channel) {
  return output_stage64(acc, rescale64_of(rq, channel), rq);
}

}  // namespace detail
}  // namespace kernels
}  // namespace dpga

#endif
