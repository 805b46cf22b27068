#include "quant/quantize.h"

#include <algorithm>
#include <cmath>

#include "diffusion/schedule.h"
#include "dpga_shared/gaussian.h"
#include "dpga_shared/quantize_multiplier.h"
#include "nn/embedding.h"
#include "nn/norm.h"
#include "nn/rng.h"
#include "policy/markers.h"
#include "policy/pinv.h"
#include "util/error.h"

namespace dpga::quant {

namespace {

using fmt::section_id;
namespace enc = fmt::enc;
namespace un = fmt::unet;

struct QP {
  double s = 1.0;
  int zp = 0;
  bool wide = false;  // int16, symmetric (zero point 0)
};

QP qp_from(const Range& r, bool wide = false) {
  double lo = std::min(r.lo, 0.0), hi = std::max(r.hi, 0.0);
  if (!(hi - lo > 1e-6)) hi = lo + 1e-6;
  QP q;
  if (wide) {
    q.s = std::max(-lo, hi) / 32767.0;
    q.wide = true;
    return q;
  }
  q.s = (hi - lo) / 255.0;
  q.zp = static_cast<int>(std::clamp<double>(std::round(-128.0 - lo / q.s), -128, 127));
  return q;
}

const QP kQ12{1.0 / 4096.0, 0};
const QP kUnitS8{1.0 / 127.0, 0};  // normalized state and unit coordinates in int8

double mish(double x) {
  const double sp = x > 20 ? x : std::log1p(std::exp(x));
  return x * std::tanh(sp);
}

int64_t round_clamp(double v, int64_t lo, int64_t hi) {
  if (!std::isfinite(v)) return v > 0 ? hi : lo;
  return std::clamp<int64_t>(static_cast<int64_t>(std::llround(std::clamp(v, -9.2e18, 9.2e18))), lo, hi);
}

struct FT {
  std::vector<float> v;
  QP q;
};

// [Co][Ci][k...] (PyTorch) -> [Co][k...][Ci]; `taps` = product of kernel dims.
std::vector<float> to_channels_last(const float* w, int co, int ci, int taps) {
  std::vector<float> out(static_cast<size_t>(co) * ci * taps);
  for (int o = 0; o < co; ++o)
    for (int i = 0; i < ci; ++i)
      for (int t = 0; t < taps; ++t)
        out[(static_cast<size_t>(o) * taps + t) * ci + i] = w[(static_cast<size_t>(o) * ci + i) * taps + t];
  return out;
}

// The operations, each with its float meaning, range recording and parameter emission.
struct Ctx {
  RangeMap* rec;
  QuantizedModel* em;
  const RangeMap* rg;
  const fmt::Dims* dims = nullptr;  // its unet_wide flags pick int16 tensors
  const std::function<bool(uint32_t)>* fake = nullptr;  // FloatGraph::fake

  // Whether the tensor recorded under `key` is one of the U-Net tensors chosen int16.
  bool wide(uint32_t key) const {
    if (!dims || (key >> 16) != fmt::kUnet || (key & 15u) != 0) return false;
    if (dims->unet_s16) return true;  // every U-Net activation
    const uint32_t layer = (key >> 4) & 0xFFFu;
    for (int32_t i = 0; i < fmt::unet::norm_chains(*dims); ++i) {
      const uint32_t n = fmt::unet::norm_chain_layer(*dims, i);
      if (layer == n) return fmt::unet::norm_wide(*dims, i);
      if (layer == n + 1) return fmt::unet::mish_wide(*dims, i);
    }
    return false;
  }

  void observe(uint32_t key, const std::vector<float>& v) const {
    if (!rec) return;
    Range& r = (*rec)[key];
    for (float x : v) r.add(x);
  }
  QP qp(uint32_t key) const {
    if (!rg) return QP{};
    auto it = rg->find(key);
    require(it != rg->end(), "quantize: no calibration range for " + section_name(key));
    return qp_from(it->second, wide(key));
  }
  FT out(uint32_t key, std::vector<float> v) const {
    observe(key, v);
    if (fake && rg && (*fake)(key)) {
      const QP q = qp(key);
      const double lo = q.wide ? -32768 : -128, hi = q.wide ? 32767 : 127;
      for (float& x : v) x = static_cast<float>(q.s * (std::clamp(std::round(x / q.s) + q.zp, lo, hi) - q.zp));
    }
    return FT{std::move(v), qp(key)};
  }
  // The weights as the integer kernels see them (per output channel int8) when `fake` asks.
  const std::vector<float>& weights_seen(uint32_t comp, uint32_t layer, const std::vector<float>& w, int co,
                                         std::vector<float>& r) const {
    if (!(fake && (*fake)(section_id(comp, layer, fmt::kWeights)))) return w;
    r = w;
    const size_t n = w.size() / co;
    for (int c = 0; c < co; ++c) {
      double mx = 0;
      for (size_t i = 0; i < n; ++i) mx = std::max(mx, std::fabs(double(w[c * n + i])));
      const double sw = mx > 0 ? mx / 127.0 : 1.0;
      for (size_t i = 0; i < n; ++i) r[c * n + i] = static_cast<float>(sw * std::clamp(std::round(w[c * n + i] / sw), -127.0, 127.0));
    }
    return r;
  }
  std::vector<int64_t>& S(uint32_t comp, uint32_t layer, uint32_t role) const {
    return em->at(section_id(comp, layer, role));
  }
  static void ms(double real, int64_t& m, int64_t& s, int max_shift = 30) {
    bool ok = true;
    const fx::QuantizedMultiplier q = fx::quantize_multiplier(real, &ok);
    require(ok && q.shift <= max_shift, "quantize: scale ratio " + std::to_string(real) + " cannot be encoded");
    m = q.multiplier;
    s = q.shift;
  }

  // Weights `w` [Co][...][Ci] channels-last, bias [Co] (may be empty), per-output-channel int8.
  void emit_conv(uint32_t comp, uint32_t layer, const std::vector<float>& w, const std::vector<float>& b, int co,
                 QP in, QP o, bool relu, bool bias64, int lo = -128, int hi = 127) const {
    if (!em) return;
    const size_t n = w.size() / co;
    auto& P = S(comp, layer, fmt::kParams);
    P = {in.zp, o.zp, relu ? o.zp : lo, hi};
    auto& W = S(comp, layer, fmt::kWeights);
    auto& B = S(comp, layer, fmt::kBias);
    auto& M = S(comp, layer, fmt::kMult);
    auto& Sh = S(comp, layer, fmt::kShift);
    for (int c = 0; c < co; ++c) {
      double mx = 0;
      for (size_t i = 0; i < n; ++i) mx = std::max(mx, std::fabs(double(w[c * n + i])));
      const double sw = mx > 0 ? mx / 127.0 : 1.0;
      for (size_t i = 0; i < n; ++i) W[c * n + i] = round_clamp(w[c * n + i] / sw, -127, 127);
      const double bv = b.empty() ? 0.0 : b[c];
      B[c] = bias64 ? round_clamp(bv / (in.s * sw), -(int64_t{1} << 46), int64_t{1} << 46)
                    : round_clamp(bv / (in.s * sw), INT32_MIN, INT32_MAX);
      ms(in.s * sw / o.s, M[c], Sh[c], bias64 ? 14 : 30);
    }
  }

  // ---- float ops (channels-last) -----------------------------------------------------------
  FT conv2d(const FT& x, int H, int W, int Ci, const std::vector<float>& w, const std::vector<float>& b, int Co, int k,
            int stride, int pad, bool relu, uint32_t comp, uint32_t layer, int& Ho, int& Wo) const {
    Ho = (H + 2 * pad - k) / stride + 1;
    Wo = (W + 2 * pad - k) / stride + 1;
    std::vector<float> y(static_cast<size_t>(Ho) * Wo * Co);
    for (int oy = 0; oy < Ho; ++oy)
      for (int ox = 0; ox < Wo; ++ox)
        for (int oc = 0; oc < Co; ++oc) {
          double acc = b.empty() ? 0.0 : b[oc];
          for (int ky = 0; ky < k; ++ky) {
            const int iy = oy * stride - pad + ky;
            if (iy < 0 || iy >= H) continue;
            for (int kx = 0; kx < k; ++kx) {
              const int ix = ox * stride - pad + kx;
              if (ix < 0 || ix >= W) continue;
              const float* xp = &x.v[(static_cast<size_t>(iy) * W + ix) * Ci];
              const float* wp = &w[((static_cast<size_t>(oc) * k + ky) * k + kx) * Ci];
              for (int ic = 0; ic < Ci; ++ic) acc += double(xp[ic]) * wp[ic];
            }
          }
          y[(static_cast<size_t>(oy) * Wo + ox) * Co + oc] = static_cast<float>(relu ? std::max(acc, 0.0) : acc);
        }
    FT o = out(section_id(comp, layer, 0), std::move(y));
    emit_conv(comp, layer, w, b, Co, x.q, o.q, relu, false);
    return o;
  }

  // conv1d / linear over [len][Ci] with weights [Co][k][Ci]. `s16_in`: the int16 sample input.
  FT conv1d(const FT& x, int len, int Ci, const std::vector<float>& w, const std::vector<float>& b, int Co, int k,
            int stride, int pad, int Lo, bool relu, uint32_t comp, uint32_t layer, bool s16_in = false,
            const QP* fixed_out = nullptr) const {
    std::vector<float> rounded;
    const std::vector<float>& ws = weights_seen(comp, layer, w, Co, rounded);
    std::vector<float> y(static_cast<size_t>(Lo) * Co);
    for (int t = 0; t < Lo; ++t)
      for (int oc = 0; oc < Co; ++oc) {
        double acc = b.empty() ? 0.0 : b[oc];
        for (int j = 0; j < k; ++j) {
          const int i = t * stride - pad + j;
          if (i < 0 || i >= len) continue;
          for (int ic = 0; ic < Ci; ++ic)
            acc += double(x.v[static_cast<size_t>(i) * Ci + ic]) * ws[(static_cast<size_t>(oc) * k + j) * Ci + ic];
        }
        y[static_cast<size_t>(t) * Co + oc] = static_cast<float>(relu ? std::max(acc, 0.0) : acc);
      }
    FT o;
    if (fixed_out) {
      o = FT{std::move(y), *fixed_out};
      emit_conv(comp, layer, w, b, Co, x.q, o.q, false, s16_in, -32768, 32767);
    } else {
      o = out(section_id(comp, layer, 0), std::move(y));
      // int16 input (the sample, or the int16 U-Net): int64 bias; int16 output: its range.
      emit_conv(comp, layer, w, b, Co, x.q, o.q, relu, s16_in || x.q.wide, o.q.wide ? -32768 : -128, o.q.wide ? 32767 : 127);
    }
    return o;
  }
  FT linear(const FT& x, int rows, int Ci, const nn::Linear<float>& l, int Co, bool relu, uint32_t comp,
            uint32_t layer) const {
    const std::vector<float> w(l.weight.value.data.begin(), l.weight.value.data.end());
    const std::vector<float> b(l.bias.value.data.begin(), l.bias.value.data.end());
    return conv1d(x, rows, Ci, w, b, Co, 1, 1, 0, rows, relu, comp, layer);
  }

