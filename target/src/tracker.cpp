// Fixed-point pyramidal Lucas-Kanade tracker (docs/fixed-point.md, "Tracker").
//
// Same algorithm and integer details as OpenCV's calcOpticalFlowPyrLK (flags = 0), with every
// float replaced by exact integer arithmetic:
//   - pyramid: pyr_down_u8 (bit-identical to cv::pyrDown), levels limited like
//     buildOpticalFlowPyramid (stop when the next level would not exceed the window);
//   - gradients: Scharr (3 10 3) on the reference level, BORDER_REFLECT_101 inside the image and
//     0 outside it (OpenCV pads the derivative image with zeros);
//   - sampling: Q14 bilinear weights; image values in Q5 (x32) as OpenCV's W_BITS1-5 descale,
//     derivatives descaled by 2^14; pixels outside the image are reflected (BORDER_REFLECT_101);
//   - normal equations: G = sum [Ix Ix, Ix Iy; Ix Iy, Iy Iy], b = sum (J - I) [Ix, Iy] in int64;
//     both normalised to < 2^30 before the 2x2 solve so products fit int64; the minimum
//     eigenvalue uses an integer square root; the update is rounded to Q16.
// Positions are Q16.16 throughout; level scaling is an arithmetic shift.
#include <string.h>

#include "dpga/dpga.h"
#include "dpga_shared/fixed_point.h"

