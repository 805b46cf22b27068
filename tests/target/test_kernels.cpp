// Reference kernels: each against a naive loop written from docs/fixed-point.md in this file
// (padding read as the zero point, direct gather for the transposed conv, ...), on Philox data,
// plus hand-checked known answers, plus one golden hash of all outputs that must be identical on
// every architecture (x86-64 value committed; --print on Linux prints it).
#include "dpga/dpga.h"
#include "dpga_shared/crc32.h"
#include "dpga_shared/fixed_point.h"
#include "dpga_shared/gaussian.h"
#include "dpga_shared/philox.h"
#include "harness.h"
#include "naive_norm.h"
#include "../../target/src/kernels/norm_internal.h"     // the encoder's multi-row layer norm
#include "../../target/src/kernels/requant_internal.h"  // the kernels' fast requantize, checked below

using namespace dpga;
using namespace dpga::kernels;

namespace {

using harness::hash_bytes;

// Deterministic int8 / int32 data.
void fill_s8(int8_t* p, int32_t n, uint32_t stream, int32_t lo = -128, int32_t hi = 127) {
  for (int32_t i = 0; i < n; i += 4) {
    const Philox4x32 b = philox_block(77, static_cast<uint64_t>(i / 4), stream);
    for (int32_t j = 0; j < 4 && i + j < n; ++j)
      p[i + j] = static_cast<int8_t>(lo + static_cast<int32_t>(b.v[j] % static_cast<uint32_t>(hi - lo + 1)));
  }
}
void fill_s32(int32_t* p, int32_t n, uint32_t stream, int32_t range) {
  for (int32_t i = 0; i < n; ++i) {
    const Philox4x32 b = philox_block(78, static_cast<uint64_t>(i), stream);
    p[i] = static_cast<int32_t>(b.v[0] % static_cast<uint32_t>(2 * range + 1)) - range;
  }
}
void fill_requant(int32_t* m, int32_t* s, int32_t n, uint32_t stream) {
  for (int32_t i = 0; i < n; ++i) {
    const Philox4x32 b = philox_block(79, static_cast<uint64_t>(i), stream);
    m[i] = static_cast<int32_t>((b.v[0] >> 1) | 0x40000000u);
    s[i] = -static_cast<int32_t>(6 + b.v[1] % 6u);  // scales 2^-7 .. 2^-12
  }
}

using naive::requant_out;

int32_t g_m[64], g_s[64];

// The group norm's split isqrt against fx::isqrt_u64: squares k^2 - 1, k^2, k^2 + 1 around the
// word boundaries (k = 2^16, 2^31, 2^32 - 1), every bit length, and Philox values shifted to each length.
void test_isqrt_split() {
  int32_t mismatches = 0;
  const uint64_t roots[] = {0, 1, 2, 3, 255, 256, 65535, 65536, 65537, (uint64_t{1} << 30) - 1, uint64_t{1} << 30,
                            (uint64_t{1} << 31) - 1, uint64_t{1} << 31, (uint64_t{1} << 31) + 1, 0xFFFFFFFFull};
  for (uint64_t k : roots) {
    const uint64_t sq = k * k;
    const uint64_t near[4] = {sq - 1, sq, sq + 1, sq + 2 * k};
    for (uint64_t x : near) mismatches += detail::isqrt_u64_split(x) != fx::isqrt_u64(x);
  }
  mismatches += detail::isqrt_u64_split(~uint64_t{0}) != fx::isqrt_u64(~uint64_t{0});
  for (int bits = 0; bits < 64; ++bits) {
    const uint64_t p2 = uint64_t{1} << bits;
    const uint64_t near[3] = {p2 - 1, p2, p2 + 1};
    for (uint64_t x : near) mismatches += detail::isqrt_u64_split(x) != fx::isqrt_u64(x);
  }
  for (uint32_t i = 0; i < 4096; ++i) {
    const Philox4x32 b = philox_block(91, i, 5);
    const uint64_t raw = (uint64_t{b.v[0]} << 32) | b.v[1];
    const uint64_t x = raw >> (i % 64);
    mismatches += detail::isqrt_u64_split(x) != fx::isqrt_u64(x);
    const uint64_t r = x >> 32;  // a root near a square: r^2 - 1 and r^2
    mismatches += detail::isqrt_u64_split(r * r - 1) != fx::isqrt_u64(r * r - 1);
    mismatches += detail::isqrt_u64_split(r * r) != fx::isqrt_u64(r * r);
  }
  DPGA_CHECK_EQ(mismatches, 0);
}

// The group norm's two-digit division against the 64-bit one: every divisor length (its clz
// 0..31), high = 0 and high = divisor - 1 with low at 0, 2^31 and all ones, and Philox triples.
void test_divide_u64_u32() {
  int32_t mismatches = 0;
  auto check = [&mismatches](uint32_t high, uint32_t low, uint32_t divisor) {
    const uint64_t n = (uint64_t{high} << 32) | low;
    mismatches += detail::divide_u64_u32(high, low, divisor) != static_cast<uint32_t>(n / divisor);
  };
  const uint32_t lows[3] = {0, 0x80000000u, 0xFFFFFFFFu};
  for (int bits = 1; bits <= 32; ++bits) {
    const uint32_t top = uint32_t{1} << (bits - 1);
    const uint32_t divisors[3] = {top, top | (top - 1), top + 1 > top ? top + 1 : top};
    for (uint32_t d : divisors)
      for (uint32_t low : lows) {
        check(0, low, d);
        check(d - 1, low, d);
        check((d - 1) / 2, low, d);
      }
  }
  for (uint32_t i = 0; i < 4096; ++i) {
    const Philox4x32 b = philox_block(92, i, 6);
    const uint32_t divisor = (b.v[0] >> (i % 32)) | 1u;
    check(b.v[1] % divisor, b.v[2], divisor);
    check(divisor - 1, b.v[2], divisor);
  }
  DPGA_CHECK_EQ(mismatches, 0);
}

// The kernels' requantize / saturating_left_shift (32-bit restatement) against fx's on every
// shift in [-40, 40] (the caps at +-31 included) crossed with edge accumulators and multipliers,
// then on Philox triples (raw, narrowed accumulators, in-range multipliers).
void test_requantize_restated() {
  const int32_t edges[] = {fx::kInt32Min, fx::kInt32Min + 1, -(1 << 30) - 1, -(1 << 30), -(1 << 30) + 1, -65537, -2,
                           -1, 0, 1, 2, 65537, (1 << 30) - 1, 1 << 30, (1 << 30) + 1, fx::kInt32Max - 1, fx::kInt32Max};
  int32_t mismatches = 0;
  for (int32_t a : edges) {
    for (int32_t s = -40; s <= 40; ++s) {
      mismatches += detail::saturating_left_shift(a, s) != fx::saturating_left_shift(a, s);
      for (int32_t m : edges) mismatches += detail::requantize(a, m, s) != fx::requantize(a, m, s);
    }
  }
  for (uint64_t i = 0; i < 20000; ++i) {
    const Philox4x32 b = philox_block(80, i, 1);
    int32_t a = static_cast<int32_t>(b.v[0]), m = static_cast<int32_t>(b.v[1]);
    if ((i & 1) != 0) a >>= b.v[3] % 31u;
    if ((i & 2) != 0) m = static_cast<int32_t>((b.v[1] >> 1) | 0x40000000u);
    const int32_t s = static_cast<int32_t>(b.v[2] % 81u) - 40;
    mismatches += detail::requantize(a, m, s) != fx::requantize(a, m, s);
  }
  DPGA_CHECK_EQ(mismatches, 0);
}

// The int64 output stage's restatement (make_rescale64 / rescale64) against fx::requantize64 on
// every shift in [-50, 20] (total shifts 0..62 and the caps) crossed with edge accumulators (the
// +-2^47 clamp, int64's ends, ties at every total shift) and multipliers (the 0x7FFF0000 rounding
// edge, negative ones), then on Philox triples.
void test_requantize64_restated() {
  const int64_t big = int64_t{1} << 47;
  const int64_t accs[] = {INT64_MIN, -big - 1, -big, -big + 1, -(int64_t{1} << 31), -65537, -3, -2, -1, 0, 1, 2, 3,
                          65537, int64_t{1} << 31, big - 1, big, big + 1, INT64_MAX};
  const int32_t mults[] = {fx::kInt32Min, -(1 << 30), -1, 0, 1, 32767, 32768, 1 << 30, 0x7FFEFFFF, 0x7FFF0000, fx::kInt32Max};
  int32_t mismatches = 0, checked = 0;
  for (int32_t s = -50; s <= 20; ++s)
    for (int32_t m : mults) {
      const detail::Rescale64 r = detail::make_rescale64(m, s);
      for (int64_t a : accs) {
        mismatches += detail::rescale64(r, a) != fx::requantize64(a, m, s);
        ++checked;
      }
      // m = 2^30 gives m16 = 2^14: p = 2^14 a lands on a tie at total shift e for a = (2k + 1) 2^(e - 15).
      const int32_t e = 15 - s;
      if (e >= 16 && e <= 60)
        for (int32_t k = -3; k <= 3; ++k)
          for (int32_t d = -1; d <= 1; ++d) {
            const int64_t a = (2 * k + 1) * (int64_t{1} << (e - 15)) + d;
            mismatches += detail::rescale64(detail::make_rescale64(1 << 30, s), a) != fx::requantize64(a, 1 << 30, s);
            ++checked;
          }
    }
  for (uint64_t i = 0; i < 20000; ++i) {
    const Philox4x32 b = philox_block(95, i, 1);
    int64_t a = static_cast<int64_t>((uint64_t{b.v[0]} << 32) | b.v[1]);
    a >>= b.v[3] % 40u;
    const int32_t m = (i & 1) != 0 ? static_cast<int32_t>((b.v[2] >> 1) | 0x40000000u) : static_cast<int32_t>(b.v[2]);
    const int32_t s = static_cast<int32_t>(b.v[3] >> 8) % 50 - 35;
    mismatches += detail::rescale64(detail::make_rescale64(m, s), a) != fx::requantize64(a, m, s);
    ++checked;
  }
  DPGA_CHECK_EQ(mismatches, 0);
  DPGA_CHECK(checked > 20000);
}

// rescale_fast (SMMULR and the added-half rounding on Arm) against fx::requantize where it
// applies: |acc| <= 2^30 - 1, shift in [-31, -1], multiplier != INT32_MIN; edge accumulators
// (the bound, ties at every right shift: odd multiples of 2^(right - 1) after the product with
// m = 2^30), edge multipliers (negative ones too), then Philox triples.
void test_rescale_fast() {
  const int32_t accs[] = {-(1 << 30) + 1, -(1 << 29), -65537, -3, -2, -1, 0, 1, 2, 3, 65537, 1 << 29, (1 << 30) - 1};
  const int32_t mults[] = {fx::kInt32Min + 1, -(1 << 30), 0, 1, 1 << 30, (1 << 30) + 1, 0x5A827999, fx::kInt32Max};
  int32_t mismatches = 0, checked = 0;
  for (int32_t s = -31; s <= -1; ++s) {
    for (int32_t m : mults) {
      const detail::FastScale f = detail::make_fast_scale(m, s);
      for (int32_t a : accs) mismatches += detail::rescale_fast(f, a) != fx::requantize(a, m, s);
      // With m = 2^30 the product halves a, so a = 2 (2k + 1) 2^(right - 1) lands on a tie.
      for (int32_t k = -3; k <= 3; ++k) {
        const int64_t tie = 2 * (2 * k + 1) * (int64_t{1} << (-s - 1));
        if (tie <= -(1 << 30) || tie >= (1 << 30)) continue;
        const int32_t a = static_cast<int32_t>(tie);
        for (int32_t d = -1; d <= 1; ++d) {
          const detail::FastScale h = detail::make_fast_scale(1 << 30, s);
          mismatches += detail::rescale_fast(h, a + d) != fx::requantize(a + d, 1 << 30, s);
          ++checked;
        }
      }
    }
  }
  for (uint64_t i = 0; i < 20000; ++i) {
    const Philox4x32 b = philox_block(93, i, 1);
    const int32_t a = static_cast<int32_t>(b.v[0] >> (2 + b.v[3] % 30u)) * ((b.v[3] & 32u) != 0 ? -1 : 1);
    const int32_t m = (i & 1) != 0 ? static_cast<int32_t>((b.v[1] >> 1) | 0x40000000u)
                                   : (static_cast<int32_t>(b.v[1]) == fx::kInt32Min ? 0 : static_cast<int32_t>(b.v[1]));
    const int32_t s = -1 - static_cast<int32_t>(b.v[2] % 31u);
    mismatches += detail::rescale_fast(detail::make_fast_scale(m, s), a) != fx::requantize(a, m, s);
    ++checked;
  }
  DPGA_CHECK_EQ(mismatches, 0);
  DPGA_CHECK(checked > 20000);
}

void test_conv2d() {
  static int8_t in[9 * 11 * 5], w[8 * 3 * 3 * 5], out[5 * 6 * 8];
  static int32_t bias[8];
  fill_s8(in, sizeof in, 1);
  fill_s8(w, sizeof w, 2, -127, 127);
  fill_s32(bias, 8, 3, 2000);
  fill_requant(g_m, g_s, 8, 4);
  Conv2dDims d{9, 11, 5, 5, 6, 8, 3, 3, 2, 2, 1, 1};
  const Requant rq{g_m, g_s, 1, -5, -128, 127};
  const int32_t zp = 7;
  conv2d_s8(in, zp, d, w, bias, rq, out);
  int32_t mismatches = 0;
  for (int32_t oy = 0; oy < d.out_h; ++oy)
    for (int32_t ox = 0; ox < d.out_w; ++ox)
      for (int32_t oc = 0; oc < d.out_c; ++oc) {
        int32_t acc = bias[oc];
        for (int32_t ky = 0; ky < 3; ++ky)
          for (int32_t kx = 0; kx < 3; ++kx)
            for (int32_t ic = 0; ic < 5; ++ic) {
              const int32_t iy = oy * 2 - 1 + ky, ix = ox * 2 - 1 + kx;
              const bool inside = iy >= 0 && iy < 9 && ix >= 0 && ix < 11;
              const int32_t x = inside ? in[(iy * 11 + ix) * 5 + ic] : zp;  // padding = zero point
              acc += (x - zp) * w[((oc * 3 + ky) * 3 + kx) * 5 + ic];
            }
        mismatches += out[(oy * 6 + ox) * 8 + oc] != requant_out(acc, rq, oc);
      }
  DPGA_CHECK_EQ(mismatches, 0);
  hash_bytes(out, sizeof out);
}

// Naive conv2d from fixed-point.md: padding reads the zero point; number of mismatching outputs.
int32_t conv2d_mismatches(const int8_t* in, int32_t zp, const Conv2dDims& d, const int8_t* w, const int32_t* bias,
                          const Requant& rq, const int8_t* out) {
  int32_t mismatches = 0;
  for (int32_t oy = 0; oy < d.out_h; ++oy)
    for (int32_t ox = 0; ox < d.out_w; ++ox)
      for (int32_t oc = 0; oc < d.out_c; ++oc) {
        int32_t acc = bias != nullptr ? bias[oc] : 0;
        for (int32_t ky = 0; ky < d.k_h; ++ky)
          for (int32_t kx = 0; kx < d.k_w; ++kx)
            for (int32_t ic = 0; ic < d.in_c; ++ic) {
              const int32_t iy = oy * d.stride_h - d.pad_top + ky, ix = ox * d.stride_w - d.pad_left + kx;
              const bool inside = iy >= 0 && iy < d.in_h && ix >= 0 && ix < d.in_w;
              const int32_t x = inside ? in[(iy * d.in_w + ix) * d.in_c + ic] : zp;
              acc += (x - zp) * w[((oc * d.k_h + ky) * d.k_w + kx) * d.in_c + ic];
            }
        mismatches += out[(oy * d.out_w + ox) * d.out_c + oc] != requant_out(acc, rq, oc);
      }
  return mismatches;
}

// Channel counts that are multiples of 4 (the Arm path that converts input words straight into
// SMLAD pairs and skips taps that are padding for both outputs of a pair), and the stem's 3
// channels over 7 x 7 (the byte-patch path with its tail taps): odd output counts
// (pairs straddling rows, a last single output), odd output channels, strides 1 and 2, 1-row
// kernels (conv1d, whose padding columns are trimmed) with outputs that see only part of the
// kernel, the largest tap count of that path (256 x 5 = 1280) and one past it (reference loop).
// Six outputs at a time take the 6x1 blocks, row-major across rows: blocks straddling rows
// (with padding rows, and a 1 x 3 kernel whose padding columns differ inside a block), then 1-5
// outputs as pairs and a single, a 1x1 conv (linear layer), the blocks' largest tap count (640)
// and one shape past it (pairs only); channel counts that
// are not multiples of 4 on rows of 6 or more take the row-word blocks (stem-like shapes).
void test_conv_pair_shapes() {
  static int8_t in[8 * 264], w[7 * 5 * 264], out[64 * 8];
  static int32_t bias[7];
  struct Shape { int32_t in_h, in_w, in_c, out_c, k_h, k_w, stride, pad; };
  const Shape shapes[] = {
      {5, 7, 8, 7, 3, 3, 1, 1},   // 35 outputs: pairs straddle rows, last one single
      {7, 5, 4, 6, 3, 3, 2, 1},   // stride 2: 4 x 3 outputs
      {3, 3, 12, 5, 3, 3, 1, 1},  // 3 x 3: every output touches the border
      {1, 5, 8, 7, 1, 5, 1, 2},   // conv1d k5 pad 2 on 5 positions (odd)
      {1, 4, 16, 4, 1, 5, 1, 2},  // the U-Net's shortest level: no output sees all 5 taps
      {1, 8, 8, 3, 1, 3, 2, 1},   // Downsample1d: k3 s2 p1
      {1, 4, 256, 3, 1, 5, 1, 2}, // 1280 taps
      {1, 3, 264, 3, 1, 5, 1, 2}, // 1320 taps: past the paired paths
      {9, 11, 3, 6, 7, 7, 2, 3},  // the stem's shape (147 taps: a 3-tap tail), even channels
      {6, 6, 3, 5, 7, 7, 2, 3},   // odd channels, 9 outputs
      {4, 13, 8, 5, 3, 3, 1, 1},  // 6x1: 8 blocks across rows of 13 + 4, padding rows, odd channels
      {3, 5, 4, 3, 1, 3, 1, 1},   // 1 x 3 kernel, rows of 5: a block's column range over all six
      {1, 17, 12, 3, 1, 5, 1, 2}, // conv1d of 17: blocks with padding columns, then 2 pairs + 1
      {9, 16, 4, 4, 3, 3, 2, 1},  // stride 2, rows of 8: a block and a pair
      {1, 14, 20, 5, 1, 1, 1, 0}, // 1x1 (a linear layer over 14 rows)
      {1, 7, 128, 2, 1, 5, 1, 2}, // 640 taps: the blocks' limit
      {1, 6, 160, 3, 1, 5, 1, 2}, // 800 taps: pairs only
      {12, 17, 3, 5, 7, 7, 2, 3}, // the stem's kernel on rows of 9: row-word blocks, the last overlapping
      {5, 9, 5, 3, 3, 3, 1, 1},   // 5 channels x 3 columns: 15-byte rows, 3 tail bytes each
      {4, 6, 6, 7, 1, 3, 1, 0},   // 18-byte rows, 2 tail bytes, no padding
  };
  int32_t mismatches = 0;
  uint32_t stream = 60;
  for (const Shape& sh : shapes) {
    Conv2dDims d{sh.in_h, sh.in_w, sh.in_c, (sh.in_h + 2 * (sh.k_h > 1 ? sh.pad : 0) - sh.k_h) / sh.stride + 1,
                 (sh.in_w + 2 * sh.pad - sh.k_w) / sh.stride + 1, sh.out_c, sh.k_h, sh.k_w, sh.stride, sh.stride,
                 sh.k_h > 1 ? sh.pad : 0, sh.pad};
    fill_s8(in, d.in_h * d.in_w * d.in_c, stream++);
    fill_s8(w, d.out_c * d.k_h * d.k_w * d.in_c, stream++, -127, 127);
    fill_s32(bias, d.out_c, stream++, 3000);
    fill_requant(g_m, g_s, d.out_c, stream++);
    for (int32_t c = 0; c < d.out_c; ++c) g_s[c] -= d.in_c > 64 ? 3 : 0;  // long sums: smaller scale
    if (stream % 3 == 0) g_s[1] = 1;  // a positive shift: the general output stage for that pair
    // Every other shape with a fused ReLU-like range (general output stage) instead of int8's.
    const Requant rq{g_m, g_s, 1, -3, (stream & 4) != 0 ? -3 : -128, 127};
    const int32_t zp = static_cast<int32_t>(stream % 7u) - 3;
    conv2d_s8(in, zp, d, w, bias, rq, out);
    mismatches += conv2d_mismatches(in, zp, d, w, bias, rq, out);
    hash_bytes(out, static_cast<size_t>(d.out_h * d.out_w * d.out_c));
  }
  DPGA_CHECK_EQ(mismatches, 0);
}

// Odd channel counts and tap counts exercise every tail of the Arm DSP path (4/2/1 outputs at a
// time, n % 4 taps): conv 7 output channels over 2x2x3 = 12 taps with stride 1, no padding, 15 outputs, and a
// 37-input linear layer with 5 outputs.
void test_odd_shapes() {
  static int8_t in[6 * 4 * 3], w[7 * 2 * 2 * 3], out[5 * 3 * 7], lin_in[2 * 37], lin_w[5 * 37], lin_out[2 * 5];
  static int32_t bias[7];
  fill_s8(in, sizeof in, 30);
  fill_s8(w, sizeof w, 31, -127, 127);
  fill_s8(lin_in, sizeof lin_in, 32);
  fill_s8(lin_w, sizeof lin_w, 33, -127, 127);
  fill_s32(bias, 7, 34, 900);
  fill_requant(g_m, g_s, 7, 35);
  const Requant rq{g_m, g_s, 1, 2, -128, 127};
  Conv2dDims d{6, 4, 3, 5, 3, 7, 2, 2, 1, 1, 0, 0};  // 15 outputs: odd, so the single-output path runs
  conv2d_s8(in, -6, d, w, bias, rq, out);
  int32_t mismatches = 0;
  for (int32_t oy = 0; oy < 5; ++oy)
    for (int32_t ox = 0; ox < 3; ++ox)
      for (int32_t oc = 0; oc < 7; ++oc) {
        int32_t acc = bias[oc];
        for (int32_t ky = 0; ky < 2; ++ky)
          for (int32_t kx = 0; kx < 2; ++kx)
            for (int32_t ic = 0; ic < 3; ++ic)
              acc += (in[((oy + ky) * 4 + ox + kx) * 3 + ic] + 6) * w[((oc * 2 + ky) * 2 + kx) * 3 + ic];
        mismatches += out[(oy * 3 + ox) * 7 + oc] != requant_out(acc, rq, oc);
      }
  linear_s8(lin_in, 9, 2, 37, lin_w, bias, 5, rq, lin_out);
  for (int32_t r = 0; r < 2; ++r)
    for (int32_t o = 0; o < 5; ++o) {
      int32_t acc = bias[o];
      for (int32_t i = 0; i < 37; ++i) acc += (lin_in[r * 37 + i] - 9) * lin_w[o * 37 + i];
      mismatches += lin_out[r * 5 + o] != requant_out(acc, rq, o);
    }
  DPGA_CHECK_EQ(mismatches, 0);
  hash_bytes(out, sizeof out);
  hash_bytes(lin_out, sizeof lin_out);
}

void test_conv1d_and_transpose() {
  static int8_t in[16 * 6], w[4 * 5 * 6], out[16 * 4], wt[4 * 4 * 6], outt[32 * 4];
  static int32_t bias[4], scratch[32 * 4];
  fill_s8(in, sizeof in, 5);
  fill_s8(w, sizeof w, 6, -127, 127);
  fill_s8(wt, sizeof wt, 7, -127, 127);
  fill_s32(bias, 4, 8, 500);
  fill_requant(g_m, g_s, 4, 9);
  const Requant rq{g_m, g_s, 1, 3, -128, 127};
  conv1d_s8(in, -2, 16, 6, w, bias, 16, 4, 5, 1, 2, rq, out);  // U-Net Conv1d k5 pad 2
  int32_t mismatches = 0;
  for (int32_t t = 0; t < 16; ++t)
    for (int32_t oc = 0; oc < 4; ++oc) {
      int32_t acc = bias[oc];
      for (int32_t j = 0; j < 5; ++j) {
        const int32_t i = t + j - 2;
        if (i < 0 || i >= 16) continue;
        for (int32_t c = 0; c < 6; ++c) acc += (in[i * 6 + c] + 2) * w[(oc * 5 + j) * 6 + c];
      }
      mismatches += out[t * 4 + oc] != requant_out(acc, rq, oc);
    }
  // Upsample1d = ConvTranspose1d(k 4, stride 2, pad 1): 16 -> 32. Reference gathers per output.
  conv_transpose1d_s8(in, -2, 16, 6, wt, bias, 32, 4, 4, 2, 1, rq, scratch, outt);
  for (int32_t t = 0; t < 32; ++t)
    for (int32_t oc = 0; oc < 4; ++oc) {
      int32_t acc = bias[oc];
      for (int32_t j = 0; j < 4; ++j) {
        const int32_t num = t + 1 - j;  // t = 2 i + j - 1
        if (num < 0 || (num & 1) != 0 || num / 2 >= 16) continue;
        for (int32_t c = 0; c < 6; ++c) acc += (in[(num / 2) * 6 + c] + 2) * wt[(oc * 4 + j) * 6 + c];
      }
      mismatches += outt[t * 4 + oc] != requant_out(acc, rq, oc);
    }
  DPGA_CHECK_EQ(mismatches, 0);
  hash_bytes(out, sizeof out);
  hash_bytes(outt, sizeof outt);
}

// Transposed conv1d with channels a multiple of 4 (the Arm gather-form path): Upsample1d's
// k4 s2 p1, k3 s2 p0 and k3 s1 p1, odd lengths (a last single output per stride class) and an
// odd channel count, against the per-output gather.
void test_conv_transpose_c4() {
  static int8_t in[5 * 8], w[5 * 4 * 8], out[11 * 5];
  static int32_t bias[5], scratch[11 * 5];
  struct Up { int32_t k, stride, pad; };
  const Up ups[3] = {{4, 2, 1}, {3, 2, 0}, {3, 1, 1}};
  int32_t mismatches = 0;
  uint32_t stream = 90;
  for (const Up& u : ups) {
    fill_s8(in, sizeof in, stream++);
    fill_s8(w, sizeof w, stream++, -127, 127);
    fill_s32(bias, 5, stream++, 800);
    fill_requant(g_m, g_s, 5, stream++);
    const Requant rq{g_m, g_s, 1, 4, -128, 127};
    const int32_t out_len = (5 - 1) * u.stride - 2 * u.pad + u.k;
    conv_transpose1d_s8(in, 3, 5, 8, w, bias, out_len, 5, u.k, u.stride, u.pad, rq, scratch, out);
    for (int32_t t = 0; t < out_len; ++t)
      for (int32_t oc = 0; oc < 5; ++oc) {
        int32_t acc = bias[oc];
        for (int32_t j = 0; j < u.k; ++j) {
          const int32_t num = t + u.pad - j;
          if (num < 0 || num % u.stride != 0 || num / u.stride >= 5) continue;
          for (int32_t c = 0; c < 8; ++c) acc += (in[(num / u.stride) * 8 + c] - 3) * w[(oc * u.k + j) * 8 + c];
        }
        mismatches += out[t * 5 + oc] != requant_out(acc, rq, oc);
      }
    hash_bytes(out, static_cast<size_t>(out_len * 5));
  }
  DPGA_CHECK_EQ(mismatches, 0);
}

// int16 paths: the U-Net's first conv (x_t int16 -> int8) and last conv (int8 -> eps int16).
void test_conv1d_int16_paths() {
  static int16_t x16[16 * 7], out16[16 * 5];
  static int8_t x8[16 * 6], w1[5 * 5 * 7], w2[5 * 5 * 6], out8[16 * 5];
  static int64_t bias64[5];
  static int32_t bias32[5];
  for (int32_t i = 0; i < 16 * 7; ++i) {
    const Philox4x32 b = philox_block(81, static_cast<uint64_t>(i), 1);
    x16[i] = static_cast<int16_t>(b.v[0]);
  }
  x16[0] = -32768;
  x16[1] = 32767;
  fill_s8(x8, sizeof x8, 40);
  fill_s8(w1, sizeof w1, 41, -127, 127);
  fill_s8(w2, sizeof w2, 42, -127, 127);
  for (int32_t c = 0; c < 5; ++c) {
    bias64[c] = (c - 2) * 1234567;
    bias32[c] = (c - 2) * 777;
  }
  fill_requant(g_m, g_s, 5, 43);
  for (int32_t c = 0; c < 5; ++c) g_s[c] -= 8;  // int16 x int8 sums are ~2^8 larger
  const Requant rq8{g_m, g_s, 1, -4, -128, 127};
  conv1d_s16_s8(x16, 16, 7, w1, bias64, 16, 5, 5, 1, 2, rq8, out8);
  int32_t mismatches = 0;
  for (int32_t t = 0; t < 16; ++t)
    for (int32_t oc = 0; oc < 5; ++oc) {
      int64_t acc = bias64[oc];
      for (int32_t j = 0; j < 5; ++j) {
        const int32_t i = t + j - 2;
        if (i < 0 || i >= 16) continue;
        for (int32_t c = 0; c < 7; ++c) acc += static_cast<int64_t>(x16[i * 7 + c]) * w1[(oc * 5 + j) * 7 + c];
      }
      int64_t v = static_cast<int64_t>(fx::requantize64(acc, g_m[oc], g_s[oc])) - 4;
      v = v < -128 ? -128 : (v > 127 ? 127 : v);
      mismatches += out8[t * 5 + oc] != v;
    }
  fill_requant(g_m, g_s, 5, 44);
  for (int32_t c = 0; c < 5; ++c) g_s[c] += 6;  // int16 output: larger scale factor
  const Requant rq16{g_m, g_s, 1, 0, -32768, 32767};
  conv1d_s8_s16(x8, 3, 16, 6, w2, bias32, 8, 5, 5, 2, 2, rq16, out16);  // stride 2 (Downsample1d-like)
  for (int32_t t = 0; t < 8; ++t)
    for (int32_t oc = 0; oc < 5; ++oc) {
      int32_t acc = bias32[oc];
      for (int32_t j = 0; j < 5; ++j) {
        const int32_t i = 2 * t + j - 2;
        if (i < 0 || i >= 16) continue;
        for (int32_t c = 0; c < 6; ++c) acc += (x8[i * 6 + c] - 3) * w2[(oc * 5 + j) * 6 + c];
      }
      mismatches += out16[t * 5 + oc] != requant_out(acc, rq16, oc);
    }
  DPGA_CHECK_EQ(mismatches, 0);
  // requantize64 known answers: m = 2^30 (0.5 -> m16 = 2^14), shift 0: x * 2^14 / 2^15.
  DPGA_CHECK_EQ(fx::requantize64(int64_t{3} << 40, 1 << 30, 0), 2147483647);  // 3 * 2^39 saturates
  DPGA_CHECK_EQ(fx::requantize64(1001, 1 << 30, 0), 501);    // 500.5 -> 501
  DPGA_CHECK_EQ(fx::requantize64(-1001, 1 << 30, 0), -501);  // half away from zero
  DPGA_CHECK_EQ(fx::requantize64(1000000, 1 << 30, -10), 488);  // 1e6 / 2048 = 488.28
  hash_bytes(out8, sizeof out8);
  hash_bytes(out16, sizeof out16);
}

void test_linear_matmul() {
  static int8_t in[3 * 40], w[24 * 40], out[3 * 24], b[5 * 40], mm[3 * 5];
  static int32_t bias[24];
  fill_s8(in, sizeof in, 10);
  fill_s8(w, sizeof w, 11, -127, 127);
  fill_s8(b, sizeof b, 12);
  fill_s32(bias, 24, 13, 3000);
  fill_requant(g_m, g_s, 24, 14);
  const Requant rq{g_m, g_s, 1, 0, 0, 127};  // fused ReLU: act_min = zero point
  linear_s8(in, 11, 3, 40, w, bias, 24, rq, out);
  int32_t mismatches = 0;
  for (int32_t r = 0; r < 3; ++r)
    for (int32_t o = 0; o < 24; ++o) {
      int32_t acc = bias[o];
      for (int32_t i = 0; i < 40; ++i) acc += (in[r * 40 + i] - 11) * w[o * 40 + i];
      mismatches += out[r * 24 + o] != requant_out(acc, rq, o);
    }
  const Requant rq1{g_m, g_s, 0, -3, -128, 127};  // per tensor
  matmul_s8(in, 4, b, -9, 3, 5, 40, rq1, mm);
  for (int32_t i = 0; i < 3; ++i)
    for (int32_t j = 0; j < 5; ++j) {
      int32_t acc = 0;
      for (int32_t t = 0; t < 40; ++t) acc += (in[i * 40 + t] - 4) * (b[j * 40 + t] + 9);
      mismatches += mm[i * 5 + j] != requant_out(acc, rq1, 0);
    }
  DPGA_CHECK_EQ(mismatches, 0);
  hash_bytes(out, sizeof out);
  hash_bytes(mm, sizeof mm);
}

void test_elementwise() {
  static int8_t a[200], b[200], out[200], row[20];
  fill_s8(a, 200, 15);
  fill_s8(b, 200, 16);
  fill_s8(row, 20, 17);
  // Known answer: equal scales 0.1 in, out 0.2: (x1 - 0) * 0.1 + (x2 - 0) * 0.1 = out * 0.2.
  // TFLite parameters: twice_max = 0.2, real1 = real2 = 0.5, real_out = 0.2 / (2^20 * 0.2) = 2^-20.
  const AddParams p{0, 1 << 30, 0, 0, 1 << 30, 0, 20, 1 << 30, -19, 0, -128, 127};
  const int8_t x1[3] = {10, -10, 127}, x2[3] = {30, -31, 127};
  int8_t o3[3];
  add_s8(x1, x2, 3, p, o3);
  DPGA_CHECK_EQ(o3[0], 20);   // (10 + 30) / 2
  DPGA_CHECK_EQ(o3[1], -21);  // -20.5 -> -21 (half away from zero)
  DPGA_CHECK_EQ(o3[2], 127);
  const AddParams q{3, 1518500250, 0, -7, 1073741824, 0, 20, 1431655765, -19, 5, -128, 127};
  add_s8(a, b, 200, q, out);
  hash_bytes(out, 200);
  mul_s8(a, 2, row, -1, 10, 20, 0, 1 << 30, -6, 4, -128, 127, out);  // FiLM-style broadcast
  int32_t mismatches = 0;
  for (int32_t r = 0; r < 10; ++r)
    for (int32_t c = 0; c < 20; ++c) {
      int64_t v = fx::requantize((a[r * 20 + c] - 2) * (row[c] + 1), 1 << 30, -6) + 4;
      v = v < -128 ? -128 : (v > 127 ? 127 : v);
      mismatches += out[r * 20 + c] != v;
    }
  DPGA_CHECK_EQ(mismatches, 0);
  hash_bytes(out, 200);
  relu_s8(a, 200, -20, 100, out);
  for (int32_t i = 0; i < 200; ++i) mismatches += out[i] != (a[i] < -20 ? -20 : (a[i] > 100 ? 100 : a[i]));
  DPGA_CHECK_EQ(mismatches, 0);
  hash_bytes(out, 200);
}

// add_s8 element by element, straight from docs/fixed-point.md (TFLite ADD).
int32_t add_s8_naive(int8_t a, int8_t b, const AddParams& p) {
  const int32_t x1 = fx::requantize(fx::saturating_left_shift(a - p.zero_point1, p.left_shift), p.multiplier1, p.shift1);
  const int32_t x2 = fx::requantize(fx::saturating_left_shift(b - p.zero_point2, p.left_shift), p.multiplier2, p.shift2);
  const int32_t sum = fx::saturate_to_int32(int64_t{x1} + x2);
  const int32_t v = fx::saturate_to_int32(int64_t{fx::requantize(sum, p.out_multiplier, p.out_shift)} + p.out_zero_point);
  return v < p.act_min ? p.act_min : (v > p.act_max ? p.act_max : v);
}

// add_s8 against its formula (fx primitives) on both sides of the 512-element table threshold,
// with TFLite-like parameters and with a left shift that saturates the input stage.
void test_add_paths() {
  static int8_t a[700], b[700], out[700];
  fill_s8(a, sizeof a, 75);
  fill_s8(b, sizeof b, 76);
  const AddParams params[] = {{3, 1518500250, -1, -7, 1073741824, 0, 20, 1431655765, -19, 5, -128, 127},
                              {-128, 2147483647, 2, 127, 1200000000, -3, 27, 1900000000, -8, -9, -100, 90}};
  int32_t mismatches = 0;
  const int32_t counts[2] = {511, 700};
  for (const AddParams& p : params)
    for (int32_t count : counts) {
      add_s8(a, b, count, p, out);
      for (int32_t i = 0; i < count; ++i) {
        mismatches += out[i] != add_s8_naive(a[i], b[i], p);
      }
      hash_bytes(out, static_cast<size_t>(count));
    }
  DPGA_CHECK_EQ(mismatches, 0);
}

// add_s8's table built by stepping the shifted input (zero points within +-255, left shift <= 22)
// at its edges: |v - zp| = 383 with left 22 (largest unsaturated value), left 23 and a zero point of
// 256 (the saturating form), a zero left shift, a plain (shift 0) and a non-plain (shift 1) input stage.
void test_add_table_edges() {
  static int8_t a[600], b[600], out[600];
  fill_s8(a, sizeof a, 78);
  fill_s8(b, sizeof b, 79);
  a[0] = -128; a[1] = 127; b[0] = 127; b[1] = -128;
  const AddParams params[] = {{255, 1518500250, -9, -255, 1200000000, -10, 22, 1431655765, -19, 5, -128, 127},
                              {255, 1518500250, -9, -255, 1200000000, -10, 23, 1431655765, -19, 5, -128, 127},
                              {256, 1518500250, -9, -7, 1200000000, -10, 22, 1431655765, -19, 5, -128, 127},
                              {-255, 2147483647, 0, 255, 1073741824, -1, 0, 1900000000, -2, -3, -128, 127},
                              {3, 1518500250, 1, -7, 1073741824, -12, 20, 1431655765, -19, 5, -60, 127}};
  int32_t mismatches = 0;
  for (const AddParams& p : params) {
    add_s8(a, b, 600, p, out);
    for (int32_t i = 0; i < 600; ++i) {
      mismatches += out[i] != add_s8_naive(a[i], b[i], p);
    }
  }
  DPGA_CHECK_EQ(mismatches, 0);
}

// Max pooling with 8 channels (the Arm path's bytewise SSUB8/SEL max), values at both ends of
// the int8 range, k3 s2 p1 and k2 s1 p0.
void test_maxpool_words() {
  static int8_t in[7 * 9 * 8], out[4 * 5 * 8];
  fill_s8(in, sizeof in, 77);
  for (int32_t i = 0; i < 7 * 9 * 8; i += 13) in[i] = static_cast<int8_t>(i % 2 == 0 ? -128 : 127);
  struct Pool { int32_t k, s, p, oh, ow; };
  const Pool pools[2] = {{3, 2, 1, 4, 5}, {2, 1, 0, 6, 8}};
  int32_t mismatches = 0;
  static int8_t out2[6 * 8 * 8];
  for (const Pool& q : pools) {
    int8_t* o = q.k == 3 ? out : out2;
    maxpool2d_s8(in, 7, 9, 8, q.k, q.k, q.s, q.s, q.p, q.p, q.oh, q.ow, o);
    for (int32_t oy = 0; oy < q.oh; ++oy)
      for (int32_t ox = 0; ox < q.ow; ++ox)
        for (int32_t c = 0; c < 8; ++c) {
          int32_t m = -128;
          for (int32_t ky = 0; ky < q.k; ++ky)
            for (int32_t kx = 0; kx < q.k; ++kx) {
              const int32_t iy = oy * q.s - q.p + ky, ix = ox * q.s - q.p + kx;
              if (iy >= 0 && iy < 7 && ix >= 0 && ix < 9 && in[(iy * 9 + ix) * 8 + c] > m) m = in[(iy * 9 + ix) * 8 + c];
            }
          mismatches += o[(oy * q.ow + ox) * 8 + c] != m;
        }
    hash_bytes(o, static_cast<size_t>(q.oh * q.ow * 8));
  }
  // 16 channels (the stem's width: its maxima held in registers), k3 s2 p1.
  static int8_t in16[7 * 9 * 16], out16[4 * 5 * 16];
  fill_s8(in16, sizeof in16, 96);
  for (int32_t i = 0; i < 7 * 9 * 16; i += 11) in16[i] = static_cast<int8_t>(i % 2 == 0 ? -128 : 127);
  maxpool2d_s8(in16, 7, 9, 16, 3, 3, 2, 2, 1, 1, 4, 5, out16);
  for (int32_t oy = 0; oy < 4; ++oy)
    for (int32_t ox = 0; ox < 5; ++ox)
      for (int32_t c = 0; c < 16; ++c) {
        int32_t m = -128;
        for (int32_t ky = 0; ky < 3; ++ky)
          for (int32_t kx = 0; kx < 3; ++kx) {
            const int32_t iy = oy * 2 - 1 + ky, ix = ox * 2 - 1 + kx;
            if (iy >= 0 && iy < 7 && ix >= 0 && ix < 9 && in16[(iy * 9 + ix) * 16 + c] > m) m = in16[(iy * 9 + ix) * 16 + c];
          }
        mismatches += out16[(oy * 5 + ox) * 16 + c] != m;
      }
  DPGA_CHECK_EQ(mismatches, 0);
}

void test_pool_lut_softmax() {
  static int8_t in[7 * 9 * 3], out[4 * 5 * 3], table[256];
  fill_s8(in, sizeof in, 18);
  maxpool2d_s8(in, 7, 9, 3, 3, 3, 2, 2, 1, 1, 4, 5, out);  // ResNet stem pool k3 s2 p1
  int32_t mismatches = 0;
  for (int32_t oy = 0; oy < 4; ++oy)
    for (int32_t ox = 0; ox < 5; ++ox)
      for (int32_t c = 0; c < 3; ++c) {
        int32_t m = -128;
        for (int32_t ky = 0; ky < 3; ++ky)
          for (int32_t kx = 0; kx < 3; ++kx) {
            const int32_t iy = 2 * oy - 1 + ky, ix = 2 * ox - 1 + kx;
            if (iy >= 0 && iy < 7 && ix >= 0 && ix < 9 && in[(iy * 9 + ix) * 3 + c] > m) m = in[(iy * 9 + ix) * 3 + c];
          }
        mismatches += out[(oy * 5 + ox) * 3 + c] != m;
      }
  DPGA_CHECK_EQ(mismatches, 0);
  hash_bytes(out, sizeof out);
  for (int32_t i = 0; i < 256; ++i) table[i] = static_cast<int8_t>((i - 128) / 2);
  lut_s8(in, 20, table, out);
  for (int32_t i = 0; i < 20; ++i) mismatches += out[i] != in[i] / 2;
  // int16 table: identity ramp t[i] = (i - 256) * 128 (clamped) interpolates to x exactly.
  static int16_t t16[513], x16[64], y16[64];
  for (int32_t i = 0; i < 513; ++i) t16[i] = fx::saturate_to_int16((i - 256) * 128);
  for (int32_t i = 0; i < 64; ++i) x16[i] = static_cast<int16_t>(i * 1000 - 32000);
  lut_s16(x16, 64, t16, y16);
  for (int32_t i = 0; i < 64; ++i) mismatches += y16[i] != x16[i];
  DPGA_CHECK_EQ(mismatches, 0);
  // Softmax: exp table for a scale where one step = ln(2) / 16 (e halves every 16 steps).
  static uint16_t exp_table[256];
  exp_table[0] = 32768;
  for (int32_t d = 1; d < 256; ++d) {
    // 2^(-d/16) in Q15 by repeated multiplication with round(2^(-1/16) * 2^16) = 62757.
    exp_table[d] = static_cast<uint16_t>((static_cast<uint32_t>(exp_table[d - 1]) * 62757u + 32768u) >> 16);
  }
  static int8_t scores[4 * 10];
  static int16_t probs[4 * 10];
  fill_s8(scores, sizeof scores, 19);
  softmax_s8_s16(scores, 4, 10, exp_table, probs);
  for (int32_t r = 0; r < 4; ++r) {
    int32_t sum = 0;
    for (int32_t c = 0; c < 10; ++c) sum += probs[r * 10 + c];
    DPGA_CHECK(sum > 32768 - 12 && sum < 32768 + 12);  // rows sum to 1 within rounding
  }
  const int8_t two[2] = {5, 5};
  int16_t p2[2];
  softmax_s8_s16(two, 1, 2, exp_table, p2);
  DPGA_CHECK_EQ(p2[0], 16384);
  DPGA_CHECK_EQ(p2[1], 16384);
  hash_bytes(probs, sizeof probs);
}

void test_norms() {
  static int8_t in[16 * 8], out[16 * 8];
  static int16_t out16[16 * 8], gamma[8];
  static int32_t beta[8];
  fill_s8(in, sizeof in, 20);
  for (int32_t c = 0; c < 8; ++c) {
    gamma[c] = static_cast<int16_t>(1 << 10);  // 1.0 in Q10
    beta[c] = 0;
    g_m[c] = 1 << 30;
    g_s[c] = -14;  // z (Q11) * gamma (Q10) = Q21, x 0.5 x 2^-14 -> Q6: 64 per unit
  }
  const NormParams p{-3, 2, 0, gamma, beta};
  const Requant rq{g_m, g_s, 1, 0, -128, 127};
  group_norm_s8(in, 16, 8, p, rq, out);
  group_norm_s8_s16(in, 16, 8, p, Requant{g_m, g_s, 1, 0, -32768, 32767}, out16);
  // Normalised output (Q6, 64 values per group): mean ~ 0 and mean square ~ 1.
  for (int32_t g = 0; g < 2; ++g) {
    int32_t s1 = 0, s2 = 0;
    for (int32_t t = 0; t < 16; ++t)
      for (int32_t c = 4 * g; c < 4 * g + 4; ++c) {
        s1 += out16[t * 8 + c];
        s2 += out16[t * 8 + c] * out16[t * 8 + c];
      }
    DPGA_CHECK(s1 > -64 * 4 && s1 < 64 * 4);  // |mean| < 1/16 unit (rounding only)
    DPGA_CHECK(s2 > 64 * 64 * 64 * 99 / 100 && s2 < 64 * 64 * 64 * 101 / 100);  // variance 1 +- 1 %
  }
  hash_bytes(out, sizeof out);
  hash_bytes(out16, sizeof out16);
}

// Group norm against the naive form: the narrow (int32 product) path with z saturating (one
// group of 480 values around an outlier: |z| > 16), large gamma and beta (z gamma + beta
// saturates), a constant group (variance = epsilon = 0), and a zero point outside the narrow
// bound (the int64 path).
void test_group_norm_paths() {
  static int8_t in[40 * 12], out[40 * 12];
  static int16_t gamma[12];
  static int32_t beta[12];
  int32_t mismatches = 0;
  for (int32_t variant = 0; variant < 4; ++variant) {
    fill_s8(in, sizeof in, 70 + static_cast<uint32_t>(variant), -3, 3);  // tight groups
    in[5] = 127;                                                      // outlier
    if (variant == 2)
      for (int32_t t = 0; t < 40; ++t)
        for (int32_t c = 0; c < 4; ++c) in[t * 12 + c] = 9;  // constant first group
    for (int32_t c = 0; c < 12; ++c) {
      gamma[c] = static_cast<int16_t>(variant == 1 ? 32767 - c : (c * 3001) % 4096 - 2048);
      beta[c] = variant == 1 ? static_cast<int32_t>(2147000000 - int64_t{c % 6} * 800000000) : c * 1000 - 6000;
      g_m[c] = static_cast<int32_t>(0x40000000u | (philox_block(71, static_cast<uint64_t>(c), 1).v[0] >> 2));
      g_s[c] = variant == 1 ? -26 : -12;
    }
    const NormParams p{variant == 3 ? 300 : 2, variant == 0 ? 1 : 3, variant == 2 ? 0 : 5000, gamma, beta};
    const Requant rq{g_m, g_s, 1, -2, -128, 127};
    group_norm_s8(in, 40, 12, p, rq, out);
    mismatches += naive::group_norm_mismatches(in, 40, 12, p, rq, out);
    hash_bytes(out, sizeof out);
  }
  DPGA_CHECK_EQ(mismatches, 0);
}

// layer_norm_rows_s8 against group_norm_s8 row by row: channels with rescale_fast and without
// (large gamma / beta, a positive shift), the whole int8 range and a fused one, a zero point past
// the narrow form and more rows than its statistics buffer (both fall back to group_norm).
void test_layer_norm_rows() {
  static int8_t in[300 * 8], want[300 * 24], got[300 * 24];
  static int16_t gamma[24];
  static int32_t beta[24];
  struct Case { int32_t rows, e, zp, lo; };
  const Case cases[] = {{5, 24, -3, -128}, {7, 16, 11, -20}, {4, 8, 300, -128}, {300, 8, 2, -128}};
  int32_t mismatches = 0;
  uint32_t stream = 94;
  for (const Case& k : cases) {
    fill_s8(in, static_cast<size_t>(k.rows * k.e), stream++);
    for (int32_t c = 0; c < k.e; ++c) {
      gamma[c] = static_cast<int16_t>(c % 5 == 4 ? 32767 - c : (c * 3001) % 4096 - 2048);
      beta[c] = c % 7 == 6 ? 2100000000 - c : c * 1000 - 6000;
      g_m[c] = static_cast<int32_t>(0x40000000u | (philox_block(72, static_cast<uint64_t>(c), 1).v[0] >> 2));
      g_s[c] = c == 3 ? 1 : -12 - c % 3;
    }
    const NormParams p{k.zp, 1, 5000, gamma, beta};
    const Requant rq{g_m, g_s, 1, -2, k.lo, 127};
    for (int32_t r = 0; r < k.rows; ++r) group_norm_s8(in + r * k.e, 1, k.e, p, rq, want + r * k.e);
    layer_norm_rows_s8(in, k.rows, k.e, p, rq, got);
    for (int32_t i = 0; i < k.rows * k.e; ++i) mismatches += got[i] != want[i];
  }
  DPGA_CHECK_EQ(mismatches, 0);
}

int64_t rhaz64(int64_t x, int e) { return fx::rounding_divide_by_pot64(x, e); }
int32_t sat32(int64_t v) { return v > 2147483647 ? 2147483647 : (v < -2147483647 - 1 ? -2147483647 - 1 : static_cast<int32_t>(v)); }
int32_t sat8(int64_t v) { return v > 127 ? 127 : (v < -128 ? -128 : static_cast<int32_t>(v)); }
int32_t sat16(int64_t v) { return v > 32767 ? 32767 : (v < -32768 ? -32768 : static_cast<int32_t>(v)); }

// The graph operations of docs/quantization.md section 2, against the formulas as written there.
void test_graph_ops() {
  int32_t mismatches = 0;
  // P x V for head 1 of 2 (D = 4, E = 8), Lq = 3, Lk = 6.
  static int16_t probs[3 * 6];
  static int8_t v[6 * 8], o[3 * 8];
  for (int32_t i = 0; i < 18; ++i) probs[i] = static_cast<int16_t>(philox_block(90, static_cast<uint64_t>(i), 1).v[0] & 0x7FFF);
  fill_s8(v, sizeof v, 50);
  for (int32_t i = 0; i < 24; ++i) o[i] = 99;
  pv_s16_s8(probs, v, -3, 3, 6, 8, 1, 4, 1 << 30, -14, 2, o);
  for (int32_t m = 0; m < 3; ++m)
    for (int32_t n = 0; n < 8; ++n) {
      if (n < 4) { mismatches += o[m * 8 + n] != 99; continue; }  // other head untouched
      int32_t acc = 0;
      for (int32_t k = 0; k < 6; ++k) acc += probs[m * 6 + k] * (v[k * 8 + n] + 3);
      mismatches += o[m * 8 + n] != sat8(sat32(int64_t{fx::requantize(acc, 1 << 30, -14)} + 2));
    }
  hash_bytes(o, sizeof o);
  // FiLM with int16 scales, concat, head, override, conversions.
  static int8_t h[5 * 6], y[5 * 6], a[5 * 2], b[5 * 3], cat[5 * 5], f[8], wh[2 * 8], z[8];
  static int16_t sc[6];
  static int32_t bc[6], kp[2], hb[2] = {100, -250}, hm[2] = {1 << 30, 1 << 30}, hs[2] = {2, 3};
  fill_s8(h, sizeof h, 51);
  fill_s8(a, sizeof a, 52);
  fill_s8(b, sizeof b, 53);
  fill_s8(f, sizeof f, 54);
  fill_s8(wh, sizeof wh, 55, -127, 127);
  for (int32_t c = 0; c < 6; ++c) {
    sc[c] = static_cast<int16_t>(c * 5000 - 12000);
    bc[c] = c * 100000 - 200000;
  }
  film_s8(h, 4, 5, 6, sc, bc, 1 << 30, -10, -1, y);
  for (int32_t t = 0; t < 5; ++t)
    for (int32_t c = 0; c < 6; ++c)
      mismatches += y[t * 6 + c] != sat8(sat32(int64_t{fx::requantize(sat32(int64_t{sc[c]} * (h[t * 6 + c] - 4) + bc[c]), 1 << 30, -10)} - 1));
  // A bias near INT32_MAX: the sum saturates, so not the rescale_fast form.
  static int8_t y_saturating[5 * 6];
  int32_t bc_large[6];
  for (int32_t c = 0; c < 6; ++c) bc_large[c] = c == 5 ? 2147000000 : bc[c];
  film_s8(h, 4, 5, 6, sc, bc_large, 1 << 30, -10, -1, y_saturating);
  for (int32_t t = 0; t < 5; ++t)
    for (int32_t c = 0; c < 6; ++c)
      mismatches += y_saturating[t * 6 + c] !=
                    sat8(sat32(int64_t{fx::requantize(sat32(int64_t{sc[c]} * (h[t * 6 + c] - 4) + bc_large[c]), 1 << 30, -10)} - 1));
  concat_s8(a, 1, 1 << 30, 1, 2, b, -2, 1431655765, 0, 3, 5, 3, cat);
  for (int32_t t = 0; t < 5; ++t)
    for (int32_t c = 0; c < 5; ++c) {
      const int32_t want = c < 2 ? sat8(sat32(int64_t{fx::requantize(a[t * 2 + c] - 1, 1 << 30, 1)} + 3))
                                 : sat8(sat32(int64_t{fx::requantize(b[t * 3 + c - 2] + 2, 1431655765, 0)} + 3));
      mismatches += cat[t * 5 + c] != want;
    }
  // Right shifts on both inputs: the rescale_fast form.
  static int8_t cat_fast[5 * 5];
  concat_s8(a, 1, 1 << 30, -1, 2, b, -2, 1431655765, -3, 3, 5, 3, cat_fast);
  for (int32_t t = 0; t < 5; ++t)
    for (int32_t c = 0; c < 5; ++c) {
      const int32_t want = c < 2 ? sat8(sat32(int64_t{fx::requantize(a[t * 2 + c] - 1, 1 << 30, -1)} + 3))
                                 : sat8(sat32(int64_t{fx::requantize(b[t * 3 + c - 2] + 2, 1431655765, -3)} + 3));
      mismatches += cat_fast[t * 5 + c] != want;
    }
  head_q16(f, 7, 8, wh, hb, hm, hs, 2, kp);
  for (int32_t j = 0; j < 2; ++j) {
    int32_t acc = hb[j];
    for (int32_t i = 0; i < 8; ++i) acc += (f[i] - 7) * wh[j * 8 + i];
    mismatches += kp[j] != fx::requantize(acc, hm[j], hs[j]);
  }
  static int32_t pinv[8 * 2], kb[2] = {30 << 16, 20 << 16};
  fill_s32(pinv, 16, 56, 1 << 28);
  const int32_t clicks[2] = {35 << 16, 12 << 16};
  override_s8(clicks, pinv, kb, 2, 8, -5, z);
  for (int32_t i = 0; i < 8; ++i) {
    const int64_t sum = int64_t{pinv[2 * i]} * (clicks[0] - kb[0]) + int64_t{pinv[2 * i + 1]} * (clicks[1] - kb[1]);
    mismatches += z[i] != sat8(int64_t{sat32(rhaz64(sum, 30))} - 5);
  }
  // Clicks far outside the image saturate, never overflow (UBSan would flag it).
  const int32_t extreme[2] = {INT32_MAX, INT32_MIN};
  override_s8(extreme, pinv, kb, 2, 8, -5, z);
  hash_bytes(z, sizeof z);
  const int32_t state[4] = {0, 65536, -3 * (1 << 20), INT32_MAX};
  int8_t qs[4];
  convert_q16_s8(state, 4, 1 << 30, -9, 10, qs);
  for (int32_t i = 0; i < 4; ++i) mismatches += qs[i] != sat8(int64_t{fx::requantize(state[i], 1 << 30, -9)} + 10);
  const int32_t mid[4] = {0, 1 << 16, -(1 << 18), 5}, inv_half[4] = {1 << 16, 1 << 15, 12345, INT32_MAX};
  int32_t nq[4];
  normalize_q16(state, mid, inv_half, 4, nq);
  for (int32_t i = 0; i < 4; ++i) mismatches += nq[i] != sat32(rhaz64((int64_t{state[i]} - mid[i]) * inv_half[i], 16));
  DPGA_CHECK_EQ(nq[3], 2147483647);  // extreme proprioception saturates
  // DDIM step and actions.
  static int16_t x[16 * 7], eps[16 * 7], xn[16 * 7];
  static int32_t act[16 * 7];
  gaussian_fill_q12(x, 16 * 7, 7, 9);
  gaussian_fill_q12(eps, 16 * 7, 8, 9);
  const int64_t A = int64_t{3} << 33, B = int64_t{5} << 32, C = int64_t{1} << 31, D = int64_t{3} << 30;
  ddim_step_s16(x, eps, nullptr, 16 * 7, A, B, C, D, 0, xn);
  for (int32_t i = 0; i < 16 * 7; ++i) {
    int64_t x0 = rhaz64(A * x[i] - B * eps[i], 32);
    x0 = x0 < -4096 ? -4096 : (x0 > 4096 ? 4096 : x0);
    mismatches += xn[i] != sat16(rhaz64(C * x0 + D * eps[i], 32));
  }
  // With noise (eta > 0): S z enters before the one rounding.
  static int16_t zn[16 * 7], xz[16 * 7];
  gaussian_fill_q12(zn, 16 * 7, 9, 9);
  const int64_t S = int64_t{7} << 29;
  ddim_step_s16(x, eps, zn, 16 * 7, A, B, C, D, S, xz);
  int changed = 0;
  for (int32_t i = 0; i < 16 * 7; ++i) {
    int64_t x0 = rhaz64(A * x[i] - B * eps[i], 32);
    x0 = x0 < -4096 ? -4096 : (x0 > 4096 ? 4096 : x0);
    mismatches += xz[i] != sat16(rhaz64(C * x0 + D * eps[i] + S * zn[i], 32));
    changed += xz[i] != xn[i];
  }
  DPGA_CHECK(changed > 16 * 7 / 2);
  const int32_t amid[7] = {0, 1, -2, 3, 100000, -100000, 7}, ahalf[7] = {65536, 32768, 1, 99999, 5, -65536, 2 << 20};
  actions_q16(xn, 16, 7, amid, ahalf, act);
  for (int32_t t = 0; t < 16; ++t)
    for (int32_t i = 0; i < 7; ++i)
      mismatches += act[t * 7 + i] != sat32(int64_t{amid[i]} + rhaz64(int64_t{xn[t * 7 + i]} * ahalf[i], 12));
  DPGA_CHECK_EQ(mismatches, 0);
  hash_bytes(y, sizeof y);
  hash_bytes(cat, sizeof cat);
  hash_bytes(kp, sizeof kp);
  hash_bytes(xn, sizeof xn);
  hash_bytes(act, sizeof act);
}

constexpr uint32_t kKernelsHash = 0x9b88fadau;  // x86-64

}  // namespace

int main(int argc, char** argv) {
  test_requantize_restated();
  test_isqrt_split();
  test_divide_u64_u32();
  test_requantize64_restated();
  test_rescale_fast();
  test_conv2d();
  test_conv_pair_shapes();
  test_odd_shapes();
  test_conv1d_and_transpose();
  test_conv_transpose_c4();
  test_conv1d_int16_paths();
  test_linear_matmul();
  test_elementwise();
  test_add_paths();
  test_add_table_edges();
  test_pool_lut_softmax();
  test_maxpool_words();
  test_norms();
  test_group_norm_paths();
  test_layer_norm_rows();
  test_graph_ops();
  return harness::finish_with_hash(argc, argv, "kernels", harness::output_hash(), kKernelsHash, "kernels_hash");
}
