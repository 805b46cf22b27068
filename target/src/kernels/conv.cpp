// Convolutions: conv2d (NHWC), conv1d (as a 1-row conv2d) and transposed conv1d, int8 in/out,
// int8 per-channel weights, int32 accumulators. Reference loops: one multiply-accumulate per
// (output, tap, input channel); padding taps are skipped, which equals reading the input zero
// point because (zp - zp) * w = 0.
#include <string.h>

#include "dpga/dpga.h"
#include "dot_internal.h"
#include "requant_internal.h"

namespace dpga {
namespace kernels {

#if defined(DPGA_KERNELS_SIMD32)
namespace {
// Arm DSP path: the patches of two outputs (all taps, zero point subtracted, 0 for padding) are
// gathered as int16 and packed in SMLAD pairs, then every weight word serves both outputs, two
// channels at a time (CMSIS-NN's 2x2 scheme); an odd last output goes four channels at a time.
// Same integer sums as the reference loop below.
// Gathers the patch of output (oy, ox): taps in weight order, zero point subtracted, 0 for padding.
void gather_patch(const int8_t* in, int32_t in_zero_point, const Conv2dDims& d, int32_t oy, int32_t ox,
                  int16_t* patch) {
  const int32_t iy0 = oy * d.stride_h - d.pad_top, ix0 = ox * d.stride_w - d.pad_left;
  int16_t* p = patch;
  for (int32_t ky = 0; ky < d.k_h; ++ky) {
    const int32_t iy = iy0 + ky;
    for (int32_t kx = 0; kx < d.k_w; ++kx, p += d.in_c) {
      const int32_t ix = ix0 + kx;
      if (iy < 0 || iy >= d.in_h || ix < 0 || ix >= d.in_w) {
        for (int32_t ic = 0; ic < d.in_c; ++ic) p[ic] = 0;
      } else {
        const int8_t* x = in + (iy * d.in_w + ix) * d.in_c;
        for (int32_t ic = 0; ic < d.in_c; ++ic) p[ic] = static_cast<int16_t>(x[ic] - in_zero_point);
      }
    }
  }
}

// One output position, all channels (the odd last position of a row pair).
void conv2d_one_output(const Conv2dDims& d, const int16_t* patch, const uint32_t* pairs, int32_t taps,
                       const int8_t* weights, const int32_t* bias, const Requant& rq, int8_t* o) {
  int32_t oc = 0;
  for (; oc + 4 <= d.out_c; oc += 4) {
    int32_t acc[4];
    for (int32_t j = 0; j < 4; ++j) acc[j] = bias != nullptr ? bias[oc + j] : 0;
    detail::dot4_paired(pairs, patch, taps, weights + oc * taps, taps, acc);
    for (int32_t j = 0; j < 4; ++j) o[oc + j] = static_cast<int8_t>(detail::output_stage(acc[j], rq, oc + j));
  }
  for (; oc < d.out_c; ++oc) {
    const int32_t a = detail::dot_paired(pairs, patch, taps, weights + oc * taps, bias != nullptr ? bias[oc] : 0);
    o[oc] = static_cast<int8_t>(detail::output_stage(a, rq, oc));
  }
}

void conv2d_s8_paired(const int8_t* in, int32_t in_zero_point, const Conv2dDims& d, const int8_t* weights,
                      const int32_t* bias, const Requant& rq, int8_t* out) {
  const int32_t taps = d.k_h * d.k_w * d.in_c;
  int16_t patch_a[detail::kMaxPairedTaps], patch_b[detail::kMaxPairedTaps];
  uint32_t pairs_ab[detail::kMaxPairedTaps];
  const int32_t outputs = d.out_h * d.out_w;
  int32_t pos = 0;
  for (; pos + 2 <= outputs; pos += 2) {  // two output positions share every weight load
    gather_patch(in, in_zero_point, d, pos / d.out_w, pos % d.out_w, patch_a);
    gather_patch(in, in_zero_point, d, (pos + 1) / d.out_w, (pos + 1) % d.out_w, patch_b);
    detail::pack_pairs_interleaved(patch_a, patch_b, taps, pairs_ab);
    int8_t* oa = out + pos * d.out_c;
    int8_t* ob = oa + d.out_c;
    int32_t oc = 0;
    for (; oc + 2 <= d.out_c; oc += 2) {
      int32_t acc[4];
      acc[0] = acc[2] = bias != nullptr ? bias[oc] : 0;
      acc[1] = acc[3] = bias != nullptr ? bias[oc + 1] : 0;
      detail::dot2x2_paired(pairs_ab, patch_a, patch_b, taps, weights + oc * taps, taps, acc);
      oa[oc] = static_cast<int8_t>(detail::output_stage(acc[0], rq, oc));
      oa[oc + 1] = static_cast<int8_t>(detail::output_stage(acc[1], rq, oc + 1));
      ob[oc] = static_cast<int8_t>(detail::output_stage(acc[2], rq, oc));
      ob[oc + 1] = static_cast<int8_t>(detail::output_stage(acc[3], rq, oc + 1));
    }
    for (; oc < d.out_c; ++oc) {  // odd last channel: plain loops over the int16 patches
      const int32_t b0 = bias != nullptr ? bias[oc] : 0;
      int32_t sa = b0, sb = b0;
      const int8_t* w = weights + oc * taps;
      for (int32_t i = 0; i < taps; ++i) {
        sa += patch_a[i] * w[i];
        sb += patch_b[i] * w[i];
      }
      oa[oc] = static_cast<int8_t>(detail::output_stage(sa, rq, oc));
      ob[oc] = static_cast<int8_t>(detail::output_stage(sb, rq, oc));
    }
  }
  if (pos < outputs) {
    gather_patch(in, in_zero_point, d, pos / d.out_w, pos % d.out_w, patch_a);
    detail::pack_pairs(patch_a, taps, pairs_ab);
    conv2d_one_output(d, patch_a, pairs_ab, taps, weights, bias, rq, out + pos * d.out_c);
  }
}

// in_c % 4 == 0 (every m7 layer but the stem): each group of 4 taps is 4 channels of one pixel,
// so the patches go straight from the input words into interleaved SMLAD pairs (no int16 patch,
// no packing pass), and taps that are padding for both outputs of a pair are not computed at all:
// kernel rows outside the image for both, and for 1-row kernels (conv1d) also the columns.
constexpr int32_t kMaxC4Taps = 1280;  // the largest m7 U-Net conv: 256 channels x 5 taps

// Writes one output's words of the interleaved layout ({x02, x13} at dst[4g], dst[4g + 1]) for
// `groups` groups of 4 channels of the pixel at px, or zeros where px is null (padding).
inline void pixel_pairs(const int8_t* px, uint32_t zp_pair, int32_t groups, uint32_t* dst) {
  if (px == nullptr) {
    for (int32_t g = 0; g < groups; ++g, dst += 4) dst[0] = dst[1] = 0;
    return;
  }
  for (int32_t g = 0; g < groups; ++g, dst += 4, px += 4) {
    uint32_t v;
    memcpy(&v, px, 4);
    dst[0] = __ssub16(__sxtb16(v), zp_pair);
    dst[1] = __ssub16(detail::sxtb16_ror8(v), zp_pair);
  }
}

// Valid kernel range [lo, hi) of one output along one axis.
inline void valid_taps(int32_t o, int32_t stride, int32_t pad, int32_t k, int32_t in_size, int32_t* lo, int32_t* hi) {
  const int32_t i0 = o * stride - pad;
  *lo = i0 < 0 ? -i0 : 0;
  *hi = i0 + k > in_size ? in_size - i0 : k;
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
};

void conv2d_s8_c4(const int8_t* in, int32_t in_zero_point, const Conv2dDims& d, const int8_t* weights,
                  const int32_t* bias, const Requant& rq, int8_t* out) {
  uint32_t ab[kMaxC4Taps];  // two outputs' pairs: taps words
  const OutStage os(rq);
  const uint32_t zp_pair = (static_cast<uint32_t>(in_zero_point) & 0xFFFFu) | (static_cast<uint32_t>(in_zero_point) << 16);
  const int32_t groups_per_pixel = d.in_c >> 2, w_taps = d.k_h * d.k_w * d.in_c;
  const int32_t outputs = d.out_h * d.out_w;
  for (int32_t pos = 0; pos < outputs; pos += 2) {
    const bool single = pos + 1 == outputs;  // odd last output: computed as a pair with itself
    const int32_t oya = pos / d.out_w, oxa = pos % d.out_w;
    const int32_t oyb = single ? oya : (pos + 1) / d.out_w, oxb = single ? oxa : (pos + 1) % d.out_w;
    int32_t ya_lo, ya_hi, yb_lo, yb_hi;
    valid_taps(oya, d.stride_h, d.pad_top, d.k_h, d.in_h, &ya_lo, &ya_hi);
    valid_taps(oyb, d.stride_h, d.pad_top, d.k_h, d.in_h, &yb_lo, &yb_hi);
    const int32_t ky0 = ya_lo < yb_lo ? ya_lo : yb_lo, ky1 = ya_hi > yb_hi ? ya_hi : yb_hi;
    int32_t kx0 = 0, kx1 = d.k_w;
    if (d.k_h == 1) {  // one kernel row: trimmed columns keep the weights contiguous
      int32_t xa_lo, xa_hi, xb_lo, xb_hi;
      valid_taps(oxa, d.stride_w, d.pad_left, d.k_w, d.in_w, &xa_lo, &xa_hi);
      valid_taps(oxb, d.stride_w, d.pad_left, d.k_w, d.in_w, &xb_lo, &xb_hi);
      kx0 = xa_lo < xb_lo ? xa_lo : xb_lo;
      kx1 = xa_hi > xb_hi ? xa_hi : xb_hi;
    }
    int32_t groups = 0;
    for (int32_t ky = ky0; ky < ky1; ++ky)
      for (int32_t kx = kx0; kx < kx1; ++kx) {
        const int32_t iya = oya * d.stride_h - d.pad_top + ky, ixa = oxa * d.stride_w - d.pad_left + kx;
        const int32_t iyb = oyb * d.stride_h - d.pad_top + ky, ixb = oxb * d.stride_w - d.pad_left + kx;
        const bool ina = iya >= 0 && iya < d.in_h && ixa >= 0 && ixa < d.in_w;
        const bool inb = iyb >= 0 && iyb < d.in_h && ixb >= 0 && ixb < d.in_w;
        uint32_t* dst = ab + 4 * groups;
        pixel_pairs(ina ? in + (iya * d.in_w + ixa) * d.in_c : nullptr, zp_pair, groups_per_pixel, dst);
        pixel_pairs(inb ? in + (iyb * d.in_w + ixb) * d.in_c : nullptr, zp_pair, groups_per_pixel, dst + 2);
        groups += groups_per_pixel;
      }
    const int8_t* w0 = weights + (ky0 * d.k_w + kx0) * d.in_c;
    int8_t* oa = out + pos * d.out_c;
    int8_t* ob = oa + d.out_c;
    int32_t oc = 0;
    for (; oc + 2 <= d.out_c; oc += 2) {
      int32_t acc[4];
      acc[0] = acc[2] = bias != nullptr ? bias[oc] : 0;
      acc[1] = acc[3] = bias != nullptr ? bias[oc + 1] : 0;
      detail::dot2x2_groups(ab, groups, w0 + oc * w_taps, w_taps, acc);
      const detail::Rescale r0 = os.rescale_of(oc), r1 = os.rescale_of(oc + 1);
      oa[oc] = os.s8(acc[0], r0);
      oa[oc + 1] = os.s8(acc[1], r1);
      if (!single) {
        ob[oc] = os.s8(acc[2], r0);
        ob[oc + 1] = os.s8(acc[3], r1);
      }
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
  if (d.k_h * d.k_w * d.in_c <= detail::kMaxPairedTaps) {
    conv2d_s8_paired(in, in_zero_point, d, weights, bias, rq, out);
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

void conv1d_s16_s8(const int16_t* in, int32_t in_len, int32_t in_c, const int8_t* weights, const int64_t* bias,
                   int32_t out_len, int32_t out_c, int32_t k, int32_t stride, int32_t pad, const Requant& rq,
                   int8_t* out) {
  for (int32_t t = 0; t < out_len; ++t) {
    const int32_t i0 = t * stride - pad;
    const int32_t j_lo = i0 < 0 ? -i0 : 0;
    const int32_t j_hi = i0 + k > in_len ? in_len - i0 : k;
    for (int32_t oc = 0; oc < out_c; ++oc) {
      int64_t acc = bias != nullptr ? bias[oc] : 0;
      for (int32_t j = j_lo; j < j_hi; ++j) {
        const int16_t* x = in + (i0 + j) * in_c;
        const int8_t* w = weights + (oc * k + j) * in_c;
        int32_t row = 0;  // in_c * 32767 * 127 < 2^31 for in_c <= 512
        for (int32_t c = 0; c < in_c; ++c) row += x[c] * w[c];
        acc += row;
      }
      out[t * out_c + oc] = static_cast<int8_t>(detail::output_stage64(acc, rq, oc));
    }
  }
}

void conv_transpose1d_s8(const int8_t* in, int32_t in_zero_point, int32_t in_len, int32_t in_c,
                         const int8_t* weights, const int32_t* bias, int32_t out_len, int32_t out_c, int32_t k,
                         int32_t stride, int32_t pad, const Requant& rq, int32_t* scratch, int8_t* out) {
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