namespace dpga {
namespace {

constexpr uint32_t kTrackerMagic = 0x4B4C5054u;  // "TPLK"
constexpr int32_t kOne = 1 << 16;                // 1.0 in Q16
constexpr int32_t kWeightOne = 1 << 14;          // bilinear weights, Q14 (OpenCV W_BITS)
constexpr int32_t kOscillationQ16 = 655;         // OpenCV's fixed 0.01 px oscillation test
constexpr int32_t kPointLimit = 1 << 29;         // input points and guesses clamped to +-8192 px
constexpr int32_t kDeltaLimit = 1 << 27;         // one update is at most 2048 px

inline int32_t reflect101(int32_t i, int32_t n) {
  if (n == 1) return 0;
  while (i < 0 || i >= n) {
    if (i < 0) i = -i;
    if (i >= n) i = 2 * n - 2 - i;
  }
  return i;
}

inline int32_t clamp_point(int32_t v) {
  return v > kPointLimit ? kPointLimit : (v < -kPointLimit ? -kPointLimit : v);
}

inline int32_t abs32(int32_t v) { return v < 0 ? -v : v; }
inline uint64_t abs64(int64_t v) { return v < 0 ? static_cast<uint64_t>(0) - static_cast<uint64_t>(v) : static_cast<uint64_t>(v); }

inline size_t align4(size_t n) { return (n + 3u) & ~static_cast<size_t>(3u); }

bool config_valid(const TrackerConfig& c) {
  return c.width >= 8 && c.height >= 8 && c.width <= kTrackerMaxDimension &&
         c.height <= kTrackerMaxDimension && c.max_level >= 0 && c.max_level < kTrackerMaxLevels &&
         c.window >= 3 && c.window <= kTrackerMaxWindow && (c.window & 1) == 1 &&
         c.max_iterations >= 1 && c.max_iterations <= 100 && c.epsilon_q16 >= 0 &&
         c.epsilon_q16 <= 10 * kOne && c.min_eig_q20 >= 0 && c.max_error_q8 >= 0;
}

// Scratch areas inside the state buffer, for a window side W.
struct ScratchLayout {
  size_t ipatch, jpatch, grad, iwin, dwin, row, total;
};
ScratchLayout scratch_layout(int32_t window, int32_t width) {
  const size_t w = static_cast<size_t>(window);
  ScratchLayout s;
  s.ipatch = 0;                                             // (W+3)^2 uint8: reference patch
  s.jpatch = s.ipatch + align4((w + 3) * (w + 3));          // (W+1)^2 uint8: target patch
  s.grad = s.jpatch + align4((w + 1) * (w + 1));            // (W+1)^2 x 2 int16: Scharr grid
  s.iwin = s.grad + align4((w + 1) * (w + 1) * 2 * sizeof(int16_t));  // W^2 int16: I (Q5)
  s.dwin = s.iwin + align4(w * w * sizeof(int16_t));        // W^2 x 2 int16: Ix, Iy
  s.row = s.dwin + align4(w * w * 2 * sizeof(int16_t));     // width uint16: pyr_down rows
  s.total = s.row + align4(static_cast<size_t>(width) * sizeof(uint16_t));
  return s;
}

// Copies the pw x ph region at (x0, y0) of a w x h image into out, reflecting outside pixels.
void extract_patch(const uint8_t* img, int32_t w, int32_t h, int32_t x0, int32_t y0, int32_t pw,
                   int32_t ph, uint8_t* out) {
  if (x0 >= 0 && y0 >= 0 && x0 + pw <= w && y0 + ph <= h) {
    for (int32_t y = 0; y < ph; ++y)
      memcpy(out + y * pw, img + static_cast<ptrdiff_t>(y0 + y) * w + x0, static_cast<size_t>(pw));
    return;
  }
  for (int32_t y = 0; y < ph; ++y) {
    const uint8_t* row = img + static_cast<ptrdiff_t>(reflect101(y0 + y, h)) * w;
    for (int32_t x = 0; x < pw; ++x) out[y * pw + x] = row[reflect101(x0 + x, w)];
  }
}

struct Weights {
  int32_t w00, w01, w10, w11;
};
// Q14 bilinear weights from Q16 fractions, rounded like OpenCV's cvRound(... * (1 << 14)).
inline Weights bilinear_weights(int32_t fx, int32_t fy) {
  const uint64_t ax = static_cast<uint32_t>(fx), ay = static_cast<uint32_t>(fy);
  const uint64_t bx = static_cast<uint64_t>(kOne) - ax, by = static_cast<uint64_t>(kOne) - ay;
  const uint64_t half = uint64_t{1} << 17;  // Q32 product -> Q14
  Weights w;
  w.w00 = static_cast<int32_t>((bx * by + half) >> 18);
  w.w01 = static_cast<int32_t>((ax * by + half) >> 18);
  w.w10 = static_cast<int32_t>((bx * ay + half) >> 18);
  w.w11 = kWeightOne - w.w00 - w.w01 - w.w10;
  return w;
}

// round(num / den * 2^e) with den > 0, saturated to +-kDeltaLimit. Both operands are first
// normalised to 31 significant bits so one 64-bit division gives a Q31 quotient.
int32_t scaled_divide(int64_t num, int64_t den, int e) {
  if (num == 0 || den <= 0) return 0;
  const bool negative = num < 0;
  uint64_t n = abs64(num);
  uint64_t d = static_cast<uint64_t>(den);
  const int r = fx::bit_length_u64(d) > 31 ? fx::bit_length_u64(d) - 31 : 0;
  d >>= r;
  const int u = fx::bit_length_u64(n) > 31 ? fx::bit_length_u64(n) - 31 : 0;
  n >>= u;
  const uint64_t q = ((n << 31) + (d >> 1)) / d;  // n / d in Q31, < 2^63
  const int t = e + u - r - 31;  // num / den = (n / d) * 2^(u - r)
  const uint64_t limit = static_cast<uint64_t>(kDeltaLimit);
  uint64_t mag;
  if (t >= 0) {
    mag = (t >= 40 || q > (limit >> t)) ? limit : (q << t);
  } else {
    const int s = -t;
    mag = s >= 63 ? 0 : (q + (uint64_t{1} << (s - 1))) >> s;  // q <= 2^62: no overflow
    if (mag > limit) mag = limit;
  }
  const int32_t m = static_cast<int32_t>(mag);
  return negative ? -m : m;
}

struct PointResult {
  TrackPoint next;
  uint8_t status;
  int32_t error_q8;
};

class PointTracker {
 public:
  PointTracker(const Tracker& t, int32_t ref, int32_t cur) : t_(t), ref_(ref), cur_(cur) {
    const ScratchLayout s = scratch_layout(t.config.window, t.config.width);
    ipatch_ = t.scratch + s.ipatch;
    jpatch_ = t.scratch + s.jpatch;
    grad_ = reinterpret_cast<int16_t*>(t.scratch + s.grad);
    iwin_ = reinterpret_cast<int16_t*>(t.scratch + s.iwin);
    dwin_ = reinterpret_cast<int16_t*>(t.scratch + s.dwin);
  }

