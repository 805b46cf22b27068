// Convolutions: conv2d (NHWC), conv1d (as a 1-row conv2d) and transposed conv1d, int8 in/out,
// int8 per-channel weights, int32 accumulators. Reference loops: one multiply-accumulate per
// (output, tap, input channel); padding taps are skipped, which equals reading the input zero
// point because (zp - zp) * w = 0.
#include <string.h>

#include "dpga/dpga.h"
#include "dot_internal.h"
#include "wide.h"  // conv1d_s16_s16
#include "requant_internal.h"

namespace dpga {
namespace kernels {

namespace {
// Valid kernel range [lo, hi) of one output along one axis (empty when hi <= lo; 0 <= lo and
// hi <= k always).
inline void valid_taps(int32_t o, int32_t stride, int32_t pad, int32_t k, int32_t in_size, int32_t* lo, int32_t* hi) {
  const int32_t i0 = o * stride - pad;
  *lo = i0 < 0 ? -i0 : 0;
  *hi = i0 + k > in_size ? in_size - i0 : k;
}
}  // namespace

#if defined(DPGA_KERNELS_SIMD32)
namespace {
// Arm DSP paths (CMSIS-NN's 2x2 scheme): the patches of two outputs are converted to SMLAD pairs
// (zero point subtracted, 0 for padding) and interleaved group by group, then each weight word
// serves both outputs, two channels at a time (detail::dot2x2_groups). An odd last output is
// computed as a pair with itself; an odd last channel takes one weight row against both patches.
// Same integer sums as the reference loop in conv2d_s8 (test_kernels checks both against naive
// loops on every architecture).

// Writes one output's words of the interleaved layout ({x02, x13} at dst[0], dst[1], then
// every `step` words: 4 for the 2x2 loop's two outputs, 12 for the 6x1 loop's six) for `groups`
// groups of 4 channels of the pixel at px, or zeros where px is null (padding).
inline void pixel_pairs(const int8_t* px, uint32_t zp_pair, int32_t groups, uint32_t* dst, int32_t step = 4) {
  if (px == nullptr) {
    for (int32_t g = 0; g < groups; ++g, dst += step) dst[0] = dst[1] = 0;
    return;
  }
  for (int32_t g = 0; g < groups; ++g, dst += step, px += 4) {
    uint32_t v;
    memcpy(&v, px, 4);
    dst[0] = __ssub16(__sxtb16(v), zp_pair);
    dst[1] = __ssub16(detail::sxtb16_ror8(v), zp_pair);
  }
}

// The output stage with its parameters in registers (a store through int8_t* may alias the
// Requant, so reading them from it would reload them for every output).
struct OutStage {
  const int32_t* multiplier;
  const int32_t* shift;
  int32_t channel_stride, zero_point, lo, hi;
  explicit OutStage(const Requant& rq)
      : multiplier(rq.multiplier), shift(rq.shift), channel_stride(rq.channel_stride), zero_point(rq.out_zero_point),
        lo(rq.act_min), hi(rq.act_max) {}
  detail::Rescale rescale_of(int32_t channel) const {
    const int32_t i = channel * channel_stride;
    return detail::make_rescale(multiplier[i], shift[i]);
  }
  int8_t s8(int32_t acc, const detail::Rescale& r) const {
    return static_cast<int8_t>(detail::add_zero_point_clamp(detail::rescale(r, acc), zero_point, lo, hi));
  }
  // Two channels' four outputs {A.c0, A.c1, B.c0, B.c1}; B skipped for a single output. The
  // usual parameters without a fused activation (shift <= 0, the whole int8 range) take a short
  // form: one SMLAL product, the rounding shift, QADD and SSAT. (A branch for fused ReLU ranges
  // as well made the channel loop slower here: more registers live across the SMLAD loop.)
  bool short_form(const detail::Rescale& r0, const detail::Rescale& r1) const {
    return lo == -128 && hi == 127 && detail::rescale_is_plain(r0) && detail::rescale_is_plain(r1);
  }
  // The output stage through rescale_fast: the whole int8 range (SSAT) or the fused range.
  int8_t fast_s8(int32_t acc, const detail::FastScale& f, bool full) const {
    const int32_t v = detail::rescale_fast(f, acc);
    return static_cast<int8_t>(full ? detail::add_zero_point_sat8(v, zero_point)
                                    : detail::add_zero_point_clamp(v, zero_point, lo, hi));
  }
  void store_2x2(const int32_t acc[4], int32_t oc, bool single, int8_t* oa, int8_t* ob) const {
    const detail::Rescale r0 = rescale_of(oc), r1 = rescale_of(oc + 1);
    store_2x2(acc, r0, r1, short_form(r0, r1), oc, single, oa, ob);
  }
  void store_2x2(const int32_t acc[4], const detail::Rescale& r0, const detail::Rescale& r1, bool is_short, int32_t oc,
                 bool single, int8_t* oa, int8_t* ob) const {
    if (is_short) {
      oa[oc] = static_cast<int8_t>(detail::add_zero_point_sat8(detail::rescale_plain(r0, acc[0]), zero_point));
      oa[oc + 1] = static_cast<int8_t>(detail::add_zero_point_sat8(detail::rescale_plain(r1, acc[1]), zero_point));
      if (!single) {
        ob[oc] = static_cast<int8_t>(detail::add_zero_point_sat8(detail::rescale_plain(r0, acc[2]), zero_point));
        ob[oc + 1] = static_cast<int8_t>(detail::add_zero_point_sat8(detail::rescale_plain(r1, acc[3]), zero_point));
      }
      return;
    }
    oa[oc] = s8(acc[0], r0);
    oa[oc + 1] = s8(acc[1], r1);
    if (!single) {
      ob[oc] = s8(acc[2], r0);
      ob[oc + 1] = s8(acc[3], r1);
    }
  }
};

// Each channel's output stage, decided once per call: rescale_fast where its shift allows and
// no accumulator can reach 2^30 (|bias| + taps (128 + |zp|) 128 below it: |x - zp| <= 128 + |zp|,
// |w| <= 128), else the general stage from the Requant.
constexpr int32_t kMaxScaledChannels = 256;
struct ChannelStages {
  detail::FastScale fast[kMaxScaledChannels];
  bool is_fast[kMaxScaledChannels];
  int32_t count;  // channels with an entry (0 past kMaxScaledChannels: all general)
  bool full;      // the whole int8 range: SSAT instead of the clamp

  ChannelStages(const OutStage& os, const int32_t* bias, int32_t channels, int32_t taps, int32_t in_zero_point) {
    count = channels <= kMaxScaledChannels ? channels : 0;
    full = os.lo == -128 && os.hi == 127;
    const uint64_t x_max = 128u + static_cast<uint64_t>(in_zero_point < 0 ? -static_cast<int64_t>(in_zero_point)
                                                                           : in_zero_point);
    const uint64_t sum_max = static_cast<uint64_t>(taps) * x_max * 128u;
    for (int32_t c = 0; c < count; ++c) {
      const int32_t i = c * os.channel_stride;
      const int64_t b = bias != nullptr ? bias[c] : 0;
      const uint64_t bound = static_cast<uint64_t>(b < 0 ? -b : b) + sum_max;
      is_fast[c] = detail::fast_scale_applies(os.multiplier[i], os.shift[i]) && bound <= detail::kFastScaleBound;
      if (is_fast[c]) fast[c] = detail::make_fast_scale(os.multiplier[i], os.shift[i]);
    }
  }
  bool fast_at(int32_t c) const { return c < count && is_fast[c]; }

