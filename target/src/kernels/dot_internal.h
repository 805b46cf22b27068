// Internal helpers: sum_i (x[i] - zp) * w[i] over n int8 pairs, exact in int32 (callers keep
// n * 255 * 127 below 2^31), and the 2x2 SMLAD loop of the convolutions. With the Arm
// SIMD32/DSP extension (Cortex-M4/M7, armv7-a) four pairs go through two SMLAD dual 16-bit
// multiply-accumulates; the sum is the same integer in any order, so these paths are bit-exact
// to the plain loops (tests/target/test_kernels.cpp checks both against naive references on
// every architecture).
#ifndef DPGA_TARGET_KERNELS_DOT_INTERNAL_H
#define DPGA_TARGET_KERNELS_DOT_INTERNAL_H

#include <stdint.h>
#include <string.h>

// Thumb-2 only (every Cortex-M, and armhf's default): the 2x2 loop's LDRD takes any two
// registers there, while A32 wants an even/odd pair. A32 builds use the portable loops.
#if defined(__ARM_FEATURE_SIMD32) && defined(__ARM_FEATURE_DSP) && defined(__thumb2__)
#include <arm_acle.h>
#define DPGA_KERNELS_SIMD32 1
#endif

namespace dpga {
namespace kernels {
namespace detail {

#if defined(DPGA_KERNELS_SIMD32)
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

// The 6x1 loop: six outputs' pairs interleaved in `ab` ({A02, A13, B02, B13, ..., F02, F13}
// per group of 4 taps) against one channel's weights; acc = {A.w, ..., F.w}. One weight word
// converted once serves six outputs: 21 instructions per 24 MACs (one LDR, 2 SXTB16, 6 LDRD,
// 12 SMLAD) instead of the 2x2 loop's 16 per 16; 13 registers.
#define DPGA_KERNELS_DOT6X1_OUTPUT(acc)           \
  "ldrd %[x0], %[x1], [%[p]], #8\n\t"            \
  "smlad %[" acc "], %[x0], %[t], %[" acc "]\n\t" \
  "smlad %[" acc "], %[x1], %[q], %[" acc "]\n\t"
#define DPGA_KERNELS_DOT6X1_GROUP                                                                       \
  "ldr %[q], [%[wp]], #4\n\t"                                                                          \
  "sxtb16 %[t], %[q]\n\t"                                                                              \
  "sxtb16 %[q], %[q], ror #8\n\t" DPGA_KERNELS_DOT6X1_OUTPUT("a0") DPGA_KERNELS_DOT6X1_OUTPUT("a1")     \
      DPGA_KERNELS_DOT6X1_OUTPUT("a2") DPGA_KERNELS_DOT6X1_OUTPUT("a3") DPGA_KERNELS_DOT6X1_OUTPUT("a4") \
          DPGA_KERNELS_DOT6X1_OUTPUT("a5")
#define DPGA_KERNELS_DOT6X1_OPERANDS                                                                        \
  : [a0] "+r"(a0), [a1] "+r"(a1), [a2] "+r"(a2), [a3] "+r"(a3), [a4] "+r"(a4), [a5] "+r"(a5), [p] "+r"(p), \
    [wp] "+r"(wp), [x0] "=&r"(x0), [x1] "=&r"(x1), [q] "=&r"(q), [t] "=&r"(t)                             \
  : [end] "r"(end)                                                                                        \
  : "cc", "memory"

inline void dot6x1_groups(const uint32_t* ab, int32_t groups, const int8_t* w, int32_t acc[6]) {
  int32_t a0 = acc[0], a1 = acc[1], a2 = acc[2], a3 = acc[3], a4 = acc[4], a5 = acc[5];
  const uint32_t* p = ab;
  const int8_t* wp = w;
  const uint32_t* const end = ab + 12 * groups;
  uint32_t x0, x1, q, t;
  if ((groups & 1) != 0) __asm__ volatile(DPGA_KERNELS_DOT6X1_GROUP DPGA_KERNELS_DOT6X1_OPERANDS);
  if (groups > 1)
    __asm__ volatile("1:\n\t" DPGA_KERNELS_DOT6X1_GROUP DPGA_KERNELS_DOT6X1_GROUP
                     "cmp %[p], %[end]\n\t"
                     "bne 1b\n\t" DPGA_KERNELS_DOT6X1_OPERANDS);
  acc[0] = a0;
  acc[1] = a1;
  acc[2] = a2;
  acc[3] = a3;
  acc[4] = a4;
  acc[5] = a5;
}
#undef DPGA_KERNELS_DOT6X1_OUTPUT
#undef DPGA_KERNELS_DOT6X1_GROUP
#undef DPGA_KERNELS_DOT6X1_OPERANDS
#endif

// sum x[i] w[i] over n terms, int16 activations x int8 weights, exact in int64: int32 partial
// sums of at most 508 terms (508 * 2^15 * 128 < 2^31) added in int64. On Arm each 4 terms are the
// x pairs re-paired (x0, x2), (x1, x3) to meet SXTB16's weight pairs, two SMLAD.
inline int64_t dot_s16_s8(const int16_t* x, const int8_t* w, int32_t n) {
  int64_t acc = 0;
  for (int32_t c0 = 0; c0 < n; c0 += 508) {
    const int32_t c1 = n - c0 < 508 ? n : c0 + 508;
    int32_t part = 0, i = c0;
#if defined(DPGA_KERNELS_SIMD32)
    for (; i + 4 <= c1; i += 4) {
      uint32_t x01, x23, wv;
      memcpy(&x01, x + i, 4);
      memcpy(&x23, x + i + 2, 4);
      memcpy(&wv, w + i, 4);
      const uint32_t x02 = (x01 & 0xFFFFu) | (x23 << 16), x13 = (x01 >> 16) | (x23 & 0xFFFF0000u);
      part = __smlad(x02, __sxtb16(wv), part);
      part = __smlad(x13, sxtb16_ror8(wv), part);
    }
#endif
    for (; i < c1; ++i) part += x[i] * w[i];
    acc += part;
  }
  return acc;
}

#if defined(DPGA_KERNELS_SIMD32)
// The 4x1 loop of dot4_s16_s8: `groups` groups of 4 int16 x (at x) against 4 int8 weight rows
// (w, then w + rs1 + 4, w + rs2 + 4, w + rs3 + 4: offsets relative to the row-0 pointer after its
// post-increment); acc = {row 0, ..., row 3}. Per group the 4 x are loaded (two LDR: x may be
// only halfword-aligned, which LDRD does not take) and re-paired (x0, x2), (x1, x3) once (two
// PKH), then each row takes one LDR, two SXTB16 and two SMLAD: 24 instructions per 16 MACs,
// two groups per loop test. 14 registers: the whole file set but sp and pc.
#define DPGA_KERNELS_DOT4X1_ROW(acc, load)            \
  load                                                \
  "sxtb16 %[x0], %[q]\n\t"                            \
  "sxtb16 %[q], %[q], ror #8\n\t"                     \
  "smlad %[" acc "], %[t], %[x0], %[" acc "]\n\t"     \
  "smlad %[" acc "], %[x1], %[q], %[" acc "]\n\t"
#define DPGA_KERNELS_DOT4X1_GROUP                                                                          \
  "ldr %[x0], [%[xp]], #4\n\t"                                                                          \
  "ldr %[x1], [%[xp]], #4\n\t"                                                                          \
  "pkhbt %[t], %[x0], %[x1], lsl #16\n\t"                                                               \
  "pkhtb %[x1], %[x1], %[x0], asr #16\n\t" DPGA_KERNELS_DOT4X1_ROW("a0", "ldr %[q], [%[wp]], #4\n\t") \
      DPGA_KERNELS_DOT4X1_ROW("a1", "ldr %[q], [%[wp], %[rs1]]\n\t")                                    \
          DPGA_KERNELS_DOT4X1_ROW("a2", "ldr %[q], [%[wp], %[rs2]]\n\t")                                \
              DPGA_KERNELS_DOT4X1_ROW("a3", "ldr %[q], [%[wp], %[rs3]]\n\t")
#define DPGA_KERNELS_DOT4X1_OPERANDS                                                                        \
  : [a0] "+r"(a0), [a1] "+r"(a1), [a2] "+r"(a2), [a3] "+r"(a3), [xp] "+r"(xp), [wp] "+r"(wp), [x0] "=&r"(x0), \
    [x1] "=&r"(x1), [q] "=&r"(q), [t] "=&r"(t)                                                               \
  : [rs1] "r"(rs1), [rs2] "r"(rs2), [rs3] "r"(rs3), [end] "r"(end)                                          \
  : "cc", "memory"

inline void dot4x1_groups(const int16_t* x, int32_t groups, const int8_t* w, int32_t w_stride, int32_t acc[4]) {
  int32_t a0 = acc[0], a1 = acc[1], a2 = acc[2], a3 = acc[3];
  const int16_t* xp = x;
  const int8_t* wp = w;
  const int16_t* const end = x + 4 * groups;
  const int32_t rs1 = w_stride - 4, rs2 = 2 * w_stride - 4, rs3 = 3 * w_stride - 4;
  uint32_t x0, x1, q, t;
  if ((groups & 1) != 0) __asm__ volatile(DPGA_KERNELS_DOT4X1_GROUP DPGA_KERNELS_DOT4X1_OPERANDS);
  if (groups > 1)
    __asm__ volatile("1:\n\t" DPGA_KERNELS_DOT4X1_GROUP DPGA_KERNELS_DOT4X1_GROUP
                     "cmp %[xp], %[end]\n\t"
                     "bne 1b\n\t" DPGA_KERNELS_DOT4X1_OPERANDS);
  acc[0] = a0;
  acc[1] = a1;
  acc[2] = a2;
  acc[3] = a3;
}
#undef DPGA_KERNELS_DOT4X1_ROW
#undef DPGA_KERNELS_DOT4X1_GROUP
#undef DPGA_KERNELS_DOT4X1_OPERANDS
#endif

// dot_s16_s8 of one x run against the weight rows of 4 output channels (w, w + w_stride,
// w + 2 w_stride, w + 3 w_stride): acc[r] += sum x[i] w_r[i], each row summed exactly as
// dot_s16_s8 sums it (int32 partials over the same 508-term chunks, each added to its int64), so
// the results are the same integers. On Arm each 4 x values are loaded and re-paired once for
// the 4 rows (dot4x1_groups); the chunk's last n % 4 terms (only the last chunk has any) one by one.
inline void dot4_s16_s8(const int16_t* x, const int8_t* w, int32_t w_stride, int32_t n, int64_t acc[4]) {
  const int8_t* const w0 = w;
  const int8_t* const w1 = w + w_stride;
  const int8_t* const w2 = w1 + w_stride;
  const int8_t* const w3 = w2 + w_stride;
  for (int32_t c0 = 0; c0 < n; c0 += 508) {
    const int32_t c1 = n - c0 < 508 ? n : c0 + 508;
    int32_t p[4] = {0, 0, 0, 0};
    int32_t i = c0;
#if defined(DPGA_KERNELS_SIMD32)
    const int32_t groups = (c1 - c0) / 4;
    if (groups > 0) dot4x1_groups(x + c0, groups, w + c0, w_stride, p);
    i += 4 * groups;
#endif
    for (; i < c1; ++i) {
      const int32_t xi = x[i];
      p[0] += xi * w0[i];
      p[1] += xi * w1[i];
      p[2] += xi * w2[i];
      p[3] += xi * w3[i];
    }
    acc[0] += p[0];
    acc[1] += p[1];
    acc[2] += p[2];
    acc[3] += p[3];
  }
}

}  // namespace detail
}  // namespace kernels
}  // namespace dpga

#endif