  PointResult track(TrackPoint prev) const {
    const TrackerConfig& c = t_.config;
    const int32_t win = c.window;
    const int32_t half_win = (win - 1) << 15;  // (W - 1) / 2 pixels, Q16
    prev.x = clamp_point(prev.x);
    prev.y = clamp_point(prev.y);
    PointResult res{prev, kTrackOk, 0};
    int32_t nx = 0, ny = 0;
    bool level0_done = false;

    for (int32_t level = t_.levels - 1; level >= 0; --level) {
      const int32_t lw = t_.level_width[level], lh = t_.level_height[level];
      const uint8_t* img_i = t_.pyramid[ref_][level];
      const uint8_t* img_j = t_.pyramid[cur_][level];
      const int32_t px = (prev.x >> level) - half_win, py = (prev.y >> level) - half_win;
      if (level == t_.levels - 1) {
        nx = prev.x >> level;
        ny = prev.y >> level;
      } else {
        // The guess is clamped after every level (here, for the level above, whichever way it
        // ended), so doubling it cannot pass int32.
        nx = 2 * clamp_point(nx);
        ny = 2 * clamp_point(ny);
      }
      const int32_t ipx = px >> 16, ipy = py >> 16;  // floor
      if (ipx < -win || ipx >= lw || ipy < -win || ipy >= lh) {
        if (level == 0) res.status = kTrackLostOutOfImage;
        continue;
      }

      // Reference window: values (Q5), gradients and the 2x2 gradient matrix G.
      int64_t a11 = 0, a12 = 0, a22 = 0;
      reference_window(img_i, lw, lh, ipx, ipy, bilinear_weights(px & 0xFFFF, py & 0xFFFF), &a11, &a12, &a22);
      const int32_t area = win * win;

      // Normalise G below 2^30 so every product below fits int64.
      uint64_t gmax = static_cast<uint64_t>(a11 > a22 ? a11 : a22);
      if (abs64(a12) > gmax) gmax = abs64(a12);
      const int sa = fx::bit_length_u64(gmax) > 30 ? fx::bit_length_u64(gmax) - 30 : 0;
      const int64_t g11 = a11 >> sa, g12 = a12 >> sa, g22 = a22 >> sa;
      const int64_t det = g11 * g22 - g12 * g12;
      // Minimum eigenvalue test, as OpenCV: lambda_min / 2^20 / area >= min_eig_q20 / 2^20.
      const int64_t gdiff = g11 - g22;
      const uint64_t disc = static_cast<uint64_t>(gdiff * gdiff) + 4u * static_cast<uint64_t>(g12 * g12);
      const int64_t two_lambda_min = (g11 + g22) - static_cast<int64_t>(fx::isqrt_u64(disc));
      const bool low_texture = two_lambda_min * (int64_t{1} << sa) < 2 * static_cast<int64_t>(c.min_eig_q20) * area;
      // OpenCV also rejects det / 2^40 < FLT_EPSILON = 2^-23, i.e. det (unshifted) < 2^17.
      const bool singular = (2 * sa >= 17) ? det <= 0 : det < (int64_t{1} << (17 - 2 * sa));
      if (low_texture || singular) {
        if (level == 0) res.status = kTrackLostLowTexture;
        continue;
      }

      int32_t wx = nx - half_win, wy = ny - half_win;
      int32_t prev_dx = 0, prev_dy = 0;
      for (int32_t it = 0; it < c.max_iterations; ++it) {
        const int32_t ix = wx >> 16, iy = wy >> 16;
        if (ix < -win || ix >= lw || iy < -win || iy >= lh) {
          if (level == 0) res.status = kTrackLostOutOfImage;
          break;
        }
        int64_t b1 = 0, b2 = 0;
        mismatch(img_j, lw, lh, ix, iy, bilinear_weights(wx & 0xFFFF, wy & 0xFFFF), &b1, &b2);
        uint64_t bmax = abs64(b1) > abs64(b2) ? abs64(b1) : abs64(b2);
        const int sb = fx::bit_length_u64(bmax) > 30 ? fx::bit_length_u64(bmax) - 30 : 0;
        const int64_t h1 = b1 >> sb, h2 = b2 >> sb;
        const int32_t dx = scaled_divide(g12 * h2 - g22 * h1, det, 16 + sb - sa);
        const int32_t dy = scaled_divide(g12 * h1 - g11 * h2, det, 16 + sb - sa);
        wx += dx;
        wy += dy;
        const int64_t eps = c.epsilon_q16;
        if (static_cast<int64_t>(dx) * dx + static_cast<int64_t>(dy) * dy <= eps * eps) break;
        if (it > 0 && abs32(dx + prev_dx) < kOscillationQ16 && abs32(dy + prev_dy) < kOscillationQ16) {
          wx -= fx::rounding_divide_by_pot(dx, 1);
          wy -= fx::rounding_divide_by_pot(dy, 1);
          break;
        }
        prev_dx = dx;
        prev_dy = dy;
      }
      nx = wx + half_win;
      ny = wy + half_win;
      if (level == 0) level0_done = true;
    }
    nx = clamp_point(nx);  // level 0's clamp: every result lies within +-2^29, as the inputs
    ny = clamp_point(ny);
    res.next.x = nx;
    res.next.y = ny;

    if (res.status == kTrackOk && level0_done) {
      const int32_t wx = nx - half_win, wy = ny - half_win;
      const int32_t ix = wx >> 16, iy = wy >> 16;
      if (ix < -win || ix >= t_.level_width[0] || iy < -win || iy >= t_.level_height[0]) {
        res.status = kTrackLostOutOfImage;
      } else {
        const int32_t sum = abs_mismatch(t_.pyramid[cur_][0], t_.level_width[0], t_.level_height[0], ix, iy,
                                         bilinear_weights(wx & 0xFFFF, wy & 0xFFFF));
        const uint32_t area = static_cast<uint32_t>(win * win);
        // mean |J - I| in grey levels * 256 = sum(Q5) * 8 / area, rounded.
        res.error_q8 = static_cast<int32_t>((static_cast<uint32_t>(sum) * 8u + area / 2u) / area);
        if (c.max_error_q8 > 0 && res.error_q8 > c.max_error_q8) res.status = kTrackLostHighError;
      }
    }
    return res;
  }