  // Outputs o[0], o[stride], ..., o[(n - 1) stride] of channel c.
  void store(const OutStage& os, const int32_t* acc, int32_t n, int32_t c, int8_t* o, int32_t stride) const {
    if (fast_at(c)) {
      const detail::FastScale f = fast[c];
      if (full) {
        for (int32_t j = 0; j < n; ++j)
          o[j * stride] = static_cast<int8_t>(detail::add_zero_point_sat8(detail::rescale_fast(f, acc[j]), os.zero_point));
      } else {
        for (int32_t j = 0; j < n; ++j) o[j * stride] = os.fast_s8(acc[j], f, false);
      }
      return;
    }
    const detail::Rescale r = os.rescale_of(c);
    for (int32_t j = 0; j < n; ++j) o[j * stride] = os.s8(acc[j], r);
  }
  // The 2x2 loop's {A.c0, A.c1, B.c0, B.c1}; B skipped for a single output.
  void store_2x2(const OutStage& os, const int32_t acc[4], int32_t oc, bool single, int8_t* oa, int8_t* ob) const {
    if (fast_at(oc) && fast_at(oc + 1)) {
      const detail::FastScale f0 = fast[oc], f1 = fast[oc + 1];
      oa[oc] = os.fast_s8(acc[0], f0, full);
      oa[oc + 1] = os.fast_s8(acc[1], f1, full);
      if (!single) {
        ob[oc] = os.fast_s8(acc[2], f0, full);
        ob[oc + 1] = os.fast_s8(acc[3], f1, full);
      }
      return;
    }
    os.store_2x2(acc, oc, single, oa, ob);
  }
};

// in_c % 4 == 0 (every m7 layer but the stem): each group of 4 taps is 4 channels of one pixel,
// so the patches go straight from the input words into interleaved SMLAD pairs (no byte patch),
// and taps that are padding for every output of a block are not computed at all: kernel rows
// outside the image, and for 1-row kernels (conv1d) also the columns. Outputs go 6 at a time
// through the 6x1 loop (one weight word for six outputs), in row-major order across rows; the
// last outputs % 6 in pairs through the 2x2 loop.
constexpr int32_t kMaxC4Taps = 1280;   // the largest m7 U-Net conv: 256 channels x 5 taps
constexpr int32_t kBlock = 6;          // outputs of the 6x1 loop
constexpr int32_t kMaxBlockTaps = 640;  // 6x1 blocks up to 640 taps (the encoder's largest: 576)
// Words of the interleaved pairs: one per tap for two outputs, three per tap for six.
constexpr int32_t kC4Words = kMaxC4Taps > 3 * kMaxBlockTaps ? kMaxC4Taps : 3 * kMaxBlockTaps;

struct C4Conv {
  const int8_t* in;
  const Conv2dDims& d;
  const int8_t* weights;
  const int32_t* bias;
  const OutStage& os;
  uint32_t zp_pair;
  int32_t groups_per_pixel, w_taps;
  const ChannelStages& stages;
  int8_t* out;

  // The union of the valid kernel rows [ky0, ky1) and columns [kx0, kx1) of a block's first and
  // last outputs, which covers those between them (columns trimmed only for 1-row kernels, which
  // keeps the weights contiguous); taps invalid for one output of the block read as zeros.
  void tap_range(int32_t oy_first, int32_t oy_last, int32_t ox_first, int32_t ox_last, int32_t* ky0, int32_t* ky1,
                 int32_t* kx0, int32_t* kx1) const {
    int32_t lo, hi, lo2, hi2;
    valid_taps(oy_first, d.stride_h, d.pad_top, d.k_h, d.in_h, &lo, &hi);
    valid_taps(oy_last, d.stride_h, d.pad_top, d.k_h, d.in_h, &lo2, &hi2);
    *ky0 = lo < lo2 ? lo : lo2;
    *ky1 = hi > hi2 ? hi : hi2;
    *kx0 = 0;
    *kx1 = d.k_w;
    if (d.k_h == 1) {
      valid_taps(ox_first, d.stride_w, d.pad_left, d.k_w, d.in_w, &lo, &hi);
      valid_taps(ox_last, d.stride_w, d.pad_left, d.k_w, d.in_w, &lo2, &hi2);
      *kx0 = lo < lo2 ? lo : lo2;
      *kx1 = hi > hi2 ? hi : hi2;
    }
  }
  const int8_t* pixel(int32_t oy, int32_t ox, int32_t ky, int32_t kx) const {
    const int32_t iy = oy * d.stride_h - d.pad_top + ky, ix = ox * d.stride_w - d.pad_left + kx;
    return iy >= 0 && iy < d.in_h && ix >= 0 && ix < d.in_w ? in + (iy * d.in_w + ix) * d.in_c : nullptr;
  }

  // Outputs pos .. pos + 5 (row-major, possibly across rows) through the 6x1 loop: the union of
  // their valid kernel rows (from the first and last output's, rows being monotonic) and, for
  // 1-row kernels, columns (over all six: across a row end the columns are not monotonic).
  void block6(int32_t pos, uint32_t* ab) const {
    int32_t oy[kBlock], ox[kBlock];
    for (int32_t j = 0; j < kBlock; ++j) {
      oy[j] = (pos + j) / d.out_w;
      ox[j] = (pos + j) % d.out_w;
    }
    int32_t ky0, ky1, kx0, kx1;
    tap_range(oy[0], oy[kBlock - 1], ox[0], ox[kBlock - 1], &ky0, &ky1, &kx0, &kx1);
    if (d.k_h == 1)
      for (int32_t j = 1; j + 1 < kBlock; ++j) {
        int32_t lo, hi;
        valid_taps(ox[j], d.stride_w, d.pad_left, d.k_w, d.in_w, &lo, &hi);
        kx0 = lo < kx0 ? lo : kx0;
        kx1 = hi > kx1 ? hi : kx1;
      }
    int32_t groups = 0;
    for (int32_t ky = ky0; ky < ky1; ++ky)
      for (int32_t kx = kx0; kx < kx1; ++kx, groups += groups_per_pixel)
        for (int32_t j = 0; j < kBlock; ++j)
          pixel_pairs(pixel(oy[j], ox[j], ky, kx), zp_pair, groups_per_pixel, ab + 12 * groups + 2 * j, 12);
    const int8_t* w0 = weights + (ky0 * d.k_w + kx0) * d.in_c;
    int8_t* o = out + pos * d.out_c;
    for (int32_t oc = 0; oc < d.out_c; ++oc, ++o) {
      int32_t acc[kBlock];
      const int32_t b = bias != nullptr ? bias[oc] : 0;
      for (int32_t j = 0; j < kBlock; ++j) acc[j] = b;
      detail::dot6x1_groups(ab, groups, w0 + oc * w_taps, acc);
      stages.store(os, acc, kBlock, oc, o, d.out_c);
    }
  }

