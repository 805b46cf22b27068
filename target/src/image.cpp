// Image helpers shared by the tracker and the encoder input: RGB -> gray (BT.601, OpenCV's
// integer weights) and one 8-bit pyramid step identical to cv::pyrDown.
#include <string.h>

#include "dpga/dpga.h"

namespace dpga {
namespace {

// BORDER_REFLECT_101 (gfedcb|abcdefgh|gfedcba) for any overhang; n >= 1.
inline int32_t reflect101(int32_t i, int32_t n) {
  if (n == 1) return 0;
  while (i < 0 || i >= n) {
    if (i < 0) i = -i;
    if (i >= n) i = 2 * n - 2 - i;
  }
  return i;
}

}  // namespace

Status rgb_to_gray(const uint8_t* rgb, int32_t width, int32_t height, int32_t rgb_stride,
                   uint8_t* gray, int32_t gray_stride) {
  if (rgb == nullptr || gray == nullptr) return kErrNullPointer;
  if (width <= 0 || height <= 0 || rgb_stride < 3 * width || gray_stride < width) return kErrInvalidArgument;
  for (int32_t y = 0; y < height; ++y) {
    const uint8_t* s = rgb + static_cast<ptrdiff_t>(y) * rgb_stride;
    uint8_t* d = gray + static_cast<ptrdiff_t>(y) * gray_stride;
    for (int32_t x = 0; x < width; ++x, s += 3)
      d[x] = static_cast<uint8_t>((9798u * s[0] + 19235u * s[1] + 3735u * s[2] + 16384u) >> 15);
  }
  return kOk;
}

Status pyr_down_u8(const uint8_t* src, int32_t src_width, int32_t src_height, int32_t src_stride,
                   uint8_t* dst, int32_t dst_stride, uint16_t* row_scratch) {
  if (src == nullptr || dst == nullptr || row_scratch == nullptr) return kErrNullPointer;
  if (src_width <= 0 || src_height <= 0 || src_stride < src_width) return kErrInvalidArgument;
  const int32_t dst_width = (src_width + 1) / 2, dst_height = (src_height + 1) / 2;
  if (dst_stride < dst_width) return kErrInvalidArgument;
  for (int32_t y = 0; y < dst_height; ++y) {
    // Vertical 1-4-6-4-1 over source rows 2y-2 .. 2y+2 (reflected), max 16 * 255 fits uint16.
    const uint8_t* r[5];
    for (int32_t k = 0; k < 5; ++k)
      r[k] = src + static_cast<ptrdiff_t>(reflect101(2 * y + k - 2, src_height)) * src_stride;
    for (int32_t x = 0; x < src_width; ++x)
      row_scratch[x] = static_cast<uint16_t>(r[0][x] + 4 * r[1][x] + 6 * r[2][x] + 4 * r[3][x] + r[4][x]);
    uint8_t* d = dst + static_cast<ptrdiff_t>(y) * dst_stride;
    for (int32_t x = 0; x < dst_width; ++x) {
      const int32_t c = 2 * x;
      uint32_t sum;
      if (c >= 2 && c + 2 < src_width) {
        const uint16_t* t = row_scratch + c;
        sum = t[-2] + 4u * t[-1] + 6u * t[0] + 4u * t[1] + t[2];
      } else {
        sum = row_scratch[reflect101(c - 2, src_width)] + 4u * row_scratch[reflect101(c - 1, src_width)] +
              6u * row_scratch[c] + 4u * row_scratch[reflect101(c + 1, src_width)] +
              row_scratch[reflect101(c + 2, src_width)];
      }
      d[x] = static_cast<uint8_t>((sum + 128u) >> 8);
    }
  }
  return kOk;
}

}  // namespace dpga
