// The int16-input conv1d (target/src/kernels/conv.cpp, conv1d_s16_s8 / conv1d_s16_s16; and the
// transposed conv1d of wide.cpp, conv_transpose1d_s16) in its forms: the reference loop (one exact
// dot_s16_s8 per output and channel), the output channels tiled by 4 (detail::dot4_s16_s8) and,
// for in_c % 4 == 0, the pairs form (two outputs re-paired once, the 2x2 loop); the Arm DSP paths
// (their SMLAD inner loops) run on Cortex-M and armhf, the same layouts with plain inner loops
// elsewhere. Each against a naive
// int64 loop written from docs/fixed-point.md (conv1d_s16_s8) and against each other, on the
// shapes where a tiling goes wrong: out_c not a multiple of 4 (and below 4), in_c * k not a
// multiple of 4, runs longer than the 508-term int32 chunks, padding and stride at the borders,
// outputs entirely in the padding, halfword-aligned x and unaligned weight rows (dot4, and the
// pairs form in test_pairs_unaligned); the extreme
// values make any chunk longer than 508 terms overflow int32. One hash of all outputs, the same
// on every architecture.
#include "dpga/dpga.h"
#include "dpga_shared/crc32.h"
#include "dpga_shared/fixed_point.h"
#include "dpga_shared/philox.h"
#include "harness.h"
#include "../../target/src/kernels/dot_internal.h"
#include "../../target/src/kernels/wide.h"

using namespace dpga;
using namespace dpga::kernels;

