// The int16-activation kernels of the U-Net (target/src/kernels/wide.h) against naive loops
// written from docs/fixed-point.md §7 ("int16 activations"), on every architecture (the Arm builds
// take the QADD forms), plus one hash of all outputs that must be identical everywhere.
#include "dpga/dpga.h"
#include "dpga_shared/crc32.h"
#include "dpga_shared/fixed_point.h"
#include "dpga_shared/philox.h"
#include "harness.h"
#include "naive_norm.h"
#include "../../target/src/kernels/wide.h"

using namespace dpga;
using namespace dpga::kernels;

namespace {

using harness::hash_bytes;

// Deterministic values in [lo, hi].
int32_t draw(uint32_t stream, uint32_t i, int32_t lo, int32_t hi) { return harness::philox_draw(91, i, stream, lo, hi); }
void fill_s16(int16_t* p, int32_t n, uint32_t stream) {
  for (int32_t i = 0; i < n; ++i) p[i] = static_cast<int16_t>(draw(stream, uint32_t(i), -32768, 32767));
  if (n >= 2) {  // the ends of the range
    p[0] = -32768;
    p[1] = 32767;
  }
}
void fill_s8(int8_t* p, int32_t n, uint32_t stream) {
  for (int32_t i = 0; i < n; ++i) p[i] = static_cast<int8_t>(draw(stream, uint32_t(i), -128, 127));
}

int64_t clamp64(int64_t v, int64_t lo, int64_t hi) { return v < lo ? lo : (v > hi ? hi : v); }
// round half away from zero of v / 2^e (e >= 1), by the definition.
int64_t rhaz(int64_t v, int e) {
  const int64_t d = int64_t{1} << e;
  const int64_t q = (v < 0 ? -v : v) / d, r = (v < 0 ? -v : v) % d;
  const int64_t m = q + (2 * r >= d ? 1 : 0);
  return v < 0 ? -m : m;
}

// Interpolated table: t[i] + rhaz((t[i+1] - t[i]) f / 128), i = (x + 32768) / 128.
int64_t interp_naive(const int16_t* t, int32_t x) {
  const int64_t u = int64_t{x} + 32768, i = u / 128, f = u % 128;
  return t[i] + rhaz((int64_t{t[i + 1]} - t[i]) * f, 7);
}

void test_tables() {
  static int16_t t513[513], t256[256], x[65536], out16[65536];
  static int8_t out8[65536], x8[256];
  for (int32_t i = 0; i < 513; ++i) t513[i] = static_cast<int16_t>(draw(3, uint32_t(i), -32768, 32767));
  t513[0] = -32768;  // steepest segments at the ends: differences of +-65535
  t513[1] = 32767;
  t513[511] = 32767;
  t513[512] = -32768;
  for (int32_t i = 0; i < 65536; ++i) x[i] = static_cast<int16_t>(i - 32768);
  lut_s16(x, 65536, t513, out16);
  lut_s16_s8(x, 65536, t513, out8);
  int32_t bad16 = 0, bad8 = 0;
  for (int32_t i = 0; i < 65536; ++i) {
    const int64_t v = interp_naive(t513, x[i]);
    bad16 += out16[i] != clamp64(v, -32768, 32767);
    bad8 += out8[i] != clamp64(v, -128, 127);
  }
  DPGA_CHECK_EQ(bad16, 0);
  DPGA_CHECK_EQ(bad8, 0);
  hash_bytes(out16, sizeof out16);
  hash_bytes(out8, sizeof out8);
  // Known answer: a linear table (t[i] = i - 256) interpolates to (x + 32768) / 128 - 256 rounded.
  for (int32_t i = 0; i < 513; ++i) t513[i] = static_cast<int16_t>(i - 256);
  const int16_t probe[4] = {-32768, -32704, 64, 32767};  // u = 0, 64 (half: rounds up), 32832, 65535
  int8_t got[4];
  lut_s16_s8(probe, 4, t513, got);
  DPGA_CHECK_EQ(got[0], -128);  // t[0] = -256 saturates
  DPGA_CHECK_EQ(got[1], -128);
  DPGA_CHECK_EQ(got[2], 1);     // 32832 / 128 - 256 = 0.5 -> 1
  DPGA_CHECK_EQ(got[3], 127);
  for (int32_t i = 0; i < 256; ++i) {
    t256[i] = static_cast<int16_t>(draw(4, uint32_t(i), -32768, 32767));
    x8[i] = static_cast<int8_t>(i - 128);
  }
  lut_s8_s16(x8, 256, t256, out16);
  int32_t bad = 0;
  for (int32_t i = 0; i < 256; ++i) bad += out16[i] != t256[x8[i] + 128];
  DPGA_CHECK_EQ(bad, 0);
  hash_bytes(out16, 512);
}

// film_s16_s8 and film_s16_s16 against y = requantize(sat32(Sc h + Bc), mult, shift) (+ zp), clamped.
void test_film() {
  constexpr int32_t kLen = 9, kCh = 13;
  static int16_t h[kLen * kCh], sc[kCh];
  static int32_t bias[kCh];
  static int8_t out[kLen * kCh];
  static int16_t out16[kLen * kCh];
  fill_s16(h, kLen * kCh, 5);
  for (int32_t c = 0; c < kCh; ++c) {
    sc[c] = static_cast<int16_t>(draw(6, uint32_t(c), -32768, 32767));
    bias[c] = draw(7, uint32_t(c), -2000000000, 2000000000);
  }
  sc[0] = -32768;  // with h = -32768: the largest product, 2^30
  bias[1] = 2147483647;  // saturating sums
  bias[2] = -2147483647 - 1;
  const int32_t mults[3] = {1 << 30, 2147483647, 1518500250}, shifts[3] = {-20, 1, -31}, zps[3] = {0, -128, 77};
  int32_t bad = 0;
  for (int32_t k = 0; k < 3; ++k) {
    film_s16_s8(h, kLen, kCh, sc, bias, mults[k], shifts[k], zps[k], out);
    film_s16_s16(h, kLen, kCh, sc, bias, mults[k], shifts[k], out16);  // no zero point (symmetric)
    for (int32_t t = 0; t < kLen; ++t)
      for (int32_t c = 0; c < kCh; ++c) {
        const int32_t pre = fx::saturate_to_int32(int64_t{sc[c]} * h[t * kCh + c] + bias[c]);
        const int32_t scaled = fx::requantize(pre, mults[k], shifts[k]);
        bad += out[t * kCh + c] != clamp64(fx::saturate_to_int32(int64_t{scaled} + zps[k]), -128, 127);
        bad += out16[t * kCh + c] != clamp64(scaled, -32768, 32767);
      }
    hash_bytes(out, sizeof out);
    hash_bytes(out16, sizeof out16);
  }
  DPGA_CHECK_EQ(bad, 0);
}

void test_add() {
  static int16_t a[700];
  static int8_t b[700], out[700];
  fill_s16(a, 700, 8);
  fill_s8(b, 700, 9);
  // left shift 15 (the quantizer's for an int16 input), one that saturates, non-plain rescales.
  const AddParams params[] = {{0, 1518500250, -9, -7, 1073741824, 0, 15, 1431655765, -14, 5, -128, 127},
                              {0, 2147483647, 0, 127, 1200000000, -3, 17, 1900000000, -8, -9, -100, 90},
                              {3, 1073741824, 2, -128, 1300000000, 1, 15, 1431655765, -19, 0, -128, 127}};
  int32_t bad = 0;
  for (const AddParams& p : params) {
    add_s16_s8(a, b, 700, p, out);
    for (int32_t i = 0; i < 700; ++i) {
      const int32_t x1 = fx::requantize(fx::saturating_left_shift(a[i] - p.zero_point1, p.left_shift), p.multiplier1, p.shift1);
      const int32_t x2 = fx::requantize(fx::saturating_left_shift(b[i] - p.zero_point2, p.left_shift), p.multiplier2, p.shift2);
      const int32_t sum = fx::saturate_to_int32(int64_t{x1} + x2);
      const int64_t v = fx::saturate_to_int32(int64_t{fx::requantize(sum, p.out_multiplier, p.out_shift)} + p.out_zero_point);
      bad += out[i] != clamp64(v, p.act_min, p.act_max);
    }
    hash_bytes(out, sizeof out);
  }
  DPGA_CHECK_EQ(bad, 0);
}

// add_s16_s16 against the formula: the quantizer's parameters (zero points 0, left shift 15, input
// scales <= 1/2: the kernel's short path, with a plain and a left-shifting output rescale), and
// parameters that take the general loop (left shift 17 saturating, a zero point outside int16,
// an input multiplier of INT32_MIN, an input scale > 1 with a left shift in the rescale).
// Inputs over the whole range, with pairs of ends so that sums saturate.
void test_add_s16_s16() {
  static int16_t a[700], b[700], out[700];
  fill_s16(a, 700, 20);
  fill_s16(b, 700, 21);
  for (int32_t i = 2; i < 12; ++i) {
    a[i] = static_cast<int16_t>((i & 1) != 0 ? 32767 : -32768);
    b[i] = static_cast<int16_t>((i & 2) != 0 ? 32767 : -32768);
  }
  // Input scales 2^-1 .. 2^-2 with output 2^-14 as the quantizer makes them; those with an output
  // left shift use small input scales, so that the outputs stay inside the clamp.
  const AddParams params[] = {
      {0, 1518500250, -1, 0, 1073741824, -2, 15, 1431655765, -14, 0, -32768, 32767},    // short path
      {0, 1073741824, -20, 0, 1500000000, -21, 15, 1073741824, 1, 7, -32768, 32767},    // short, output left shift
      {0, 1300000000, -2, 0, 1100000000, -1, 15, 1431655765, -13, -5, 0, 32767},        // short, relu clamp
      {0, 1518500250, -1, 0, 1073741824, -2, 17, 1431655765, -16, 0, -32768, 32767},    // left 17: saturates
      {40000, 1518500250, -3, 0, 1073741824, -2, 15, 1431655765, -14, 0, -32768, 32767},  // zp outside int16
      {0, -2147483647 - 1, -1, 0, 1073741824, -2, 15, 1431655765, -14, 0, -32768, 32767},  // INT32_MIN multiplier
      {0, 1073741824, 1, 0, 1073741824, -20, 15, 1073741824, -19, 0, -32768, 32767},    // input scale > 1
  };
  int32_t bad = 0;
  for (const AddParams& p : params) {
    add_s16_s16(a, b, 700, p, out);
    int32_t inside = 0;
    for (int32_t i = 0; i < 700; ++i) {
      const int32_t x1 = fx::requantize(fx::saturating_left_shift(a[i] - p.zero_point1, p.left_shift), p.multiplier1, p.shift1);
      const int32_t x2 = fx::requantize(fx::saturating_left_shift(b[i] - p.zero_point2, p.left_shift), p.multiplier2, p.shift2);
      const int32_t sum = fx::saturate_to_int32(int64_t{x1} + x2);
      const int64_t v = fx::saturate_to_int32(int64_t{fx::requantize(sum, p.out_multiplier, p.out_shift)} + p.out_zero_point);
      const int64_t want = clamp64(v, p.act_min, p.act_max);
      bad += out[i] != want;
      inside += want > p.act_min && want < p.act_max;
    }
    DPGA_CHECK(3 * inside >= 700);  // a third or more see the sums, not the clamp (relu: half clamp at 0)
    hash_bytes(out, sizeof out);
  }
  DPGA_CHECK_EQ(bad, 0);
}

void test_conv1d_s16_s16() {
  constexpr int32_t kLen = 11, kIn = 32, kOut = 7, kK = 3;
  static int16_t x[kLen * kIn], out[kLen * kOut];
  static int8_t w[kOut * kK * kIn];
  static int64_t bias[kOut];
  static int32_t mult[kOut], shift[kOut];
  fill_s16(x, kLen * kIn, 10);
  fill_s8(w, kOut * kK * kIn, 11);
  for (int32_t c = 0; c < kOut; ++c) {
    bias[c] = int64_t{draw(12, uint32_t(c), -1000000000, 1000000000)} * 64;
    mult[c] = static_cast<int32_t>(0x40000000u | static_cast<uint32_t>(draw(13, uint32_t(c), 0, 0x3FFFFFFF)));
    shift[c] = -draw(14, uint32_t(c), 4, 14);
  }
  const Requant rq{mult, shift, 1, 3, -30000, 30000};
  for (int32_t pad = 0; pad <= 1; ++pad) {
    const int32_t out_len = kLen + 2 * pad - kK + 1;
    conv1d_s16_s16(x, kLen, kIn, w, bias, out_len, kOut, kK, 1, pad, rq, out);
    int32_t bad = 0;
    for (int32_t t = 0; t < out_len; ++t)
      for (int32_t oc = 0; oc < kOut; ++oc) {
        int64_t acc = bias[oc];
        for (int32_t j = 0; j < kK; ++j) {
          const int32_t i = t - pad + j;
          if (i < 0 || i >= kLen) continue;  // padding reads 0
          for (int32_t c = 0; c < kIn; ++c) acc += int64_t{x[i * kIn + c]} * w[(oc * kK + j) * kIn + c];
        }
        const int64_t v = int64_t{fx::requantize64(acc, mult[oc], shift[oc])} + rq.out_zero_point;
        bad += out[t * kOut + oc] != clamp64(v, rq.act_min, rq.act_max);
      }
    DPGA_CHECK_EQ(bad, 0);
    hash_bytes(out, static_cast<size_t>(out_len * kOut) * 2);
  }
}

// group_norm_s16 against the formula (naive_norm.h): tight groups around an outlier (|z| > 16
// saturates), gamma and beta that saturate z gamma + beta, a constant group with epsilon 0, a
// fused activation range (the general loop), a zero point (the int64 form: the narrow one needs
// zp = 0), inputs over the whole range; then the narrow bound itself: n = 2^15 - 1 with every
// value at one end and one at the other (|n x - S1| just below 2^31), and n = 2^15 (int64 form);
// the Arm sums' bound n = 2^16 - 1, n = 2^16, and a zero point of -32768.
void test_group_norm_s16() {
  static int16_t in[65536], out[65536], gamma[256];
  static int32_t beta[256], mult[256], shift[256];
  int32_t bad = 0;
  // The kernel on in[len][channels], its mismatches against the formula, its output hashed.
  auto check = [&](int32_t len, int32_t channels, const NormParams& p, const Requant& rq) {
    group_norm_s16(in, len, channels, p, rq, out);
    bad += naive::group_norm_mismatches(in, len, channels, p, rq, out);
    hash_bytes(out, static_cast<size_t>(len * channels) * 2);
  };
  for (int32_t variant = 0; variant < 6; ++variant) {
    constexpr int32_t kLen = 40, kCh = 12;
    if (variant == 5) {
      fill_s16(in, kLen * kCh, 20);
    } else {
      for (int32_t i = 0; i < kLen * kCh; ++i) in[i] = static_cast<int16_t>(draw(21 + uint32_t(variant), uint32_t(i), -300, 300));
      in[5] = 32767;
    }
    if (variant == 2)
      for (int32_t t = 0; t < kLen; ++t)
        for (int32_t c = 0; c < 4; ++c) in[t * kCh + c] = 9;
    for (int32_t c = 0; c < kCh; ++c) {
      gamma[c] = static_cast<int16_t>(variant == 1 ? 32767 - c : (c * 3001) % 4096 - 2048);
      beta[c] = variant == 1 ? static_cast<int32_t>(2147000000 - int64_t{c % 6} * 800000000) : c * 1000 - 6000;
      mult[c] = static_cast<int32_t>(0x40000000u | static_cast<uint32_t>(draw(27, uint32_t(c), 0, 0x3FFFFFFF)));
      shift[c] = variant == 1 ? -26 : -draw(28, uint32_t(c), 2, 12);
    }
    const NormParams p{variant == 4 ? 3 : 0, variant == 0 ? 1 : 3, variant == 2 ? 0 : 5000, gamma, beta};
    const Requant rq{mult, shift, 1, variant == 3 ? -7 : 0, variant == 3 ? -20000 : -32768, variant == 3 ? 25000 : 32767};
    check(kLen, kCh, p, rq);
  }
  for (int32_t c = 0; c < 256; ++c) {
    gamma[c] = static_cast<int16_t>(draw(29, uint32_t(c), -32768, 32767));
    beta[c] = draw(30, uint32_t(c), -(1 << 20), 1 << 20);
    mult[c] = static_cast<int32_t>(0x40000000u | static_cast<uint32_t>(draw(31, uint32_t(c), 0, 0x3FFFFFFF)));
    shift[c] = -draw(32, uint32_t(c), 10, 16);
  }
  const Requant rq{mult, shift, 1, 0, -32768, 32767};
  for (int32_t end = 0; end < 2; ++end) {  // 151 x 217 = 32767 values, one group
    for (int32_t i = 0; i < 151 * 217; ++i) in[i] = static_cast<int16_t>(end == 0 ? -32768 : 32767);
    in[217 * 75 + 100] = static_cast<int16_t>(end == 0 ? 32767 : -32768);
    check(151, 217, NormParams{0, 1, 0, gamma, beta}, rq);
  }
  fill_s16(in, 1024 * 64, 33);  // 2 groups of 1024 x 32 = 2^15 values
  check(1024, 64, NormParams{0, 2, 1 << 20, gamma, beta}, rq);
  // The Arm sums' own bound: n = 2^16 - 1 (257 x 255) at the ends of the range (S1 about -2^31
  // in int32), then n = 2^16 (the scalar int64 sums, the largest n allowed).
  for (int32_t i = 0; i < 257 * 255; ++i) in[i] = -32768;
  in[255 * 128 + 7] = 32767;
  check(257, 255, NormParams{0, 1, 0, gamma, beta}, rq);
  fill_s16(in, 256 * 256, 36);
  check(256, 256, NormParams{0, 1, 7, gamma, beta}, rq);
  // A zero point at the end of the range (x - zp up to 65535: int64 squares).
  fill_s16(in, 40 * 12, 37);
  check(40, 12, NormParams{-32768, 3, 5000, gamma, beta}, rq);
  DPGA_CHECK_EQ(bad, 0);
}

// concat_s16 against out[t] = (sat16(requantize(a[t][c], m_a, s_a)) for c < ca, then b's):
// identity scales, a shrinking and a growing one (which saturates), a left shift, uneven widths.
void test_concat_s16() {
  constexpr int32_t kLen = 13;
  static int16_t a[kLen * 19], b[kLen * 19], out[kLen * 38];
  fill_s16(a, kLen * 19, 34);
  fill_s16(b, kLen * 19, 35);
  struct Case { int32_t m_a, s_a, ca, m_b, s_b, cb; };
  const Case cases[] = {{1 << 30, 1, 16, 1 << 30, 1, 16},
                        {1518500250, 0, 19, 2147483647, 1, 3},
                        {1200000000, 3, 1, 1073741825, -5, 19},
                        {2147483647, -31, 7, 1431655765, 2, 8}};
  int32_t bad = 0;
  for (const Case& k : cases) {
    concat_s16(a, k.m_a, k.s_a, k.ca, b, k.m_b, k.s_b, k.cb, kLen, out);
    const int32_t c_out = k.ca + k.cb;
    for (int32_t t = 0; t < kLen; ++t) {
      for (int32_t c = 0; c < k.ca; ++c)
        bad += out[t * c_out + c] != clamp64(fx::requantize(a[t * k.ca + c], k.m_a, k.s_a), -32768, 32767);
      for (int32_t c = 0; c < k.cb; ++c)
        bad += out[t * c_out + k.ca + c] != clamp64(fx::requantize(b[t * k.cb + c], k.m_b, k.s_b), -32768, 32767);
    }
    hash_bytes(out, static_cast<size_t>(kLen * c_out) * 2);
  }
  DPGA_CHECK_EQ(bad, 0);
}

constexpr uint32_t kWideHash = 0x07a2028bu;  // x86-64, aarch64, armhf, Cortex-M (the same bytes)

}  // namespace

int main(int argc, char** argv) {
  test_tables();
  test_film();
  test_add();
  test_add_s16_s16();
  test_conv1d_s16_s16();
  test_group_norm_s16();
  test_concat_s16();
  return harness::finish_with_hash(argc, argv, "kernels_wide", harness::output_hash(), kWideHash, "kernels_wide_hash");
}
