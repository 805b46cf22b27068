#include "quant/int_reference.h"

#include <algorithm>

#include "dpga_shared/fixed_point.h"
#include "dpga_shared/gaussian.h"
#include "util/error.h"

namespace dpga::quant {

namespace {

using Vec = std::vector<int64_t>;
using fx::rounding_divide_by_pot64;
using fx::saturate_to_int32;

int32_t sat32(int64_t v) { return saturate_to_int32(v); }
int8_t sat8(int64_t v) { return static_cast<int8_t>(std::clamp<int64_t>(v, -128, 127)); }
int16_t sat16(int64_t v) { return static_cast<int16_t>(std::clamp<int64_t>(v, -32768, 32767)); }
int32_t rq(int32_t acc, int64_t m, int64_t s) { return fx::requantize(acc, static_cast<int32_t>(m), static_cast<int>(s)); }

// Output stage of every accumulating kernel: clamp(requantize(acc) + zp, lo, hi), int64 add.
int64_t out_stage(int32_t acc, int64_t m, int64_t s, int64_t zp, int64_t lo, int64_t hi) {
  return std::clamp<int64_t>(int64_t{rq(acc, m, s)} + zp, lo, hi);
}

// One conv-like layer's sections (docs/model-format.md §5).
struct ConvL {
  int64_t in_zp, out_zp, lo, hi;
  const Vec *w, *bias, *mult, *shift;
};

class Graph {
 public:
  explicit Graph(const QuantizedModel& m) : m_(m), d_(m.dims) {}

  const Vec& sec(uint32_t comp, uint32_t layer, uint32_t role) const {
    return m_.at(fmt::section_id(comp, layer, role));
  }
  ConvL conv(uint32_t comp, uint32_t layer) const {
    const Vec& p = sec(comp, layer, fmt::kParams);
    return {p[0], p[1], p[2], p[3], &sec(comp, layer, fmt::kWeights), &sec(comp, layer, fmt::kBias),
            &sec(comp, layer, fmt::kMult), &sec(comp, layer, fmt::kShift)};
  }

  // ---- kernels (fixed-point.md §7 and quantization.md §2) ---------------------------------
  // conv2d_s8 NHWC, weights [out][kh][kw][in]; taps outside the input are skipped.
  std::vector<int8_t> conv2d(const std::vector<int8_t>& x, int H, int W, int Ci, const ConvL& L, int Co, int k,
                             int stride, int pad, int& Ho, int& Wo) const {
    Ho = (H + 2 * pad - k) / stride + 1;
    Wo = (W + 2 * pad - k) / stride + 1;
    std::vector<int8_t> y(static_cast<size_t>(Ho) * Wo * Co);
    for (int oy = 0; oy < Ho; ++oy)
      for (int ox = 0; ox < Wo; ++ox)
        for (int oc = 0; oc < Co; ++oc) {
          int32_t acc = static_cast<int32_t>((*L.bias)[oc]);
          for (int ky = 0; ky < k; ++ky) {
            const int iy = oy * stride - pad + ky;
            if (iy < 0 || iy >= H) continue;
            for (int kx = 0; kx < k; ++kx) {
              const int ix = ox * stride - pad + kx;
              if (ix < 0 || ix >= W) continue;
              const int8_t* xp = &x[(static_cast<size_t>(iy) * W + ix) * Ci];
              const int64_t* wp = &(*L.w)[((static_cast<size_t>(oc) * k + ky) * k + kx) * Ci];
              for (int ic = 0; ic < Ci; ++ic) acc += (int32_t{xp[ic]} - int32_t(L.in_zp)) * int32_t(wp[ic]);
            }
          }
          y[(static_cast<size_t>(oy) * Wo + ox) * Co + oc] =
              static_cast<int8_t>(out_stage(acc, (*L.mult)[oc], (*L.shift)[oc], L.out_zp, L.lo, L.hi));
        }
    return y;
  }

  // conv1d_s8 / linear_s8 (k = 1): [len][Ci] -> [Lo][Co], int32 accumulators, int8 or int16 out.
  template <typename Out>
  std::vector<Out> conv1d(const std::vector<int8_t>& x, int len, int Ci, const ConvL& L, int Co, int k, int stride,
                          int pad, int Lo) const {
    std::vector<Out> y(static_cast<size_t>(Lo) * Co);
    for (int t = 0; t < Lo; ++t)
      for (int oc = 0; oc < Co; ++oc) {
        int32_t acc = static_cast<int32_t>((*L.bias)[oc]);
        for (int j = 0; j < k; ++j) {
          const int i = t * stride - pad + j;
          if (i < 0 || i >= len) continue;
          const int8_t* xp = &x[static_cast<size_t>(i) * Ci];
          const int64_t* wp = &(*L.w)[(static_cast<size_t>(oc) * k + j) * Ci];
          for (int ic = 0; ic < Ci; ++ic) acc += (int32_t{xp[ic]} - int32_t(L.in_zp)) * int32_t(wp[ic]);
        }
        y[static_cast<size_t>(t) * Co + oc] =
            static_cast<Out>(out_stage(acc, (*L.mult)[oc], (*L.shift)[oc], L.out_zp, L.lo, L.hi));
      }
    return y;
  }
  std::vector<int8_t> linear(const std::vector<int8_t>& x, int rows, int Ci, const ConvL& L, int Co) const {
    return conv1d<int8_t>(x, rows, Ci, L, Co, 1, 1, 0, rows);
  }

  // conv1d_s16_s8 / conv1d_s16_s16: int16 input (zero point 0), int64 accumulator and bias,
  // requantize64, clamp to the record's act_min / act_max.
  template <typename Out = int8_t>
  std::vector<Out> conv1d_s16(const std::vector<int16_t>& x, int len, int Ci, const ConvL& L, int Co, int k,
                              int pad) const {
    std::vector<Out> y(static_cast<size_t>(len) * Co);
    for (int t = 0; t < len; ++t)
      for (int oc = 0; oc < Co; ++oc) {
        int64_t acc = (*L.bias)[oc];
        for (int j = 0; j < k; ++j) {
          const int i = t - pad + j;
          if (i < 0 || i >= len) continue;
          for (int ic = 0; ic < Ci; ++ic)
            acc += int64_t{x[static_cast<size_t>(i) * Ci + ic]} * (*L.w)[(static_cast<size_t>(oc) * k + j) * Ci + ic];
        }
        const int64_t v = int64_t{fx::requantize64(acc, static_cast<int32_t>((*L.mult)[oc]),
                                                   static_cast<int>((*L.shift)[oc]))} + L.out_zp;
        y[static_cast<size_t>(t) * Co + oc] = static_cast<Out>(std::clamp(v, L.lo, L.hi));
      }
    return y;
  }

