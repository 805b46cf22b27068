// Fully connected layers and activation x activation products (attention), int8, int32
// accumulators, output stage per channel (linear) or per tensor (matmul).
#include "dpga/dpga.h"
#include "dot_internal.h"
#include "requant_internal.h"

namespace dpga {
namespace kernels {

void linear_s8(const int8_t* in, int32_t in_zero_point, int32_t batch, int32_t in_features, const int8_t* weights,
               const int32_t* bias, int32_t out_features, const Requant& rq, int8_t* out) {
#if defined(DPGA_KERNELS_SIMD32)
  // Arm DSP path (see conv.cpp): the input row packed once, two outputs at a time.
  if (in_features <= detail::kMaxPairedTaps) {
    int16_t v[detail::kMaxPairedTaps];
    uint32_t pairs[detail::kMaxPairedTaps / 2];
    for (int32_t b = 0; b < batch; ++b) {
      const int8_t* x = in + b * in_features;
      for (int32_t i = 0; i < in_features; ++i) v[i] = static_cast<int16_t>(x[i] - in_zero_point);
      detail::pack_pairs(v, in_features, pairs);
      int32_t o = 0;
      for (; o + 2 <= out_features; o += 2) {
        int32_t a0 = bias != nullptr ? bias[o] : 0, a1 = bias != nullptr ? bias[o + 1] : 0;
        detail::dot2_paired(pairs, v, in_features, weights + o * in_features, weights + (o + 1) * in_features, &a0, &a1);
        out[b * out_features + o] = static_cast<int8_t>(detail::output_stage(a0, rq, o));
        out[b * out_features + o + 1] = static_cast<int8_t>(detail::output_stage(a1, rq, o + 1));
      }
      for (; o < out_features; ++o) {
        const int32_t a = detail::dot_paired(pairs, v, in_features, weights + o * in_features, bias != nullptr ? bias[o] : 0);
        out[b * out_features + o] = static_cast<int8_t>(detail::output_stage(a, rq, o));
      }
    }
    return;
  }
#endif
  for (int32_t b = 0; b < batch; ++b) {
    const int8_t* x = in + b * in_features;
    for (int32_t o = 0; o < out_features; ++o) {
      const int8_t* w = weights + o * in_features;
      const int32_t acc = detail::dot_s8(x, w, in_features, in_zero_point, bias != nullptr ? bias[o] : 0);
      out[b * out_features + o] = static_cast<int8_t>(detail::output_stage(acc, rq, o));
    }
  }
}

void matmul_s8(const int8_t* a, int32_t a_zero_point, const int8_t* b, int32_t b_zero_point, int32_t m, int32_t n,
               int32_t k, const Requant& rq, int8_t* out) {
  for (int32_t i = 0; i < m; ++i) {
    const int8_t* ar = a + i * k;
    for (int32_t j = 0; j < n; ++j) {
      const int8_t* br = b + j * k;
      int32_t acc = 0;
      for (int32_t t = 0; t < k; ++t) acc += (ar[t] - a_zero_point) * (br[t] - b_zero_point);
      out[i * n + j] = static_cast<int8_t>(detail::output_stage(acc, rq, j));
    }
  }
}

}  // namespace kernels
}  // namespace dpga
