// Synthetic textured sequences with known sub-pixel motion for the tracker tests: a smooth random
// texture (Gaussian blobs + sinusoids) sampled analytically at each frame's offset, so the true
// motion of every point is exact.
#ifndef DPGA_TESTS_HOST_TRACKER_SYNTHETIC_SEQUENCE_H
#define DPGA_TESTS_HOST_TRACKER_SYNTHETIC_SEQUENCE_H

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

namespace dpga::test {

class Texture {
 public:
  explicit Texture(uint32_t seed, int blobs = 260) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> pos(-40.0, 200.0), sig(1.6, 5.0), amp(-90.0, 90.0);
    for (int i = 0; i < blobs; ++i) blobs_.push_back({pos(rng), pos(rng), sig(rng), amp(rng)});
    std::uniform_real_distribution<double> fr(0.05, 0.35), ph(0.0, 6.28);
    for (int i = 0; i < 4; ++i) waves_.push_back({fr(rng), fr(rng), ph(rng)});
  }
  double operator()(double x, double y) const {
    double v = 128.0;
    for (const Blob& b : blobs_) {
      const double dx = x - b.x, dy = y - b.y, r2 = dx * dx + dy * dy;
      if (r2 < 36.0 * b.s * b.s) v += b.a * std::exp(-r2 / (2.0 * b.s * b.s));
    }
    for (const Wave& w : waves_) v += 12.0 * std::sin(w.fx * x + w.fy * y + w.p);
    return v;
  }

 private:
  struct Blob { double x, y, s, a; };
  struct Wave { double fx, fy, p; };
  std::vector<Blob> blobs_;
  std::vector<Wave> waves_;
};

// Frame showing the texture translated by (ox, oy): pixel (x, y) = T(x - ox, y - oy), so a
// texture point at p appears at p + (ox, oy).
inline std::vector<uint8_t> render(const Texture& t, int w, int h, double ox, double oy) {
  std::vector<uint8_t> img(static_cast<size_t>(w) * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double v = std::round(t(x - ox, y - oy));
      img[static_cast<size_t>(y) * w + x] = static_cast<uint8_t>(v < 0 ? 0 : (v > 255 ? 255 : v));
    }
  return img;
}

}  // namespace dpga::test

#endif
