// Max pooling, NHWC int8 (the ResNet stem). Padding taps are ignored; a window with no valid
// tap (impossible for valid dims) would give -128.
#include <string.h>

#include "dpga/dpga.h"
#include "dot_internal.h"  // DPGA_KERNELS_SIMD32

namespace dpga {
namespace kernels {

#if defined(DPGA_KERNELS_SIMD32)
namespace {
// Arm SIMD path for c % 4 == 0: four channels per word, max by SSUB8 (sets the GE flag of each
// byte where v >= m) + SEL (takes v there); the max does not depend on the order of the taps.
constexpr int32_t kMaxPoolWords = 64;  // channels / 4 held per output pixel

// kWords > 0: that many words per pixel as a constant (the running maxima stay in registers);
// 0: c / 4 of them.
template <int32_t kWords>
void maxpool2d_s8_simd(const int8_t* in, int32_t in_h, int32_t in_w, int32_t c, int32_t k_h, int32_t k_w,
                       int32_t stride_h, int32_t stride_w, int32_t pad_top, int32_t pad_left, int32_t out_h,
                       int32_t out_w, int8_t* out) {
  const int32_t words = kWords > 0 ? kWords : c >> 2;
  uint32_t m[kMaxPoolWords];
  for (int32_t oy = 0; oy < out_h; ++oy)
    for (int32_t ox = 0; ox < out_w; ++ox) {
      for (int32_t g = 0; g < words; ++g) m[g] = 0x80808080u;  // -128 in every byte
      for (int32_t ky = 0; ky < k_h; ++ky) {
        const int32_t iy = oy * stride_h - pad_top + ky;
        if (iy < 0 || iy >= in_h) continue;
        for (int32_t kx = 0; kx < k_w; ++kx) {
          const int32_t ix = ox * stride_w - pad_left + kx;
          if (ix < 0 || ix >= in_w) continue;
          const int8_t* px = in + (iy * in_w + ix) * c;
          for (int32_t g = 0; g < words; ++g) {
            uint32_t v, t;
            memcpy(&v, px + 4 * g, 4);
            __asm__("ssub8 %[t], %[v], %[m]\n\tsel %[m], %[v], %[m]" : [m] "+r"(m[g]), [t] "=&r"(t) : [v] "r"(v));
          }
        }
      }
      memcpy(out + (oy * out_w + ox) * c, m, static_cast<size_t>(c));
    }
}
}  // namespace
#endif

void maxpool2d_s8(const int8_t* in, int32_t in_h, int32_t in_w, int32_t c, int32_t k_h, int32_t k_w,
                  int32_t stride_h, int32_t stride_w, int32_t pad_top, int32_t pad_left, int32_t out_h,
                  int32_t out_w, int8_t* out) {
#if defined(DPGA_KERNELS_SIMD32)
  if (c == 16) {  // the m7 stem's width
    maxpool2d_s8_simd<4>(in, in_h, in_w, c, k_h, k_w, stride_h, stride_w, pad_top, pad_left, out_h, out_w, out);
    return;
  }
  if (c % 4 == 0 && c / 4 <= kMaxPoolWords) {
    maxpool2d_s8_simd<0>(in, in_h, in_w, c, k_h, k_w, stride_h, stride_w, pad_top, pad_left, out_h, out_w, out);
    return;
  }
#endif
  for (int32_t oy = 0; oy < out_h; ++oy)
    for (int32_t ox = 0; ox < out_w; ++ox)
      for (int32_t ch = 0; ch < c; ++ch) {
        int32_t m = -128;
        for (int32_t ky = 0; ky < k_h; ++ky) {
          const int32_t iy = oy * stride_h - pad_top + ky;
          if (iy < 0 || iy >= in_h) continue;
          for (int32_t kx = 0; kx < k_w; ++kx) {
            const int32_t ix = ox * stride_w - pad_left + kx;
            if (ix < 0 || ix >= in_w) continue;
            const int32_t v = in[(iy * in_w + ix) * c + ch];
            if (v > m) m = v;
          }
        }
        out[(oy * out_w + ox) * c + ch] = static_cast<int8_t>(m);
      }
}

}  // namespace kernels
}  // namespace dpga