  // Outputs pos_a and pos_b (row-major indices; pos_b = pos_a when single) through the 2x2 loop.
  void pair(int32_t pos_a, int32_t pos_b, bool single, uint32_t* ab) const {
    const int32_t oya = pos_a / d.out_w, oxa = pos_a % d.out_w, oyb = pos_b / d.out_w, oxb = pos_b % d.out_w;
    int32_t ky0, ky1, kx0, kx1;
    tap_range(oya, oyb, oxa, oxb, &ky0, &ky1, &kx0, &kx1);
    int32_t groups = 0;
    for (int32_t ky = ky0; ky < ky1; ++ky)
      for (int32_t kx = kx0; kx < kx1; ++kx, groups += groups_per_pixel) {
        uint32_t* dst = ab + 4 * groups;
        pixel_pairs(pixel(oya, oxa, ky, kx), zp_pair, groups_per_pixel, dst);
        pixel_pairs(pixel(oyb, oxb, ky, kx), zp_pair, groups_per_pixel, dst + 2);
      }
    const int8_t* w0 = weights + (ky0 * d.k_w + kx0) * d.in_c;
    int8_t* oa = out + pos_a * d.out_c;
    int8_t* ob = out + pos_b * d.out_c;
    int32_t oc = 0;
    for (; oc + 2 <= d.out_c; oc += 2) {
      int32_t acc[4];
      acc[0] = acc[2] = bias != nullptr ? bias[oc] : 0;
      acc[1] = acc[3] = bias != nullptr ? bias[oc + 1] : 0;
      detail::dot2x2_groups(ab, groups, w0 + oc * w_taps, w_taps, acc);
      stages.store_2x2(os, acc, oc, single, oa, ob);
    }
    if (oc < d.out_c) {  // odd last channel: one weight row against both patches
      int32_t a = bias != nullptr ? bias[oc] : 0, b = a;
      const int8_t* w = w0 + oc * w_taps;
      for (int32_t g = 0; g < groups; ++g, w += 4) {
        uint32_t q;
        memcpy(&q, w, 4);
        const uint32_t we = __sxtb16(q), wo = detail::sxtb16_ror8(q);
        a = __smlad(ab[4 * g], we, a);
        a = __smlad(ab[4 * g + 1], wo, a);
        b = __smlad(ab[4 * g + 2], we, b);
        b = __smlad(ab[4 * g + 3], wo, b);
      }
      const detail::Rescale r = os.rescale_of(oc);
      oa[oc] = os.s8(a, r);
      if (!single) ob[oc] = os.s8(b, r);
    }
  }

};

void conv2d_s8_c4(const int8_t* in, int32_t in_zero_point, const Conv2dDims& d, const int8_t* weights,
                  const int32_t* bias, const Requant& rq, int8_t* out) {
  uint32_t ab[kC4Words];  // the interleaved pairs of two outputs (2x2) or six (6x1)
  const OutStage os(rq);
  const int32_t w_taps = d.k_h * d.k_w * d.in_c;
  const ChannelStages stages(os, bias, d.out_c, w_taps, in_zero_point);
  const C4Conv cv{in,
                  d,
                  weights,
                  bias,
                  os,
                  (static_cast<uint32_t>(in_zero_point) & 0xFFFFu) | (static_cast<uint32_t>(in_zero_point) << 16),
                  d.in_c >> 2,
                  w_taps,
                  stages,
                  out};
  const int32_t outputs = d.out_h * d.out_w;
  int32_t pos = 0;
  if (cv.w_taps <= kMaxBlockTaps)
    for (; pos + kBlock <= outputs; pos += kBlock) cv.block6(pos, ab);
  for (; pos < outputs; pos += 2) {  // the rest in pairs, row-major, straddling rows
    const bool single = pos + 1 == outputs;  // odd last output: a pair with itself
    cv.pair(pos, single ? pos : pos + 1, single, ab);
  }
}

// Any in_c (the stem's 3 channels), zero point in int8: the two patches are gathered as bytes,
// padding written as the zero point (its pair value is 0), rounded up to whole groups of 4 with
// more zero-point bytes, then converted word by word. The rounded-up last group's weight word
// reaches into the next channel's row, harmless (times 0) except past the last row, so the last
// channel pair takes the remaining taps one by one.
constexpr int32_t kMaxByteTaps = 640;  // the stem: 3 channels x 7 x 7 = 147

inline void fill_bytes(int8_t* dst, int32_t n, int8_t value) {
  for (int32_t i = 0; i < n; ++i) dst[i] = value;
}

inline void copy_bytes(int8_t* dst, const int8_t* src, int32_t n) {
  int32_t i = 0;
  for (; i + 4 <= n; i += 4) {  // unaligned word copies (LDR/STR)
    uint32_t v;
    memcpy(&v, src + i, 4);
    memcpy(dst + i, &v, 4);
  }
  for (; i < n; ++i) dst[i] = src[i];
}

// The patch of output (oy, ox) in weight order, padding = zp, then zp up to a multiple of 4.
void gather_bytes(const int8_t* in, int8_t zp, const Conv2dDims& d, int32_t oy, int32_t ox, int32_t taps_rounded,
                  int8_t* patch) {
  const int32_t row = d.k_w * d.in_c, iy0 = oy * d.stride_h - d.pad_top, ix0 = ox * d.stride_w - d.pad_left;
  int32_t kx_lo, kx_hi;
  valid_taps(ox, d.stride_w, d.pad_left, d.k_w, d.in_w, &kx_lo, &kx_hi);
  int8_t* p = patch;
  for (int32_t ky = 0; ky < d.k_h; ++ky, p += row) {
    const int32_t iy = iy0 + ky;
    if (iy < 0 || iy >= d.in_h || kx_hi <= kx_lo) {
      fill_bytes(p, row, zp);
      continue;
    }
    fill_bytes(p, kx_lo * d.in_c, zp);
    copy_bytes(p + kx_lo * d.in_c, in + (iy * d.in_w + ix0 + kx_lo) * d.in_c, (kx_hi - kx_lo) * d.in_c);
    fill_bytes(p + kx_hi * d.in_c, (d.k_w - kx_hi) * d.in_c, zp);
  }
  fill_bytes(patch + d.k_h * row, taps_rounded - d.k_h * row, zp);
}

// Interleaved pairs ({A02, A13, B02, B13} per group) of two byte patches.
void bytes_to_pairs(const int8_t* pa, const int8_t* pb, uint32_t zp_pair, int32_t groups, uint32_t* ab) {
  for (int32_t g = 0; g < groups; ++g, pa += 4, pb += 4, ab += 4) {
    uint32_t va, vb;
    memcpy(&va, pa, 4);
    memcpy(&vb, pb, 4);
    ab[0] = __ssub16(__sxtb16(va), zp_pair);
    ab[1] = __ssub16(detail::sxtb16_ror8(va), zp_pair);
    ab[2] = __ssub16(__sxtb16(vb), zp_pair);
    ab[3] = __ssub16(detail::sxtb16_ror8(vb), zp_pair);
  }
}

void conv2d_s8_bytes(const int8_t* in, int32_t in_zero_point, const Conv2dDims& d, const int8_t* weights,
                     const int32_t* bias, const Requant& rq, int8_t* out) {
  int8_t patch_a[kMaxByteTaps + 4], patch_b[kMaxByteTaps + 4];
  uint32_t ab[kMaxByteTaps + 4];  // 4 words per group of 4 taps
  const OutStage os(rq);
  const int8_t zp = static_cast<int8_t>(in_zero_point);
  const uint32_t zp_pair = (static_cast<uint32_t>(in_zero_point) & 0xFFFFu) | (static_cast<uint32_t>(in_zero_point) << 16);
  const int32_t taps = d.k_h * d.k_w * d.in_c, groups_floor = taps >> 2, groups = (taps + 3) >> 2;
  const int32_t outputs = d.out_h * d.out_w;
  // The channels' rescales once per call (the stem has 16 channels).
  constexpr int32_t kMaxByteChannels = 64;
  detail::Rescale scales[kMaxByteChannels];
  bool short_pairs[kMaxByteChannels / 2];
  const bool scaled = d.out_c <= kMaxByteChannels;
  for (int32_t c = 0; scaled && c < d.out_c; ++c) scales[c] = os.rescale_of(c);
  for (int32_t c = 0; scaled && c + 2 <= d.out_c; c += 2) short_pairs[c / 2] = os.short_form(scales[c], scales[c + 1]);
  for (int32_t pos = 0; pos < outputs; pos += 2) {
    const bool single = pos + 1 == outputs;
    const int32_t pb = single ? pos : pos + 1;
    gather_bytes(in, zp, d, pos / d.out_w, pos % d.out_w, 4 * groups, patch_a);
    gather_bytes(in, zp, d, pb / d.out_w, pb % d.out_w, 4 * groups, patch_b);
    bytes_to_pairs(patch_a, patch_b, zp_pair, groups, ab);
    int8_t* oa = out + pos * d.out_c;
    int8_t* ob = oa + d.out_c;
    int32_t oc = 0;
    for (; oc + 2 <= d.out_c; oc += 2) {
      int32_t acc[4];
      acc[0] = acc[2] = bias != nullptr ? bias[oc] : 0;
      acc[1] = acc[3] = bias != nullptr ? bias[oc + 1] : 0;
      const int8_t* w = weights + oc * taps;
      if (oc + 2 < d.out_c) {
        detail::dot2x2_groups(ab, groups, w, taps, acc);
      } else {  // last rows: whole groups, then the tail taps
        detail::dot2x2_groups(ab, groups_floor, w, taps, acc);
        for (int32_t i = 4 * groups_floor; i < taps; ++i) {
          const int32_t xa = patch_a[i] - in_zero_point, xb = patch_b[i] - in_zero_point;
          acc[0] += xa * w[i];
          acc[1] += xa * w[taps + i];
          acc[2] += xb * w[i];
          acc[3] += xb * w[taps + i];
        }
      }
      if (scaled) os.store_2x2(acc, scales[oc], scales[oc + 1], short_pairs[oc / 2], oc, single, oa, ob);
      else os.store_2x2(acc, oc, single, oa, ob);
    }
    if (oc < d.out_c) {  // odd last channel (the last row): plain loop over the bytes
      int32_t a = bias != nullptr ? bias[oc] : 0, b = a;
      const int8_t* w = weights + oc * taps;
      for (int32_t i = 0; i < taps; ++i) {
        a += (patch_a[i] - in_zero_point) * w[i];
        b += (patch_b[i] - in_zero_point) * w[i];
      }
      const detail::Rescale r = os.rescale_of(oc);
      oa[oc] = os.s8(a, r);
      if (!single) ob[oc] = os.s8(b, r);
    }
  }
}

// in_c % 4 != 0 with rows of at least 6 outputs (the stem: 3 channels x 7 columns, stride 2):
// each kernel row (k_w x in_c bytes, contiguous in the input and the weights) splits into its
// whole words, which convert straight from the input into SMLAD pairs (no byte patch), and its
// last row % 4 bytes, which all rows' together fill the last groups (the stem: 7 x 5 words + 7
// bytes = 37 groups, as many as taps / 4 rounded up). The weights are reordered the same way, in
// a copy on the stack (zero weights fill the last group). The input zero point moves into the
// bias, sum (x - zp) w = sum x w - zp sum w (the same int32: SMLAD and these sums wrap modulo
// 2^32 and the reference's sum fits int32), so pairs are the raw bytes and padding pixels read as
// zp. Six outputs of a row at a time (6x1 loop); a row's last block starts at out_w - 6 and
// recomputes outputs of the one before.
constexpr int32_t kMaxRowBytes = 32;      // one kernel row (the stem: 21)
constexpr int32_t kMaxTailBytes = 32;     // the rows' last row % 4 bytes together (the stem: 7)
constexpr int32_t kMaxRowGroups = 64;     // groups of 4 taps (the stem: 37)
constexpr int32_t kMaxRowWeights = 4096;  // the reordered weight copy (the stem: 16 x 37 x 4 = 2368)
constexpr int32_t kMaxRowChannels = 64;

struct RowLayout {
  int32_t row, row_words, rem, tail_words, groups;
  explicit RowLayout(const Conv2dDims& d)
      : row(d.k_w * d.in_c), row_words(row >> 2), rem(row & 3), tail_words((d.k_h * rem + 3) >> 2),
        groups(d.k_h * row_words + tail_words) {}
};

bool rows_path_fits(const Conv2dDims& d) {
  const RowLayout l(d);
  return d.out_w >= kBlock && d.out_c <= kMaxRowChannels && l.row <= kMaxRowBytes && d.k_h * l.rem <= kMaxTailBytes &&
         l.groups <= kMaxRowGroups && d.out_c * 4 * l.groups <= kMaxRowWeights;
}

// Six outputs' words of the interleaved layout (12 per group) from `words` input words at src.
inline void raw_pairs(const int8_t* src, int32_t words, uint32_t* dst) {
  for (int32_t i = 0; i < words; ++i, src += 4, dst += 12) {
    uint32_t v;
    memcpy(&v, src, 4);
    dst[0] = __sxtb16(v);
    dst[1] = detail::sxtb16_ror8(v);
  }
}

void conv2d_s8_rows(const int8_t* in, int32_t in_zero_point, const Conv2dDims& d, const int8_t* weights,
                    const int32_t* bias, const Requant& rq, int8_t* out) {
  alignas(4) int8_t packed[kMaxRowWeights];  // per channel: each row's words, then the tail bytes
  uint32_t ab[12 * kMaxRowGroups];
  int32_t folded_bias[kMaxRowChannels];
  const OutStage os(rq);
  const ChannelStages stages(os, bias, d.out_c, d.k_h * d.k_w * d.in_c, in_zero_point);
  const RowLayout l(d);
  const int32_t words_bytes = 4 * l.row_words, channel_bytes = 4 * l.groups;
  const int8_t zp8 = static_cast<int8_t>(in_zero_point);
  const uint32_t zp = static_cast<uint32_t>(in_zero_point);
  const uint32_t zp_pair = (zp & 0xFFFFu) | (zp << 16);
  for (int32_t oc = 0; oc < d.out_c; ++oc) {
    int8_t* dst = packed + oc * channel_bytes;
    for (int32_t i = 0; i < channel_bytes; ++i) dst[i] = 0;
    uint32_t sum = 0;
    for (int32_t ky = 0; ky < d.k_h; ++ky) {
      const int8_t* w = weights + (oc * d.k_h + ky) * l.row;
      for (int32_t i = 0; i < l.row; ++i) {
        const int32_t at = i < words_bytes ? ky * words_bytes + i : d.k_h * words_bytes + ky * l.rem + i - words_bytes;
        dst[at] = w[i];
        sum += static_cast<uint32_t>(static_cast<int32_t>(w[i]));
      }
    }
    const uint32_t b = bias != nullptr ? static_cast<uint32_t>(bias[oc]) : 0u;
    folded_bias[oc] = static_cast<int32_t>(b - zp * sum);
  }
  for (int32_t oy = 0; oy < d.out_h; ++oy)
    for (int32_t bx = 0; bx < d.out_w; bx += kBlock) {
      const int32_t ox0 = bx + kBlock <= d.out_w ? bx : d.out_w - kBlock;
      for (int32_t j = 0; j < kBlock; ++j) {
        const int32_t ix0 = (ox0 + j) * d.stride_w - d.pad_left;
        alignas(4) int8_t tail[kMaxTailBytes + 4];
        for (int32_t i = 0; i < 4 * l.tail_words; ++i) tail[i] = zp8;  // rows' tails (zp in the unused bytes)
        for (int32_t ky = 0; ky < d.k_h; ++ky) {
          uint32_t* dst = ab + 12 * ky * l.row_words + 2 * j;
          const int32_t iy = oy * d.stride_h - d.pad_top + ky;
          if (iy < 0 || iy >= d.in_h) {  // a padding row: zp everywhere (the tail already is)
            for (int32_t i = 0; i < l.row_words; ++i, dst += 12) dst[0] = dst[1] = zp_pair;
            continue;
          }
          const int8_t* src = in + (iy * d.in_w + ix0) * d.in_c;
          alignas(4) int8_t bytes[kMaxRowBytes];
          if (ix0 < 0 || ix0 + d.k_w > d.in_w) {  // the row with its padding pixels as zp
            for (int32_t i = 0; i < l.row; ++i) bytes[i] = zp8;
            for (int32_t kx = 0; kx < d.k_w; ++kx) {
              const int32_t ix = ix0 + kx;
              if (ix >= 0 && ix < d.in_w) memcpy(bytes + kx * d.in_c, in + (iy * d.in_w + ix) * d.in_c, size_t(d.in_c));
            }
            src = bytes;
          }
          raw_pairs(src, l.row_words, dst);
          for (int32_t i = 0; i < l.rem; ++i) tail[ky * l.rem + i] = src[words_bytes + i];
        }
        raw_pairs(tail, l.tail_words, ab + 12 * d.k_h * l.row_words + 2 * j);
      }
      int8_t* o = out + (oy * d.out_w + ox0) * d.out_c;
      for (int32_t oc = 0; oc < d.out_c; ++oc, ++o) {
        int32_t acc[kBlock];
        for (int32_t j = 0; j < kBlock; ++j) acc[j] = folded_bias[oc];
        detail::dot6x1_groups(ab, l.groups, packed + oc * channel_bytes, acc);
        stages.store(os, acc, kBlock, oc, o, d.out_c);
      }
    }
}

// Transposed conv1d, in_c % 4 == 0, in gather form on the 2x2 path: output t takes the taps j
// with (t + pad - j) divisible by the stride, from input i = (t + pad - j) / stride (none where i
// is outside). Outputs t and t + stride use the same taps from inputs i and i + 1, so they are
// the pair; per tap one weight segment [oc][j][:], both outputs' pixels gathered as pairs.
constexpr int32_t kMaxTransposeTaps = 32;  // kernel taps of the gather-form path (m7: 4)

void conv_transpose1d_s8_c4(const int8_t* in, int32_t in_zero_point, int32_t in_len, int32_t in_c,
                            const int8_t* weights, const int32_t* bias, int32_t out_len, int32_t out_c, int32_t k,
                            int32_t stride, int32_t pad, const Requant& rq, int8_t* out) {
  uint32_t ab[kMaxC4Taps];
  const OutStage os(rq);
  const uint32_t zp_pair = (static_cast<uint32_t>(in_zero_point) & 0xFFFFu) | (static_cast<uint32_t>(in_zero_point) << 16);
  const int32_t groups = in_c >> 2, w_row = k * in_c;
  const ChannelStages stages(os, bias, out_c, in_c * ((k + stride - 1) / stride), in_zero_point);
  for (int32_t r = 0; r < stride && r < out_len; ++r)
    for (int32_t ta = r; ta < out_len; ta += 2 * stride) {
      const int32_t tb = ta + stride;
      const bool single = tb >= out_len;
      int32_t taps[kMaxTransposeTaps];
      int32_t segments = 0;
      for (int32_t j = 0; j < k; ++j) {
        const int32_t num = ta + pad - j;
        if (num % stride != 0) continue;  // C++ remainder: 0 for every multiple, negative ones too
        const int32_t ia = num / stride, ib = single ? ia : ia + 1;
        uint32_t* dst = ab + 4 * groups * segments;
        pixel_pairs(ia >= 0 && ia < in_len ? in + ia * in_c : nullptr, zp_pair, groups, dst);
        pixel_pairs(ib >= 0 && ib < in_len ? in + ib * in_c : nullptr, zp_pair, groups, dst + 2);
        taps[segments++] = j;
      }
      int8_t* oa = out + ta * out_c;
      int8_t* ob = single ? oa : out + tb * out_c;
      int32_t oc = 0;
      for (; oc + 2 <= out_c; oc += 2) {
        int32_t acc[4];
        acc[0] = acc[2] = bias != nullptr ? bias[oc] : 0;
        acc[1] = acc[3] = bias != nullptr ? bias[oc + 1] : 0;
        for (int32_t sgm = 0; sgm < segments; ++sgm)
          detail::dot2x2_groups(ab + 4 * groups * sgm, groups, weights + oc * w_row + taps[sgm] * in_c, w_row, acc);
        stages.store_2x2(os, acc, oc, single, oa, ob);
      }
      if (oc < out_c) {  // odd last channel
        int32_t a = bias != nullptr ? bias[oc] : 0, b = a;
        for (int32_t sgm = 0; sgm < segments; ++sgm) {
          const uint32_t* pr = ab + 4 * groups * sgm;
          const int8_t* w = weights + oc * w_row + taps[sgm] * in_c;
          for (int32_t g = 0; g < groups; ++g, w += 4, pr += 4) {
            uint32_t q;
            memcpy(&q, w, 4);
            const uint32_t we = __sxtb16(q), wo = detail::sxtb16_ror8(q);
            a = __smlad(pr[0], we, a);
            a = __smlad(pr[1], wo, a);
            b = __smlad(pr[2], we, b);
            b = __smlad(pr[3], wo, b);
          }
        }
        const detail::Rescale rr = os.rescale_of(oc);
        oa[oc] = os.s8(a, rr);
        if (!single) ob[oc] = os.s8(b, rr);
      }
    }
}
}  // namespace
#endif

void conv2d_s8(const int8_t* in, int32_t in_zero_point, const Conv2dDims& d, const int8_t* weights,
               const int32_t* bias, const Requant& rq, int8_t* out) {
#if defined(DPGA_KERNELS_SIMD32)
  if (d.in_c % 4 == 0 && d.k_h * d.k_w * d.in_c <= kMaxC4Taps) {
    conv2d_s8_c4(in, in_zero_point, d, weights, bias, rq, out);
    return;
  }
  if (in_zero_point >= -128 && in_zero_point <= 127 && rows_path_fits(d)) {
    conv2d_s8_rows(in, in_zero_point, d, weights, bias, rq, out);
    return;
  }
  if (d.k_h * d.k_w * d.in_c <= kMaxByteTaps && in_zero_point >= -128 && in_zero_point <= 127) {
    conv2d_s8_bytes(in, in_zero_point, d, weights, bias, rq, out);
    return;
  }
#endif
  // A kernel row (k_w taps x in_c) is contiguous in the input and in the weights, so each
  // (output, kernel row) is one dot product; border outputs clip the row to the valid taps.
  const int32_t row_len = d.k_w * d.in_c;
  for (int32_t oy = 0; oy < d.out_h; ++oy) {
    const int32_t iy0 = oy * d.stride_h - d.pad_top;
    const int32_t ky_lo = iy0 < 0 ? -iy0 : 0;
    const int32_t ky_hi = iy0 + d.k_h > d.in_h ? d.in_h - iy0 : d.k_h;
    for (int32_t ox = 0; ox < d.out_w; ++ox) {
      const int32_t ix0 = ox * d.stride_w - d.pad_left;
      const int32_t kx_lo = ix0 < 0 ? -ix0 : 0;
      const int32_t kx_hi = ix0 + d.k_w > d.in_w ? d.in_w - ix0 : d.k_w;
      const int32_t seg = (kx_hi - kx_lo) * d.in_c;  // valid taps of one kernel row
      int8_t* o = out + (oy * d.out_w + ox) * d.out_c;
      for (int32_t oc = 0; oc < d.out_c; ++oc) {
        int32_t acc = bias != nullptr ? bias[oc] : 0;
        const int8_t* wk = weights + oc * d.k_h * row_len;
        for (int32_t ky = ky_lo; ky < ky_hi; ++ky) {
          if (seg <= 0) break;
          const int8_t* x = in + ((iy0 + ky) * d.in_w + ix0 + kx_lo) * d.in_c;
          const int8_t* w = wk + ky * row_len + kx_lo * d.in_c;
          acc = detail::dot_s8(x, w, seg, in_zero_point, acc);
        }
        o[oc] = static_cast<int8_t>(detail::output_stage(acc, rq, oc));
      }
    }
  }
}

void conv1d_s8(const int8_t* in, int32_t in_zero_point, int32_t in_len, int32_t in_c, const int8_t* weights,
               const int32_t* bias, int32_t out_len, int32_t out_c, int32_t k, int32_t stride, int32_t pad,
               const Requant& rq, int8_t* out) {
  Conv2dDims d;
  d.in_h = 1;
  d.in_w = in_len;
  d.in_c = in_c;
  d.out_h = 1;
  d.out_w = out_len;
  d.out_c = out_c;
  d.k_h = 1;
  d.k_w = k;
  d.stride_h = 1;
  d.stride_w = stride;
  d.pad_top = 0;
  d.pad_left = pad;
  conv2d_s8(in, in_zero_point, d, weights, bias, rq, out);
}

void conv1d_s8_s16(const int8_t* in, int32_t in_zero_point, int32_t in_len, int32_t in_c, const int8_t* weights,
                   const int32_t* bias, int32_t out_len, int32_t out_c, int32_t k, int32_t stride, int32_t pad,
                   const Requant& rq, int16_t* out) {
  for (int32_t t = 0; t < out_len; ++t) {
    const int32_t i0 = t * stride - pad;
    const int32_t j_lo = i0 < 0 ? -i0 : 0;
    const int32_t j_hi = i0 + k > in_len ? in_len - i0 : k;
    for (int32_t oc = 0; oc < out_c; ++oc) {
      int32_t acc = bias != nullptr ? bias[oc] : 0;
      if (j_hi > j_lo)
        acc = detail::dot_s8(in + (i0 + j_lo) * in_c, weights + (oc * k + j_lo) * in_c, (j_hi - j_lo) * in_c,
                             in_zero_point, acc);
      out[t * out_c + oc] = static_cast<int16_t>(detail::output_stage(acc, rq, oc));
    }
  }
}

namespace {
// conv1d of int16 activations (zero point 0): the valid taps of an output are one contiguous run
// in x and in the weights, summed exactly (detail::dot_s16_s8); int64 bias, requantize64. The
// reference loop: one dot per (output, channel).
template <typename Out>
void conv1d_s16_reference(const int16_t* in, int32_t in_len, int32_t in_c, const int8_t* weights,
                          const int64_t* bias, int32_t out_len, int32_t out_c, int32_t k, int32_t stride, int32_t pad,
                          const Requant& rq, Out* out) {
  for (int32_t t = 0; t < out_len; ++t) {
    const int32_t i0 = t * stride - pad;
    const int32_t j_lo = i0 < 0 ? -i0 : 0;
    const int32_t j_hi = i0 + k > in_len ? in_len - i0 : k;
    const int32_t seg = (j_hi - j_lo) * in_c;
    for (int32_t oc = 0; oc < out_c; ++oc) {
      int64_t acc = bias != nullptr ? bias[oc] : 0;
      if (seg > 0) acc += detail::dot_s16_s8(in + (i0 + j_lo) * in_c, weights + (oc * k + j_lo) * in_c, seg);
      out[t * out_c + oc] = static_cast<Out>(detail::output_stage64(acc, rq, oc));
    }
  }
}

// The same sums with the output channels tiled by 4 (the Arm path): one output's x run is loaded
// and re-paired once per 4 weight rows (detail::dot4_s16_s8, the same 508-term int32 chunks per
// channel), the last out_c % 4 channels one by one as in the reference. Bit-exact to it
// (test_kernels_conv_s16 checks both against each other and a naive loop on every architecture).
// One function for both output types (out8 or out16 non-null; a test per output instead of a
// second 2.9 KB copy in flash; noclone keeps GCC from making one per null argument).
#if defined(__GNUC__) && !defined(__clang__)
__attribute__((noinline, noclone))
#endif
void conv1d_s16_tiled(const int16_t* in, int32_t in_len, int32_t in_c, const int8_t* weights, const int64_t* bias,
                      int32_t out_len, int32_t out_c, int32_t k, int32_t stride, int32_t pad, const Requant& rq,
                      int8_t* out8, int16_t* out16) {
  const int32_t w_row = k * in_c;
  for (int32_t t = 0; t < out_len; ++t) {
    const int32_t i0 = t * stride - pad;
    const int32_t j_lo = i0 < 0 ? -i0 : 0;
    const int32_t j_hi = i0 + k > in_len ? in_len - i0 : k;
    const int32_t seg = (j_hi - j_lo) * in_c;
    const int16_t* x = seg > 0 ? in + (i0 + j_lo) * in_c : in;
    const int8_t* w = weights + j_lo * in_c;
    const int32_t o = t * out_c;
    int32_t oc = 0;
    for (; oc + 4 <= out_c; oc += 4) {
      int64_t acc[4];
      for (int32_t r = 0; r < 4; ++r) acc[r] = bias != nullptr ? bias[oc + r] : 0;
      if (seg > 0) detail::dot4_s16_s8(x, w + oc * w_row, w_row, seg, acc);
      for (int32_t r = 0; r < 4; ++r) {
        const int32_t v = detail::output_stage64(acc[r], rq, oc + r);
        if (out8 != nullptr)
          out8[o + oc + r] = static_cast<int8_t>(v);
        else
          out16[o + oc + r] = static_cast<int16_t>(v);
      }
    }
    for (; oc < out_c; ++oc) {
      int64_t acc = bias != nullptr ? bias[oc] : 0;
      if (seg > 0) acc += detail::dot_s16_s8(x, w + oc * w_row, seg);
      const int32_t v = detail::output_stage64(acc, rq, oc);
      if (out8 != nullptr)
        out8[o + oc] = static_cast<int8_t>(v);
      else
        out16[o + oc] = static_cast<int16_t>(v);
    }
  }
}

// The pairs form (the Arm path when in_c % 4 == 0; conv2d_s8's 2x2 scheme on int16): the runs of
// two outputs are re-paired once into SMLAD pairs ({x0, x2}, {x1, x3} per group of 4 channels,
// the two outputs interleaved, {A02, A13, B02, B13}), then each weight word serves both outputs,
// two channels at a time (detail::dot2x2_groups: 16 instructions per 16 MACs against the 4-channel
// tiling's 24, which loads and re-pairs x once per 4 channels instead of once per output). The
// taps are the union of both outputs' valid ones, those of one output outside its own read as
// zeros. int32 partials over at most 127 groups (508 terms, dot_s16_s8's chunk: 508 * 2^22 < 2^31)
// are added in int64: the exact sums, so the reference's integers. An odd last output is a pair
// with itself, an odd last channel a pair with itself (weight stride 0).
constexpr int32_t kMaxPairTaps = 1280;     // k * in_c: the m7 U-Net's largest (k 5 x 256 channels)
constexpr int32_t kPairChunkGroups = 127;  // 508 terms

// (k <= kMaxPairTaps / in_c: k * in_c itself could overflow for an absurd k)
bool s16_pairs_fit(int32_t in_c, int32_t k) { return in_c % 4 == 0 && (in_c == 0 || k <= kMaxPairTaps / in_c); }

// One output's words of the interleaved layout (dst[0], dst[1], then every 4 words) for `groups`
// groups of 4 channels of the input row x, or zeros where x is null (padding).
inline void s16_row_pairs(const int16_t* x, int32_t groups, uint32_t* dst) {
  if (x == nullptr) {
    for (int32_t g = 0; g < groups; ++g, dst += 4) dst[0] = dst[1] = 0;
    return;
  }
  for (int32_t g = 0; g < groups; ++g, dst += 4, x += 4) {
#if defined(DPGA_KERNELS_SIMD32)
    uint32_t x01, x23;  // little-endian halfword pairs (two LDR; x may be only halfword-aligned)
    memcpy(&x01, x, 4);
    memcpy(&x23, x + 2, 4);
    dst[0] = (x01 & 0xFFFFu) | (x23 << 16);  // {x0, x2}
    dst[1] = (x01 >> 16) | (x23 & 0xFFFF0000u);  // {x1, x3}
#else
    dst[0] = uint32_t{static_cast<uint16_t>(x[0])} | (uint32_t{static_cast<uint16_t>(x[2])} << 16);
    dst[1] = uint32_t{static_cast<uint16_t>(x[1])} | (uint32_t{static_cast<uint16_t>(x[3])} << 16);
#endif
  }
}

// acc = {A.w0, A.w1, B.w0, B.w1} += `groups` groups of the interleaved pairs against the weight
// rows w and w + stride: dot2x2_groups on Arm, the same sums in plain code elsewhere (so the
// kernel tests check the layout on every architecture).
inline void dot2x2_s16_pairs(const uint32_t* ab, int32_t groups, const int8_t* w, int32_t stride, int32_t acc[4]) {
#if defined(DPGA_KERNELS_SIMD32)
  detail::dot2x2_groups(ab, groups, w, stride, acc);
#else
  const int8_t* w1 = w + stride;
  for (int32_t g = 0; g < groups; ++g, ab += 4, w += 4, w1 += 4) {
    const int32_t a0 = static_cast<int16_t>(ab[0] & 0xFFFFu), a2 = static_cast<int16_t>(ab[0] >> 16);
    const int32_t a1 = static_cast<int16_t>(ab[1] & 0xFFFFu), a3 = static_cast<int16_t>(ab[1] >> 16);
    const int32_t b0 = static_cast<int16_t>(ab[2] & 0xFFFFu), b2 = static_cast<int16_t>(ab[2] >> 16);
    const int32_t b1 = static_cast<int16_t>(ab[3] & 0xFFFFu), b3 = static_cast<int16_t>(ab[3] >> 16);
    acc[0] += a0 * w[0] + a1 * w[1] + a2 * w[2] + a3 * w[3];
    acc[1] += a0 * w1[0] + a1 * w1[1] + a2 * w1[2] + a3 * w1[3];
    acc[2] += b0 * w[0] + b1 * w[1] + b2 * w[2] + b3 * w[3];
    acc[3] += b0 * w1[0] + b1 * w1[1] + b2 * w1[2] + b3 * w1[3];
  }
#endif
}

#if defined(__GNUC__) && !defined(__clang__)
__attribute__((noinline, noclone))
#endif
void conv1d_s16_pairs_in(const int16_t* in, int32_t in_len, int32_t in_c, const int8_t* weights, const int64_t* bias,
                         int32_t out_len, int32_t out_c, int32_t k, int32_t stride, int32_t pad, const Requant& rq,
                         int8_t* out8, int16_t* out16, uint32_t* ab) {
  const int32_t w_row = k * in_c, row_groups = in_c >> 2;
  for (int32_t t = 0; t < out_len; t += 2) {
    const bool single = t + 1 == out_len;
    const int32_t tb = single ? t : t + 1;
    int32_t lo_a, hi_a, lo_b, hi_b;
    valid_taps(t, stride, pad, k, in_len, &lo_a, &hi_a);
    valid_taps(tb, stride, pad, k, in_len, &lo_b, &hi_b);
    // 0 <= lo and hi <= k, so the span stays within the kernel (taps of an output in the padding
    // read as zeros)
    const int32_t j0 = lo_a < lo_b ? lo_a : lo_b, j1 = hi_a > hi_b ? hi_a : hi_b;
    const int32_t groups = j1 > j0 ? (j1 - j0) * row_groups : 0;
    for (int32_t j = j0; j < j1; ++j) {
      const int32_t ia = t * stride - pad + j, ib = tb * stride - pad + j;
      uint32_t* dst = ab + 4 * (j - j0) * row_groups;
      s16_row_pairs(ia >= 0 && ia < in_len ? in + ia * in_c : nullptr, row_groups, dst);
      s16_row_pairs(ib >= 0 && ib < in_len ? in + ib * in_c : nullptr, row_groups, dst + 2);
    }
    const int8_t* w0 = weights + (groups > 0 ? j0 : 0) * in_c;
    for (int32_t oc = 0; oc < out_c; oc += 2) {
      const bool last_single = oc + 1 == out_c;
      const int32_t oc1 = last_single ? oc : oc + 1;
      const int64_t b0 = bias != nullptr ? bias[oc] : 0, b1 = bias != nullptr ? bias[oc1] : 0;
      int64_t acc[4] = {b0, b1, b0, b1};
      const int8_t* w = w0 + oc * w_row;
      for (int32_t g0 = 0; g0 < groups; g0 += kPairChunkGroups) {
        const int32_t n = groups - g0 < kPairChunkGroups ? groups - g0 : kPairChunkGroups;
        int32_t part[4] = {0, 0, 0, 0};
        dot2x2_s16_pairs(ab + 4 * g0, n, w + 4 * g0, last_single ? 0 : w_row, part);
        for (int32_t r = 0; r < 4; ++r) acc[r] += part[r];
      }
      const int32_t channels = last_single ? 1 : 2, outputs = single ? 1 : 2;
      const detail::Rescale64 r[2] = {detail::rescale64_of(rq, oc), detail::rescale64_of(rq, oc1)};
      for (int32_t u = 0; u < outputs; ++u)
        for (int32_t c = 0; c < channels; ++c) {
          const int32_t v = detail::output_stage64(acc[2 * u + c], r[c], rq);
          const int32_t o = (u == 0 ? t : tb) * out_c + oc + c;
          if (out8 != nullptr)
            out8[o] = static_cast<int8_t>(v);
          else
            out16[o] = static_cast<int16_t>(v);
        }
    }
  }
}

// The pairs buffer lives in this frame, not in the loop's: spilled locals above a 5 KB array cost
// an address computation per access (Thumb-2 load offsets reach 4 KB).
void conv1d_s16_pairs(const int16_t* in, int32_t in_len, int32_t in_c, const int8_t* weights, const int64_t* bias,
                      int32_t out_len, int32_t out_c, int32_t k, int32_t stride, int32_t pad, const Requant& rq,
                      int8_t* out8, int16_t* out16) {
  uint32_t ab[kMaxPairTaps];  // 4 words per group of 4 taps: up to kMaxPairTaps taps
  conv1d_s16_pairs_in(in, in_len, in_c, weights, bias, out_len, out_c, k, stride, pad, rq, out8, out16, ab);
}

}  // namespace

void conv1d_s16_s8(const int16_t* in, int32_t in_len, int32_t in_c, const int8_t* weights, const int64_t* bias,
                   int32_t out_len, int32_t out_c, int32_t k, int32_t stride, int32_t pad, const Requant& rq,
                   int8_t* out) {
#if defined(DPGA_KERNELS_SIMD32)
  if (s16_pairs_fit(in_c, k))
    conv1d_s16_pairs(in, in_len, in_c, weights, bias, out_len, out_c, k, stride, pad, rq, out, nullptr);
  else
    conv1d_s16_tiled(in, in_len, in_c, weights, bias, out_len, out_c, k, stride, pad, rq, out, nullptr);
#else
  conv1d_s16_reference<int8_t>(in, in_len, in_c, weights, bias, out_len, out_c, k, stride, pad, rq, out);
#endif
}

void conv1d_s16_s16(const int16_t* in, int32_t in_len, int32_t in_c, const int8_t* weights, const int64_t* bias,
                    int32_t out_len, int32_t out_c, int32_t k, int32_t stride, int32_t pad, const Requant& rq,
                    int16_t* out) {
#if defined(DPGA_KERNELS_SIMD32)
  if (s16_pairs_fit(in_c, k))
    conv1d_s16_pairs(in, in_len, in_c, weights, bias, out_len, out_c, k, stride, pad, rq, nullptr, out);
  else
    conv1d_s16_tiled(in, in_len, in_c, weights, bias, out_len, out_c, k, stride, pad, rq, nullptr, out);
#else
  conv1d_s16_reference<int16_t>(in, in_len, in_c, weights, bias, out_len, out_c, k, stride, pad, rq, out);
#endif
}

namespace detail {
void conv1d_s16_s16_reference(const int16_t* in, int32_t in_len, int32_t in_c, const int8_t* weights,
                              const int64_t* bias, int32_t out_len, int32_t out_c, int32_t k, int32_t stride,
                              int32_t pad, const Requant& rq, int16_t* out) {
  conv1d_s16_reference<int16_t>(in, in_len, in_c, weights, bias, out_len, out_c, k, stride, pad, rq, out);
}
void conv1d_s16_s16_tiled(const int16_t* in, int32_t in_len, int32_t in_c, const int8_t* weights, const int64_t* bias,
                          int32_t out_len, int32_t out_c, int32_t k, int32_t stride, int32_t pad, const Requant& rq,
                          int16_t* out) {
  conv1d_s16_tiled(in, in_len, in_c, weights, bias, out_len, out_c, k, stride, pad, rq, nullptr, out);
}
void conv1d_s16_s8_reference(const int16_t* in, int32_t in_len, int32_t in_c, const int8_t* weights,
                             const int64_t* bias, int32_t out_len, int32_t out_c, int32_t k, int32_t stride,
                             int32_t pad, const Requant& rq, int8_t* out) {
  conv1d_s16_reference<int8_t>(in, in_len, in_c, weights, bias, out_len, out_c, k, stride, pad, rq, out);
}
void conv1d_s16_s8_tiled(const int16_t* in, int32_t in_len, int32_t in_c, const int8_t* weights, const int64_t* bias,
                         int32_t out_len, int32_t out_c, int32_t k, int32_t stride, int32_t pad, const Requant& rq,
                         int8_t* out) {
  conv1d_s16_tiled(in, in_len, in_c, weights, bias, out_len, out_c, k, stride, pad, rq, out, nullptr);
}
bool conv1d_s16_pairs_fit(int32_t in_c, int32_t k) { return s16_pairs_fit(in_c, k); }
void conv1d_s16_s16_pairs(const int16_t* in, int32_t in_len, int32_t in_c, const int8_t* weights, const int64_t* bias,
                          int32_t out_len, int32_t out_c, int32_t k, int32_t stride, int32_t pad, const Requant& rq,
                          int16_t* out) {
  conv1d_s16_pairs(in, in_len, in_c, weights, bias, out_len, out_c, k, stride, pad, rq, nullptr, out);
}
void conv1d_s16_s8_pairs(const int16_t* in, int32_t in_len, int32_t in_c, const int8_t* weights, const int64_t* bias,
                         int32_t out_len, int32_t out_c, int32_t k, int32_t stride, int32_t pad, const Requant& rq,
                         int8_t* out) {
  conv1d_s16_pairs(in, in_len, in_c, weights, bias, out_len, out_c, k, stride, pad, rq, out, nullptr);
}
}  // namespace detail

void conv_transpose1d_s8(const int8_t* in, int32_t in_zero_point, int32_t in_len, int32_t in_c,
                         const int8_t* weights, const int32_t* bias, int32_t out_len, int32_t out_c, int32_t k,
                         int32_t stride, int32_t pad, const Requant& rq, int32_t* scratch, int8_t* out) {
#if defined(DPGA_KERNELS_SIMD32)
  if (in_c % 4 == 0 && stride > 0 && k <= kMaxTransposeTaps && in_c * ((k + stride - 1) / stride) <= kMaxC4Taps) {
    conv_transpose1d_s8_c4(in, in_zero_point, in_len, in_c, weights, bias, out_len, out_c, k, stride, pad, rq, out);
    return;
  }
#endif
  for (int32_t t = 0; t < out_len; ++t)
    for (int32_t oc = 0; oc < out_c; ++oc) scratch[t * out_c + oc] = bias != nullptr ? bias[oc] : 0;
  // Scatter: input position i, tap j -> output t = i * stride + j - pad.
  for (int32_t i = 0; i < in_len; ++i) {
    const int8_t* x = in + i * in_c;
    for (int32_t j = 0; j < k; ++j) {
      const int32_t t = i * stride + j - pad;
      if (t < 0 || t >= out_len) continue;
      int32_t* acc = scratch + t * out_c;
      for (int32_t oc = 0; oc < out_c; ++oc) {
        const int8_t* w = weights + (oc * k + j) * in_c;
        acc[oc] = detail::dot_s8(x, w, in_c, in_zero_point, acc[oc]);
      }
    }
  }
  for (int32_t t = 0; t < out_len; ++t)
    for (int32_t oc = 0; oc < out_c; ++oc)
      out[t * out_c + oc] = static_cast<int8_t>(detail::output_stage(scratch[t * out_c + oc], rq, oc));
}

}  // namespace kernels
}  // namespace dpga