  FT conv_t1d(const FT& x, int len, int Ci, const std::vector<float>& w /* [Co][k][Ci] */,
              const std::vector<float>& b, int Co, int k, int stride, int pad, int Lo, uint32_t comp,
              uint32_t layer) const {
    std::vector<float> rounded;
    const std::vector<float>& ws = weights_seen(comp, layer, w, Co, rounded);
    std::vector<double> acc(static_cast<size_t>(Lo) * Co);
    for (int t = 0; t < Lo; ++t)
      for (int oc = 0; oc < Co; ++oc) acc[static_cast<size_t>(t) * Co + oc] = b[oc];
    for (int i = 0; i < len; ++i)
      for (int j = 0; j < k; ++j) {
        const int t = i * stride + j - pad;
        if (t < 0 || t >= Lo) continue;
        for (int oc = 0; oc < Co; ++oc)
          for (int ic = 0; ic < Ci; ++ic)
            acc[static_cast<size_t>(t) * Co + oc] +=
                double(x.v[static_cast<size_t>(i) * Ci + ic]) * ws[(static_cast<size_t>(oc) * k + j) * Ci + ic];
      }
    FT o = out(section_id(comp, layer, 0), std::vector<float>(acc.begin(), acc.end()));
    emit_conv(comp, layer, w, b, Co, x.q, o.q, false, x.q.wide, o.q.wide ? -32768 : -128, o.q.wide ? 32767 : 127);
    return o;
  }

  FT add(const FT& a, const FT& b, bool relu, uint32_t comp, uint32_t layer) const {
    std::vector<float> y(a.v.size());
    for (size_t i = 0; i < y.size(); ++i) y[i] = relu ? std::max(a.v[i] + b.v[i], 0.0f) : a.v[i] + b.v[i];
    FT o = out(section_id(comp, layer, 0), std::move(y));
    if (em) {
      const double twice_max = 2 * std::max(a.q.s, b.q.s);
      // Headroom: TFLite's 20 bits for int8 inputs, 15 with an int16 input (|x| 2^15 < 2^31).
      const int left = a.q.wide || b.q.wide ? 15 : 20;
      auto& P = S(comp, layer, fmt::kParams);
      P.assign(fmt::kAddParams, 0);
      P[0] = a.q.zp;
      ms(a.q.s / twice_max, P[1], P[2]);
      P[3] = b.q.zp;
      ms(b.q.s / twice_max, P[4], P[5]);
      P[6] = left;
      ms(twice_max / (double(1 << left) * o.q.s), P[7], P[8]);
      P[9] = o.q.zp;
      P[10] = relu ? o.q.zp : (o.q.wide ? -32768 : -128);
      P[11] = o.q.wide ? 32767 : 127;
    }
    return o;
  }

  // GroupNorm over [len][C] (LayerNorm: len = 1 per row, groups = 1), eps 1e-5.
  FT norm(const FT& x, int rows, int len, int C, int groups, const nn::Parameter<float>& gamma,
          const nn::Parameter<float>& beta, uint32_t comp, uint32_t layer) const {
    const double eps = 1e-5;
    const int cg = C / groups;
    std::vector<float> y(x.v.size());
    for (int r = 0; r < rows; ++r) {
      const size_t base = static_cast<size_t>(r) * len * C;
      for (int g = 0; g < groups; ++g) {
        double s1 = 0, s2 = 0;
        const double n = double(len) * cg;
        for (int t = 0; t < len; ++t)
          for (int c = g * cg; c < (g + 1) * cg; ++c) s1 += x.v[base + static_cast<size_t>(t) * C + c];
        const double mean = s1 / n;
        for (int t = 0; t < len; ++t)
          for (int c = g * cg; c < (g + 1) * cg; ++c) {
            const double dv = x.v[base + static_cast<size_t>(t) * C + c] - mean;
            s2 += dv * dv;
          }
        const double inv = 1.0 / std::sqrt(s2 / n + eps);
        for (int t = 0; t < len; ++t)
          for (int c = g * cg; c < (g + 1) * cg; ++c) {
            const size_t i = base + static_cast<size_t>(t) * C + c;
            y[i] = static_cast<float>((x.v[i] - mean) * inv * gamma.value[c] + beta.value[c]);
          }
      }
    }
    FT o = out(section_id(comp, layer, 0), std::move(y));
    if (em) {
      double gmax = 0;
      for (int c = 0; c < C; ++c) gmax = std::max(gmax, std::fabs(double(gamma.value[c])));
      const double sg = gmax > 0 ? gmax / 16383.0 : 1.0;
      const double n = double(len) * cg;
      const int64_t eps_n2 = round_clamp(eps / (x.q.s * x.q.s) * n * n, 0, (int64_t{1} << 48) - 1);  // loader bound
      auto& P = S(comp, layer, fmt::kParams);
      P = {x.q.zp, static_cast<int64_t>(static_cast<int32_t>(static_cast<uint32_t>(eps_n2 & 0xFFFFFFFF))),
           static_cast<int64_t>(static_cast<int32_t>(static_cast<uint32_t>(eps_n2 >> 32))), o.q.zp,
           o.q.wide ? -32768 : -128, o.q.wide ? 32767 : 127};
      auto& G = S(comp, layer, fmt::kGamma);
      auto& B = S(comp, layer, fmt::kBias);
      auto& M = S(comp, layer, fmt::kMult);
      auto& Sh = S(comp, layer, fmt::kShift);
      for (int c = 0; c < C; ++c) {
        G[c] = round_clamp(gamma.value[c] / sg, -32767, 32767);
        B[c] = round_clamp(beta.value[c] / (sg / 2048.0), INT32_MIN, INT32_MAX);
        ms(sg / 2048.0 / o.q.s, M[c], Sh[c]);
      }
    }
    return o;
  }

  FT mish_lut(const FT& x, uint32_t comp, uint32_t layer) const {
    std::vector<float> y(x.v.size());
    for (size_t i = 0; i < y.size(); ++i) y[i] = static_cast<float>(mish(x.v[i]));
    FT o = out(section_id(comp, layer, 0), std::move(y));
    if (x.q.wide || o.q.wide) emit_wide_table(S_or_null(comp, layer, fmt::kTable), x.q, o.q);
    else emit_table(S_or_null(comp, layer, fmt::kTable), x.q, o.q);
    return o;
  }
  // Mish tables with an int16 side (model-format.md §3.4): int8 in -> 256 int16 entries; int16
  // in -> 513 entries T[i] at x = s_in (128 i - 32768), interpolated by the kernel.
  static void emit_wide_table(std::vector<int64_t>* T, QP in, QP o) {
    if (!T) return;
    const int64_t lo = o.wide ? -32768 : -128, hi = o.wide ? 32767 : 127;
    auto entry = [&](double x) { return std::clamp<int64_t>(round_clamp(mish(x) / o.s, -100000, 100000) + o.zp, lo, hi); };
    if (in.wide)
      for (int i = 0; i <= 512; ++i) (*T)[i] = entry(in.s * (128.0 * i - 32768.0));
    else
      for (int q = -128; q < 128; ++q) (*T)[q + 128] = entry(in.s * (q - in.zp));
  }
  std::vector<int64_t>* S_or_null(uint32_t comp, uint32_t layer, uint32_t role) const {
    return em ? &S(comp, layer, role) : nullptr;
  }
  static void emit_table(std::vector<int64_t>* T, QP in, QP o) {
    if (!T) return;
    for (int q = -128; q < 128; ++q)
      (*T)[q + 128] = std::clamp<int64_t>(round_clamp(mish(in.s * (q - in.zp)) / o.s, -1000, 1000) + o.zp, -128, 127);
  }