  // conv_transpose1d_s8: input i, tap j -> output t = i stride + j - pad; weights [out][k][in].
  std::vector<int8_t> conv_t1d(const std::vector<int8_t>& x, int len, int Ci, const ConvL& L, int Co, int k,
                               int stride, int pad, int Lo) const {
    std::vector<int32_t> acc(static_cast<size_t>(Lo) * Co);
    for (int t = 0; t < Lo; ++t)
      for (int oc = 0; oc < Co; ++oc) acc[static_cast<size_t>(t) * Co + oc] = static_cast<int32_t>((*L.bias)[oc]);
    for (int i = 0; i < len; ++i)
      for (int j = 0; j < k; ++j) {
        const int t = i * stride + j - pad;
        if (t < 0 || t >= Lo) continue;
        for (int oc = 0; oc < Co; ++oc) {
          int32_t s = 0;
          for (int ic = 0; ic < Ci; ++ic)
            s += (int32_t{x[static_cast<size_t>(i) * Ci + ic]} - int32_t(L.in_zp)) *
                 int32_t((*L.w)[(static_cast<size_t>(oc) * k + j) * Ci + ic]);
          acc[static_cast<size_t>(t) * Co + oc] += s;
        }
      }
    std::vector<int8_t> y(acc.size());
    for (int t = 0; t < Lo; ++t)
      for (int oc = 0; oc < Co; ++oc) {
        const size_t i = static_cast<size_t>(t) * Co + oc;
        y[i] = static_cast<int8_t>(out_stage(acc[i], (*L.mult)[oc], (*L.shift)[oc], L.out_zp, L.lo, L.hi));
      }
    return y;
  }

  // add_s8 (TFLite ADD) with a 12-field record; `a` int8 or (U-Net, int16 Mish output) int16.
  template <typename A>
  std::vector<int8_t> add(const std::vector<A>& a, const std::vector<int8_t>& b, uint32_t comp,
                          uint32_t layer) const {
    const Vec& p = sec(comp, layer, fmt::kParams);
    require(a.size() == b.size(), "int reference: add of different sizes");
    std::vector<int8_t> y(a.size());
    const int ls = static_cast<int>(p[6]);
    for (size_t i = 0; i < a.size(); ++i) {
      const int32_t x1 = rq(sat32((int64_t{a[i]} - p[0]) * (int64_t{1} << ls)), p[1], p[2]);
      const int32_t x2 = rq(sat32((int64_t{b[i]} - p[3]) * (int64_t{1} << ls)), p[4], p[5]);
      const int64_t v = sat32(int64_t{rq(sat32(int64_t{x1} + x2), p[7], p[8])} + p[9]);
      y[i] = static_cast<int8_t>(std::clamp<int64_t>(v, p[10], p[11]));
    }
    return y;
  }

  // group_norm_s8 (Out int8) / group_norm_s8_s16 (Out int16) over [len][C] in `groups` groups of
  // channels (fixed-point.md §7); the record's act_min / act_max are within Out.
  // In int16: group_norm_s16 of the int16 U-Net (same recipe, zero point 0).
  template <typename Out = int8_t, typename In = int8_t>
  std::vector<Out> norm(const std::vector<In>& x, int len, int C, int groups, uint32_t comp,
                        uint32_t layer) const {
    const Vec& p = sec(comp, layer, fmt::kParams);
    const Vec& gamma = sec(comp, layer, fmt::kGamma);
    const Vec& beta = sec(comp, layer, fmt::kBias);
    const Vec& mult = sec(comp, layer, fmt::kMult);
    const Vec& shift = sec(comp, layer, fmt::kShift);
    const int64_t zp = p[0];
    const int64_t eps = static_cast<int64_t>((static_cast<uint64_t>(static_cast<uint32_t>(p[2])) << 32) |
                                             static_cast<uint32_t>(p[1]));
    const int cg = C / groups;
    const int64_t n = int64_t{len} * cg;
    std::vector<Out> y(x.size());
    for (int g = 0; g < groups; ++g) {
      int64_t s1 = 0, s2 = 0;
      for (int t = 0; t < len; ++t)
        for (int c = g * cg; c < (g + 1) * cg; ++c) {
          const int64_t v = x[static_cast<size_t>(t) * C + c] - zp;
          s1 += v;
          s2 += v * v;
        }
      const int64_t V = std::max<int64_t>(1, n * s2 - s1 * s1 + eps);
      int q = 30;
      while (q > 0 && (static_cast<unsigned __int128>(V) << (2 * q)) >= (static_cast<unsigned __int128>(1) << 62)) --q;
      const uint64_t r = fx::isqrt_u64(static_cast<uint64_t>(V) << (2 * q));
      const uint64_t inv = ((uint64_t{1} << (30 + q)) + r / 2) / r;
      for (int t = 0; t < len; ++t)
        for (int c = g * cg; c < (g + 1) * cg; ++c) {
          const size_t i = static_cast<size_t>(t) * C + c;
          const int64_t xv = x[i] - zp;
          const int64_t z = sat16(sat32(rounding_divide_by_pot64((n * xv - s1) * static_cast<int64_t>(inv), 19)));
          const int32_t a = sat32(z * gamma[c] + beta[c]);
          y[i] = static_cast<Out>(out_stage(a, mult[c], shift[c], p[3], p[4], p[5]));
        }
    }
    return y;
  }
  std::vector<int8_t> layer_norm(const std::vector<int8_t>& x, int rows, int E, uint32_t comp, uint32_t layer) const {
    std::vector<int8_t> y(x.size());
    for (int r = 0; r < rows; ++r) {
      std::vector<int8_t> row(x.begin() + r * E, x.begin() + (r + 1) * E);
      std::vector<int8_t> o = norm(row, 1, E, 1, comp, layer);
      std::copy(o.begin(), o.end(), y.begin() + r * E);
    }
    return y;
  }

  std::vector<int8_t> lut(const std::vector<int8_t>& x, const Vec& table) const {
    std::vector<int8_t> y(x.size());
    for (size_t i = 0; i < x.size(); ++i) y[i] = static_cast<int8_t>(table[x[i] + 128]);
    return y;
  }

