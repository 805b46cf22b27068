#include "quant/int_tracker.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "util/error.h"

// Every formula below is docs/fixed-point.md §5 / §6; comments name the OpenCV step each one
// replaces (calcOpticalFlowPyrLK, LKTrackerInvoker) where that explains a choice.
namespace dpga::quant {
namespace {

constexpr int64_t kQ16One = int64_t{1} << 16;
constexpr int64_t kPointClamp = int64_t{1} << 29;  // 8192 px: inputs and guesses, so any input is defined
constexpr int64_t kDeltaClamp = int64_t{1} << 27;  // 2048 px: largest step magnitude
constexpr int64_t kOscillation = 655;              // OpenCV's fixed 0.01 px oscillation test

int reflect101(int i, int n) {
  if (n == 1) return 0;
  while (i < 0 || i >= n) i = i < 0 ? -i : 2 * n - 2 - i;
  return i;
}

int bit_length(uint64_t x) {
  int n = 0;
  for (; x != 0; x >>= 1) ++n;
  return n;
}

// floor(sqrt(x)), exact: a float estimate corrected by integer steps.
uint64_t isqrt(uint64_t x) {
  uint64_t r = static_cast<uint64_t>(std::sqrt(static_cast<long double>(x)));
  while (r > 0 && r * r > x) --r;
  while ((r + 1) * (r + 1) <= x) ++r;
  return r;
}

// rhaz(d / 2): half of a step, ties away from zero.
int64_t half_away_from_zero(int64_t d) { return d >= 0 ? (d + 1) / 2 : -((1 - d) / 2); }

// Q14 bilinear weights from the Q16 fractions (OpenCV's iw00..iw11 with W_BITS = 14).
struct Bilinear {
  int64_t w00, w01, w10, w11;
};
Bilinear bilinear_weights(int64_t ax, int64_t ay) {
  const uint64_t ux = static_cast<uint64_t>(ax), uy = static_cast<uint64_t>(ay);
  const uint64_t bx = kQ16One - ux, by = kQ16One - uy, half = uint64_t{1} << 17;
  Bilinear w;
  w.w00 = static_cast<int64_t>((bx * by + half) >> 18);
  w.w01 = static_cast<int64_t>((ux * by + half) >> 18);
  w.w10 = static_cast<int64_t>((bx * uy + half) >> 18);
  w.w11 = (int64_t{1} << 14) - w.w00 - w.w01 - w.w10;
  return w;
}

// round(num / det * 2^exponent) by the normalised 31-bit quotient of §6, magnitude saturated
// to 2^27 (det > 0: the low-texture check guarantees it).
int64_t scaled_quotient(int64_t num, int64_t det, int exponent) {
  if (num == 0) return 0;
  const bool negative = num < 0;
  const uint64_t magnitude = negative ? static_cast<uint64_t>(-num) : static_cast<uint64_t>(num);
  const int u = std::max(0, bit_length(magnitude) - 31);
  const int r = std::max(0, bit_length(static_cast<uint64_t>(det)) - 31);
  const uint64_t n = magnitude >> u, d = static_cast<uint64_t>(det) >> r;
  const uint64_t q31 = ((n << 31) + d / 2) / d;
  const int e = exponent + u - r - 31;
  uint64_t result;
  if (e >= 0) {
    result = (e >= 28 || q31 > (static_cast<uint64_t>(kDeltaClamp) >> e)) ? static_cast<uint64_t>(kDeltaClamp)
                                                                           : q31 << e;
  } else {
    const int k = -e;
    result = k >= 64 ? 0 : (q31 + (uint64_t{1} << (k - 1))) >> k;  // round half up
  }
  result = std::min(result, static_cast<uint64_t>(kDeltaClamp));
  return negative ? -static_cast<int64_t>(result) : static_cast<int64_t>(result);
}

void validate(const IntTrackerConfig& c) {
  require(c.width >= 8 && c.width <= 4096 && c.height >= 8 && c.height <= 4096,
          "int tracker: image size " + std::to_string(c.width) + "x" + std::to_string(c.height) +
              " outside 8..4096");
  require(c.window >= 3 && c.window <= 31 && c.window % 2 == 1,
          "int tracker: window " + std::to_string(c.window) + " must be odd, 3..31");
  require(c.max_level >= 0 && c.max_level <= 7, "int tracker: max_level must be 0..7");
  require(c.max_iterations >= 1 && c.max_iterations <= 100, "int tracker: max_iterations must be 1..100");
  require(c.epsilon_q16 >= 0 && c.min_eig_q20 >= 0 && c.max_error_q8 >= 0,
          "int tracker: epsilon, min_eig and max_error must be >= 0");
}

}  // namespace

IntTrackerConfig int_tracker_default_config(int width, int height) {
  IntTrackerConfig c;
  c.width = width;
  c.height = height;
  c.max_level = 3;
  c.window = 21;
  c.max_iterations = 30;
  c.epsilon_q16 = 655;       // 0.01 px
  c.min_eig_q20 = 105;       // 1e-4 * 2^20
  c.max_error_q8 = 48 * 256;  // 48 grey levels
  return c;
}

int int_tracker_levels(const IntTrackerConfig& config) {
  validate(config);
  // buildOpticalFlowPyramid: stop before a level whose size would be <= the window.
  int levels = 1, w = config.width, h = config.height;
  for (int l = 0; l < config.max_level; ++l) {
    w = (w + 1) / 2;
    h = (h + 1) / 2;
    if (w <= config.window || h <= config.window) break;
    ++levels;
  }
  return levels;
}

std::vector<uint8_t> rgb_to_gray_ref(const uint8_t* rgb, int width, int height) {
  std::vector<uint8_t> gray(static_cast<size_t>(width) * height);
  for (size_t i = 0; i < gray.size(); ++i) {
    const uint32_t r = rgb[3 * i], g = rgb[3 * i + 1], b = rgb[3 * i + 2];
    gray[i] = static_cast<uint8_t>((9798 * r + 19235 * g + 3735 * b + 16384) >> 15);
  }
  return gray;
}

std::vector<uint8_t> pyr_down_ref(const std::vector<uint8_t>& src, int width, int height) {
  static const int kTaps[5] = {1, 4, 6, 4, 1};
  const int dw = (width + 1) / 2, dh = (height + 1) / 2;
  std::vector<uint8_t> dst(static_cast<size_t>(dw) * dh);
  for (int y = 0; y < dh; ++y)
    for (int x = 0; x < dw; ++x) {
      int sum = 0;
      for (int i = 0; i < 5; ++i) {
        const int sy = reflect101(2 * y + i - 2, height);
        for (int j = 0; j < 5; ++j) {
          const int sx = reflect101(2 * x + j - 2, width);
          sum += kTaps[i] * kTaps[j] * src[static_cast<size_t>(sy) * width + sx];
        }
      }
      dst[static_cast<size_t>(y) * dw + x] = static_cast<uint8_t>((sum + 128) >> 8);
    }
  return dst;
}

IntTracker::IntTracker(const IntTrackerConfig& config) : config_(config) {
  const int levels = int_tracker_levels(config);
  int w = config.width, h = config.height;
  for (int l = 0; l < levels; ++l) {
    level_size_.push_back({w, h});
    w = (w + 1) / 2;
    h = (h + 1) / 2;
  }
}

IntTracker::Pyramid IntTracker::build_pyramid(const uint8_t* gray, bool with_gradients) const {
  Pyramid pyr(level_size_.size());
  for (size_t l = 0; l < pyr.size(); ++l) {
    Level& L = pyr[l];
    L.width = level_size_[l].first;
    L.height = level_size_[l].second;
    L.pixels = l == 0 ? std::vector<uint8_t>(gray, gray + static_cast<size_t>(L.width) * L.height)
                      : pyr_down_ref(pyr[l - 1].pixels, pyr[l - 1].width, pyr[l - 1].height);
    if (!with_gradients) continue;
    // Scharr (OpenCV's calcSharrDeriv), neighbours by BORDER_REFLECT_101.
    const int w = L.width, h = L.height;
    auto px = [&](int x, int y) { return static_cast<int32_t>(L.pixels[static_cast<size_t>(y) * w + x]); };
    L.grad_x.assign(static_cast<size_t>(w) * h, 0);
    L.grad_y.assign(static_cast<size_t>(w) * h, 0);
    for (int y = 0; y < h; ++y) {
      const int ym = reflect101(y - 1, h), yp = reflect101(y + 1, h);
      for (int x = 0; x < w; ++x) {
        const int xm = reflect101(x - 1, w), xp = reflect101(x + 1, w);
        auto t0 = [&](int c) { return 3 * (px(c, ym) + px(c, yp)) + 10 * px(c, y); };
        auto t1 = [&](int c) { return px(c, yp) - px(c, ym); };
        L.grad_x[static_cast<size_t>(y) * w + x] = t0(xp) - t0(xm);
        L.grad_y[static_cast<size_t>(y) * w + x] = 3 * (t1(xm) + t1(xp)) + 10 * t1(x);
      }
    }
  }
  return pyr;
}

void IntTracker::set_reference(const uint8_t* gray) {
  reference_ = build_pyramid(gray, true);
  has_reference_ = true;
}

std::vector<IntTracker::Result> IntTracker::track(const uint8_t* gray,
                                                  const std::vector<std::pair<int32_t, int32_t>>& prev_q16) {
  require(has_reference_, "int tracker: no reference frame (call set_reference first)");
  Pyramid next = build_pyramid(gray, true);
  std::vector<Result> out;
  out.reserve(prev_q16.size());
  for (const auto& p : prev_q16) out.push_back(track_point(reference_, next, p.first, p.second));
  reference_ = std::move(next);
  return out;
}

IntTracker::Result IntTracker::track_point(const Pyramid& prev, const Pyramid& next, int64_t px, int64_t py) const {
  const int W = config_.window, hw = (W - 1) / 2, area = W * W;
  const int64_t half_window = int64_t{hw} << 16;
  px = std::clamp(px, -kPointClamp, kPointClamp);
  py = std::clamp(py, -kPointClamp, kPointClamp);

  // Bilinear sample (Q5) of level pixels and of the zero-padded gradient grid.
  auto sample = [](const Level& L, int64_t ix, int64_t iy, const Bilinear& w) {
    auto at = [&](int64_t x, int64_t y) {
      return static_cast<int64_t>(L.pixels[static_cast<size_t>(reflect101(static_cast<int>(y), L.height)) * L.width +
                                           reflect101(static_cast<int>(x), L.width)]);
    };
    return (w.w00 * at(ix, iy) + w.w01 * at(ix + 1, iy) + w.w10 * at(ix, iy + 1) + w.w11 * at(ix + 1, iy + 1) +
            (1 << 8)) >> 9;
  };
  auto gradient = [](const Level& L, const std::vector<int32_t>& g, int64_t ix, int64_t iy, const Bilinear& w) {
    auto at = [&](int64_t x, int64_t y) -> int64_t {
      if (x < 0 || x >= L.width || y < 0 || y >= L.height) return 0;
      return g[static_cast<size_t>(y) * L.width + x];
    };
    return (w.w00 * at(ix, iy) + w.w01 * at(ix + 1, iy) + w.w10 * at(ix, iy + 1) + w.w11 * at(ix + 1, iy + 1) +
            (1 << 13)) >> 14;
  };
  auto outside = [&](int64_t ix, int64_t iy, const Level& L) {
    return ix < -W || ix >= L.width || iy < -W || iy >= L.height;
  };

  Result res;
  const int top = levels() - 1;
  int64_t nx = 0, ny = 0;
  std::vector<int64_t> templ(area), tgx(area), tgy(area);
  // §6: the guess is clamped to the input bound at the end of every level, however it ended, so
  // a saturated step at the top cannot be doubled past int32 on the way down.
  auto clamp_guess = [&] {
    nx = std::clamp(nx, -kPointClamp, kPointClamp);
    ny = std::clamp(ny, -kPointClamp, kPointClamp);
  };
  for (int l = top; l >= 0; --l) {
    const Level& I = prev[l];
    const Level& J = next[l];
    const int64_t plx = (px >> l) - half_window, ply = (py >> l) - half_window;
    nx = l == top ? (px >> l) : 2 * nx;
    ny = l == top ? (py >> l) : 2 * ny;
    const int64_t ipx = plx >> 16, ipy = ply >> 16;
    if (outside(ipx, ipy, I)) {
      if (l == 0) res.status = kLostOutOfImage;
      clamp_guess();
      continue;
    }
    // Template and gradient matrix G over the reference window. (Fractions by multiplying: a left
    // shift of the negative ipx is undefined in C++17, UBSan's finding.)
    const Bilinear wi = bilinear_weights(plx - ipx * kQ16One, ply - ipy * kQ16One);
    int64_t g11 = 0, g12 = 0, g22 = 0;
    for (int y = 0; y < W; ++y)
      for (int x = 0; x < W; ++x) {
        const int k = y * W + x;
        templ[k] = sample(I, ipx + x, ipy + y, wi);
        tgx[k] = gradient(I, I.grad_x, ipx + x, ipy + y, wi);
        tgy[k] = gradient(I, I.grad_y, ipx + x, ipy + y, wi);
        g11 += tgx[k] * tgx[k];
        g12 += tgx[k] * tgy[k];
        g22 += tgy[k] * tgy[k];
      }
    const int sa = std::max(0, bit_length(static_cast<uint64_t>(std::max({g11, g22, std::abs(g12)}))) - 30);
    g11 >>= sa;
    g12 >>= sa;
    g22 >>= sa;
    const int64_t det = g11 * g22 - g12 * g12;
    const uint64_t disc = static_cast<uint64_t>((g11 - g22) * (g11 - g22)) + 4 * static_cast<uint64_t>(g12 * g12);
    const int64_t twice_min_eig = (g11 + g22 - static_cast<int64_t>(isqrt(disc))) * (int64_t{1} << sa);
    // OpenCV's D < FLT_EPSILON on its 2^-20-scaled values: det * 2^(2 sa) < 2^17.
    const int64_t det_floor = 2 * sa >= 17 ? 1 : int64_t{1} << (17 - 2 * sa);
    if (twice_min_eig < int64_t{2} * config_.min_eig_q20 * area || det < det_floor) {
      if (l == 0) res.status = kLostLowTexture;
      clamp_guess();
      continue;
    }

    int64_t qx = nx - half_window, qy = ny - half_window, prev_dx = 0, prev_dy = 0;
    const int64_t eps2 = int64_t{config_.epsilon_q16} * config_.epsilon_q16;
    for (int j = 0; j < config_.max_iterations; ++j) {
      const int64_t iqx = qx >> 16, iqy = qy >> 16;
      if (outside(iqx, iqy, J)) {
        if (l == 0) res.status = kLostOutOfImage;
        break;
      }
      const Bilinear wj = bilinear_weights(qx - iqx * kQ16One, qy - iqy * kQ16One);
      int64_t b1 = 0, b2 = 0;
      for (int y = 0; y < W; ++y)
        for (int x = 0; x < W; ++x) {
          const int k = y * W + x;
          const int64_t diff = sample(J, iqx + x, iqy + y, wj) - templ[k];
          b1 += diff * tgx[k];
          b2 += diff * tgy[k];
        }
      const int sb = std::max(0, bit_length(static_cast<uint64_t>(std::max(std::abs(b1), std::abs(b2)))) - 30);
      const int64_t h1 = b1 >> sb, h2 = b2 >> sb;
      const int64_t dx = scaled_quotient(g12 * h2 - g22 * h1, det, 16 + sb - sa);
      const int64_t dy = scaled_quotient(g12 * h1 - g11 * h2, det, 16 + sb - sa);
      qx += dx;
      qy += dy;
      if (dx * dx + dy * dy <= eps2) break;
      if (j > 0 && std::abs(dx + prev_dx) < kOscillation && std::abs(dy + prev_dy) < kOscillation) {
        qx -= half_away_from_zero(dx);
        qy -= half_away_from_zero(dy);
        break;
      }
      prev_dx = dx;
      prev_dy = dy;
    }
    nx = qx + half_window;
    ny = qy + half_window;
    clamp_guess();
  }

  // Residual at the final level-0 position (OpenCV's err, re-checking the window bounds).
  if (res.status == kOk) {
    const Level& I = prev[0];
    const Level& J = next[0];
    const int64_t qx = nx - half_window, qy = ny - half_window, iqx = qx >> 16, iqy = qy >> 16;
    const int64_t plx = px - half_window, ply = py - half_window, ipx = plx >> 16, ipy = ply >> 16;
    if (outside(iqx, iqy, J)) {
      res.status = kLostOutOfImage;
    } else {
      const Bilinear wi = bilinear_weights(plx - ipx * kQ16One, ply - ipy * kQ16One);
      const Bilinear wj = bilinear_weights(qx - iqx * kQ16One, qy - iqy * kQ16One);
      int64_t sum = 0;
      for (int y = 0; y < W; ++y)
        for (int x = 0; x < W; ++x) sum += std::abs(sample(J, iqx + x, iqy + y, wj) - sample(I, ipx + x, ipy + y, wi));
      res.error_q8 = static_cast<int32_t>((8 * sum + area / 2) / area);
      if (config_.max_error_q8 > 0 && res.error_q8 > config_.max_error_q8) res.status = kLostHighError;
    }
  }
  res.x_q16 = static_cast<int32_t>(nx);  // within +-2^29 by the clamp
  res.y_q16 = static_cast<int32_t>(ny);
  return res;
}

std::vector<uint8_t> template_patch_ref(const uint8_t* gray, int width, int height, int32_t x_q16, int32_t y_q16,
                                        int side) {
  require(side >= 3 && side <= 15 && side % 2 == 1, "template check: side must be odd, 3..15");
  require(width > 0 && height > 0, "template check: empty image");
  const int half = side / 2;
  // Nearest pixel: floor((x + 1/2)) of the Q16 value.
  const int64_t cx = static_cast<int64_t>(std::floor((static_cast<double>(x_q16) + 32768.0) / 65536.0));
  const int64_t cy = static_cast<int64_t>(std::floor((static_cast<double>(y_q16) + 32768.0) / 65536.0));
  std::vector<uint8_t> patch;
  patch.reserve(static_cast<size_t>(side) * side);
  for (int64_t y = cy - half; y <= cy + half; ++y)
    for (int64_t x = cx - half; x <= cx + half; ++x) {
      const int64_t yy = std::clamp<int64_t>(y, 0, height - 1), xx = std::clamp<int64_t>(x, 0, width - 1);
      patch.push_back(gray[yy * width + xx]);
    }
  return patch;
}

int32_t patch_ncc_q15_ref(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b) {
  require(a.size() == b.size() && !a.empty(), "template check: patches of different sizes");
  const int64_t n = static_cast<int64_t>(a.size());
  int64_t sum_a = 0, sum_b = 0, sum_aa = 0, sum_bb = 0, sum_ab = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    sum_a += a[i];
    sum_b += b[i];
    sum_aa += int64_t{a[i]} * a[i];
    sum_bb += int64_t{b[i]} * b[i];
    sum_ab += int64_t{a[i]} * b[i];
  }
  const int64_t var_a = n * sum_aa - sum_a * sum_a, var_b = n * sum_bb - sum_b * sum_b;
  if (var_a == 0 || var_b == 0) return 0;
  const int64_t cov = n * sum_ab - sum_a * sum_b;
  const int64_t den = static_cast<int64_t>(isqrt(static_cast<uint64_t>(var_a)) * isqrt(static_cast<uint64_t>(var_b)));
  // Division truncating toward zero, written out on magnitudes.
  const int64_t mag = (cov < 0 ? -cov : cov) * 32768 / den;
  return static_cast<int32_t>(std::clamp<int64_t>(cov < 0 ? -mag : mag, -32768, 32768));
}

}  // namespace dpga::quant