 private:
  // Fills iwin_ (Q5 values) and dwin_ (Ix, Iy) for the window at (ipx, ipy) with weights w and
  // accumulates G. Gradients are computed on the (W+1)^2 integer grid the bilinear taps touch.
  void reference_window(const uint8_t* img, int32_t lw, int32_t lh, int32_t ipx, int32_t ipy, Weights w,
                        int64_t* a11, int64_t* a12, int64_t* a22) const {
    const int32_t win = t_.config.window;
    const int32_t pw = win + 3, gw = win + 1;
    extract_patch(img, lw, lh, ipx - 1, ipy - 1, pw, pw, ipatch_);
    for (int32_t y = 0; y < gw; ++y) {
      const int32_t gy = ipy + y;
      const uint8_t* r0 = ipatch_ + y * pw;  // grid row y is patch row y + 1
      const uint8_t* r1 = r0 + pw;
      const uint8_t* r2 = r1 + pw;
      int16_t* g = grad_ + 2 * y * gw;
      for (int32_t x = 0; x < gw; ++x) {
        const int32_t gx = ipx + x;
        if (gx < 0 || gx >= lw || gy < 0 || gy >= lh) {
          g[2 * x] = 0;
          g[2 * x + 1] = 0;
          continue;
        }
        const int32_t c = x + 1;
        // Vertical pass (t0 smooth, t1 difference) at columns c-1, c, c+1, then horizontal.
        const int32_t t0l = (r0[c - 1] + r2[c - 1]) * 3 + r1[c - 1] * 10;
        const int32_t t0r = (r0[c + 1] + r2[c + 1]) * 3 + r1[c + 1] * 10;
        const int32_t t1l = r2[c - 1] - r0[c - 1];
        const int32_t t1c = r2[c] - r0[c];
        const int32_t t1r = r2[c + 1] - r0[c + 1];
        g[2 * x] = static_cast<int16_t>(t0r - t0l);
        g[2 * x + 1] = static_cast<int16_t>((t1l + t1r) * 3 + t1c * 10);
      }
    }
    for (int32_t y = 0; y < win; ++y) {
      const uint8_t* s0 = ipatch_ + (y + 1) * pw + 1;
      const uint8_t* s1 = s0 + pw;
      const int16_t* g0 = grad_ + 2 * y * gw;
      const int16_t* g1 = g0 + 2 * gw;
      int16_t* iw = iwin_ + y * win;
      int16_t* dw = dwin_ + 2 * y * win;
      int32_t r11 = 0, r12 = 0, r22 = 0;  // row sums fit int32 (W <= 31)
      for (int32_t x = 0; x < win; ++x) {
        iw[x] = static_cast<int16_t>(
            (s0[x] * w.w00 + s0[x + 1] * w.w01 + s1[x] * w.w10 + s1[x + 1] * w.w11 + (1 << 8)) >> 9);
        const int32_t ixv = (g0[2 * x] * w.w00 + g0[2 * x + 2] * w.w01 + g1[2 * x] * w.w10 +
                             g1[2 * x + 2] * w.w11 + (1 << 13)) >> 14;
        const int32_t iyv = (g0[2 * x + 1] * w.w00 + g0[2 * x + 3] * w.w01 + g1[2 * x + 1] * w.w10 +
                             g1[2 * x + 3] * w.w11 + (1 << 13)) >> 14;
        dw[2 * x] = static_cast<int16_t>(ixv);
        dw[2 * x + 1] = static_cast<int16_t>(iyv);
        r11 += ixv * ixv;
        r12 += ixv * iyv;
        r22 += iyv * iyv;
      }
      *a11 += r11;
      *a12 += r12;
      *a22 += r22;
    }
  }