  // Mish of U-Net norm chain `chain` on its GroupNorm output z (int8 or int16 by norm_wide):
  // int8 z indexes a 256-entry table; int16 z interpolates the 513-entry table at u = z + 32768
  // (segment u / 128, weight (u mod 128) / 128, rounded half away from zero). Result saturated to
  // int8 or int16 by mish_wide, returned widened to int32.
  std::vector<int32_t> mish(const std::vector<int32_t>& z, int chain) const {
    const Vec& t = sec(fmt::kUnet, fmt::unet::norm_chain_layer(d_, chain) + 1, fmt::kTable);
    const bool in16 = fmt::unet::norm_wide(d_, chain), out16 = fmt::unet::mish_wide(d_, chain);
    std::vector<int32_t> y(z.size());
    for (size_t i = 0; i < z.size(); ++i) {
      int64_t v;
      if (in16) {
        const int64_t u = int64_t{z[i]} + 32768, seg = u / 128, f = u % 128;
        v = t[seg] + rounding_divide_by_pot64((t[seg + 1] - t[seg]) * f, 7);
      } else {
        v = t[z[i] + 128];
      }
      y[i] = out16 ? sat16(v) : sat8(v);
    }
    return y;
  }
  // GroupNorm then Mish of chain `chain` (model-format.md §3.4).
  std::vector<int32_t> norm_mish(const std::vector<int8_t>& h, int len, int C, int chain) const {
    const uint32_t layer = fmt::unet::norm_chain_layer(d_, chain);
    std::vector<int32_t> z;
    if (fmt::unet::norm_wide(d_, chain)) {
      const std::vector<int16_t> n = norm<int16_t>(h, len, C, d_.groups, fmt::kUnet, layer);
      z.assign(n.begin(), n.end());
    } else {
      const std::vector<int8_t> n = norm<int8_t>(h, len, C, d_.groups, fmt::kUnet, layer);
      z.assign(n.begin(), n.end());
    }
    return mish(z, chain);
  }

  // softmax_s8_s16 per row of [rows][cols] (Q15 out).
  static void softmax(const int8_t* x, int rows, int cols, const Vec& table, int16_t* P) {
    for (int m = 0; m < rows; ++m) {
      const int8_t* s = x + static_cast<size_t>(m) * cols;
      const int mx = *std::max_element(s, s + cols);
      uint32_t S = 0;
      for (int n = 0; n < cols; ++n) S += static_cast<uint32_t>(table[mx - s[n]]);
      const uint64_t inv = ((uint64_t{1} << 30) + S / 2) / S;
      for (int n = 0; n < cols; ++n) {
        const uint64_t e = static_cast<uint64_t>(table[mx - s[n]]);
        P[static_cast<size_t>(m) * cols + n] = static_cast<int16_t>(std::min<uint64_t>(32767, (e * inv + (1u << 14)) >> 15));
      }
    }
  }

  // Multi-head attention at base `a` of component `comp` (model-format.md §3.1).
  std::vector<int8_t> attention(const std::vector<int8_t>& q_in, int Lq, const std::vector<int8_t>& k_in,
                                const std::vector<int8_t>& v_in, int Lk, uint32_t comp, uint32_t a) const {
    const int E = d_.d_model, Hh = d_.heads, D = E / Hh;
    const std::vector<int8_t> Q = linear(q_in, Lq, E, conv(comp, a + fmt::enc::kAttnQ), E);
    const std::vector<int8_t> K = linear(k_in, Lk, E, conv(comp, a + fmt::enc::kAttnK), E);
    const std::vector<int8_t> V = linear(v_in, Lk, E, conv(comp, a + fmt::enc::kAttnV), E);
    const Vec& sp = sec(comp, a + fmt::enc::kAttnScores, fmt::kParams);
    const Vec& table = sec(comp, a + fmt::enc::kAttnSoftmax, fmt::kTable);
    const Vec& pv = sec(comp, a + fmt::enc::kAttnPV, fmt::kParams);
    std::vector<int8_t> O(static_cast<size_t>(Lq) * E);
    std::vector<int8_t> scores(static_cast<size_t>(Lq) * Lk);
    std::vector<int16_t> P(scores.size());
    for (int h = 0; h < Hh; ++h) {
      // scores = matmul_s8(Qh, Kh^T), per-tensor output stage, full int8 range.
      for (int m = 0; m < Lq; ++m)
        for (int n = 0; n < Lk; ++n) {
          int32_t acc = 0;
          for (int j = 0; j < D; ++j)
            acc += (int32_t{Q[static_cast<size_t>(m) * E + h * D + j]} - int32_t(sp[0])) *
                   (int32_t{K[static_cast<size_t>(n) * E + h * D + j]} - int32_t(sp[1]));
          scores[static_cast<size_t>(m) * Lk + n] = static_cast<int8_t>(out_stage(acc, sp[2], sp[3], sp[4], -128, 127));
        }
      softmax(scores.data(), Lq, Lk, table, P.data());
      // pv_s16_s8.
      for (int m = 0; m < Lq; ++m)
        for (int n = 0; n < D; ++n) {
          int32_t acc = 0;
          for (int k = 0; k < Lk; ++k)
            acc += int32_t{P[static_cast<size_t>(m) * Lk + k]} *
                   (int32_t{V[static_cast<size_t>(k) * E + h * D + n]} - int32_t(pv[0]));
          O[static_cast<size_t>(m) * E + h * D + n] = sat8(sat32(int64_t{rq(acc, pv[1], pv[2])} + pv[3]));
        }
    }
    return linear(O, Lq, E, conv(comp, a + fmt::enc::kAttnOut), E);
  }

