// Fully connected layers and activation x activation products (attention), int8, int32
// accumulators, output stage per channel (linear) or per tensor (matmul).
#include <string.h>

#include "dpga/dpga.h"
#include "dot_internal.h"
#include "requant_internal.h"

namespace dpga {
namespace kernels {

void linear_s8(const int8_t* in, int32_t in_zero_point, int32_t batch, int32_t in_features, const int8_t* weights,
               const int32_t* bias, int32_t out_features, const Requant& rq, int8_t* out) {
#if defined(DPGA_KERNELS_SIMD32)
  // Arm DSP path: a linear layer is a 1x1 convolution over `batch` positions (weights [out][in]
  // are [out_c][1][1][in_c]), so it takes conv2d_s8's 2 rows x 2 outputs SMLAD paths.
  const Conv2dDims d{1, batch, in_features, 1, batch, out_features, 1, 1, 1, 1, 0, 0};
  conv2d_s8(in, in_zero_point, d, weights, bias, rq, out);
#else
  for (int32_t b = 0; b < batch; ++b) {
    const int8_t* x = in + b * in_features;
    for (int32_t o = 0; o < out_features; ++o) {
      const int8_t* w = weights + o * in_features;
      const int32_t acc = detail::dot_s8(x, w, in_features, in_zero_point, bias != nullptr ? bias[o] : 0);
      out[b * out_features + o] = static_cast<int8_t>(detail::output_stage(acc, rq, o));
    }
  }
#endif
}

void matmul_s8(const int8_t* a, int32_t a_zero_point, const int8_t* b, int32_t b_zero_point, int32_t m, int32_t n,
               int32_t k, const Requant& rq, int8_t* out) {
#if defined(DPGA_KERNELS_SIMD32)
  // Arm DSP path (attention scores, k = head_dim): both operands as SMLAD pairs with their zero
  // points subtracted, B packed once for all rows of A; the same integer sums.
  constexpr int32_t kMaxPackedB = 1024, kMaxPackedA = 128;  // words
  if (k % 4 == 0 && n * (k / 2) <= kMaxPackedB && k / 2 <= kMaxPackedA) {
    const uint32_t za = (static_cast<uint32_t>(a_zero_point) & 0xFFFFu) | (static_cast<uint32_t>(a_zero_point) << 16);
    const uint32_t zb = (static_cast<uint32_t>(b_zero_point) & 0xFFFFu) | (static_cast<uint32_t>(b_zero_point) << 16);
    uint32_t bp[kMaxPackedB], ap[kMaxPackedA];
    const int32_t words = k / 2;
    // One rescale for the tensor (channel_stride 0, the attention scores) where |acc| <= k (128 +
    // |za|) (128 + |zb|) stays below 2^30: rescale_fast.
    const uint64_t a_max = 128u + static_cast<uint64_t>(a_zero_point < 0 ? -static_cast<int64_t>(a_zero_point) : a_zero_point);
    const uint64_t b_max = 128u + static_cast<uint64_t>(b_zero_point < 0 ? -static_cast<int64_t>(b_zero_point) : b_zero_point);
    const bool fast = rq.channel_stride == 0 && detail::fast_scale_applies(rq.multiplier[0], rq.shift[0]) &&
                      static_cast<uint64_t>(k) * a_max * b_max <= detail::kFastScaleBound;
    const detail::FastScale f = fast ? detail::make_fast_scale(rq.multiplier[0], rq.shift[0]) : detail::FastScale{0, 0, 0};
    const int32_t zp = rq.out_zero_point, lo = rq.act_min, hi = rq.act_max;
    for (int32_t j = 0; j < n; ++j)
      for (int32_t g = 0; g < k / 4; ++g) {
        uint32_t v;
        memcpy(&v, b + j * k + 4 * g, 4);
        bp[j * words + 2 * g] = __ssub16(__sxtb16(v), zb);
        bp[j * words + 2 * g + 1] = __ssub16(detail::sxtb16_ror8(v), zb);
      }
    for (int32_t i = 0; i < m; ++i) {
      for (int32_t g = 0; g < k / 4; ++g) {
        uint32_t v;
        memcpy(&v, a + i * k + 4 * g, 4);
        ap[2 * g] = __ssub16(__sxtb16(v), za);
        ap[2 * g + 1] = __ssub16(detail::sxtb16_ror8(v), za);
      }
      const uint32_t* q = bp;
      if (fast) {
        for (int32_t j = 0; j < n; ++j, q += words) {
          int32_t acc = 0;
          for (int32_t w = 0; w < words; ++w) acc = __smlad(ap[w], q[w], acc);
          out[i * n + j] = static_cast<int8_t>(detail::add_zero_point_clamp(detail::rescale_fast(f, acc), zp, lo, hi));
        }
        continue;
      }
      for (int32_t j = 0; j < n; ++j, q += words) {
        int32_t acc = 0;
        for (int32_t w = 0; w < words; ++w) acc = __smlad(ap[w], q[w], acc);
        out[i * n + j] = static_cast<int8_t>(detail::output_stage(acc, rq, j));
      }
    }
    return;
  }
#endif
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