  // b = sum (J(window at ix, iy; weights w) - I) * [Ix, Iy].
  void mismatch(const uint8_t* img, int32_t lw, int32_t lh, int32_t ix, int32_t iy, Weights w, int64_t* b1,
                int64_t* b2) const {
    const int32_t win = t_.config.window, pw = win + 1;
    extract_patch(img, lw, lh, ix, iy, pw, pw, jpatch_);
    for (int32_t y = 0; y < win; ++y) {
      const uint8_t* s0 = jpatch_ + y * pw;
      const uint8_t* s1 = s0 + pw;
      const int16_t* iw = iwin_ + y * win;
      const int16_t* dw = dwin_ + 2 * y * win;
      int32_t r1 = 0, r2 = 0;
      for (int32_t x = 0; x < win; ++x) {
        const int32_t diff =
            ((s0[x] * w.w00 + s0[x + 1] * w.w01 + s1[x] * w.w10 + s1[x + 1] * w.w11 + (1 << 8)) >> 9) - iw[x];
        r1 += diff * dw[2 * x];
        r2 += diff * dw[2 * x + 1];
      }
      *b1 += r1;
      *b2 += r2;
    }
  }

  // sum |J - I| over the window (Q5 units).
  int32_t abs_mismatch(const uint8_t* img, int32_t lw, int32_t lh, int32_t ix, int32_t iy, Weights w) const {
    const int32_t win = t_.config.window, pw = win + 1;
    extract_patch(img, lw, lh, ix, iy, pw, pw, jpatch_);
    int32_t sum = 0;
    for (int32_t y = 0; y < win; ++y) {
      const uint8_t* s0 = jpatch_ + y * pw;
      const uint8_t* s1 = s0 + pw;
      const int16_t* iw = iwin_ + y * win;
      for (int32_t x = 0; x < win; ++x)
        sum += abs32(((s0[x] * w.w00 + s0[x + 1] * w.w01 + s1[x] * w.w10 + s1[x + 1] * w.w11 + (1 << 8)) >> 9) - iw[x]);
    }
    return sum;
  }