  // Multi-head attention (model-format.md §3.1) at base a.
  FT attention(const FT& q_in, int Lq, const FT& k_in, const FT& v_in, int Lk, nn::MultiheadAttention<float>& mha,
               int E, int heads, uint32_t comp, uint32_t a) const {
    const int D = E / heads;
    const FT Q = linear(q_in, Lq, E, mha.q_proj, E, false, comp, a + enc::kAttnQ);
    const FT K = linear(k_in, Lk, E, mha.k_proj, E, false, comp, a + enc::kAttnK);
    const FT V = linear(v_in, Lk, E, mha.v_proj, E, false, comp, a + enc::kAttnV);
    const double scale = 1.0 / std::sqrt(double(D));
    std::vector<float> scores(static_cast<size_t>(heads) * Lq * Lk), O(static_cast<size_t>(Lq) * E);
    for (int h = 0; h < heads; ++h)
      for (int m = 0; m < Lq; ++m)
        for (int n = 0; n < Lk; ++n) {
          double acc = 0;
          for (int j = 0; j < D; ++j)
            acc += double(Q.v[static_cast<size_t>(m) * E + h * D + j]) * K.v[static_cast<size_t>(n) * E + h * D + j];
          scores[(static_cast<size_t>(h) * Lq + m) * Lk + n] = static_cast<float>(acc * scale);
        }
    const FT Sc = out(section_id(comp, a + enc::kAttnScores, 0), scores);
    for (int h = 0; h < heads; ++h)
      for (int m = 0; m < Lq; ++m) {
        const float* s = &Sc.v[(static_cast<size_t>(h) * Lq + m) * Lk];
        const double mx = *std::max_element(s, s + Lk);
        std::vector<double> p(Lk);
        double sum = 0;
        for (int n = 0; n < Lk; ++n) sum += p[n] = std::exp(s[n] - mx);
        for (int n = 0; n < D; ++n) {
          double acc = 0;
          for (int k = 0; k < Lk; ++k) acc += p[k] / sum * V.v[static_cast<size_t>(k) * E + h * D + n];
          O[static_cast<size_t>(m) * E + h * D + n] = static_cast<float>(acc);
        }
      }
    const FT Of = out(section_id(comp, a + enc::kAttnPV, 0), std::move(O));
    if (em) {
      auto& P = S(comp, a + enc::kAttnScores, fmt::kParams);
      P.assign(fmt::kScoresParams, 0);
      P[0] = Q.q.zp;
      P[1] = K.q.zp;
      ms(Q.q.s * K.q.s * scale / Sc.q.s, P[2], P[3]);
      P[4] = Sc.q.zp;
      auto& T = S(comp, a + enc::kAttnSoftmax, fmt::kTable);
      for (int dd = 0; dd < 256; ++dd) T[dd] = round_clamp(32768.0 * std::exp(-dd * Sc.q.s), 0, 32768);
      auto& V6 = S(comp, a + enc::kAttnPV, fmt::kParams);
      V6.assign(fmt::kPVParams, 0);
      V6[0] = V.q.zp;
      ms(V.q.s / 32768.0 / Of.q.s, V6[1], V6[2]);
      V6[3] = Of.q.zp;
    }
    return linear(Of, Lq, E, mha.out_proj, E, false, comp, a + enc::kAttnOut);
  }
};

std::vector<float> vec(const nn::Parameter<float>& p) { return std::vector<float>(p.value.data.begin(), p.value.data.end()); }

// Input (rgb - 128) / 128, stem, max pool and the residual blocks (model-format.md 3.1 steps 1-4),
// shared by AttnEnc and GlobalEnc. Returns the feature map [h][w][in].
FT float_backbone(const Ctx& X, nn::ResNetBackbone<float>& bb, const fmt::Dims& d, uint32_t comp, const uint8_t* img,
                  int& h, int& w, int& in) {
  const int H = d.image_height, W = d.image_width;
  FT x{std::vector<float>(static_cast<size_t>(H) * W * 3), QP{1.0 / 128.0, 0}};
  for (size_t i = 0; i < x.v.size(); ++i) x.v[i] = (float(img[i]) - 128.0f) / 128.0f;
  nn::Tensor<float> fw, fb;
  nn::fold_batchnorm(bb.stem, bb.stem_bn, fw, fb);
  const int w0 = d.stage_widths[0];
  FT stem = X.conv2d(x, H, W, 3, to_channels_last(fw.ptr(), w0, 3, 49), fb.data, w0, 7, 2, 3, true, comp, enc::kStem,
                     h, w);
  const int ph = (h - 1) / 2 + 1, pw = (w - 1) / 2 + 1;
  FT cur{std::vector<float>(static_cast<size_t>(ph) * pw * w0), stem.q};
  for (int oy = 0; oy < ph; ++oy)
    for (int ox = 0; ox < pw; ++ox)
      for (int ch = 0; ch < w0; ++ch) {
        float mx = -1e30f;
        for (int ky = 0; ky < 3; ++ky)
          for (int kx = 0; kx < 3; ++kx) {
            const int iy = oy * 2 - 1 + ky, ix = ox * 2 - 1 + kx;
            if (iy < 0 || iy >= h || ix < 0 || ix >= w) continue;
            mx = std::max(mx, stem.v[(static_cast<size_t>(iy) * w + ix) * w0 + ch]);
          }
        cur.v[(static_cast<size_t>(oy) * pw + ox) * w0 + ch] = mx;
      }
  h = ph;
  w = pw;
  in = w0;
  for (int s = 0; s < d.stages; ++s)
    for (int b = 0; b < d.blocks_per_stage; ++b) {
      const int oc = d.stage_widths[s], stride = (s > 0 && b == 0) ? 2 : 1;
      const int bi = s * d.blocks_per_stage + b;
      nn::BasicBlock<float>& blk = bb.blocks[bi];
      const uint32_t base = enc::block_base(static_cast<uint32_t>(bi));
      int h1, w1, h2, w2;
      fold_batchnorm(blk.conv1, blk.bn1, fw, fb);
      FT a = X.conv2d(cur, h, w, in, to_channels_last(fw.ptr(), oc, in, 9), fb.data, oc, 3, stride, 1, true, comp,
                      base + 0, h1, w1);
      fold_batchnorm(blk.conv2, blk.bn2, fw, fb);
      FT y = X.conv2d(a, h1, w1, oc, to_channels_last(fw.ptr(), oc, oc, 9), fb.data, oc, 3, 1, 1, false, comp,
                      base + 1, h2, w2);
      FT skip = cur;
      if (blk.has_downsample()) {
        int h3, w3;
        fold_batchnorm(blk.down_conv, blk.down_bn, fw, fb);
        skip = X.conv2d(cur, h, w, in, to_channels_last(fw.ptr(), oc, in, 1), fb.data, oc, 1, stride, 0, false,
                        comp, base + 2, h3, w3);
      }
      cur = X.add(y, skip, true, comp, base + 3);
      h = h2;
      w = w2;
      in = oc;
    }
  return cur;
}

// SpatialSoftmax's coordinate grid (host/nn/embedding.cpp).
double lin(int i, int n) { return n > 1 ? -1.0 + 2.0 * i / (n - 1) : 0.0; }

}  // namespace

fmt::Dims dims_of(const policy::PolicyConfig& cfg, policy::Variant variant) {
  using policy::Variant;
  fmt::Dims d{};
  switch (variant) {
    case Variant::kDefault: d.variant = fmt::kVariantDefault; break;
    case Variant::kCoord: d.variant = fmt::kVariantCoord; break;
    case Variant::kNoRouting: d.variant = fmt::kVariantNoRouting; break;
    case Variant::kNoAttnSup: d.variant = fmt::kVariantNoAttnSup; break;
    case Variant::kDp: d.variant = fmt::kVariantDp; break;
    case Variant::kMopBox: d.variant = fmt::kVariantMopBox; break;
    case Variant::kMopPoint: d.variant = fmt::kVariantMopPoint; break;
    case Variant::kAct:
      throw Error("quantize: variant 'act' is a float-only baseline: it has no .dpga format (the target library runs "
                  "the diffusion variants)");
    default: throw Error("quantize: variant '" + policy::variant_name(variant) + "' has no .dpga format yet");
  }
  d.cameras = cfg.num_cameras();
  d.image_width = cfg.image_width;
  d.image_height = cfg.image_height;
  d.keypoints = cfg.attention.keypoints_per_camera;
  d.obs_horizon = cfg.obs_horizon;
  d.action_horizon = cfg.action_horizon;
  d.action_execute = cfg.action_execute;
  d.state_dim = cfg.state_dim;
  d.action_dim = cfg.action_dim;
  d.stages = static_cast<int32_t>(cfg.backbone.stage_widths.size());
  require(d.stages <= fmt::kMaxStages, "quantize: too many backbone stages");
  for (int i = 0; i < d.stages; ++i) d.stage_widths[i] = cfg.backbone.stage_widths[i];
  d.blocks_per_stage = cfg.backbone.blocks_per_stage;
  d.d_model = cfg.attention.d_model;
  if (fmt::is_global_family(d.variant)) {  // GlobalEnc: no transformer
    d.spatial_keypoints = policy::GlobalEnc<float>::kNumKp;
  } else {
    d.heads = cfg.attention.heads;
    d.ffn_dim = cfg.attention.ffn_dim;
    d.encoder_layers = cfg.attention.encoder_layers;
    d.decoder_layers = cfg.attention.decoder_layers;
  }
  d.unet_levels = static_cast<int32_t>(cfg.unet.down_dims.size());
  require(d.unet_levels <= fmt::kMaxUnetLevels, "quantize: too many U-Net levels");
  for (int i = 0; i < d.unet_levels; ++i) d.down_dims[i] = cfg.unet.down_dims[i];
  d.kernel_size = cfg.unet.kernel_size;
  d.groups = cfg.unet.groups;
  d.step_embed_dim = cfg.unet.step_embed_dim;
  d.ddim_steps = cfg.diffusion.ddim_steps;
  d.train_steps = cfg.diffusion.train_steps;
  require(d.ddim_steps <= fmt::kMaxDdimSteps, "quantize: too many DDIM steps");
  const diffusion::DdimSampler s(diffusion::NoiseSchedule::make(cfg.diffusion.train_steps, cfg.diffusion.beta_schedule),
                                 cfg.diffusion.ddim_steps, cfg.diffusion.clip_sample);
  for (int i = 0; i < d.ddim_steps; ++i) d.ddim_timesteps[i] = s.timesteps()[i];
  require(fmt::dims_valid(d), "quantize: the model's dimensions are outside what the format supports");
  return d;
}

FloatGraph::FloatGraph(policy::PolicyNet<float>& net, const policy::Normalizer& sn, const policy::Normalizer& an)
    : net_(net),
      kp_net_(dynamic_cast<policy::DpgaNet<float>*>(&net)),
      dp_net_(dynamic_cast<policy::DpNet<float>*>(&net)),
      sn_(sn),
      an_(an),
      d_(dims_of(net.config(), net.variant())) {
  require(kp_net_ || dp_net_, "quantize: the network is neither a DpgaNet nor a DpNet");
  require(static_cast<int>(sn.min.size()) == d_.state_dim && static_cast<int>(an.min.size()) == d_.action_dim,
          "quantize: normalizer sizes do not match the model");
}

policy::ConditionalUnet1D<float>& FloatGraph::unet_net() {
  return kp_net_ ? kp_net_->diffusion_head().unet : dp_net_->diffusion_head().unet;
}

// GlobalEnc (model-format.md 3.6): backbone -> pool 1x1 conv -> spatial softmax -> linear -> g.
FloatGraph::Encoding FloatGraph::encode_global(const uint8_t* rgb) {
  const Ctx X{record, emit, ranges};
  const fmt::Dims& d = d_;
  const int H = d.image_height, W = d.image_width, E = d.d_model, nk = d.spatial_keypoints;
  Encoding res;
  for (int c = 0; c < d.cameras; ++c) {
    const uint32_t comp = static_cast<uint32_t>(1 + c), ab = enc::after_backbone(d);
    policy::GlobalEnc<float>& ge = dp_net_->encoders()[c];
    int h = 0, w = 0, in = 0;
    const FT fmap = float_backbone(X, ge.backbone, d, comp, rgb + static_cast<size_t>(c) * H * W * 3, h, w, in);
    int hh, ww;
    const FT logits = X.conv2d(fmap, h, w, in, to_channels_last(ge.keypoint_conv.weight.value.ptr(), nk, in, 1),
                               vec(ge.keypoint_conv.bias), nk, 1, 1, 0, false, comp, ab + enc::kPoolConv, hh, ww);
    const int L = h * w;
    const double inv_t = 1.0 / ge.spatial_softmax.temperature.value[0];
    std::vector<float> coords(static_cast<size_t>(2) * nk);
    for (int k = 0; k < nk; ++k) {
      double mx = -1e300;
      for (int l = 0; l < L; ++l) mx = std::max(mx, logits.v[static_cast<size_t>(l) * nk + k] * inv_t);
      double sum = 0, ex = 0, ey = 0;
      for (int l = 0; l < L; ++l) {
        const double a = std::exp(logits.v[static_cast<size_t>(l) * nk + k] * inv_t - mx);
        sum += a;
        ex += a * lin(l % w, w);
        ey += a * lin(l / w, h);
      }
      coords[2 * k] = static_cast<float>(ex / sum);
      coords[2 * k + 1] = static_cast<float>(ey / sum);
    }
    const FT cq = X.out(section_id(comp, ab + enc::kSpatialSoftmax, 0), std::move(coords));
    if (emit) {
      auto& T = X.S(comp, ab + enc::kSpatialSoftmax, fmt::kTable);
      for (int dd = 0; dd < 256; ++dd) T[dd] = round_clamp(32768.0 * std::exp(-dd * logits.q.s * inv_t), 0, 32768);
      auto& P = X.S(comp, ab + enc::kSpatialSoftmax, fmt::kParams);
      P.assign(fmt::kExpectParams, 0);
      Ctx::ms(1.0 / double(1 << 29) / cq.q.s, P[0], P[1]);  // Q15 probabilities x Q14 grid
      P[2] = cq.q.zp;
    }
    const FT g = X.linear(cq, 1, 2 * nk, ge.linear, E, false, comp, ab + enc::kGlobalLinear);
    if (emit)
      Ctx::emit_table(&X.S(comp, ab + enc::kGlobalMish, fmt::kTable), g.q,
                      X.qp(section_id(fmt::kGlobal, fmt::glob::kMishCond, 0)));
    res.features.push_back(g.v);
    res.keypoints.emplace_back();
  }
  return res;
}

std::vector<int> FloatGraph::timesteps() const { return std::vector<int>(d_.ddim_timesteps, d_.ddim_timesteps + d_.ddim_steps); }

FloatGraph::Encoding FloatGraph::encode(const uint8_t* rgb) {
  if (dp_net_) return encode_global(rgb);
  const Ctx X{record, emit, ranges};
  const fmt::Dims& d = d_;
  const int H = d.image_height, W = d.image_width, E = d.d_model, K = d.keypoints, L = d.tokens();
  Encoding res;
  for (int c = 0; c < d.cameras; ++c) {
    const uint32_t comp = static_cast<uint32_t>(1 + c);
    policy::AttnEnc<float>& ae = kp_net_->encoders()[c];
    int h = 0, w = 0, in = 0;
    const FT cur = float_backbone(X, ae.backbone, d, comp, rgb + static_cast<size_t>(c) * H * W * 3, h, w, in);
    const uint32_t ab = enc::after_backbone(d);
    int hh, ww;
    FT mem = X.conv2d(cur, h, w, in, to_channels_last(ae.input_proj.weight.value.ptr(), E, in, 1),
                      vec(ae.input_proj.bias), E, 1, 1, 0, false, comp, ab + enc::kInputProj, hh, ww);
    // Positional embedding [E][h][w] -> tokens [L][E].
    nn::Tensor<float> pe;
    nn::position_embedding_sine(E, d.feature_rows(), d.feature_cols(), pe);
    std::vector<float> posv(static_cast<size_t>(L) * E);
    for (int l = 0; l < L; ++l)
      for (int e = 0; e < E; ++e) posv[static_cast<size_t>(l) * E + e] = pe[static_cast<size_t>(e) * L + l];
    const FT pos = X.out(section_id(comp, ab + enc::kPos, 0), posv);
    const FT qpos = X.out(section_id(comp, ab + enc::kQueryPos, 0), vec(ae.query_embed));
    if (emit) {
      auto& P = X.S(comp, ab + enc::kPos, fmt::kConst);
      for (size_t i = 0; i < P.size(); ++i) P[i] = std::clamp<int64_t>(round_clamp(pos.v[i] / pos.q.s, -999, 999) + pos.q.zp, -128, 127);
      auto& Qp = X.S(comp, ab + enc::kQueryPos, fmt::kConst);
      for (size_t i = 0; i < Qp.size(); ++i) Qp[i] = std::clamp<int64_t>(round_clamp(qpos.v[i] / qpos.q.s, -999, 999) + qpos.q.zp, -128, 127);
    }
    for (int l = 0; l < d.encoder_layers; ++l) {
      policy::DetrEncoderLayer<float>& el = ae.encoder[l];
      const uint32_t B = enc::encoder_layer_base(d, static_cast<uint32_t>(l));
      const FT qk = X.add(mem, pos, false, comp, B + 0);
      const FT sa = X.attention(qk, L, qk, mem, L, el.self_attn, E, d.heads, comp, B);
      const FT n1 = X.norm(X.add(mem, sa, false, comp, B + 8), L, 1, E, 1, el.norm1.weight, el.norm1.bias, comp, B + 9);
      const FT hid = X.linear(n1, L, E, el.ffn.linear1, d.ffn_dim, true, comp, B + 10);
      const FT ff = X.linear(hid, L, d.ffn_dim, el.ffn.linear2, E, false, comp, B + 11);
      mem = X.norm(X.add(n1, ff, false, comp, B + 12), L, 1, E, 1, el.norm2.weight, el.norm2.bias, comp, B + 13);
    }
    const FT mpos = X.add(mem, pos, false, comp, ab + enc::kMemoryPos);
    FT tgt{std::vector<float>(static_cast<size_t>(K) * E, 0.0f), QP{1.0 / 128.0, 0}};
    for (int l = 0; l < d.decoder_layers; ++l) {
      policy::DetrDecoderLayer<float>& dl = ae.decoder[l];
      const uint32_t B = enc::decoder_layer_base(d, static_cast<uint32_t>(l));
      const FT qk = X.add(tgt, qpos, false, comp, B + 0);
      const FT sa = X.attention(qk, K, qk, tgt, K, dl.self_attn, E, d.heads, comp, B);
      const FT n1 = X.norm(X.add(tgt, sa, false, comp, B + 8), K, 1, E, 1, dl.norm1.weight, dl.norm1.bias, comp, B + 9);
      const FT cq = X.add(n1, qpos, false, comp, B + 10);
      const FT ca = X.attention(cq, K, mpos, mem, L, dl.cross_attn, E, d.heads, comp, B + 10);
      const FT n2 = X.norm(X.add(n1, ca, false, comp, B + 18), K, 1, E, 1, dl.norm2.weight, dl.norm2.bias, comp, B + 19);
      const FT hid = X.linear(n2, K, E, dl.ffn.linear1, d.ffn_dim, true, comp, B + 20);
      const FT ff = X.linear(hid, K, d.ffn_dim, dl.ffn.linear2, E, false, comp, B + 21);
      tgt = X.norm(X.add(n2, ff, false, comp, B + 22), K, 1, E, 1, dl.norm3.weight, dl.norm3.bias, comp, B + 23);
    }
    const FT f = X.norm(tgt, K, 1, E, 1, ae.decoder_norm.weight, ae.decoder_norm.bias, comp, ab + enc::kDecoderNorm);
    // Head p = A f + b, and the override path's range (z = A^+ (p - b)) folded into f's range.
    const float* A = ae.head.weight.value.ptr();
    const float* hb = ae.head.bias.value.ptr();
    std::vector<double> Ad(A, A + 2 * E), Ap(static_cast<size_t>(E) * 2);
    policy::pseudo_inverse_2xE<double>(Ad.data(), E, Ap.data());
    std::vector<float> kp(static_cast<size_t>(K) * 2), zs(static_cast<size_t>(K) * E);
    for (int k = 0; k < K; ++k) {
      for (int j = 0; j < 2; ++j) {
        double acc = hb[j];
        for (int e = 0; e < E; ++e) acc += double(A[j * E + e]) * f.v[static_cast<size_t>(k) * E + e];
        kp[2 * k + j] = static_cast<float>(acc);
      }
      for (int e = 0; e < E; ++e)
        zs[static_cast<size_t>(k) * E + e] =
            static_cast<float>(Ap[2 * e] * (kp[2 * k] - hb[0]) + Ap[2 * e + 1] * (kp[2 * k + 1] - hb[1]));
    }
    X.observe(section_id(comp, ab + enc::kDecoderNorm, 0), zs);
    if (emit) {
      const QP fq = f.q;
      auto& HP = X.S(comp, ab + enc::kHead, fmt::kParams);
      HP = {fq.zp};
      std::vector<float> hw(A, A + 2 * E), hbv(hb, hb + 2);
      auto& HW = X.S(comp, ab + enc::kHead, fmt::kWeights);
      auto& HB = X.S(comp, ab + enc::kHead, fmt::kBias);
      auto& HM = X.S(comp, ab + enc::kHead, fmt::kMult);
      auto& HS = X.S(comp, ab + enc::kHead, fmt::kShift);
      for (int j = 0; j < 2; ++j) {
        double mx = 0;
        for (int e = 0; e < E; ++e) mx = std::max(mx, std::fabs(double(hw[j * E + e])));
        const double sw = mx > 0 ? mx / 127.0 : 1.0;
        for (int e = 0; e < E; ++e) HW[j * E + e] = round_clamp(hw[j * E + e] / sw, -127, 127);
        HB[j] = round_clamp(hbv[j] / (fq.s * sw), INT32_MIN, INT32_MAX);
        Ctx::ms(fq.s * sw * 65536.0, HM[j], HS[j]);
      }
      auto& OP = X.S(comp, ab + enc::kOverride, fmt::kParams);
      OP = {fq.zp};
      auto& OW = X.S(comp, ab + enc::kOverride, fmt::kWeights);
      for (int i = 0; i < 2 * E; ++i) OW[i] = round_clamp(Ap[i] / fq.s * 16384.0, INT32_MIN, INT32_MAX);
      auto& OB = X.S(comp, ab + enc::kOverride, fmt::kBias);
      for (int j = 0; j < 2; ++j) OB[j] = round_clamp(hbv[j] * 65536.0, INT32_MIN, INT32_MAX);
      if (d.variant != fmt::kVariantCoord)
        Ctx::emit_table(&X.S(comp, ab + enc::kFeatureMish, fmt::kTable), fq, X.qp(section_id(fmt::kGlobal, fmt::glob::kMishCond, 0)));
    }
    res.features.push_back(f.v);
    res.keypoints.push_back(kp);
  }
  return res;
}

std::vector<float> FloatGraph::mish_cond(const Encoding* frames, const double* state, const KeypointOverride* ov) {
  const Ctx X{record, emit, ranges};
  const fmt::Dims& d = d_;
  const int C = d.cameras, K = d.keypoints, E = d.d_model, zw = d.z_width(), Ds = d.state_dim, sw = d.cond_step_width();
  const bool coord = d.variant == fmt::kVariantCoord, global = fmt::is_global_family(d.variant);
  const int vec_w = d.cond_vectors() * zw;
  std::vector<float> mg(static_cast<size_t>(d.cond_dim()));
  for (int o = 0; o < d.obs_horizon; ++o) {
    const KeypointOverride* v = ov ? &ov[o] : nullptr;
    const bool any = v && !v->mask.empty();
    for (int c = 0; c < C && global; ++c)  // dp family: Mish(g) per camera; overrides are markers
      for (int e = 0; e < E; ++e)
        mg[static_cast<size_t>(o) * sw + static_cast<size_t>(c) * E + e] = static_cast<float>(mish(frames[o].features[c][e]));
    for (int c = 0; c < C && !global; ++c) {
      policy::AttnEnc<float>& ae = kp_net_->encoders()[c];
      const float* A = ae.head.weight.value.ptr();
      const float* hb = ae.head.bias.value.ptr();
      std::vector<double> Ad(A, A + 2 * E), Ap(static_cast<size_t>(E) * 2);
      policy::pseudo_inverse_2xE<double>(Ad.data(), E, Ap.data());
      for (int k = 0; k < K; ++k) {
        const size_t ck = static_cast<size_t>(c) * K + k;
        const bool use = any && v->mask[ck];
        float* dst = mg.data() + static_cast<size_t>(o) * sw + ck * zw;
        if (coord) {
          for (int j = 0; j < 2; ++j)
            dst[j] = static_cast<float>(mish(use ? v->unit_q16[2 * ck + j] / 65536.0 : frames[o].keypoints[c][2 * k + j]));
          continue;
        }
        for (int e = 0; e < E; ++e) {
          double z = frames[o].features[c][static_cast<size_t>(k) * E + e];
          if (use)
            z = Ap[2 * e] * (v->unit_q16[2 * ck] / 65536.0 - hb[0]) + Ap[2 * e + 1] * (v->unit_q16[2 * ck + 1] / 65536.0 - hb[1]);
          dst[e] = static_cast<float>(mish(z));
        }
      }
    }
    for (int i = 0; i < Ds; ++i)
      mg[static_cast<size_t>(o) * sw + C * vec_w + i] = static_cast<float>(mish(sn_.normalize(i, state[o * Ds + i])));
  }
  const uint32_t mkey = section_id(fmt::kGlobal, fmt::glob::kMishCond, 0);
  X.observe(mkey, mg);
  if (emit) {
    const QP mq = X.qp(mkey);
    X.S(fmt::kGlobal, fmt::glob::kMishCond, fmt::kParams) = {mq.zp, 0};
    auto& sp = X.S(fmt::kGlobal, fmt::glob::kStateCond, fmt::kParams);
    sp.assign(3, 0);
    Ctx::ms(1.0 / 65536.0 / kUnitS8.s, sp[0], sp[1]);
    sp[2] = kUnitS8.zp;
    Ctx::emit_table(&X.S(fmt::kGlobal, fmt::glob::kStateCond, fmt::kTable), kUnitS8, mq);
    if (coord) {
      auto& cp = X.S(fmt::kGlobal, fmt::glob::kCoordCond, fmt::kParams);
      cp.assign(3, 0);
      Ctx::ms(1.0 / 65536.0 / kUnitS8.s, cp[0], cp[1]);
      cp[2] = kUnitS8.zp;
      Ctx::emit_table(&X.S(fmt::kGlobal, fmt::glob::kCoordCond, fmt::kTable), kUnitS8, mq);
    }
    auto& mid = X.S(fmt::kGlobal, fmt::glob::kNormalizer, fmt::kConst);
    auto& inv = X.S(fmt::kGlobal, fmt::glob::kNormalizer, fmt::kExtra);
    for (int i = 0; i < Ds; ++i) {
      mid[i] = round_clamp((sn_.min[i] + sn_.max[i]) / 2 * 65536.0, INT32_MIN, INT32_MAX);
      inv[i] = round_clamp(sn_.scale(i) * 65536.0, INT32_MIN, INT32_MAX);
    }
    auto& amid = X.S(fmt::kGlobal, fmt::glob::kNormalizer, fmt::kExtra2);
    auto& ahalf = X.S(fmt::kGlobal, fmt::glob::kNormalizer, fmt::kExtra3);
    for (int i = 0; i < d.action_dim; ++i) {
      amid[i] = round_clamp((an_.min[i] + an_.max[i]) / 2 * 65536.0, INT32_MIN, INT32_MAX);
      ahalf[i] = round_clamp((an_.max[i] - an_.min[i]) / 2 * 65536.0, INT32_MIN, INT32_MAX);
    }
  }
  return mg;
}

std::vector<float> FloatGraph::unet(const std::vector<float>& xin, int k, const std::vector<float>& mg) {
  const Ctx X{record, emit, ranges, &d_, fake};
  const fmt::Dims& d = d_;
  policy::ConditionalUnet1D<float>& U = unet_net();
  const int Lv = d.unet_levels, ks = d.kernel_size, grp = d.groups, Dg = d.cond_dim(), dsed = d.step_embed_dim;
  using fmt::kUnet;
  // Mish(step feature) at timestep t_k, in double.
  std::vector<double> mstep(dsed);
  {
    nn::Tensor<double> te;
    nn::sinusoidal_step_embedding(std::vector<double>{double(d.ddim_timesteps[k])}, dsed, te);
    const int h = U.step_lin1.out_features();
    std::vector<double> s1(h);
    for (int o = 0; o < h; ++o) {
      double a = U.step_lin1.bias.value[o];
      for (int i = 0; i < dsed; ++i) a += double(U.step_lin1.weight.value[static_cast<size_t>(o) * dsed + i]) * te[i];
      s1[o] = mish(a);
    }
    for (int o = 0; o < dsed; ++o) {
      double a = U.step_lin2.bias.value[o];
      for (int i = 0; i < h; ++i) a += double(U.step_lin2.weight.value[static_cast<size_t>(o) * h + i]) * s1[i];
      mstep[o] = mish(a);
    }
  }
  const QP mq = emit ? X.qp(section_id(fmt::kGlobal, fmt::glob::kMishCond, 0)) : QP{};
  const FT xs{xin, kQ12};
  auto conv_w = [](const nn::Conv1d<float>& c, int co, int ci, int kk) { return to_channels_last(c.weight.value.ptr(), co, ci, kk); };
  auto block = [&](policy::ConditionalResidualBlock1D<float>& blk, int r, const FT& Xin) {
    int in, out, len;
    un::res_channels(d, r, &in, &out, &len);
    const uint32_t b = un::res_base(r);
    const bool s16 = r == 0;
    const FT& src = s16 ? xs : Xin;
    FT h = X.conv1d(src, len, in, conv_w(blk.block0.conv, out, in, ks), vec(blk.block0.conv.bias), out, ks, 1, ks / 2,
                    len, false, kUnet, b + un::kB0Conv, s16);
    h = X.mish_lut(X.norm(h, 1, len, out, grp, blk.block0.norm.weight, blk.block0.norm.bias, kUnet, b + un::kB0Norm),
                   kUnet, b + un::kB0Mish);
    // FiLM in float: emb = W [mish(step), mg] + bias.
    const nn::Linear<float>& ce = blk.cond_encoder;
    const int cd = dsed + Dg;
    std::vector<double> stepacc(2 * out), emb(2 * out);
    for (int c = 0; c < 2 * out; ++c) {
      double a = ce.bias.value[c];
      for (int j = 0; j < dsed; ++j) a += double(ce.weight.value[static_cast<size_t>(c) * cd + j]) * mstep[j];
      stepacc[c] = a;
      for (int i = 0; i < Dg; ++i) a += double(ce.weight.value[static_cast<size_t>(c) * cd + dsed + i]) * mg[i];
      emb[c] = a;
    }
    std::vector<float> scales(emb.begin(), emb.begin() + out);
    const uint32_t skey = section_id(kUnet, b + un::kFilm, 15);
    X.observe(skey, scales);
    std::vector<float> hf(h.v.size());
    for (int t = 0; t < len; ++t)
      for (int c = 0; c < out; ++c) {
        const size_t i = static_cast<size_t>(t) * out + c;
        hf[i] = static_cast<float>(emb[c] * h.v[i] + emb[out + c]);
      }
    const FT hfq = X.out(section_id(kUnet, b + un::kFilm, 0), std::move(hf));
    if (emit) {
      auto it = ranges->find(skey);
      require(it != ranges->end(), "quantize: no FiLM scale range");
      const double smax = std::max(std::fabs(it->second.lo), std::fabs(it->second.hi));
      const double sS = smax > 0 ? smax / 32767.0 : 1.0;
      auto& P = X.S(kUnet, b + un::kFilm, fmt::kParams);
      P.assign(fmt::kFilmParams, 0);
      P[0] = h.q.zp;
      Ctx::ms(sS * h.q.s / hfq.q.s, P[1], P[2]);
      P[3] = hfq.q.zp;
      auto& W = X.S(kUnet, b + un::kFilm, fmt::kWeights);
      auto& M = X.S(kUnet, b + un::kFilm, fmt::kMult);
      auto& Sh = X.S(kUnet, b + un::kFilm, fmt::kShift);
      auto& T = X.S(kUnet, b + un::kFilm, fmt::kTable);
      for (int c = 0; c < 2 * out; ++c) {
        double mx = 0;
        for (int i = 0; i < Dg; ++i) mx = std::max(mx, std::fabs(double(ce.weight.value[static_cast<size_t>(c) * cd + dsed + i])));
        const double sw = mx > 0 ? mx / 127.0 : 1.0;
        for (int i = 0; i < Dg; ++i)
          W[static_cast<size_t>(c) * Dg + i] = round_clamp(ce.weight.value[static_cast<size_t>(c) * cd + dsed + i] / sw, -127, 127);
        Ctx::ms(c < out ? mq.s * sw / sS : mq.s * sw / (sS * h.q.s), M[c], Sh[c]);
        T[static_cast<size_t>(k) * 2 * out + c] = round_clamp(stepacc[c] / (mq.s * sw), INT32_MIN, INT32_MAX);
      }
    }
    FT h1 = X.conv1d(hfq, len, out, conv_w(blk.block1.conv, out, out, ks), vec(blk.block1.conv.bias), out, ks, 1,
                     ks / 2, len, false, kUnet, b + un::kB1Conv);
    h1 = X.mish_lut(X.norm(h1, 1, len, out, grp, blk.block1.norm.weight, blk.block1.norm.bias, kUnet, b + un::kB1Norm),
                    kUnet, b + un::kB1Mish);
    FT rs = src;
    if (in != out)
      rs = X.conv1d(src, len, in, conv_w(blk.residual_conv, out, in, 1), vec(blk.residual_conv.bias), out, 1, 1, 0, len,
                    false, kUnet, b + un::kResConv, s16);
    return X.add(h1, rs, false, kUnet, b + un::kResAdd);
  };
  auto res_block = [&](int r) -> policy::ConditionalResidualBlock1D<float>& {
    if (r < 2 * Lv) return U.down_res[r];
    if (r < 2 * Lv + 2) return U.mid[r - 2 * Lv];
    return U.up_res[r - 2 * Lv - 2];
  };
  const uint32_t T = un::tail_base(d);
  std::vector<FT> skip(Lv);
  FT cur;
  int len = d.action_horizon;
  for (int i = 0; i < Lv; ++i) {
    cur = block(res_block(2 * i), 2 * i, cur);
    skip[i] = block(res_block(2 * i + 1), 2 * i + 1, cur);
    if (i + 1 < Lv) {
      const int c = d.down_dims[i];
      cur = X.conv1d(skip[i], len, c, conv_w(U.downsample[i], c, c, 3), vec(U.downsample[i].bias), c, 3, 2, 1, len / 2,
                     false, kUnet, T + un::kDown + i);
      len /= 2;
    } else {
      cur = skip[i];
    }
  }
  cur = block(res_block(2 * Lv), 2 * Lv, cur);
  cur = block(res_block(2 * Lv + 1), 2 * Lv + 1, cur);
  for (int j = 0; j + 1 < Lv; ++j) {
    const int ca = d.down_dims[Lv - 1 - j];
    const FT& S = skip[Lv - 1 - j];
    std::vector<float> cat(static_cast<size_t>(len) * 2 * ca);
    for (int t = 0; t < len; ++t)
      for (int c = 0; c < ca; ++c) {
        cat[static_cast<size_t>(t) * 2 * ca + c] = cur.v[static_cast<size_t>(t) * ca + c];
        cat[static_cast<size_t>(t) * 2 * ca + ca + c] = S.v[static_cast<size_t>(t) * ca + c];
      }
    const FT catq = X.out(section_id(kUnet, T + un::kConcat + j, 0), std::move(cat));
    if (emit) {
      auto& P = X.S(kUnet, T + un::kConcat + j, fmt::kParams);
      P.assign(fmt::kConcatParams, 0);
      P[0] = cur.q.zp;
      Ctx::ms(cur.q.s / catq.q.s, P[1], P[2]);
      P[3] = S.q.zp;
      Ctx::ms(S.q.s / catq.q.s, P[4], P[5]);
      P[6] = catq.q.zp;
    }
    cur = block(res_block(2 * Lv + 2 + 2 * j), 2 * Lv + 2 + 2 * j, catq);
    cur = block(res_block(2 * Lv + 3 + 2 * j), 2 * Lv + 3 + 2 * j, cur);
    const int dn = d.down_dims[Lv - 2 - j];
    // ConvTranspose1d weight [in][out][k] -> [out][k][in].
    const float* wt = U.upsample[j].weight.value.ptr();
    std::vector<float> w(static_cast<size_t>(dn) * 4 * dn);
    for (int ic = 0; ic < dn; ++ic)
      for (int oc = 0; oc < dn; ++oc)
        for (int kk = 0; kk < 4; ++kk) w[(static_cast<size_t>(oc) * 4 + kk) * dn + ic] = wt[(static_cast<size_t>(ic) * dn + oc) * 4 + kk];
    cur = X.conv_t1d(cur, len, dn, w, vec(U.upsample[j].bias), dn, 4, 2, 1, 2 * len, kUnet, T + un::kUp + j);
    len *= 2;
  }
  const int d0 = d.down_dims[0];
  policy::Conv1dBlock<float>& fbk = U.final_block;
  cur = X.conv1d(cur, len, d0, conv_w(fbk.conv, d0, d0, ks), vec(fbk.conv.bias), d0, ks, 1, ks / 2, len, false, kUnet,
                 T + un::kFinalConv);
  cur = X.mish_lut(X.norm(cur, 1, len, d0, grp, fbk.norm.weight, fbk.norm.bias, kUnet, T + un::kFinalNorm), kUnet,
                   T + un::kFinalMish);
  const FT eps = X.conv1d(cur, len, d0, conv_w(U.final_conv, d.action_dim, d0, 1), vec(U.final_conv.bias),
                          d.action_dim, 1, 1, 0, len, false, kUnet, T + un::kEpsConv, cur.q.wide, &kQ12);
  return eps.v;
}

std::vector<float> FloatGraph::sample(const std::vector<float>& mg, uint64_t seed, std::vector<std::vector<float>>* trace) {
  const fmt::Dims& d = d_;
  const policy::PolicyConfig& cfg = net_.config();
  // eta from the checkpoint's config (dpga export --ddim-eta sets it): the blob's S coefficients.
  const diffusion::DdimSampler s(diffusion::NoiseSchedule::make(cfg.diffusion.train_steps, cfg.diffusion.beta_schedule),
                                 cfg.diffusion.ddim_steps, cfg.diffusion.clip_sample, cfg.diffusion.ddim_eta);
  const size_t n = static_cast<size_t>(d.action_horizon) * d.action_dim;
  std::vector<int16_t> q(n);
  gaussian_fill_q12(q.data(), n, seed, fmt::kNoiseStream, 0);
  std::vector<float> x(n);
  for (size_t i = 0; i < n; ++i) x[i] = q[i] / 4096.0f;
  std::vector<float> z(n);
  for (int k = 0; k < d.ddim_steps; ++k) {
    const std::vector<float> eps = unet(x, k, mg);
    if (trace) trace->push_back(eps);
    const bool noisy = s.needs_noise(k);
    if (noisy) {  // the target's noise for this step (model_format.h), so both see the same z
      gaussian_fill_q12(q.data(), n, seed, fmt::kNoiseStream, (static_cast<uint64_t>(k) + 1) * n);
      for (size_t i = 0; i < n; ++i) z[i] = q[i] / 4096.0f;
    }
    s.step(k, eps.data(), x.data(), static_cast<int>(n), noisy ? z.data() : nullptr);
  }
  if (emit) {
    auto& T = emit->at(section_id(fmt::kGlobal, fmt::glob::kDdim, fmt::kTable));
    for (int k = 0; k < d.ddim_steps; ++k) {
      const diffusion::DdimStepCoeffs& c = s.steps()[k];
      const double v[fmt::kDdimCoeffs] = {c.inv_sqrt_ab, c.sqrt_1mab_over_sab, c.sqrt_ab_prev, c.dir_eps, c.sigma};
      for (int j = 0; j < fmt::kDdimCoeffs; ++j)
        T[fmt::kDdimCoeffs * k + j] = round_clamp(v[j] * 4294967296.0, -(int64_t{1} << 46) + 1, (int64_t{1} << 46) - 1);
    }
  }
  return x;
}

std::vector<int32_t> state_to_q16(const std::vector<double>& state) {
  std::vector<int32_t> q(state.size());
  for (size_t i = 0; i < state.size(); ++i) q[i] = static_cast<int32_t>(round_clamp(state[i] * 65536.0, INT32_MIN, INT32_MAX));
  return q;
}

void Range::clip_to_percentile(double p) {
  if (kept.empty() || p >= 100.0) return;
  std::vector<float> v = kept;
  const auto at = [&](double q) {
    const size_t k = static_cast<size_t>(std::clamp(q, 0.0, 1.0) * static_cast<double>(v.size() - 1));
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
    return static_cast<double>(v[k]);
  };
  lo = std::max(lo, at((100.0 - p) / 200.0));
  hi = std::min(hi, at((100.0 + p) / 200.0));
}

namespace {
std::string wide_name(const fmt::Dims& d, int t) {
  const int chain = t / 2;
  const std::string what = t % 2 == 0 ? "norm " : "mish ";
  if (chain == 2 * d.res_blocks()) return what + "final";
  return what + "r" + std::to_string(chain / 2) + (chain % 2 == 0 ? ".b0" : ".b1");
}
int64_t wide_elements(const fmt::Dims& d, int t) {
  const int chain = t / 2;
  if (chain == 2 * d.res_blocks()) return int64_t{d.action_horizon} * d.down_dims[0];
  int32_t in, out, len;
  un::res_channels(d, chain / 2, &in, &out, &len);
  return int64_t{len} * out;
}
}  // namespace

std::vector<uint8_t> frame_with_markers(const fmt::Dims& d, const PolicySample& s, int o) {
  std::vector<uint8_t> f = s.frames[o];
  if (!fmt::draws_markers(d.variant) || s.marker_px.empty()) return f;
  const int W = d.image_width, H = d.image_height, K = d.keypoints;
  require(static_cast<int>(s.marker_px.size()) == d.obs_horizon &&
              s.marker_px[o].size() == static_cast<size_t>(d.cameras) * K * 2,
          "quantize: marker positions must be [To][C*K*2]");
  const policy::MarkerKind kind =
      d.variant == fmt::kVariantMopBox ? policy::MarkerKind::kBox : policy::MarkerKind::kPoint;
  for (int c = 0; c < d.cameras; ++c)
    policy::draw_markers_hwc(f.data() + static_cast<size_t>(c) * W * H * 3, W, H,
                             s.marker_px[o].data() + static_cast<size_t>(c) * K * 2, nullptr, K, kind,
                             policy::default_marker_style(W));
  return f;
}

QuantizedModel quantize_model(policy::PolicyNet<float>& net, const policy::Normalizer& sn, const policy::Normalizer& an,
                              const std::vector<PolicySample>& calib, const std::string& task, double range_percentile,
                              const WideOptions& wo, WideReport* wr, RangeMap* ranges_out) {
  require(!calib.empty(), "quantize: no calibration samples");
  require(range_percentile > 50.0 && range_percentile <= 100.0, "quantize: --range-percentile must be in (50, 100]");
  Range::reservoir_cap = range_percentile < 100.0 ? 65536 : 0;
  net.set_training(false);
  FloatGraph g(net, sn, an);
  RangeMap ranges;
  g.record = &ranges;
  uint64_t seed = 1;
  for (const PolicySample& s : calib) {
    require(static_cast<int>(s.frames.size()) == g.dims().obs_horizon, "quantize: sample has the wrong frame count");
    std::vector<FloatGraph::Encoding> enc;
    for (int o = 0; o < g.dims().obs_horizon; ++o) enc.push_back(g.encode(frame_with_markers(g.dims(), s, o).data()));
    const std::vector<float> mg = g.mish_cond(enc.data(), s.state.data(), nullptr);
    g.sample(mg, seed++);
  }
  g.record = nullptr;
  Range::reservoir_cap = 0;
  for (auto& [key, r] : ranges) {
    r.clip_to_percentile(range_percentile);
    r.kept = {};
  }
  if (ranges_out) *ranges_out = ranges;
  const policy::PolicyConfig& cfg = net.config();
  // Emit pass: one sample through every op (every DDIM step for the FiLM step tables).
  auto emit_with = [&](const uint8_t* flags) {
    g.set_wide(flags);
    const fmt::Dims& d = g.dims();
    QuantizedModel m;
    m.allocate(d);
    m.task = task;
    for (int c = 0; c < d.cameras; ++c) m.camera_names[c] = cfg.cameras[c];
    g.emit = &m;
    g.ranges = &ranges;
    const PolicySample& s = calib[0];
    std::vector<FloatGraph::Encoding> enc;
    // mish_cond's quant is needed by the encoder's feature table: emit it first.
    {
      FloatGraph::Encoding e0 = g.encode(frame_with_markers(d, s, 0).data());
      std::vector<FloatGraph::Encoding> tmp(d.obs_horizon, e0);
      g.mish_cond(tmp.data(), s.state.data(), nullptr);
    }
    for (int o = 0; o < d.obs_horizon; ++o) enc.push_back(g.encode(frame_with_markers(d, s, o).data()));
    const std::vector<float> mg = g.mish_cond(enc.data(), s.state.data(), nullptr);
    g.sample(mg, 1);
    g.emit = nullptr;
    g.ranges = nullptr;
    return m;
  };
  std::vector<uint8_t> flags(fmt::kMaxWideTensors, 0);
  if (wo.unet_s16) {
    require(wo.fixed.empty() && wo.select_samples == 0, "quantize: an int16 U-Net has no per-tensor choice");
    g.set_unet_s16(true);
    return emit_with(flags.data());
  }
  if (!wo.fixed.empty()) {
    require(wo.fixed.size() <= flags.size(), "quantize: too many int16 flags");
    std::copy(wo.fixed.begin(), wo.fixed.end(), flags.begin());
  } else if (wo.select_samples > 0) {
    // The encoder, the conditioning and the float sampler do not depend on the U-Net's choice:
    // compute them once; each trial re-emits only the U-Net sections.
    const QuantizedModel base = emit_with(flags.data());
    const fmt::Dims d0 = base.dims;
    const int n = std::min<int>(wo.select_samples, static_cast<int>(calib.size()));
    std::vector<std::vector<int8_t>> img(n);
    std::vector<std::vector<float>> fx0(n);
    std::vector<float> emit_mg;
    {
      const IntReference ref(base);
      for (int i = 0; i < n; ++i) {
        const PolicySample& s = calib[static_cast<size_t>(i) * calib.size() / n];
        std::vector<FloatGraph::Encoding> fe;
        std::vector<FrameTrace> ie;
        for (int o = 0; o < d0.obs_horizon; ++o) {
          const std::vector<uint8_t> f = frame_with_markers(d0, s, o);
          fe.push_back(g.encode(f.data()));
          ie.push_back(ref.encode_frame(f.data()));
        }
        const std::vector<int32_t> sq = state_to_q16(s.state);
        img[i] = ref.condition(ie.data(), sq.data(), nullptr, nullptr);
        fx0[i] = g.sample(g.mish_cond(fe.data(), s.state.data(), nullptr), 7000 + i);
      }
      std::vector<FloatGraph::Encoding> e;
      for (int o = 0; o < d0.obs_horizon; ++o) e.push_back(g.encode(frame_with_markers(d0, calib[0], o).data()));
      emit_mg = g.mish_cond(e.data(), calib[0].state.data(), nullptr);
    }
    auto rms_of = [&](const std::vector<uint8_t>& f) {
      QuantizedModel m = base;
      g.set_wide(f.data());
      m.dims = g.dims();
      fmt::for_each_section(m.dims, [&](uint32_t id, uint32_t dtype, uint32_t count) {
        if ((id >> 16) != fmt::kUnet) return;
        Section& sec = m.sections.at(id);
        sec.dtype = dtype;
        sec.values.assign(count, 0);
      });
      g.emit = &m;
      g.ranges = &ranges;
      g.sample(emit_mg, 1);
      g.emit = nullptr;
      g.ranges = nullptr;
      const IntReference ref(m);
      double e2 = 0;
      size_t cnt = 0;
      for (int i = 0; i < n; ++i) {
        const SampleTrace t = ref.sample(img[i], 7000 + i);
        for (size_t j = 0; j < fx0[i].size(); ++j) {
          const double e = t.x.back()[j] / 4096.0 - fx0[i][j];
          e2 += e * e;
          ++cnt;
        }
      }
      return std::sqrt(e2 / cnt);
    };
    WideReport rep;
    rep.samples = n;
    rep.rms_int8 = rms_of(flags);
    const int tensors = 2 * un::norm_chains(d0);
    for (int t = 0; t < tensors; ++t) {
      std::vector<uint8_t> f(flags.size(), 0);
      f[t] = 1;
      rep.candidates.push_back({t, wide_name(d0, t), wide_elements(d0, t), rms_of(f), false});
    }
    std::vector<int> order(tensors);
    for (int t = 0; t < tensors; ++t) order[t] = t;
    std::stable_sort(order.begin(), order.end(),
                     [&](int a, int b) { return rep.candidates[a].rms_alone < rep.candidates[b].rms_alone; });
    double best = rep.rms_int8;
    int taken = 0;
    for (int t : order) {
      if (taken >= wo.max_tensors || !(rep.candidates[t].rms_alone < rep.rms_int8)) break;
      std::vector<uint8_t> trial = flags;
      trial[t] = 1;
      const double r = rms_of(trial);
      if (r < best) {
        best = r;
        flags = trial;
        rep.candidates[t].chosen = true;
        ++taken;
      }
    }
    rep.rms_chosen = best;
    if (wr) *wr = rep;
  }
  return emit_with(flags.data());
}

nlohmann::json WideReport::to_json() const {
  nlohmann::json c = nlohmann::json::array();
  for (const WideCandidate& w : candidates)
    c.push_back({{"tensor", w.tensor}, {"name", w.name}, {"elements", w.elements}, {"rms_alone", w.rms_alone},
                 {"int16", w.chosen}});
  return {{"samples", samples}, {"rms_int8", rms_int8}, {"rms_chosen", rms_chosen}, {"candidates", c}};
}

nlohmann::json QuantReport::to_json() const {
  return {{"samples", samples},     {"keypoint_mean_px", kp_mean_px}, {"keypoint_max_px", kp_max_px},
          {"action_rms", action_rms}, {"action_max", action_max},     {"eps_rms_first_step", eps_rms_first},
          {"action_rms_from_condition", action_rms_from_cond}, {"condition_rms_image", cond_rms_image},
          {"condition_rms_state", cond_rms_state}, {"condition_step", cond_step}};
}

QuantReport compare_float_int(policy::PolicyNet<float>& net, const policy::Normalizer& sn, const policy::Normalizer& an,
                              const QuantizedModel& model, const std::vector<PolicySample>& samples, uint64_t seed,
                              const RangeMap* calibration_ranges) {
  net.set_training(false);
  FloatGraph g(net, sn, an);
  const IntReference ref(model);
  const fmt::Dims& d = model.dims;
  QuantReport r;
  double kp_sum = 0, a2 = 0, e2 = 0, c2 = 0, ci2 = 0, cs2 = 0;
  size_t kp_n = 0, a_n = 0, e_n = 0, ci_n = 0, cs_n = 0;
  QP mq;
  if (calibration_ranges) {
    const auto it = calibration_ranges->find(section_id(fmt::kGlobal, fmt::glob::kMishCond, 0));
    require(it != calibration_ranges->end(), "quantize: no calibration range for the condition");
    mq = qp_from(it->second);
  }
  const int sw = d.cond_step_width(), img_w = sw - d.state_dim;
  for (size_t si = 0; si < samples.size(); ++si) {
    const PolicySample& s = samples[si];
    std::vector<FloatGraph::Encoding> fe;
    std::vector<FrameTrace> ie;
    for (int o = 0; o < d.obs_horizon; ++o) {
      const std::vector<uint8_t> f = frame_with_markers(d, s, o);
      fe.push_back(g.encode(f.data()));
      ie.push_back(ref.encode_frame(f.data()));
    }
    for (int c = 0; c < d.cameras && !fmt::is_global_family(d.variant); ++c)
      for (int k = 0; k < d.keypoints; ++k) {
        const auto& fk = fe.back().keypoints[c];
        const auto& ik = ie.back().cameras[c].keypoints_q16;
        const double dx = (ik[2 * k] / 65536.0 - fk[2 * k]) * 0.5 * (d.image_width - 1);
        const double dy = (ik[2 * k + 1] / 65536.0 - fk[2 * k + 1]) * 0.5 * (d.image_height - 1);
        const double e = std::sqrt(dx * dx + dy * dy);
        kp_sum += e;
        r.kp_max_px = std::max(r.kp_max_px, e);
        ++kp_n;
      }
    const std::vector<float> fmg = g.mish_cond(fe.data(), s.state.data(), nullptr);
    const std::vector<int32_t> sq = state_to_q16(s.state);
    const std::vector<int8_t> img = ref.condition(ie.data(), sq.data(), nullptr, nullptr);
    std::vector<std::vector<float>> feps;
    const std::vector<float> fx0 = g.sample(fmg, seed + si, &feps);
    const SampleTrace it = ref.sample(img, seed + si);
    if (calibration_ranges) {
      std::vector<float> dq(img.size());
      for (size_t i = 0; i < img.size(); ++i) {
        dq[i] = static_cast<float>(mq.s * (img[i] - mq.zp));
        const double e = dq[i] - fmg[i];
        if (static_cast<int>(i % sw) < img_w) ci2 += e * e, ++ci_n;
        else cs2 += e * e, ++cs_n;
      }
      const std::vector<float> cx0 = g.sample(dq, seed + si);
      for (size_t i = 0; i < fx0.size(); ++i) c2 += double(cx0[i] - fx0[i]) * (cx0[i] - fx0[i]);
    }
    for (size_t i = 0; i < fx0.size(); ++i) {
      const double e = it.x.back()[i] / 4096.0 - fx0[i];
      a2 += e * e;
      r.action_max = std::max(r.action_max, std::fabs(e));
      ++a_n;
      const double ee = it.eps[0][i] / 4096.0 - feps[0][i];
      e2 += ee * ee;
      ++e_n;
    }
  }
  r.samples = static_cast<int>(samples.size());
  r.kp_mean_px = kp_n ? kp_sum / kp_n : 0;
  r.action_rms = a_n ? std::sqrt(a2 / a_n) : 0;
  r.eps_rms_first = e_n ? std::sqrt(e2 / e_n) : 0;
  if (calibration_ranges) {
    r.action_rms_from_cond = a_n ? std::sqrt(c2 / a_n) : 0;
    r.cond_rms_image = ci_n ? std::sqrt(ci2 / ci_n) : 0;
    r.cond_rms_state = cs_n ? std::sqrt(cs2 / cs_n) : 0;
    r.cond_step = mq.s;
  }
  return r;
}

std::vector<PolicySample> synthetic_samples(const fmt::Dims& d, int count, uint64_t seed) {
  nn::Rng rng(seed, 0x51a7);
  const int H = d.image_height, W = d.image_width;
  std::vector<PolicySample> out(count);
  for (PolicySample& s : out) {
    // A scene (background gradient + rectangles) that moves a little between the To frames.
    const double gx = rng.uniform() * 2 - 1, gy = rng.uniform() * 2 - 1;
    struct Rect { double x, y, w, h; uint8_t r, g, b; };
    std::vector<Rect> rects(3 + static_cast<int>(rng.uniform() * 4));
    for (Rect& q : rects)
      q = {rng.uniform() * W, rng.uniform() * H, 6 + rng.uniform() * W / 4, 6 + rng.uniform() * H / 4,
           static_cast<uint8_t>(rng.uniform() * 255), static_cast<uint8_t>(rng.uniform() * 255),
           static_cast<uint8_t>(rng.uniform() * 255)};
    for (int o = 0; o < d.obs_horizon; ++o) {
      std::vector<uint8_t> f(static_cast<size_t>(d.cameras) * H * W * 3);
      for (int c = 0; c < d.cameras; ++c)
        for (int y = 0; y < H; ++y)
          for (int x = 0; x < W; ++x) {
            uint8_t px[3] = {static_cast<uint8_t>(std::clamp(100 + 60 * gx * x / W, 0.0, 255.0)),
                             static_cast<uint8_t>(std::clamp(140 + 60 * gy * y / H, 0.0, 255.0)), 90};
            for (const Rect& q : rects)
              if (x >= q.x + 2 * o && x < q.x + q.w + 2 * o && y >= q.y && y < q.y + q.h) {
                px[0] = q.r;
                px[1] = q.g;
                px[2] = q.b;
              }
            std::copy(px, px + 3, &f[((static_cast<size_t>(c) * H + y) * W + x) * 3]);
          }
      s.frames.push_back(std::move(f));
    }
    s.state.resize(static_cast<size_t>(d.obs_horizon) * d.state_dim);
    for (double& v : s.state) v = rng.uniform() * 2 - 1;
  }
  return out;
}

}  // namespace dpga::quant