  const QuantizedModel& m_;
  const fmt::Dims& d_;
};

// dp family (model-format.md 3.6) after the backbone: pool conv -> spatial softmax -> expected
// coordinates -> linear = g.
void encode_global(const Graph& g, const fmt::Dims& d, uint32_t comp, int h, int w, int cb, CameraTrace& tr) {
  const int nk = d.spatial_keypoints, L = h * w, E = d.d_model;
  const uint32_t ab = fmt::enc::after_backbone(d);
  int hh, ww;
  tr.pool = g.conv2d(tr.backbone, h, w, cb, g.conv(comp, ab + fmt::enc::kPoolConv), nk, 1, 1, 0, hh, ww);
  std::vector<int8_t> rows(static_cast<size_t>(nk) * L);
  for (int l = 0; l < L; ++l)
    for (int k = 0; k < nk; ++k) rows[static_cast<size_t>(k) * L + l] = tr.pool[static_cast<size_t>(l) * nk + k];
  tr.spatial_probs.resize(rows.size());
  Graph::softmax(rows.data(), nk, L, g.sec(comp, ab + fmt::enc::kSpatialSoftmax, fmt::kTable), tr.spatial_probs.data());
  // linspace(-1, 1, n)[i] in Q14 = div_round(2^15 i, n - 1) - 2^14.
  auto grid = [](int i, int n) -> int64_t {
    if (n <= 1) return 0;
    return (int64_t{2} * 32768 * i + (n - 1)) / (int64_t{2} * (n - 1)) - 16384;
  };
  const Vec& ep = g.sec(comp, ab + fmt::enc::kSpatialSoftmax, fmt::kParams);
  tr.spatial_coords.resize(static_cast<size_t>(2) * nk);
  for (int k = 0; k < nk; ++k) {
    int64_t ax = 0, ay = 0;
    for (int l = 0; l < L; ++l) {
      const int64_t p = tr.spatial_probs[static_cast<size_t>(k) * L + l];
      ax += p * grid(l % w, w);
      ay += p * grid(l / w, h);
    }
    require(ax == sat32(ax) && ay == sat32(ay), "int reference: spatial expectation outside int32");
    tr.spatial_coords[2 * k] = sat8(int64_t{rq(static_cast<int32_t>(ax), ep[0], ep[1])} + ep[2]);
    tr.spatial_coords[2 * k + 1] = sat8(int64_t{rq(static_cast<int32_t>(ay), ep[0], ep[1])} + ep[2]);
  }
  tr.features = g.linear(tr.spatial_coords, 1, 2 * nk, g.conv(comp, ab + fmt::enc::kGlobalLinear), E);
}

}  // namespace

int32_t pixel_to_unit_q16(int32_t px_q16, int32_t size) {
  const int64_t maxp = int64_t{size - 1} << 16;
  const int64_t p = std::clamp<int64_t>(px_q16, 0, maxp);
  const int64_t n = 2 * p, d = size - 1;
  return static_cast<int32_t>((n + d / 2) / d - 65536);  // n >= 0: half away from zero = half up
}

int32_t unit_to_pixel_q16(int32_t unit_q16, int32_t size) {
  return sat32(rounding_divide_by_pot64((int64_t{unit_q16} + 65536) * (size - 1), 1));
}

IntReference::IntReference(const QuantizedModel& m) : m_(m) {
  require(fmt::dims_valid(m.dims), "int reference: invalid model dimensions");
}

FrameTrace IntReference::encode_frame(const uint8_t* rgb) const {
  const Graph g(m_);
  const fmt::Dims& d = m_.dims;
  const int H = d.image_height, W = d.image_width, E = d.d_model, K = d.keypoints, L = d.tokens();
  FrameTrace out;
  out.cameras.resize(d.cameras);
  for (int c = 0; c < d.cameras; ++c) {
    const uint32_t comp = static_cast<uint32_t>(1 + c);
    CameraTrace& tr = out.cameras[c];
    std::vector<int8_t> x(static_cast<size_t>(H) * W * 3);
    const uint8_t* img = rgb + static_cast<size_t>(c) * H * W * 3;
    for (size_t i = 0; i < x.size(); ++i) x[i] = static_cast<int8_t>(int{img[i]} - 128);
    int h = 0, w = 0;
    tr.stem = g.conv2d(x, H, W, 3, g.conv(comp, fmt::enc::kStem), d.stage_widths[0], 7, 2, 3, h, w);
    // maxpool 3x3 / 2, pad 1: maximum over the valid taps.
    const int C0 = d.stage_widths[0], ph = (h + 2 - 3) / 2 + 1, pw = (w + 2 - 3) / 2 + 1;
    std::vector<int8_t> pool(static_cast<size_t>(ph) * pw * C0);
    for (int oy = 0; oy < ph; ++oy)
      for (int ox = 0; ox < pw; ++ox)
        for (int ch = 0; ch < C0; ++ch) {
          int mx = -129;
          for (int ky = 0; ky < 3; ++ky)
            for (int kx = 0; kx < 3; ++kx) {
              const int iy = oy * 2 - 1 + ky, ix = ox * 2 - 1 + kx;
              if (iy < 0 || iy >= h || ix < 0 || ix >= w) continue;
              mx = std::max<int>(mx, tr.stem[(static_cast<size_t>(iy) * w + ix) * C0 + ch]);
            }
          pool[(static_cast<size_t>(oy) * pw + ox) * C0 + ch] = static_cast<int8_t>(mx);
        }
    x = std::move(pool);
    h = ph;
    w = pw;
    int in = C0;
    for (int s = 0; s < d.stages; ++s)
      for (int b = 0; b < d.blocks_per_stage; ++b) {
        const int out_c = d.stage_widths[s], stride = (s > 0 && b == 0) ? 2 : 1;
        const bool down = stride != 1 || in != out_c;
        const uint32_t base = fmt::enc::block_base(static_cast<uint32_t>(s * d.blocks_per_stage + b));
        int h1, w1, h2, w2;
        const std::vector<int8_t> a = g.conv2d(x, h, w, in, g.conv(comp, base + 0), out_c, 3, stride, 1, h1, w1);
        const std::vector<int8_t> y = g.conv2d(a, h1, w1, out_c, g.conv(comp, base + 1), out_c, 3, 1, 1, h2, w2);
        std::vector<int8_t> skip = x;
        if (down) {
          int h3, w3;
          skip = g.conv2d(x, h, w, in, g.conv(comp, base + 2), out_c, 1, stride, 0, h3, w3);
        }
        x = g.add(y, skip, comp, base + 3);
        h = h2;
        w = w2;
        in = out_c;
      }
    tr.backbone = x;
    const uint32_t ab = fmt::enc::after_backbone(d);
    if (fmt::is_global_family(d.variant)) {
      encode_global(g, d, comp, h, w, in, tr);
      continue;
    }
    int hh, ww;
    tr.tokens = g.conv2d(x, h, w, in, g.conv(comp, ab + fmt::enc::kInputProj), E, 1, 1, 0, hh, ww);
    const Vec& pv = g.sec(comp, ab + fmt::enc::kPos, fmt::kConst);
    const std::vector<int8_t> pos(pv.begin(), pv.end());
    std::vector<int8_t> mem = tr.tokens;
    for (int l = 0; l < d.encoder_layers; ++l) {
      const uint32_t B = fmt::enc::encoder_layer_base(d, static_cast<uint32_t>(l));
      const std::vector<int8_t> qk = g.add(mem, pos, comp, B + 0);
      const std::vector<int8_t> sa = g.attention(qk, L, qk, mem, L, comp, B);
      const std::vector<int8_t> n1 = g.layer_norm(g.add(mem, sa, comp, B + 8), L, E, comp, B + 9);
      const std::vector<int8_t> hid = g.linear(n1, L, E, g.conv(comp, B + 10), d.ffn_dim);
      const std::vector<int8_t> ff = g.linear(hid, L, d.ffn_dim, g.conv(comp, B + 11), E);
      mem = g.layer_norm(g.add(n1, ff, comp, B + 12), L, E, comp, B + 13);
      tr.encoder_layers.push_back(mem);
    }
    tr.memory_pos = g.add(mem, pos, comp, ab + fmt::enc::kMemoryPos);
    const Vec& qv = g.sec(comp, ab + fmt::enc::kQueryPos, fmt::kConst);
    const std::vector<int8_t> qpos(qv.begin(), qv.end());
    std::vector<int8_t> tgt(static_cast<size_t>(K) * E, 0);
    for (int l = 0; l < d.decoder_layers; ++l) {
      const uint32_t B = fmt::enc::decoder_layer_base(d, static_cast<uint32_t>(l));
      const std::vector<int8_t> qk = g.add(tgt, qpos, comp, B + 0);
      const std::vector<int8_t> sa = g.attention(qk, K, qk, tgt, K, comp, B);
      const std::vector<int8_t> n1 = g.layer_norm(g.add(tgt, sa, comp, B + 8), K, E, comp, B + 9);
      const std::vector<int8_t> cq = g.add(n1, qpos, comp, B + 10);
      const std::vector<int8_t> ca = g.attention(cq, K, tr.memory_pos, mem, L, comp, B + 10);
      const std::vector<int8_t> n2 = g.layer_norm(g.add(n1, ca, comp, B + 18), K, E, comp, B + 19);
      const std::vector<int8_t> hid = g.linear(n2, K, E, g.conv(comp, B + 20), d.ffn_dim);
      const std::vector<int8_t> ff = g.linear(hid, K, d.ffn_dim, g.conv(comp, B + 21), E);
      tgt = g.layer_norm(g.add(n2, ff, comp, B + 22), K, E, comp, B + 23);
      tr.decoder_layers.push_back(tgt);
    }
    tr.features = g.layer_norm(tgt, K, E, comp, ab + fmt::enc::kDecoderNorm);
    // head_q16: int32 unit coordinates, no zero point, no clamp.
    const uint32_t hd = ab + fmt::enc::kHead;
    const Vec& hp = g.sec(comp, hd, fmt::kParams);
    const Vec& hw = g.sec(comp, hd, fmt::kWeights);
    const Vec& hb = g.sec(comp, hd, fmt::kBias);
    const Vec& hm = g.sec(comp, hd, fmt::kMult);
    const Vec& hs = g.sec(comp, hd, fmt::kShift);
    tr.keypoints_q16.resize(static_cast<size_t>(K) * 2);
    for (int k = 0; k < K; ++k)
      for (int j = 0; j < 2; ++j) {
        int32_t acc = static_cast<int32_t>(hb[j]);
        for (int e = 0; e < E; ++e)
          acc += (int32_t{tr.features[static_cast<size_t>(k) * E + e]} - int32_t(hp[0])) * int32_t(hw[j * E + e]);
        tr.keypoints_q16[2 * k + j] = rq(acc, hm[j], hs[j]);
      }
  }
  return out;
}

std::vector<int8_t> IntReference::condition(const FrameTrace* frames, const int32_t* state_q16,
                                            const KeypointOverride* overrides, std::vector<int8_t>* merged) const {
  const Graph g(m_);
  const fmt::Dims& d = m_.dims;
  const int C = d.cameras, K = d.keypoints, E = d.d_model, zw = d.z_width(), Ds = d.state_dim;
  const int step_w = d.cond_step_width();
  const bool coord = d.variant == fmt::kVariantCoord, global = fmt::is_global_family(d.variant);
  const int vec_w = d.cond_vectors() * zw;
  std::vector<int8_t> mg(static_cast<size_t>(d.cond_dim()));
  if (merged) merged->assign(static_cast<size_t>(d.obs_horizon) * C * K * zw, 0);
  const Vec& norm_mid = g.sec(fmt::kGlobal, fmt::glob::kNormalizer, fmt::kConst);
  const Vec& norm_inv = g.sec(fmt::kGlobal, fmt::glob::kNormalizer, fmt::kExtra);
  const Vec& stp = g.sec(fmt::kGlobal, fmt::glob::kStateCond, fmt::kParams);
  const Vec& stt = g.sec(fmt::kGlobal, fmt::glob::kStateCond, fmt::kTable);
  for (int o = 0; o < d.obs_horizon; ++o) {
    const FrameTrace& fr = frames[o];
    require(static_cast<int>(fr.cameras.size()) == C, "int reference: frame has the wrong camera count");
    const KeypointOverride* ov = overrides ? &overrides[o] : nullptr;
    const bool any = ov && !ov->mask.empty();
    if (any)
      require(ov->mask.size() == static_cast<size_t>(C) * K && ov->unit_q16.size() == static_cast<size_t>(C) * K * 2,
              "int reference: override must be mask [C*K] and coordinates [C*K][2]");
    for (int c = 0; c < C && global; ++c) {  // Mish(g); the prompt is in the image (markers)
      const Vec& gt = g.sec(static_cast<uint32_t>(1 + c), fmt::enc::after_backbone(d) + fmt::enc::kGlobalMish, fmt::kTable);
      for (int e = 0; e < E; ++e)
        mg[static_cast<size_t>(o) * step_w + static_cast<size_t>(c) * E + e] =
            static_cast<int8_t>(gt[fr.cameras[c].features[e] + 128]);
    }
    for (int c = 0; c < C && !global; ++c) {
      const uint32_t comp = static_cast<uint32_t>(1 + c), ab = fmt::enc::after_backbone(d);
      for (int k = 0; k < K; ++k) {
        const size_t ck = static_cast<size_t>(c) * K + k;
        const bool use_ov = any && ov->mask[ck];
        int8_t* z_out = merged ? merged->data() + (static_cast<size_t>(o) * C * K + ck) * zw : nullptr;
        int8_t* dst = mg.data() + static_cast<size_t>(o) * step_w + ck * zw;
        if (coord) {
          const Vec& cp = g.sec(fmt::kGlobal, fmt::glob::kCoordCond, fmt::kParams);
          const Vec& ct = g.sec(fmt::kGlobal, fmt::glob::kCoordCond, fmt::kTable);
          for (int j = 0; j < 2; ++j) {
            const int32_t v = use_ov ? ov->unit_q16[2 * ck + j] : fr.cameras[c].keypoints_q16[2 * k + j];
            const int8_t q = sat8(sat32(int64_t{rq(v, cp[0], cp[1])} + cp[2]));
            if (z_out) z_out[j] = q;
            dst[j] = static_cast<int8_t>(ct[q + 128]);
          }
          continue;
        }
        std::vector<int8_t> z(fr.cameras[c].features.begin() + k * E, fr.cameras[c].features.begin() + (k + 1) * E);
        if (use_ov) {
          // override_s8: z = A^+ (p - b) in the features' quantization.
          const Vec& op = g.sec(comp, ab + fmt::enc::kOverride, fmt::kParams);
          const Vec& ap = g.sec(comp, ab + fmt::enc::kOverride, fmt::kWeights);
          const Vec& ob = g.sec(comp, ab + fmt::enc::kOverride, fmt::kBias);
          for (int e = 0; e < E; ++e) {
            int64_t acc = 0;
            for (int j = 0; j < 2; ++j)
              acc += ap[2 * e + j] * (std::clamp<int64_t>(ov->unit_q16[2 * ck + j], -(1 << 17), 1 << 17) - ob[j]);
            z[e] = sat8(int64_t{sat32(rounding_divide_by_pot64(acc, 30))} + op[0]);
          }
        }
        const Vec& ft = g.sec(comp, ab + fmt::enc::kFeatureMish, fmt::kTable);
        for (int e = 0; e < E; ++e) {
          if (z_out) z_out[e] = z[e];
          dst[e] = static_cast<int8_t>(ft[z[e] + 128]);
        }
      }
    }
    for (int i = 0; i < Ds; ++i) {
      const int64_t s = state_q16[static_cast<size_t>(o) * Ds + i];
      const int32_t n = sat32(rounding_divide_by_pot64((s - norm_mid[i]) * norm_inv[i], 16));
      const int8_t q = sat8(sat32(int64_t{rq(n, stp[0], stp[1])} + stp[2]));
      mg[static_cast<size_t>(o) * step_w + C * vec_w + i] = static_cast<int8_t>(stt[q + 128]);
    }
  }
  return mg;
}

std::vector<std::vector<int32_t>> IntReference::film_accumulators(const std::vector<int8_t>& mg) const {
  const Graph g(m_);
  const fmt::Dims& d = m_.dims;
  const int Dg = d.cond_dim();
  require(static_cast<int>(mg.size()) == Dg, "int reference: mish cond has the wrong size");
  const int64_t zp = g.sec(fmt::kGlobal, fmt::glob::kMishCond, fmt::kParams)[0];
  std::vector<std::vector<int32_t>> G(d.res_blocks());
  for (int r = 0; r < d.res_blocks(); ++r) {
    int in, out, len;
    fmt::unet::res_channels(d, r, &in, &out, &len);
    const Vec& W = g.sec(fmt::kUnet, fmt::unet::res_base(r) + fmt::unet::kFilm, fmt::kWeights);
    G[r].resize(2 * out);
    for (int c = 0; c < 2 * out; ++c) {
      int32_t acc = 0;
      for (int i = 0; i < Dg; ++i) acc += (int32_t{mg[i]} - int32_t(zp)) * int32_t(W[static_cast<size_t>(c) * Dg + i]);
      G[r][c] = acc;
    }
  }
  return G;
}

std::vector<int16_t> IntReference::unet(const std::vector<int16_t>& x, int k,
                                        const std::vector<std::vector<int32_t>>& G) const {
  if (m_.dims.unet_s16) return unet_s16(x, k, G);
  const Graph g(m_);
  const fmt::Dims& d = m_.dims;
  const int Lv = d.unet_levels, ks = d.kernel_size, Da = d.action_dim;
  using fmt::kUnet;
  namespace u = fmt::unet;
  // One ConditionalResidualBlock1D; X is int8 [len][in] except for r = 0 (int16 sample x).
  auto res = [&](int r, const std::vector<int8_t>& X) {
    int in, out, len;
    u::res_channels(d, r, &in, &out, &len);
    const uint32_t b = u::res_base(r);
    std::vector<int8_t> h = r == 0 ? g.conv1d_s16(x, len, in, g.conv(kUnet, b + u::kB0Conv), out, ks, ks / 2)
                                   : g.conv1d<int8_t>(X, len, in, g.conv(kUnet, b + u::kB0Conv), out, ks, 1, ks / 2, len);
    const std::vector<int32_t> hm = g.norm_mish(h, len, out, 2 * r);
    // FiLM: a = G + T[k]; Sc int16, Bc int32; film_s8 (film_s16_s8 on an int16 hm, h_zp 0).
    const Vec& fp = g.sec(kUnet, b + u::kFilm, fmt::kParams);
    const Vec& fm = g.sec(kUnet, b + u::kFilm, fmt::kMult);
    const Vec& fs = g.sec(kUnet, b + u::kFilm, fmt::kShift);
    const Vec& T = g.sec(kUnet, b + u::kFilm, fmt::kTable);
    std::vector<int8_t> hf(h.size());
    for (int c = 0; c < out; ++c) {
      const int32_t as = sat32(int64_t{G[r][c]} + T[static_cast<size_t>(k) * 2 * out + c]);
      const int32_t ab = sat32(int64_t{G[r][out + c]} + T[static_cast<size_t>(k) * 2 * out + out + c]);
      const int64_t Sc = sat16(rq(as, fm[c], fs[c]));
      const int64_t Bc = rq(ab, fm[out + c], fs[out + c]);
      for (int t = 0; t < len; ++t) {
        const size_t i = static_cast<size_t>(t) * out + c;
        const int32_t a = sat32(Sc * (int64_t{hm[i]} - fp[0]) + Bc);
        hf[i] = sat8(sat32(int64_t{rq(a, fp[1], fp[2])} + fp[3]));
      }
    }
    const std::vector<int32_t> h1 =
        g.norm_mish(g.conv1d<int8_t>(hf, len, out, g.conv(kUnet, b + u::kB1Conv), out, ks, 1, ks / 2, len), len, out,
                    2 * r + 1);
    std::vector<int8_t> rs;
    if (in != out)
      rs = r == 0 ? g.conv1d_s16(x, len, in, g.conv(kUnet, b + u::kResConv), out, 1, 0)
                  : g.conv1d<int8_t>(X, len, in, g.conv(kUnet, b + u::kResConv), out, 1, 1, 0, len);
    else
      rs = X;
    return g.add(h1, rs, kUnet, b + u::kResAdd);
  };
  const uint32_t T = u::tail_base(d);
  std::vector<std::vector<int8_t>> skip(Lv);
  std::vector<int8_t> X;
  int len = d.action_horizon;
  for (int i = 0; i < Lv; ++i) {
    X = res(2 * i, X);
    skip[i] = res(2 * i + 1, X);
    if (i + 1 < Lv) {
      X = g.conv1d<int8_t>(skip[i], len, d.down_dims[i], g.conv(kUnet, T + u::kDown + i), d.down_dims[i], 3, 2, 1,
                           len / 2);
      len /= 2;
    } else {
      X = skip[i];
    }
  }
  X = res(2 * Lv, X);
  X = res(2 * Lv + 1, X);
  for (int j = 0; j + 1 < Lv; ++j) {
    const int ca = d.down_dims[Lv - 1 - j], cb = d.down_dims[Lv - 1 - j];
    const std::vector<int8_t>& S = skip[Lv - 1 - j];
    const Vec& cp = g.sec(kUnet, T + u::kConcat + j, fmt::kParams);
    std::vector<int8_t> cat(static_cast<size_t>(len) * (ca + cb));
    for (int t = 0; t < len; ++t) {
      for (int c = 0; c < ca; ++c)
        cat[static_cast<size_t>(t) * (ca + cb) + c] =
            sat8(sat32(int64_t{rq(int32_t{X[static_cast<size_t>(t) * ca + c]} - int32_t(cp[0]), cp[1], cp[2])} + cp[6]));
      for (int c = 0; c < cb; ++c)
        cat[static_cast<size_t>(t) * (ca + cb) + ca + c] =
            sat8(sat32(int64_t{rq(int32_t{S[static_cast<size_t>(t) * cb + c]} - int32_t(cp[3]), cp[4], cp[5])} + cp[6]));
    }
    X = res(2 * Lv + 2 + 2 * j, cat);
    X = res(2 * Lv + 3 + 2 * j, X);
    const int dn = d.down_dims[Lv - 2 - j];
    X = g.conv_t1d(X, len, dn, g.conv(kUnet, T + u::kUp + j), dn, 4, 2, 1, 2 * len);
    len *= 2;
  }
  const int d0 = d.down_dims[0];
  X = g.conv1d<int8_t>(X, len, d0, g.conv(kUnet, T + u::kFinalConv), d0, ks, 1, ks / 2, len);
  const int final_chain = 2 * d.res_blocks();
  const std::vector<int32_t> fm = g.norm_mish(X, len, d0, final_chain);
  if (u::mish_wide(d, final_chain))
    return g.conv1d_s16<int16_t>(std::vector<int16_t>(fm.begin(), fm.end()), len, d0, g.conv(kUnet, T + u::kEpsConv),
                                 Da, 1, 0);
  return g.conv1d<int16_t>(std::vector<int8_t>(fm.begin(), fm.end()), len, d0, g.conv(kUnet, T + u::kEpsConv), Da, 1,
                           1, 0, len);
}

SampleTrace IntReference::sample(const std::vector<int8_t>& mg, uint64_t seed) const {
  const fmt::Dims& d = m_.dims;
  const Graph g(m_);
  const size_t n = static_cast<size_t>(d.action_horizon) * d.action_dim;
  SampleTrace tr;
  tr.x_init.resize(n);
  gaussian_fill_q12(tr.x_init.data(), n, seed, fmt::kNoiseStream, 0);
  const auto G = film_accumulators(mg);
  const Vec& co = g.sec(fmt::kGlobal, fmt::glob::kDdim, fmt::kTable);
  std::vector<int16_t> x = tr.x_init;
  for (int k = 0; k < d.ddim_steps; ++k) {
    const std::vector<int16_t> eps = unet(x, k, G);
    const int64_t* c = &co[static_cast<size_t>(fmt::kDdimCoeffs) * k];
    const int64_t A = c[0], B = c[1], Cc = c[2], D = c[3], S = c[4];
    std::vector<int16_t> z(n, 0);
    if (S != 0) gaussian_fill_q12(z.data(), n, seed, fmt::kNoiseStream, (static_cast<uint64_t>(k) + 1) * n);
    for (size_t i = 0; i < n; ++i) {
      const int64_t x0 = std::clamp<int64_t>(rounding_divide_by_pot64(A * x[i] - B * eps[i], 32), -4096, 4096);
      x[i] = sat16(rounding_divide_by_pot64(Cc * x0 + D * eps[i] + S * z[i], 32));
    }
    tr.eps.push_back(eps);
    tr.x.push_back(x);
  }
  const Vec& amid = g.sec(fmt::kGlobal, fmt::glob::kNormalizer, fmt::kExtra2);
  const Vec& ahalf = g.sec(fmt::kGlobal, fmt::glob::kNormalizer, fmt::kExtra3);
  tr.actions_q16.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const int a = static_cast<int>(i % d.action_dim);
    tr.actions_q16[i] = sat32(amid[a] + rounding_divide_by_pot64(int64_t{x[i]} * ahalf[a], 12));
  }
  return tr;
}