  const Tracker& t_;
  int32_t ref_, cur_;
  uint8_t* ipatch_;
  uint8_t* jpatch_;
  int16_t* grad_;
  int16_t* iwin_;
  int16_t* dwin_;
};

// Builds pyramid `which` from a level-0 image.
void build_pyramid(Tracker* t, int32_t which, const uint8_t* gray, int32_t stride) {
  const TrackerConfig& c = t->config;
  for (int32_t y = 0; y < c.height; ++y)
    memcpy(t->pyramid[which][0] + static_cast<ptrdiff_t>(y) * c.width, gray + static_cast<ptrdiff_t>(y) * stride,
           static_cast<size_t>(c.width));
  uint16_t* row = reinterpret_cast<uint16_t*>(t->scratch + scratch_layout(c.window, c.width).row);
  for (int32_t l = 1; l < t->levels; ++l)
    pyr_down_u8(t->pyramid[which][l - 1], t->level_width[l - 1], t->level_height[l - 1], t->level_width[l - 1],
                t->pyramid[which][l], t->level_width[l], row);
}

bool tracker_ready(const Tracker* t) { return t != nullptr && t->magic == kTrackerMagic; }

}  // namespace

TrackerConfig tracker_default_config(int32_t width, int32_t height) {
  TrackerConfig c;
  c.width = width;
  c.height = height;
  c.max_level = 3;
  c.window = 21;
  c.max_iterations = 30;
  c.epsilon_q16 = 655;   // 0.01 px
  c.min_eig_q20 = 105;   // 1e-4 * 2^20
  c.max_error_q8 = 48 * 256;
  return c;
}

int32_t tracker_levels(const TrackerConfig& c) {
  if (!config_valid(c)) return 0;
  int32_t w = c.width, h = c.height;
  for (int32_t level = 0; level < c.max_level; ++level) {
    w = (w + 1) / 2;
    h = (h + 1) / 2;
    if (w <= c.window || h <= c.window) return level + 1;
  }
  return c.max_level + 1;
}

size_t tracker_state_size(const TrackerConfig& c) {
  const int32_t levels = tracker_levels(c);
  if (levels == 0) return 0;
  size_t pyramid = 0;
  int32_t w = c.width, h = c.height;
  for (int32_t l = 0; l < levels; ++l) {
    pyramid += static_cast<size_t>(w) * static_cast<size_t>(h);
    w = (w + 1) / 2;
    h = (h + 1) / 2;
  }
  return 3u + scratch_layout(c.window, c.width).total + 2u * pyramid;
}

Status tracker_init(Tracker* tracker, const TrackerConfig& config, void* buffer, size_t size) {
  if (tracker == nullptr || buffer == nullptr) return kErrNullPointer;
  tracker->magic = 0;
  if (!config_valid(config)) return kErrInvalidArgument;
  const size_t need = tracker_state_size(config);
  if (size < need) return kErrBufferTooSmall;
  tracker->config = config;
  tracker->levels = tracker_levels(config);
  uint8_t* base = static_cast<uint8_t*>(buffer);
  base += (4u - (reinterpret_cast<uintptr_t>(base) & 3u)) & 3u;  // scratch holds int16
  tracker->scratch = base;
  uint8_t* p = base + scratch_layout(config.window, config.width).total;
  int32_t w = config.width, h = config.height;
  for (int32_t l = 0; l < kTrackerMaxLevels; ++l) {
    const bool used = l < tracker->levels;
    tracker->level_width[l] = used ? w : 0;
    tracker->level_height[l] = used ? h : 0;
    tracker->pyramid[0][l] = used ? p : nullptr;
    tracker->pyramid[1][l] = used ? p + static_cast<size_t>(w) * static_cast<size_t>(h) : nullptr;
    if (used) p += 2u * static_cast<size_t>(w) * static_cast<size_t>(h);
    w = (w + 1) / 2;
    h = (h + 1) / 2;
  }
  tracker->reference = 0;
  tracker->has_reference = 0;
  tracker->magic = kTrackerMagic;
  return kOk;
}

Status tracker_set_reference(Tracker* tracker, const uint8_t* gray, int32_t stride) {
  if (tracker == nullptr || gray == nullptr) return kErrNullPointer;
  if (!tracker_ready(tracker)) return kErrNotInitialized;
  if (stride < tracker->config.width) return kErrInvalidArgument;
  build_pyramid(tracker, tracker->reference, gray, stride);
  tracker->has_reference = 1;
  return kOk;
}

Status tracker_track(Tracker* tracker, const uint8_t* gray, int32_t stride, const TrackPoint* prev,
                     TrackPoint* next, uint8_t* status, int32_t* error_q8, int32_t count) {
  if (tracker == nullptr || gray == nullptr) return kErrNullPointer;
  if (count > 0 && (prev == nullptr || next == nullptr || status == nullptr)) return kErrNullPointer;
  if (!tracker_ready(tracker)) return kErrNotInitialized;
  if (!tracker->has_reference) return kErrNoReference;
  if (stride < tracker->config.width || count < 0) return kErrInvalidArgument;
  const int32_t ref = tracker->reference, cur = 1 - ref;
  build_pyramid(tracker, cur, gray, stride);
  const PointTracker pt(*tracker, ref, cur);
  for (int32_t i = 0; i < count; ++i) {
    const PointResult r = pt.track(prev[i]);
    next[i] = r.next;
    status[i] = r.status;
    if (error_q8 != nullptr) error_q8[i] = r.error_q8;
  }
  tracker->reference = cur;
  return kOk;
}

// ---- template check (docs/fixed-point.md 6.1) -------------------------------------------------
Status tracker_patch_u8(const uint8_t* gray, int32_t width, int32_t height, int32_t stride, TrackPoint p,
                        int32_t side, uint8_t* patch) {
  if (gray == nullptr || patch == nullptr) return kErrNullPointer;
  if (side < 3 || side > kTrackTemplateMax || side % 2 == 0 || width < 1 || height < 1 || stride < width)
    return kErrInvalidArgument;
  const int32_t h = (side - 1) / 2;
  // Centre: the nearest pixel, (p + 2^15) >> 16 in int64 so INT32_MAX does not wrap.
  const int64_t cx = (int64_t(p.x) + 32768) >> 16, cy = (int64_t(p.y) + 32768) >> 16;
  for (int32_t i = -h; i <= h; ++i) {
    int64_t y = cy + i;
    y = y < 0 ? 0 : y >= height ? height - 1 : y;
    const uint8_t* row = gray + size_t(y) * size_t(stride);
    for (int32_t j = -h; j <= h; ++j) {
      int64_t x = cx + j;
      x = x < 0 ? 0 : x >= width ? width - 1 : x;
      *patch++ = row[x];
    }
  }
  return kOk;
}

int32_t tracker_patch_ncc_q15(const uint8_t* a, const uint8_t* b, int32_t side) {
  if (a == nullptr || b == nullptr || side < 3 || side > kTrackTemplateMax || side % 2 == 0) return 0;
  const int32_t n = side * side;
  int64_t sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
  for (int32_t i = 0; i < n; ++i) {
    const int64_t x = a[i], y = b[i];
    sa += x, sb += y, saa += x * x, sbb += y * y, sab += x * y;
  }
  const int64_t va = n * saa - sa * sa, vb = n * sbb - sb * sb, cov = n * sab - sa * sb;
  if (va == 0 || vb == 0) return 0;  // a flat patch carries no evidence
  const int64_t den = int64_t(fx::isqrt_u64(uint64_t(va))) * int64_t(fx::isqrt_u64(uint64_t(vb)));
  const int64_t q = cov * 32768 / den;
  return int32_t(q < -32768 ? -32768 : q > 32768 ? 32768 : q);
}

}  // namespace dpga