namespace dpga::quant {

std::vector<SensitivityRow> unet_sensitivity(policy::PolicyNet<float>& net, const policy::Normalizer& sn,
                                             const policy::Normalizer& an, const RangeMap& ranges,
                                             const std::vector<PolicySample>& samples, uint64_t seed,
                                             const fmt::Dims& model_dims) {
  net.set_training(false);
  FloatGraph g(net, sn, an);
  g.set_wide(model_dims.unet_wide);
  g.set_unet_s16(model_dims.unet_s16 != 0);
  const fmt::Dims& d = g.dims();
  const uint32_t tail = un::tail_base(d);
  // The class of a U-Net key, by its layer within a residual block or the tail (model_format.h).
  enum Class { kConvOut, kNormOut, kMishOut, kFilmOut, kResSum, kResample, kWeights, kOther };
  auto class_of = [&](uint32_t key) {
    if ((key >> 16) != fmt::kUnet) return kOther;
    const uint32_t layer = (key >> 4) & 0xFFFu, role = key & 15u;
    if (role == fmt::kWeights) return kWeights;
    if (role != 0) return kOther;
    if (layer >= tail) {
      const uint32_t t = layer - tail;
      if (t < un::kFinalConv) return kResample;  // down / up-sampling outputs, concatenations
      if (t == un::kFinalConv) return kConvOut;
      if (t == un::kFinalNorm) return kNormOut;
      if (t == un::kFinalMish) return kMishOut;
      return kOther;
    }
    switch (layer % 16) {
      case un::kB0Conv: case un::kB1Conv: case un::kResConv: return kConvOut;
      case un::kB0Norm: case un::kB1Norm: return kNormOut;
      case un::kB0Mish: case un::kB1Mish: return kMishOut;
      case un::kFilm: return kFilmOut;
      case un::kResAdd: return kResSum;
      default: return kOther;
    }
  };
  const auto mq = ranges.find(section_id(fmt::kGlobal, fmt::glob::kMishCond, 0));
  require(mq != ranges.end(), "quantize: no calibration range for the condition");
  const QP cq = qp_from(mq->second);
  std::vector<std::vector<float>> mg(samples.size()), fx0(samples.size());
  for (size_t i = 0; i < samples.size(); ++i) {
    std::vector<FloatGraph::Encoding> fe;
    for (int o = 0; o < d.obs_horizon; ++o) fe.push_back(g.encode(frame_with_markers(d, samples[i], o).data()));
    mg[i] = g.mish_cond(fe.data(), samples[i].state.data(), nullptr);
    fx0[i] = g.sample(mg[i], seed + i);
  }
  const char* names[] = {"conv outputs", "norm outputs", "mish outputs", "film outputs", "residual sums",
                         "concat + resample", "conv weights"};
  std::vector<SensitivityRow> rows;
  auto measure = [&](const std::string& name, const std::function<bool(uint32_t)>& pick, bool round_cond) {
    g.ranges = &ranges;
    g.fake = &pick;
    double e2 = 0;
    size_t n = 0;
    for (size_t i = 0; i < samples.size(); ++i) {
      std::vector<float> c = mg[i];
      if (round_cond)
        for (float& v : c) v = static_cast<float>(cq.s * (std::clamp(std::round(v / cq.s) + cq.zp, -128.0, 127.0) - cq.zp));
      const std::vector<float> x = g.sample(c, seed + i);
      for (size_t j = 0; j < x.size(); ++j) e2 += double(x[j] - fx0[i][j]) * (x[j] - fx0[i][j]), ++n;
    }
    g.fake = nullptr;
    g.ranges = nullptr;
    rows.push_back({name, n ? std::sqrt(e2 / n) : 0.0});
  };
  for (int c = kConvOut; c <= kWeights; ++c)
    measure(names[c], [&, c](uint32_t key) { return class_of(key) == c; }, false);
  measure("condition", [](uint32_t) { return false; }, true);
  measure("all", [&](uint32_t key) { return class_of(key) != kOther; }, true);
  // What making one class exact (e.g. int16) would leave.
  for (int c = kConvOut; c <= kWeights; ++c)
    measure(std::string("all but ") + names[c], [&, c](uint32_t key) { const Class k = class_of(key); return k != kOther && k != c; }, true);
  measure("all but conv+norm+mish", [&](uint32_t key) {
    const Class k = class_of(key);
    return k != kOther && k != kConvOut && k != kNormOut && k != kMishOut;
  }, true);
  measure("all but conv+sums", [&](uint32_t key) {
    const Class k = class_of(key);
    return k != kOther && k != kConvOut && k != kResSum;
  }, true);
  return rows;
}

}  // namespace dpga::quant
