// Convolutions: conv2d (NHWC), conv1d (as a 1-row conv2d) and transposed conv1d, int8 in/out,
// int8 per-channel weights, int32 accumulators. Reference loops: one multiply-accumulate per
// (output, tap, input channel); padding taps are skipped, which equals reading the input zero
// point because (zp - zp) * w = 0.
#include "dpga/dpga.h"
#include "requant_internal.h"

namespace dpga {
namespace kernels {

void conv2d_s8(const int8_t* in, int32_t in_zero_point, const Conv2dDims& d, const int8_t* weights,
               const int32_t* bias, const Requant& rq, int8_t* out) {
  for (int32_t oy = 0; oy < d.out_h; ++oy) {
    for (int32_t ox = 0; ox < d.out_w; ++ox) {
      const int32_t iy0 = oy * d.stride_h - d.pad_top, ix0 = ox * d.stride_w - d.pad_left;
      int8_t* o = out + (oy * d.out_w + ox) * d.out_c;
      for (int32_t oc = 0; oc < d.out_c; ++oc) {
        int32_t acc = bias != nullptr ? bias[oc] : 0;
        const int8_t* wk = weights + oc * d.k_h * d.k_w * d.in_c;
        for (int32_t ky = 0; ky < d.k_h; ++ky) {
          const int32_t iy = iy0 + ky;
          if (iy < 0 || iy >= d.in_h) continue;
          for (int32_t kx = 0; kx < d.k_w; ++kx) {
            const int32_t ix = ix0 + kx;
            if (ix < 0 || ix >= d.in_w) continue;
            const int8_t* x = in + (iy * d.in_w + ix) * d.in_c;
            const int8_t* w = wk + (ky * d.k_w + kx) * d.in_c;
            for (int32_t ic = 0; ic < d.in_c; ++ic) acc += (x[ic] - in_zero_point) * w[ic];
          }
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
        int32_t sum = 0;
        for (int32_t ic = 0; ic < in_c; ++ic) sum += (x[ic] - in_zero_point) * w[ic];
        acc[oc] += sum;
      }
    }
  }
  for (int32_t t = 0; t < out_len; ++t)
    for (int32_t oc = 0; oc < out_c; ++oc)
      out[t * out_c + oc] = static_cast<int8_t>(detail::output_stage(scratch[t * out_c + oc], rq, oc));
}

}  // namespace kernels
}  // namespace dpga
