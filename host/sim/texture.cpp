// Table textures: green base, fixed grain, optional seeded colourful square patches.
#include "sim/texture.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "sim/mesh.h"
#include "util/error.h"

namespace dpga::sim {
namespace {

// The grain is part of the table's look, not of the world: one fixed seed for every texture.
constexpr uint64_t kGrainSeed = 0x6772A1D7AB1E5EEDull;

// Value in [-1, 1) hashed from a lattice point and a salt.
double lattice_value(int64_t ix, int64_t iy, uint64_t salt) {
  uint64_t s = salt ^ (static_cast<uint64_t>(ix) * 0xD6E8FEB86659FD93ull) ^
               (static_cast<uint64_t>(iy) * 0xA0761D6478BD642Full);
  return 2.0 * uniform01(s) - 1.0;
}

// Smooth value noise with lattice spacing `cell` texels, in [-1, 1].
double value_noise(double x, double y, double cell, uint64_t salt) {
  const double gx = x / cell, gy = y / cell;
  const double fx0 = std::floor(gx), fy0 = std::floor(gy);
  const int64_t ix = static_cast<int64_t>(fx0), iy = static_cast<int64_t>(fy0);
  double fx = gx - fx0, fy = gy - fy0;
  fx = fx * fx * (3 - 2 * fx);  // smoothstep
  fy = fy * fy * (3 - 2 * fy);
  const double a = lattice_value(ix, iy, salt), b = lattice_value(ix + 1, iy, salt);
  const double c = lattice_value(ix, iy + 1, salt), d = lattice_value(ix + 1, iy + 1, salt);
  return (a + (b - a) * fx) * (1 - fy) + (c + (d - c) * fx) * fy;
}

// HSV (all in [0, 1]) to RGB in [0, 255].
void hsv_to_rgb(double h, double s, double v, double rgb[3]) {
  const double h6 = h * 6.0;
  const double i = std::floor(h6);
  const double f = h6 - i;
  const double p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
  double r, g, b;
  switch (static_cast<int>(i) % 6) {
    case 0: r = v; g = t; b = p; break;
    case 1: r = q; g = v; b = p; break;
    case 2: r = p; g = v; b = t; break;
    case 3: r = p; g = q; b = v; break;
    case 4: r = t; g = p; b = v; break;
    default: r = v; g = p; b = q; break;
  }
  rgb[0] = 255 * r;
  rgb[1] = 255 * g;
  rgb[2] = 255 * b;
}

uint8_t to_byte(double v) {
  const double r = std::floor(v + 0.5);
  return static_cast<uint8_t>(r < 0 ? 0 : (r > 255 ? 255 : r));
}

}  // namespace

Texture make_table_texture(bool patches, uint64_t seed, int texels_w, int texels_h,
                           const TablePatchOptions& opt) {
  require(texels_w >= 1 && texels_h >= 1 && texels_w <= 8192 && texels_h <= 8192,
          "table texture size must be 1..8192 texels per side, got " + std::to_string(texels_w) + "x" +
              std::to_string(texels_h));
  require(opt.count >= 0 && opt.count <= 1000, "table texture: patch count must be 0..1000");
  require(opt.min_side > 0 && opt.min_side <= opt.max_side && opt.max_side <= 1.0,
          "table texture: patch sides must satisfy 0 < min_side <= max_side <= 1");
  const int w = texels_w, h = texels_h;
  std::vector<double> img(static_cast<size_t>(w) * h * 3);
  for (size_t i = 0; i < img.size(); i += 3)
    for (int c = 0; c < 3; ++c) img[i + c] = kTableGreen[c];

  if (patches) {
    uint64_t rng = seed ^ 0x5A7C4E5D1A6B3F29ull;
    constexpr double kPi = 3.141592653589793;
    constexpr int kSub = 4;  // 4x4 coverage samples per texel: anti-aliased patch edges
    for (int k = 0; k < opt.count; ++k) {
      const double cx = uniform01(rng) * w, cy = uniform01(rng) * h;
      const double side = (opt.min_side + uniform01(rng) * (opt.max_side - opt.min_side)) * w;
      const double angle = uniform01(rng) * 0.5 * kPi;
      // Saturated hue that skips the table's green band [0.2, 0.45).
      double hue = uniform01(rng) * 0.75;
      if (hue >= 0.2) hue += 0.25;
      const double sat = 0.65 + 0.35 * uniform01(rng), val = 0.7 + 0.3 * uniform01(rng);
      double col[3];
      hsv_to_rgb(hue, sat, val, col);
      double sa, ca;
      det_sincos(angle, sa, ca);
      const double half = 0.5 * side, reach = half * 1.4142135623730951 + 1;
      const int x0 = std::max(0, static_cast<int>(std::floor(cx - reach)));
      const int x1 = std::min(w - 1, static_cast<int>(std::floor(cx + reach)));
      const int y0 = std::max(0, static_cast<int>(std::floor(cy - reach)));
      const int y1 = std::min(h - 1, static_cast<int>(std::floor(cy + reach)));
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) {
          int inside = 0;
          for (int sy = 0; sy < kSub; ++sy)
            for (int sx = 0; sx < kSub; ++sx) {
              const double dx = x + (sx + 0.5) / kSub - cx, dy = y + (sy + 0.5) / kSub - cy;
              const double lx = ca * dx + sa * dy, ly = ca * dy - sa * dx;
              inside += (std::fabs(lx) <= half && std::fabs(ly) <= half);
            }
          if (!inside) continue;
          const double a = static_cast<double>(inside) / (kSub * kSub);
          double* px = &img[(static_cast<size_t>(y) * w + x) * 3];
          for (int c = 0; c < 3; ++c) px[c] = px[c] * (1 - a) + col[c] * a;
        }
    }
  }

  // Grain: coarse and fine value noise plus per-texel noise, as a brightness factor (a few
  // percent), scaled with the texture width so that it looks the same at any resolution.
  const double coarse = std::max(2.0, w / 40.0), fine = std::max(1.0, w / 160.0);
  Texture t;
  t.width = w;
  t.height = h;
  t.rgb.resize(img.size());
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      uint64_t s = kGrainSeed ^ (static_cast<uint64_t>(y) * 0x9E3779B97F4A7C15ull + static_cast<uint64_t>(x));
      const double n = 0.05 * value_noise(x, y, coarse, kGrainSeed) +
                       0.03 * value_noise(x, y, fine, kGrainSeed + 1) + 0.02 * (2 * uniform01(s) - 1);
      const size_t i = (static_cast<size_t>(y) * w + x) * 3;
      for (int c = 0; c < 3; ++c) t.rgb[i + c] = to_byte(img[i + c] * (1 + n));
    }
  return t;
}

}  // namespace dpga::sim
