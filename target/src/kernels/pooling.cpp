// Max pooling, NHWC int8 (the ResNet stem). Padding taps are ignored; a window with no valid
// tap (impossible for valid dims) would give -128.
#include "dpga/dpga.h"

namespace dpga {
namespace kernels {

void maxpool2d_s8(const int8_t* in, int32_t in_h, int32_t in_w, int32_t c, int32_t k_h, int32_t k_w,
                  int32_t stride_h, int32_t stride_w, int32_t pad_top, int32_t pad_left, int32_t out_h,
                  int32_t out_w, int8_t* out) {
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
