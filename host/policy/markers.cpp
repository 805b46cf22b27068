#include "policy/markers.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "util/error.h"

namespace dpga::policy {

MarkerStyle default_marker_style(int width) {
  MarkerStyle s;
  s.box_half = std::max(3, static_cast<int>(std::lround(width / 21.0)));
  s.thickness = std::max(1, width / 128);
  s.dot_radius = std::max(2, static_cast<int>(std::lround(width / 42.0)));
  return s;
}

std::array<uint8_t, 3> marker_color(int k) {
  static const uint8_t kColors[8][3] = {{255, 0, 0},   {255, 165, 0},   {0, 0, 255},     {255, 0, 255},
                                        {0, 255, 255}, {255, 255, 0},   {255, 255, 255}, {128, 0, 128}};
  const uint8_t* c = kColors[((k % 8) + 8) % 8];
  return {c[0], c[1], c[2]};
}

MarkerKind marker_kind(Variant v) {
  if (v == Variant::kMopBox) return MarkerKind::kBox;
  if (v == Variant::kMopPoint) return MarkerKind::kPoint;
  throw Error("markers: variant '" + variant_name(v) + "' draws no markers");
}

namespace {
// Calls paint(x, y) for every pixel of one marker inside the image.
template <typename Paint>
void for_marker_pixels(double u, double v, int W, int H, MarkerKind kind, const MarkerStyle& s, Paint paint) {
  if (!std::isfinite(u) || !std::isfinite(v)) return;
  if (kind == MarkerKind::kBox) {
    const long cx = std::lround(u), cy = std::lround(v), h = s.box_half, t = std::max(1, s.thickness);
    for (long y = cy - h; y <= cy + h; ++y)
      for (long x = cx - h; x <= cx + h; ++x) {
        if (x < 0 || y < 0 || x >= W || y >= H) continue;
        const bool inner = x > cx - h + t - 1 && x < cx + h - t + 1 && y > cy - h + t - 1 && y < cy + h - t + 1;
        if (!inner) paint(static_cast<int>(x), static_cast<int>(y));
      }
  } else {
    const double r = s.dot_radius;
    const long x0 = static_cast<long>(std::floor(u - r)), x1 = static_cast<long>(std::ceil(u + r));
    const long y0 = static_cast<long>(std::floor(v - r)), y1 = static_cast<long>(std::ceil(v + r));
    for (long y = std::max(0L, y0); y <= std::min<long>(H - 1, y1); ++y)
      for (long x = std::max(0L, x0); x <= std::min<long>(W - 1, x1); ++x)
        if ((x - u) * (x - u) + (y - v) * (y - v) <= r * r) paint(static_cast<int>(x), static_cast<int>(y));
  }
}
}  // namespace

void draw_markers_hwc(uint8_t* rgb, int W, int H, const double* kp, const uint8_t* valid, int K, MarkerKind kind,
                      const MarkerStyle& s) {
  for (int k = 0; k < K; ++k) {
    if (valid && !valid[k]) continue;
    const auto col = marker_color(k);
    for_marker_pixels(kp[2 * k], kp[2 * k + 1], W, H, kind, s, [&](int x, int y) {
      uint8_t* p = rgb + (static_cast<size_t>(y) * W + x) * 3;
      p[0] = col[0];
      p[1] = col[1];
      p[2] = col[2];
    });
  }
}

void draw_markers_chw(float* img, int W, int H, const double* kp, const uint8_t* valid, int K, MarkerKind kind,
                      const MarkerStyle& s) {
  const size_t plane = static_cast<size_t>(W) * H;
  for (int k = 0; k < K; ++k) {
    if (valid && !valid[k]) continue;
    const auto col = marker_color(k);
    float v[3];
    for (int c = 0; c < 3; ++c) v[c] = static_cast<float>(col[c] / 127.5 - 1.0);  // training_data.h's mapping
    for_marker_pixels(kp[2 * k], kp[2 * k + 1], W, H, kind, s, [&](int x, int y) {
      for (int c = 0; c < 3; ++c) img[c * plane + static_cast<size_t>(y) * W + x] = v[c];
    });
  }
}

void apply_markers(Batch& batch, const PolicyConfig& cfg, MarkerKind kind) {
  const int To = cfg.obs_horizon, C = cfg.num_cameras(), K = cfg.attention.keypoints_per_camera;
  const int W = cfg.image_width, H = cfg.image_height;
  const size_t frames = static_cast<size_t>(batch.B) * To * C, img_n = static_cast<size_t>(3) * W * H;
  require(batch.images.size() == frames * img_n, "markers: batch images do not match the config");
  require(batch.keypoints.size() == frames * K * 2 && batch.kp_valid.size() == frames * K,
          "markers: the batch has no keypoints (mop-* needs an annotated dataset)");
  const MarkerStyle style = default_marker_style(W);
  std::vector<double> px(2 * K);
  std::vector<uint8_t> valid(K);
  for (size_t f = 0; f < frames; ++f) {
    for (int k = 0; k < K; ++k) {
      px[2 * k] = unit_to_pixel(batch.keypoints[(f * K + k) * 2], W);
      px[2 * k + 1] = unit_to_pixel(batch.keypoints[(f * K + k) * 2 + 1], H);
      valid[k] = batch.kp_valid[f * K + k] > 0.5f;
    }
    draw_markers_chw(batch.images.data() + f * img_n, W, H, px.data(), valid.data(), K, kind, style);
  }
}

}  // namespace dpga::policy