namespace {

using harness::hash_bytes;

int32_t draw(uint32_t stream, uint32_t i, int32_t lo, int32_t hi) { return harness::philox_draw(57, i, stream, lo, hi); }
// kind 0: uniform over the whole range; 1: every x -32768 and every w -128 (each term +2^22, so
// 508 terms are just below 2^31 and 512 would overflow int32); 2: alternating extremes.
void fill_s16(int16_t* p, int32_t n, uint32_t stream, int kind) {
  for (int32_t i = 0; i < n; ++i)
    p[i] = static_cast<int16_t>(kind == 1 ? -32768
                                : kind == 2 ? ((i & 1) != 0 ? 32767 : -32768)
                                            : draw(stream, uint32_t(i), -32768, 32767));
}
void fill_s8(int8_t* p, int32_t n, uint32_t stream, int kind) {
  for (int32_t i = 0; i < n; ++i)
    p[i] = static_cast<int8_t>(kind == 1 ? -128 : kind == 2 ? ((i & 1) != 0 ? -128 : 127) : draw(stream, uint32_t(i), -128, 127));
}

int64_t naive_dot(const int16_t* x, const int8_t* w, int32_t n) {
  int64_t acc = 0;
  for (int32_t i = 0; i < n; ++i) acc += int64_t{x[i]} * w[i];
  return acc;
}

// dot4_s16_s8 against 4 naive int64 dots and 4 dot_s16_s8 calls (the reference's dot), from
// non-zero starting values, for lengths around every multiple of 4 and of 508, x at even and odd
// halfword offsets, the rows at every byte offset and odd / even strides.
constexpr int32_t kMaxN = 1283;
int16_t g_x[kMaxN + 2];
int8_t g_w[4 * (kMaxN + 8) + 8];

void test_dot4() {
  static const int32_t lengths[] = {0, 1, 2, 3, 4, 5, 7, 8, 9, 15, 16, 17, 36, 507, 508, 509, 511, 512, 513, 1015, 1016, 1017, 1283};
  int32_t bad_naive = 0, bad_ref = 0, cases = 0;
  for (int kind = 0; kind < 3; ++kind) {
    fill_s16(g_x, kMaxN + 2, 1 + static_cast<uint32_t>(kind), kind);
    fill_s8(g_w, static_cast<int32_t>(sizeof g_w), 4 + static_cast<uint32_t>(kind), kind);
    for (const int32_t n : lengths)
      for (int32_t xo = 0; xo < 2; ++xo)
        for (int32_t wo = 0; wo < 4; ++wo)
          for (int32_t extra = 0; extra < 3; ++extra) {  // row stride n, n + 1, n + 5
            const int32_t stride = n + (extra == 0 ? 0 : extra == 1 ? 1 : 5);
            const int16_t* x = g_x + xo;
            const int8_t* w = g_w + wo;
            int64_t acc[4];
            for (int32_t r = 0; r < 4; ++r) acc[r] = int64_t{draw(9, uint32_t(r + 4 * n), -1000000, 1000000)} << 20;
            int64_t want[4], ref[4];
            for (int32_t r = 0; r < 4; ++r) {
              want[r] = acc[r] + naive_dot(x, w + r * stride, n);
              ref[r] = acc[r] + detail::dot_s16_s8(x, w + r * stride, n);
            }
            detail::dot4_s16_s8(x, w, stride, n, acc);
            for (int32_t r = 0; r < 4; ++r) {
              bad_naive += acc[r] != want[r];
              bad_ref += acc[r] != ref[r];
            }
            ++cases;
            if (xo == 0 && wo == 0 && extra == 1) hash_bytes(acc, sizeof acc);
          }
  }
  DPGA_CHECK_EQ(bad_naive, 0);
  DPGA_CHECK_EQ(bad_ref, 0);
  DPGA_CHECK_EQ(cases, 3 * 23 * 2 * 4 * 3);
}

struct Shape {
  int32_t in_len, in_c, out_c, k, stride, pad;
};
// out_len = (in_len + 2 pad - k) / stride + 1. Runs (k * in_c at the centre) from 1 to 1 285 terms.
const Shape kShapes[] = {
    {9, 7, 6, 5, 1, 2},     // 35 taps (not a multiple of 4), out_c % 4 = 2
    {8, 130, 9, 5, 1, 2},   // 650 taps: two chunks, 142-term tail (% 4 = 2), out_c % 4 = 1
    {6, 257, 7, 5, 2, 2},   // 1 285 taps: three chunks, stride 2, out_c % 4 = 3
    {5, 256, 4, 5, 1, 2},   // 1 280 taps: three chunks, no channel remainder
    {16, 2, 3, 5, 1, 2},    // out_c < 4: only the remainder loop (the U-Net's first conv shape)
    {12, 32, 13, 3, 1, 1},  // 96 taps, out_c % 4 = 1
    {3, 5, 11, 3, 1, 3},    // pad = k: the first and last outputs are all padding (no taps)
    {2, 9, 8, 5, 1, 2},     // in_len < k: every output clipped at both ends
    {10, 1, 5, 1, 1, 0},    // one tap per output
    {11, 127, 10, 4, 3, 3}, // 508 taps exactly at the centre, odd channel count, stride 3
    {7, 128, 6, 4, 2, 1},   // 512 taps: one full chunk + 4
    // in_c % 4 == 0: the pairs form too
    {4, 128, 9, 5, 1, 2},   // the U-Net's deepest level: 640 taps (two chunks of <= 127 groups), odd out_c
    {9, 64, 5, 5, 2, 2},    // stride 2, odd out_len (the last output a pair with itself)
    {3, 4, 3, 3, 1, 3},     // pad = k: pairs with one or both outputs entirely in the padding
    {2, 256, 3, 5, 1, 2},   // in_len < k with 1 280 taps: the pairs form's largest run, clipped
    {16, 32, 7, 5, 1, 2},   // the eps conv (out_c 7)
    {6, 8, 5, 1, 1, 0},     // a residual 1x1 conv
    {11, 64, 6, 4, 3, 3},   // stride 3: the two outputs' valid taps barely overlap
    {5, 8, 1, 3, 1, 1},     // out_c 1: the odd last channel only
    {1, 8, 3, 1, 1, 0},     // out_len 1: the odd last output only
};

int16_t g_in[2048];
int8_t g_wt[12 * 1285 + 8];
int16_t g_ref16[512], g_til16[512], g_pub16[512], g_par16[512];
int8_t g_ref8[512], g_til8[512], g_pub8[512], g_par8[512];
int64_t g_bias[16];
int32_t g_mult[16], g_shift[16];

void test_conv() {
  int32_t shapes_run = 0, pairs_run = 0;
  for (int kind = 0; kind < 3; ++kind)
    for (const Shape& s : kShapes) {
      const int32_t out_len = (s.in_len + 2 * s.pad - s.k) / s.stride + 1;
      const int32_t taps = s.k * s.in_c;
      DPGA_CHECK(s.in_len * s.in_c <= 2048 && s.out_c * taps <= 12 * 1285 && out_len * s.out_c <= 512 && s.out_c <= 16);
      fill_s16(g_in, s.in_len * s.in_c, 20 + static_cast<uint32_t>(kind), kind);
      fill_s8(g_wt, s.out_c * taps, 30 + static_cast<uint32_t>(kind), kind);
      // Output scales so that a wrong term shows: random sums are ~ sqrt(taps) 2^20.4, so
      // 2^-(7 + log2(taps) / 2) keeps most outputs inside int16 (checked below); the extreme fills
      // sum to ~ taps 2^22 and get 2^-(bits - 15), bits = log2 of the largest sum.
      int32_t bits = 1, half = 0;
      while ((int64_t{1} << bits) < int64_t{taps} * 32768 * 128) ++bits;
      while ((int32_t{1} << (2 * half)) < taps) ++half;
      for (int32_t c = 0; c < s.out_c; ++c) {
        g_bias[c] = kind == 1 ? 0 : int64_t{draw(40, uint32_t(c), -100000, 100000)} * taps;
        g_mult[c] = static_cast<int32_t>(0x40000000u | static_cast<uint32_t>(draw(41, uint32_t(c), 0, 0x3FFFFFFF)));
        g_shift[c] = (kind == 0 ? -7 - half : 16 - bits) + draw(42, uint32_t(c), 0, 2);
      }
      const Requant rq16{g_mult, g_shift, 1, 5, -32768, 32767};
      const Requant rq8{g_mult, g_shift, 1, -3, -128, 127};
      const int32_t n_out = out_len * s.out_c;
      const int64_t* bias = kind == 2 ? nullptr : g_bias;
      for (int32_t i = 0; i < 512; ++i) g_ref16[i] = g_til16[i] = g_pub16[i] = g_par16[i] = 0x5a5a;  // outputs past n_out stay
      for (int32_t i = 0; i < 512; ++i) g_ref8[i] = g_til8[i] = g_pub8[i] = g_par8[i] = 0x5a;
      detail::conv1d_s16_s16_reference(g_in, s.in_len, s.in_c, g_wt, bias, out_len, s.out_c, s.k, s.stride, s.pad, rq16, g_ref16);
      detail::conv1d_s16_s16_tiled(g_in, s.in_len, s.in_c, g_wt, bias, out_len, s.out_c, s.k, s.stride, s.pad, rq16, g_til16);
      conv1d_s16_s16(g_in, s.in_len, s.in_c, g_wt, bias, out_len, s.out_c, s.k, s.stride, s.pad, rq16, g_pub16);
      detail::conv1d_s16_s8_reference(g_in, s.in_len, s.in_c, g_wt, bias, out_len, s.out_c, s.k, s.stride, s.pad, rq8, g_ref8);
      detail::conv1d_s16_s8_tiled(g_in, s.in_len, s.in_c, g_wt, bias, out_len, s.out_c, s.k, s.stride, s.pad, rq8, g_til8);
      conv1d_s16_s8(g_in, s.in_len, s.in_c, g_wt, bias, out_len, s.out_c, s.k, s.stride, s.pad, rq8, g_pub8);
      const bool pairs = detail::conv1d_s16_pairs_fit(s.in_c, s.k);
      if (pairs) {  // (else g_par stays the fill and is not compared)
        detail::conv1d_s16_s16_pairs(g_in, s.in_len, s.in_c, g_wt, bias, out_len, s.out_c, s.k, s.stride, s.pad, rq16, g_par16);
        detail::conv1d_s16_s8_pairs(g_in, s.in_len, s.in_c, g_wt, bias, out_len, s.out_c, s.k, s.stride, s.pad, rq8, g_par8);
        ++pairs_run;
      }
      int32_t bad_naive = 0, bad_tiled = 0, bad_public = 0, bad_pairs = 0, unclamped = 0;
      for (int32_t t = 0; t < out_len; ++t)
        for (int32_t oc = 0; oc < s.out_c; ++oc) {
          int64_t acc = bias != nullptr ? bias[oc] : 0;
          for (int32_t j = 0; j < s.k; ++j) {
            const int32_t i = t * s.stride - s.pad + j;
            if (i < 0 || i >= s.in_len) continue;  // padding reads 0
            acc += naive_dot(g_in + i * s.in_c, g_wt + (oc * s.k + j) * s.in_c, s.in_c);
          }
          const int64_t v = fx::requantize64(acc, g_mult[oc], g_shift[oc]);
          const int64_t v16 = v + 5 < -32768 ? -32768 : (v + 5 > 32767 ? 32767 : v + 5);
          const int64_t v8 = v - 3 < -128 ? -128 : (v - 3 > 127 ? 127 : v - 3);
          const int32_t o = t * s.out_c + oc;
          bad_naive += (g_ref16[o] != v16) + (g_ref8[o] != v8);
          unclamped += v16 > -32768 && v16 < 32767;
        }
      for (int32_t i = 0; i < 512; ++i) {
        bad_tiled += (g_til16[i] != g_ref16[i]) + (g_til8[i] != g_ref8[i]);
        bad_public += (g_pub16[i] != g_ref16[i]) + (g_pub8[i] != g_ref8[i]);
        if (pairs) bad_pairs += (g_par16[i] != g_ref16[i]) + (g_par8[i] != g_ref8[i]);
      }
      DPGA_CHECK_EQ(bad_naive, 0);
      DPGA_CHECK_EQ(bad_tiled, 0);
      DPGA_CHECK_EQ(bad_public, 0);
      DPGA_CHECK_EQ(bad_pairs, 0);
      if (kind == 0) DPGA_CHECK(4 * unclamped >= 3 * n_out);  // the outputs see the sums, not the clamp
      hash_bytes(g_ref16, static_cast<size_t>(n_out) * 2);
      hash_bytes(g_ref8, static_cast<size_t>(n_out));
      ++shapes_run;
    }
  DPGA_CHECK_EQ(shapes_run, 3 * static_cast<int32_t>(sizeof kShapes / sizeof kShapes[0]));
  DPGA_CHECK_EQ(pairs_run, 3 * 12);  // the shapes with in_c % 4 == 0 and k in_c <= 1280
}

// The pairs form (and the public call) on an x that is only halfword-aligned and weight rows at
// an odd byte offset: the Arm path loads x with LDR (unaligned allowed) and only its own buffer
// with LDRD. Against the reference on the same pointers.
void test_pairs_unaligned() {
  const Shape s{6, 64, 5, 5, 1, 2};
  const int32_t out_len = (s.in_len + 2 * s.pad - s.k) / s.stride + 1, taps = s.k * s.in_c;
  DPGA_CHECK(detail::conv1d_s16_pairs_fit(s.in_c, s.k));
  fill_s16(g_in, s.in_len * s.in_c + 1, 80, 0);
  fill_s8(g_wt, s.out_c * taps + 1, 81, 0);
  for (int32_t c = 0; c < s.out_c; ++c) {
    g_bias[c] = int64_t{draw(82, uint32_t(c), -100000, 100000)} * taps;
    g_mult[c] = static_cast<int32_t>(0x40000000u | static_cast<uint32_t>(draw(83, uint32_t(c), 0, 0x3FFFFFFF)));
    g_shift[c] = -15 + draw(84, uint32_t(c), 0, 2);
  }
  const Requant rq16{g_mult, g_shift, 1, 0, -32768, 32767};
  const int16_t* x = g_in + 1;
  const int8_t* w = g_wt + 1;
  detail::conv1d_s16_s16_reference(x, s.in_len, s.in_c, w, g_bias, out_len, s.out_c, s.k, s.stride, s.pad, rq16, g_ref16);
  detail::conv1d_s16_s16_pairs(x, s.in_len, s.in_c, w, g_bias, out_len, s.out_c, s.k, s.stride, s.pad, rq16, g_par16);
  conv1d_s16_s16(x, s.in_len, s.in_c, w, g_bias, out_len, s.out_c, s.k, s.stride, s.pad, rq16, g_pub16);
  int32_t bad_pairs = 0, bad_public = 0, distinct = 0;
  for (int32_t i = 0; i < out_len * s.out_c; ++i) {
    bad_pairs += g_par16[i] != g_ref16[i];
    bad_public += g_pub16[i] != g_ref16[i];
    distinct += i > 0 && g_ref16[i] != g_ref16[i - 1];
  }
  DPGA_CHECK_EQ(bad_pairs, 0);
  DPGA_CHECK_EQ(bad_public, 0);
  DPGA_CHECK(distinct > out_len * s.out_c / 2);  // the outputs are sums, not a constant clamp
}

// conv_transpose1d_s16's two forms against the scatter definition (fixed-point.md: input i, tap j
// -> output t = i stride + j - pad), both fills that matter, odd channel counts, rows longer
// than a chunk.
struct TShape {
  int32_t in_len, in_c, out_c, k, stride, pad;
};
const TShape kTShapes[] = {
    {5, 7, 6, 4, 2, 1},     // the U-Net's up-sampling (k 4, stride 2, pad 1), odd in_c, out_c % 4 = 2
    {3, 600, 5, 4, 2, 1},   // rows of 600: two chunks, out_c % 4 = 1
    {6, 32, 8, 3, 3, 0},    // stride = k: one tap per output
    {3, 9, 7, 5, 2, 2},     // taps outside the output on both sides, out_c % 4 = 3
    {4, 3, 3, 4, 2, 1},     // out_c < 4
};

void test_transpose() {
  int32_t shapes_run = 0;
  for (int kind = 0; kind < 2; ++kind)
    for (const TShape& s : kTShapes) {
      const int32_t out_len = (s.in_len - 1) * s.stride - 2 * s.pad + s.k;
      DPGA_CHECK(s.in_len * s.in_c <= 2048 && s.out_c * s.k * s.in_c <= 12 * 1285 && out_len * s.out_c <= 512);
      fill_s16(g_in, s.in_len * s.in_c, 50 + static_cast<uint32_t>(kind), kind);
      fill_s8(g_wt, s.out_c * s.k * s.in_c, 60 + static_cast<uint32_t>(kind), kind);
      const int32_t terms = s.in_c * ((s.k + s.stride - 1) / s.stride);  // the most terms of an output
      int32_t half = 0;
      while ((int32_t{1} << (2 * half)) < terms) ++half;
      for (int32_t c = 0; c < s.out_c; ++c) {
        g_bias[c] = int64_t{draw(70, uint32_t(c), -100000, 100000)} * s.in_c;
        g_mult[c] = static_cast<int32_t>(0x40000000u | static_cast<uint32_t>(draw(71, uint32_t(c), 0, 0x3FFFFFFF)));
        g_shift[c] = (kind == 0 ? -8 - half : -8 - 2 * half) + draw(72, uint32_t(c), 0, 2);
      }
      const Requant rq{g_mult, g_shift, 1, -7, -32000, 32767};
      for (int32_t i = 0; i < 512; ++i) g_ref16[i] = g_til16[i] = g_pub16[i] = 0x5a5a;
      detail::conv_transpose1d_s16_reference(g_in, s.in_len, s.in_c, g_wt, g_bias, out_len, s.out_c, s.k, s.stride,
                                             s.pad, rq, g_ref16);
      detail::conv_transpose1d_s16_tiled(g_in, s.in_len, s.in_c, g_wt, g_bias, out_len, s.out_c, s.k, s.stride, s.pad,
                                         rq, g_til16);
      conv_transpose1d_s16(g_in, s.in_len, s.in_c, g_wt, g_bias, out_len, s.out_c, s.k, s.stride, s.pad, rq, g_pub16);
      static int64_t acc[512];
      for (int32_t t = 0; t < out_len; ++t)
        for (int32_t oc = 0; oc < s.out_c; ++oc) acc[t * s.out_c + oc] = g_bias[oc];
      for (int32_t i = 0; i < s.in_len; ++i)
        for (int32_t j = 0; j < s.k; ++j) {
          const int32_t t = i * s.stride + j - s.pad;
          if (t < 0 || t >= out_len) continue;
          for (int32_t oc = 0; oc < s.out_c; ++oc)
            acc[t * s.out_c + oc] += naive_dot(g_in + i * s.in_c, g_wt + (oc * s.k + j) * s.in_c, s.in_c);
        }
      int32_t bad_naive = 0, bad_tiled = 0, bad_public = 0, unclamped = 0;
      for (int32_t t = 0; t < out_len; ++t)
        for (int32_t oc = 0; oc < s.out_c; ++oc) {
          const int64_t v = int64_t{fx::requantize64(acc[t * s.out_c + oc], g_mult[oc], g_shift[oc])} - 7;
          const int64_t want = v < -32000 ? -32000 : (v > 32767 ? 32767 : v);
          bad_naive += g_ref16[t * s.out_c + oc] != want;
          unclamped += want > -32000 && want < 32767;
        }
      for (int32_t i = 0; i < 512; ++i) {
        bad_tiled += g_til16[i] != g_ref16[i];
        bad_public += g_pub16[i] != g_ref16[i];
      }
      DPGA_CHECK_EQ(bad_naive, 0);
      DPGA_CHECK_EQ(bad_tiled, 0);
      DPGA_CHECK_EQ(bad_public, 0);
      if (kind == 0) DPGA_CHECK(4 * unclamped >= 3 * out_len * s.out_c);
      hash_bytes(g_ref16, static_cast<size_t>(out_len * s.out_c) * 2);
      ++shapes_run;
    }
  DPGA_CHECK_EQ(shapes_run, 2 * static_cast<int32_t>(sizeof kTShapes / sizeof kTShapes[0]));
}

constexpr uint32_t kConvS16Hash = 0x2e5a1ee4u;  // x86-64, aarch64, armhf, Cortex-M (the same bytes)

}  // namespace

int main(int argc, char** argv) {
  test_dot4();
  test_conv();
  test_pairs_unaligned();
  test_transpose();
  return harness::finish_with_hash(argc, argv, "kernels_conv_s16", harness::output_hash(), kConvS16Hash, "kernels_conv_s16_hash");
}