// ---- the int16 U-Net ------------------------------------------------------------------------
// Every activation int16 with zero point 0 (model-format.md §3.4 "int16 U-Net"): the int8 graph's
// operations with int16 tensors, int64 conv accumulators and bias, requantize64; written here
// from the spec, in int64, independently of target/src/kernels/wide.cpp.
std::vector<int16_t> IntReference::unet_s16(const std::vector<int16_t>& x, int k,
                                            const std::vector<std::vector<int32_t>>& G) const {
  const fmt::Dims& d = m_.dims;
  const int Lv = d.unet_levels, ks = d.kernel_size;
  using fmt::kUnet;
  namespace u = fmt::unet;
  using V16 = std::vector<int16_t>;
  auto S = [&](uint32_t layer, uint32_t role) -> const Vec& { return m_.at(fmt::section_id(kUnet, layer, role)); };
  auto clamp16 = [](int64_t v, int64_t lo, int64_t hi) { return static_cast<int16_t>(std::clamp(v, lo, hi)); };
  // conv1d: [len][Ci] -> [Lo][Co], Lo = (len + 2 pad - kk) / stride + 1.
  auto conv = [&](const V16& in, int len, int Ci, uint32_t layer, int Co, int kk, int stride, int pad) {
    const Vec& p = S(layer, fmt::kParams);
    const Vec &w = S(layer, fmt::kWeights), &b = S(layer, fmt::kBias), &m = S(layer, fmt::kMult), &sh = S(layer, fmt::kShift);
    const int Lo = (len + 2 * pad - kk) / stride + 1;
    V16 y(static_cast<size_t>(Lo) * Co);
    for (int t = 0; t < Lo; ++t)
      for (int oc = 0; oc < Co; ++oc) {
        int64_t acc = b[oc];
        for (int j = 0; j < kk; ++j) {
          const int i = t * stride - pad + j;
          if (i < 0 || i >= len) continue;
          for (int ic = 0; ic < Ci; ++ic) acc += int64_t{in[static_cast<size_t>(i) * Ci + ic]} * w[(static_cast<size_t>(oc) * kk + j) * Ci + ic];
        }
        y[static_cast<size_t>(t) * Co + oc] = clamp16(int64_t{fx::requantize64(acc, int32_t(m[oc]), int(sh[oc]))} + p[1], p[2], p[3]);
      }
    return y;
  };
  // GroupNorm (fixed-point.md "Normalisation", x' = x - zp with zp 0) then the 513-entry Mish.
  // GroupNorm (Graph::norm with int16 in and out) then the 513-entry Mish, interpolated.
  const Graph g(m_);
  auto norm_mish = [&](const V16& h, int len, int C, int chain) {
    const uint32_t layer = u::norm_chain_layer(d, chain);
    const Vec& t = S(layer + 1, fmt::kTable);
    V16 y = g.norm<int16_t, int16_t>(h, len, C, d.groups, kUnet, layer);
    for (int16_t& z : y) {
      const int64_t uu = int64_t{z} + 32768, seg = uu / 128, f = uu % 128;
      z = sat16(t[seg] + rounding_divide_by_pot64((t[seg + 1] - t[seg]) * f, 7));
    }
    return y;
  };
  auto add = [&](const V16& a, const V16& b, uint32_t layer) {
    const Vec& p = S(layer, fmt::kParams);
    V16 y(a.size());
    for (size_t i = 0; i < a.size(); ++i) {
      const int32_t x1 = rq(sat32((int64_t{a[i]} - p[0]) * (int64_t{1} << p[6])), p[1], p[2]);
      const int32_t x2 = rq(sat32((int64_t{b[i]} - p[3]) * (int64_t{1} << p[6])), p[4], p[5]);
      y[i] = clamp16(sat32(int64_t{rq(sat32(int64_t{x1} + x2), p[7], p[8])} + p[9]), p[10], p[11]);
    }
    return y;
  };
  auto res = [&](int r, const V16& X) {
    int in, out, len;
    u::res_channels(d, r, &in, &out, &len);
    const uint32_t b = u::res_base(r);
    const V16 hm = norm_mish(conv(X, len, in, b + u::kB0Conv, out, ks, 1, ks / 2), len, out, 2 * r);
    const Vec &fp = S(b + u::kFilm, fmt::kParams), &fm = S(b + u::kFilm, fmt::kMult), &fs = S(b + u::kFilm, fmt::kShift);
    const Vec& T = S(b + u::kFilm, fmt::kTable);
    V16 hf(hm.size());
    for (int c = 0; c < out; ++c) {
      const int32_t as = sat32(int64_t{G[r][c]} + T[static_cast<size_t>(k) * 2 * out + c]);
      const int32_t ab = sat32(int64_t{G[r][out + c]} + T[static_cast<size_t>(k) * 2 * out + out + c]);
      const int64_t Sc = sat16(rq(as, fm[c], fs[c]));
      const int64_t Bc = rq(ab, fm[out + c], fs[out + c]);
      for (int t = 0; t < len; ++t) {
        const size_t i = static_cast<size_t>(t) * out + c;
        hf[i] = sat16(rq(sat32(Sc * hm[i] + Bc), fp[1], fp[2]));
      }
    }
    const V16 h1 = norm_mish(conv(hf, len, out, b + u::kB1Conv, out, ks, 1, ks / 2), len, out, 2 * r + 1);
    return add(h1, in != out ? conv(X, len, in, b + u::kResConv, out, 1, 1, 0) : X, b + u::kResAdd);
  };
  const uint32_t T = u::tail_base(d);
  std::vector<V16> skip(Lv);
  V16 X = x;
  int len = d.action_horizon;
  for (int i = 0; i < Lv; ++i) {
    X = res(2 * i, X);
    skip[i] = res(2 * i + 1, X);
    if (i + 1 < Lv) {
      X = conv(skip[i], len, d.down_dims[i], T + u::kDown + i, d.down_dims[i], 3, 2, 1);
      len /= 2;
    } else {
      X = skip[i];
    }
  }
  X = res(2 * Lv, X);
  X = res(2 * Lv + 1, X);
  for (int j = 0; j + 1 < Lv; ++j) {
    const int ca = d.down_dims[Lv - 1 - j];
    const V16& Sk = skip[Lv - 1 - j];
    const Vec& cp = S(T + u::kConcat + j, fmt::kParams);
    V16 cat(static_cast<size_t>(len) * 2 * ca);
    for (int t = 0; t < len; ++t)
      for (int c = 0; c < ca; ++c) {
        cat[static_cast<size_t>(t) * 2 * ca + c] = sat16(rq(X[static_cast<size_t>(t) * ca + c], cp[1], cp[2]));
        cat[static_cast<size_t>(t) * 2 * ca + ca + c] = sat16(rq(Sk[static_cast<size_t>(t) * ca + c], cp[4], cp[5]));
      }
    X = res(2 * Lv + 3 + 2 * j, res(2 * Lv + 2 + 2 * j, cat));
    // conv_transpose1d: input i, tap jj -> output t = 2 i + jj - 1.
    const int dn = d.down_dims[Lv - 2 - j];
    const uint32_t up = T + u::kUp + j;
    const Vec& p = S(up, fmt::kParams);
    const Vec &w = S(up, fmt::kWeights), &b = S(up, fmt::kBias), &m = S(up, fmt::kMult), &sh = S(up, fmt::kShift);
    std::vector<int64_t> acc(static_cast<size_t>(2 * len) * dn);
    for (int t = 0; t < 2 * len; ++t)
      for (int oc = 0; oc < dn; ++oc) acc[static_cast<size_t>(t) * dn + oc] = b[oc];
    for (int i = 0; i < len; ++i)
      for (int jj = 0; jj < 4; ++jj) {
        const int t = 2 * i + jj - 1;
        if (t < 0 || t >= 2 * len) continue;
        for (int oc = 0; oc < dn; ++oc)
          for (int ic = 0; ic < dn; ++ic)
            acc[static_cast<size_t>(t) * dn + oc] += int64_t{X[static_cast<size_t>(i) * dn + ic]} * w[(static_cast<size_t>(oc) * 4 + jj) * dn + ic];
      }
    V16 yv(acc.size());
    for (int t = 0; t < 2 * len; ++t)
      for (int oc = 0; oc < dn; ++oc) {
        const size_t i = static_cast<size_t>(t) * dn + oc;
        yv[i] = clamp16(int64_t{fx::requantize64(acc[i], int32_t(m[oc]), int(sh[oc]))} + p[1], p[2], p[3]);
      }
    X = yv;
    len *= 2;
  }
  const int d0 = d.down_dims[0];
  X = norm_mish(conv(X, len, d0, T + u::kFinalConv, d0, ks, 1, ks / 2), len, d0, 2 * d.res_blocks());
  return conv(X, len, d0, T + u::kEpsConv, d.action_dim, 1, 1, 0);
}

}  // namespace dpga::quant
