// MOP marker overlay (mop-box / mop-point) in integer arithmetic: the same pixels as
// host/policy/markers.cpp's draw_markers_hwc for positions given in Q16 pixels (tested against it
// in tests/host/quant/test_dp_format.cpp). Box: square outline around the rounded centre; point:
// the pixels whose centre lies within the radius, decided exactly in int64.
#include "dpga/dpga.h"

namespace dpga {

namespace {

// lround(v / 2^16): half away from zero.
int64_t round_q16(int64_t v) { return v >= 0 ? (v + 32768) >> 16 : -((-v + 32768) >> 16); }
// floor(v / 2^16) without shifting a negative value.
int64_t floor_q16(int64_t v) { return v >= 0 ? v >> 16 : -((-v + 65535) >> 16); }

const uint8_t kColors[8][3] = {{255, 0, 0},   {255, 165, 0},   {0, 0, 255},     {255, 0, 255},
                               {0, 255, 255}, {255, 255, 0},   {255, 255, 255}, {128, 0, 128}};

void paint(uint8_t* rgb, int32_t width, int64_t x, int64_t y, const uint8_t* col) {
  uint8_t* p = rgb + (size_t(y) * size_t(width) + size_t(x)) * 3u;
  p[0] = col[0];
  p[1] = col[1];
  p[2] = col[2];
}

}  // namespace

MarkerStyle marker_default_style(int32_t width) {
  MarkerStyle s;
  const int32_t w = width < 0 ? 0 : width;
  s.box_half = (2 * w + 21) / 42;  // lround(w / 21)
  if (s.box_half < 3) s.box_half = 3;
  s.thickness = w / 128 < 1 ? 1 : w / 128;
  s.dot_radius = (w + 21) / 42;  // lround(w / 42)
  if (s.dot_radius < 2) s.dot_radius = 2;
  return s;
}

Status draw_markers_u8(uint8_t* rgb, int32_t width, int32_t height, const TrackPoint* px, const int32_t* on,
                       int32_t count, MarkerKind kind, const MarkerStyle& style) {
  if (rgb == nullptr || (count > 0 && px == nullptr)) return kErrNullPointer;
  if (width < 1 || height < 1 || count < 0 || style.box_half < 0 || style.box_half > 1024 || style.dot_radius < 0 ||
      style.dot_radius > 1024 || (kind != kMarkerBox && kind != kMarkerPoint))
    return kErrInvalidArgument;
  for (int32_t k = 0; k < count; ++k) {
    if (on != nullptr && on[k] == 0) continue;
    const uint8_t* col = kColors[k % 8];
    const int64_t u = px[k].x, v = px[k].y;
    if (kind == kMarkerBox) {
      const int64_t cx = round_q16(u), cy = round_q16(v), h = style.box_half;
      const int64_t t = style.thickness < 1 ? 1 : style.thickness;
      for (int64_t y = cy - h; y <= cy + h; ++y)
        for (int64_t x = cx - h; x <= cx + h; ++x) {
          if (x < 0 || y < 0 || x >= width || y >= height) continue;
          const bool inner = x > cx - h + t - 1 && x < cx + h - t + 1 && y > cy - h + t - 1 && y < cy + h - t + 1;
          if (!inner) paint(rgb, width, x, y, col);
        }
    } else {
      // (x - u)^2 + (y - v)^2 <= r^2 in Q16: |x 2^16 - u| <= (r + 2) 2^16 inside the loop, so the
      // squares stay far below 2^63.
      const int64_t r = style.dot_radius, rr = (r << 16) * (r << 16);
      const int64_t fx = floor_q16(u), fy = floor_q16(v);
      const int64_t x0 = fx - r - 1 < 0 ? 0 : fx - r - 1, x1 = fx + r + 1 > width - 1 ? width - 1 : fx + r + 1;
      const int64_t y0 = fy - r - 1 < 0 ? 0 : fy - r - 1, y1 = fy + r + 1 > height - 1 ? height - 1 : fy + r + 1;
      for (int64_t y = y0; y <= y1; ++y)
        for (int64_t x = x0; x <= x1; ++x) {
          const int64_t dx = (x << 16) - u, dy = (y << 16) - v;
          if (dx * dx + dy * dy <= rr) paint(rgb, width, x, y, col);
        }
    }
  }
  return kOk;
}

}  // namespace dpga
