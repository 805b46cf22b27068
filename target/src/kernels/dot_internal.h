// Internal helper: sum_i (x[i] - zp) * w[i] over n int8 pairs, exact in int32 (callers keep
// n * 255 * 127 below 2^31). With the Arm SIMD32/DSP extension (Cortex-M4/M7, armv7-a) four
// pairs go through two SMLAD dual 16-bit multiply-accumulates; the sum is the same integer in any
// order, so this path is bit-exact to the plain loop (tests/target/test_kernels.cpp checks both
// against the naive reference on every architecture).
#ifndef DPGA_TARGET_KERNELS_DOT_INTERNAL_H
#define DPGA_TARGET_KERNELS_DOT_INTERNAL_H

#include <stdint.h>
#include <string.h>

#if defined(__ARM_FEATURE_SIMD32) && defined(__ARM_FEATURE_DSP)
#include <arm_acle.h>
#define DPGA_KERNELS_SIMD32 1
#endif

namespace dpga {
namespace kernels {
namespace detail {

#if defined(DPGA_KERNELS_SIMD32)
inline uint32_t ror8(uint32_t v) { return (v >> 8) | (v << 24); }
// SXTB16 of the word rotated by 8 in one instruction (GCC does not fold the rotate itself).
inline uint32_t sxtb16_ror8(uint32_t v) {
  uint32_t r;
  __asm__("sxtb16 %0, %1, ror #8" : "=r"(r) : "r"(v));
  return r;
}
#endif

inline int32_t dot_s8_plain(const int8_t* x, const int8_t* w, int32_t n, int32_t zp, int32_t acc) {
  for (int32_t i = 0; i < n; ++i) acc += (x[i] - zp) * w[i];
  return acc;
}

inline int32_t dot_s8(const int8_t* x, const int8_t* w, int32_t n, int32_t zp, int32_t acc) {
#if defined(DPGA_KERNELS_SIMD32)
  const uint32_t zp_pair = (static_cast<uint32_t>(zp) & 0xFFFFu) | (static_cast<uint32_t>(zp) << 16);
  int32_t i = 0;
  for (; i + 4 <= n; i += 4) {
    uint32_t xv, wv;
    memcpy(&xv, x + i, 4);  // unaligned word loads (LDR)
    memcpy(&wv, w + i, 4);
    const int16x2_t x02 = __ssub16(__sxtb16(xv), zp_pair);             // x0 - zp, x2 - zp
    const int16x2_t x13 = __ssub16(sxtb16_ror8(xv), zp_pair);   // x1 - zp, x3 - zp
    acc = __smlad(x02, __sxtb16(wv), acc);
    acc = __smlad(x13, sxtb16_ror8(wv), acc);
  }
  return dot_s8_plain(x + i, w + i, n - i, zp, acc);
#else
  return dot_s8_plain(x, w, n, zp, acc);
#endif
}

#if defined(DPGA_KERNELS_SIMD32)
// Longest patch (taps x input channels) the paired fast path handles from a stack buffer.
constexpr int32_t kMaxPairedTaps = 640;  // the largest m7 layer: 128 channels x 5 taps

// Packs n values v[i] (int16, already zero-point corrected) for SMLAD against int8 weights
// loaded four at a time: for each group of 4, pairs[2g] = (v0, v2), pairs[2g + 1] = (v1, v3),
// matching SXTB16(w) = (w0, w2) and SXTB16(ROR8(w)) = (w1, w3). The n % 4 tail stays in v.
inline void pack_pairs(const int16_t* v, int32_t n, uint32_t* pairs) {
  for (int32_t g = 0; 4 * g + 4 <= n; ++g) {
    const int16_t* q = v + 4 * g;
    pairs[2 * g] = (static_cast<uint32_t>(static_cast<uint16_t>(q[0]))) | (static_cast<uint32_t>(static_cast<uint16_t>(q[2])) << 16);
    pairs[2 * g + 1] = (static_cast<uint32_t>(static_cast<uint16_t>(q[1]))) | (static_cast<uint32_t>(static_cast<uint16_t>(q[3])) << 16);
  }
}

// Two dot products sharing one packed input: acc_a += sum v w_a, acc_b += sum v w_b.
inline void dot2_paired(const uint32_t* pairs, const int16_t* v, int32_t n, const int8_t* wa, const int8_t* wb,
                        int32_t* acc_a, int32_t* acc_b) {
  int32_t a = *acc_a, b = *acc_b;
  int32_t g = 0;
  for (; 4 * g + 4 <= n; ++g) {
    const uint32_t p02 = pairs[2 * g], p13 = pairs[2 * g + 1];
    uint32_t w1, w2;
    memcpy(&w1, wa + 4 * g, 4);
    memcpy(&w2, wb + 4 * g, 4);
    a = __smlad(p02, __sxtb16(w1), a);
    a = __smlad(p13, sxtb16_ror8(w1), a);
    b = __smlad(p02, __sxtb16(w2), b);
    b = __smlad(p13, sxtb16_ror8(w2), b);
  }
  for (int32_t i = 4 * g; i < n; ++i) {
    a += v[i] * wa[i];
    b += v[i] * wb[i];
  }
  *acc_a = a;
  *acc_b = b;
}

// Four dot products sharing one packed input: the weights of output j start at w + j * stride.
inline void dot4_paired(const uint32_t* pairs, const int16_t* v, int32_t n, const int8_t* w, int32_t stride,
                        int32_t acc[4]) {
  int32_t a0 = acc[0], a1 = acc[1], a2 = acc[2], a3 = acc[3];
  const int32_t groups = n >> 2;
  const int8_t* wp = w;
  const uint32_t* pp = pairs;
  for (int32_t g = 0; g < groups; ++g, wp += 4, pp += 2) {
    const uint32_t p02 = pp[0], p13 = pp[1];
    uint32_t q;
    memcpy(&q, wp, 4);
    a0 = __smlad(p02, __sxtb16(q), a0);
    a0 = __smlad(p13, sxtb16_ror8(q), a0);
    memcpy(&q, wp + stride, 4);
    a1 = __smlad(p02, __sxtb16(q), a1);
    a1 = __smlad(p13, sxtb16_ror8(q), a1);
    memcpy(&q, wp + 2 * stride, 4);
    a2 = __smlad(p02, __sxtb16(q), a2);
    a2 = __smlad(p13, sxtb16_ror8(q), a2);
    memcpy(&q, wp + 3 * stride, 4);
    a3 = __smlad(p02, __sxtb16(q), a3);
    a3 = __smlad(p13, sxtb16_ror8(q), a3);
  }
  for (int32_t i = 4 * groups; i < n; ++i) {
    a0 += v[i] * w[i];
    a1 += v[i] * w[i + stride];
    a2 += v[i] * w[i + 2 * stride];
    a3 += v[i] * w[i + 3 * stride];
  }
  acc[0] = a0;
  acc[1] = a1;
  acc[2] = a2;
  acc[3] = a3;
}

// Packs two patches at once, interleaved group by group: {A02, A13, B02, B13} (pairs as in
// pack_pairs), so one pointer walks both in the 2x2 loop (fewer live registers).
inline void pack_pairs_interleaved(const int16_t* va, const int16_t* vb, int32_t n, uint32_t* out) {
  for (int32_t g = 0; 4 * g + 4 <= n; ++g) {
    const int16_t* a = va + 4 * g;
    const int16_t* b = vb + 4 * g;
    out[4 * g] = static_cast<uint16_t>(a[0]) | (static_cast<uint32_t>(static_cast<uint16_t>(a[2])) << 16);
    out[4 * g + 1] = static_cast<uint16_t>(a[1]) | (static_cast<uint32_t>(static_cast<uint16_t>(a[3])) << 16);
    out[4 * g + 2] = static_cast<uint16_t>(b[0]) | (static_cast<uint32_t>(static_cast<uint16_t>(b[2])) << 16);
    out[4 * g + 3] = static_cast<uint16_t>(b[1]) | (static_cast<uint32_t>(static_cast<uint16_t>(b[3])) << 16);
  }
}

// The 2x2 loop over `groups` groups of 4 taps with the patches already interleaved in `ab`
// ({A02, A13, B02, B13} per group), channel weights at w and w + stride; acc = {A.w0, A.w1,
// B.w0, B.w1}. Written out because GCC keeps a counter and three pointer increments in this loop
// (22 instructions per 16 MACs); here one group is 16 (two LDRD for the pairs, one post-indexed
// and one register-offset LDR for the weights, 4 SXTB16, 8 SMLAD), two groups per loop test.
// 14 registers: the whole file set but sp and pc.
#define DPGA_KERNELS_DOT2X2_GROUP                     \
  "ldr %[q0], [%[wp]], #4\n\t"                      \
  "ldr %[q1], [%[wp], %[rs]]\n\t"                   \
  "ldrd %[x0], %[x1], [%[p]], #8\n\t"               \
  "sxtb16 %[t0], %[q0]\n\t"                         \
  "sxtb16 %[q0], %[q0], ror #8\n\t"                 \
  "sxtb16 %[t1], %[q1]\n\t"                         \
  "sxtb16 %[q1], %[q1], ror #8\n\t"                 \
  "smlad %[a0], %[x0], %[t0], %[a0]\n\t"            \
  "smlad %[a0], %[x1], %[q0], %[a0]\n\t"            \
  "smlad %[a1], %[x0], %[t1], %[a1]\n\t"            \
  "smlad %[a1], %[x1], %[q1], %[a1]\n\t"            \
  "ldrd %[x0], %[x1], [%[p]], #8\n\t"               \
  "smlad %[b0], %[x0], %[t0], %[b0]\n\t"            \
  "smlad %[b0], %[x1], %[q0], %[b0]\n\t"            \
  "smlad %[b1], %[x0], %[t1], %[b1]\n\t"            \
  "smlad %[b1], %[x1], %[q1], %[b1]\n\t"
#define DPGA_KERNELS_DOT2X2_OPERANDS                                                                       \
  : [a0] "+r"(a0), [a1] "+r"(a1), [b0] "+r"(b0), [b1] "+r"(b1), [p] "+r"(p), [wp] "+r"(wp), [x0] "=&r"(x0), \
    [x1] "=&r"(x1), [q0] "=&r"(q0), [q1] "=&r"(q1), [t0] "=&r"(t0), [t1] "=&r"(t1)                         \
  : [rs] "r"(rs), [end] "r"(end)                                                                           \
  : "cc", "memory"

inline void dot2x2_groups(const uint32_t* ab, int32_t groups, const int8_t* w, int32_t stride, int32_t acc[4]) {
  int32_t a0 = acc[0], a1 = acc[1], b0 = acc[2], b1 = acc[3];
  const uint32_t* p = ab;
  const int8_t* wp = w;
  const uint32_t* const end = ab + 4 * groups;
  const int32_t rs = stride - 4;  // second channel's word, relative to wp after its post-increment
  uint32_t x0, x1, q0, q1, t0, t1;
  if ((groups & 1) != 0) __asm__ volatile(DPGA_KERNELS_DOT2X2_GROUP DPGA_KERNELS_DOT2X2_OPERANDS);
  if (groups > 1)
    __asm__ volatile("1:\n\t" DPGA_KERNELS_DOT2X2_GROUP DPGA_KERNELS_DOT2X2_GROUP
                     "cmp %[p], %[end]\n\t"
                     "bne 1b\n\t" DPGA_KERNELS_DOT2X2_OPERANDS);
  acc[0] = a0;
  acc[1] = a1;
  acc[2] = b0;
  acc[3] = b1;
}
#undef DPGA_KERNELS_DOT2X2_GROUP
#undef DPGA_KERNELS_DOT2X2_OPERANDS

// Two outputs (patches A, B) x two output channels (weights w, w + stride), CMSIS-NN's 2x2
// scheme: each weight word is unpacked once and used for both patches.
// acc = {A.w0, A.w1, B.w0, B.w1}; ab = pack_pairs_interleaved(A, B); va, vb hold the n % 4 tails.
inline void dot2x2_paired(const uint32_t* ab, const int16_t* va, const int16_t* vb, int32_t n, const int8_t* w,
                          int32_t stride, int32_t acc[4]) {
  const int32_t groups = n >> 2;
  dot2x2_groups(ab, groups, w, stride, acc);
  int32_t a0 = acc[0], a1 = acc[1], b0 = acc[2], b1 = acc[3];
  for (int32_t i = 4 * groups; i < n; ++i) {
    a0 += va[i] * w[i];
    a1 += va[i] * w[i + stride];
    b0 += vb[i] * w[i];
    b1 += vb[i] * w[i + stride];
  }
  acc[0] = a0;
  acc[1] = a1;
  acc[2] = b0;
  acc[3] = b1;
}

inline int32_t dot_paired(const uint32_t* pairs, const int16_t* v, int32_t n, const int8_t* w, int32_t acc) {
  int32_t g = 0;
  for (; 4 * g + 4 <= n; ++g) {
    uint32_t wv;
    memcpy(&wv, w + 4 * g, 4);
    acc = __smlad(pairs[2 * g], __sxtb16(wv), acc);
    acc = __smlad(pairs[2 * g + 1], sxtb16_ror8(wv), acc);
  }
  for (int32_t i = 4 * g; i < n; ++i) acc += v[i] * w[i];
  return acc;
}
#endif

}  // namespace detail
}  // namespace kernels
}  // namespace dpga

#endif
