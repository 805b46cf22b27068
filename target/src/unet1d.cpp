// Conditional 1-D U-Net (docs/model-format.md section 3.4) with FiLM (section 3.3), and the DDIM
// sampler over it (section 3.5). Buffers: the arena plan (x, eps int16; work[6], skips int8).
#include <string.h>

#include "dpga/dpga.h"
#include "dpga_shared/fixed_point.h"
#include "dpga_shared/gaussian.h"
#include "kernels/dot_internal.h"      // dot_s8: sum (x - zp) w, SMLAD where the core has it
#include "kernels/requant_internal.h"  // requantize restated for 32-bit cores
#include "kernels/wide.h"              // kernels of the int16 activation tensors
#include "model_internal.h"

namespace dpga {
namespace detail {
namespace {

constexpr uint32_t U = fmt::kUnet;

void conv1d_layer(const Model& m, uint32_t layer, const int8_t* in, int32_t len, int32_t in_c, int32_t out_c, int32_t k,
                  int32_t stride, int32_t pad, int8_t* out) {
  int32_t zp;
  const kernels::Requant rq = conv_requant(m, U, layer, &zp);
  const int32_t out_len = (len + 2 * pad - k) / stride + 1;
  kernels::conv1d_s8(in, zp, len, in_c, sec_i8(m, U, layer, fmt::kWeights), sec_i32(m, U, layer, fmt::kBias), out_len,
                     out_c, k, stride, pad, rq, out);
}

void conv1d_s16_layer(const Model& m, uint32_t layer, const int16_t* in, int32_t len, int32_t in_c, int32_t out_c,
                      int32_t k, int8_t* out) {
  int32_t zp;
  const kernels::Requant rq = conv_requant(m, U, layer, &zp);
  const int64_t* bias = reinterpret_cast<const int64_t*>(section(m, fmt::section_id(U, layer, fmt::kBias)));
  kernels::conv1d_s16_s8(in, len, in_c, sec_i8(m, U, layer, fmt::kWeights), bias, len, out_c, k, 1, k / 2, rq, out);
}

// The skip of level l ([Ta >> l][d_l]) after those of the levels above it.
template <typename T>
void skip_buffers(const Model& m, T* base, T** skip) {
  for (int32_t l = 0; l < m.dims.unet_levels; ++l) {
    skip[l] = base;
    base += (m.dims.action_horizon >> l) * m.dims.down_dims[l];
  }
}

// FiLM accumulator offsets: block r's 2 out int32 start at sum_{r' < r} 2 out_r'.
int32_t film_offset(const fmt::Dims& d, int32_t r) {
  int32_t o = 0;
  for (int32_t i = 0; i < r; ++i) {
    int32_t in, out, len;
    fmt::unet::res_channels(d, i, &in, &out, &len);
    o += 2 * out;
  }
  return o;
}

// FiLM of residual block r at DDIM step `step`: a = sat32(G + T[step]) per channel, scale
// Sc = sat16(requantize(a)) (int16) and bias Bc = requantize(a) (int32), in the arena's scratch.
void film_coefficients(const Model& m, const ArenaPlan& plan, int32_t r, int32_t step, int16_t** scale, int32_t** bias) {
  int32_t in, out, len;
  fmt::unet::res_channels(m.dims, r, &in, &out, &len);
  const uint32_t b = fmt::unet::res_base(uint32_t(r));
  const int32_t* G = arena_i32(m, plan.film) + film_offset(m.dims, r);
  const int32_t* T = sec_i32(m, U, b + fmt::unet::kFilm, fmt::kTable) + step * 2 * out;
  const int32_t* M = sec_i32(m, U, b + fmt::unet::kFilm, fmt::kMult);
  const int32_t* S = sec_i32(m, U, b + fmt::unet::kFilm, fmt::kShift);
  int32_t* Bc = arena_i32(m, plan.scratch);
  int16_t* Sc = reinterpret_cast<int16_t*>(Bc + out);
  for (int32_t c = 0; c < out; ++c) {
    const int32_t as = fx::saturate_to_int32(int64_t(G[c]) + T[c]);
    const int32_t ab = fx::saturate_to_int32(int64_t(G[out + c]) + T[out + c]);
    Sc[c] = fx::saturate_to_int16(kernels::detail::requantize(as, M[c], S[c]));  // == fx::requantize
    Bc[c] = kernels::detail::requantize(ab, M[out + c], S[out + c]);
  }
  *scale = Sc;
  *bias = Bc;
}

// Norm chain `chain` after its conv: GroupNorm then Mish, each output int8 or int16 as the blob
// says (model-format.md §3.4). The GroupNorm output goes to tmp, the Mish output (int8 or int16
// by mish_wide) to out, which may be conv_out (dead once normalised) but not tmp.
void norm_mish(const Model& m, int32_t chain, int8_t* conv_out, int32_t len, int32_t ch, int8_t* tmp, int8_t* out) {
  const fmt::Dims& d = m.dims;
  const uint32_t norm = fmt::unet::norm_chain_layer(d, chain), mish = norm + 1;  // Mish follows its norm
  const int32_t n = len * ch;
  const bool nw = fmt::unet::norm_wide(d, chain), mw = fmt::unet::mish_wide(d, chain);
  const uint8_t* table = section(m, fmt::section_id(U, mish, fmt::kTable));
  if (nw) {
    int16_t* z = reinterpret_cast<int16_t*>(tmp);
    norm_layer_s16(m, U, norm, conv_out, len, ch, d.groups, z);
    if (mw) kernels::lut_s16(z, n, reinterpret_cast<const int16_t*>(table), reinterpret_cast<int16_t*>(out));
    else kernels::lut_s16_s8(z, n, reinterpret_cast<const int16_t*>(table), out);
    return;
  }
  norm_layer(m, U, norm, conv_out, len, ch, d.groups, tmp);
  if (mw) kernels::lut_s8_s16(tmp, n, reinterpret_cast<const int16_t*>(table), reinterpret_cast<int16_t*>(out));
  else kernels::lut_s8(tmp, n, reinterpret_cast<const int8_t*>(table), out);
}

// Residual block r on X ([len][in]; int16 sample for r = 0) into Y ([len][out]); w = 4 work buffers.
void res_block(const Model& m, const ArenaPlan& plan, int32_t r, int32_t step, const int8_t* X, const int16_t* X16,
               int8_t* const* w, int8_t* Y) {
  const fmt::Dims& d = m.dims;
  int32_t in, out, len;
  fmt::unet::res_channels(d, r, &in, &out, &len);
  const uint32_t b = fmt::unet::res_base(uint32_t(r));
  const int32_t k = d.kernel_size;
  if (r == 0) conv1d_s16_layer(m, b + fmt::unet::kB0Conv, X16, len, in, out, k, w[0]);
  else conv1d_layer(m, b + fmt::unet::kB0Conv, X, len, in, out, k, 1, k / 2, w[0]);
  norm_mish(m, 2 * r, w[0], len, out, w[1], w[0]);
  int16_t* Sc;
  int32_t* Bc;
  film_coefficients(m, plan, r, step, &Sc, &Bc);
  const int32_t* fp = sec_i32(m, U, b + fmt::unet::kFilm, fmt::kParams);
  if (fmt::unet::mish_wide(d, 2 * r))
    kernels::film_s16_s8(reinterpret_cast<const int16_t*>(w[0]), len, out, Sc, Bc, fp[1], fp[2], fp[3], w[2]);
  else kernels::film_s8(w[0], fp[0], len, out, Sc, Bc, fp[1], fp[2], fp[3], w[2]);
  conv1d_layer(m, b + fmt::unet::kB1Conv, w[2], len, out, out, k, 1, k / 2, w[0]);
  norm_mish(m, 2 * r + 1, w[0], len, out, w[1], w[0]);
  const int8_t* res = X;
  if (in != out) {
    if (r == 0) conv1d_s16_layer(m, b + fmt::unet::kResConv, X16, len, in, out, 1, w[3]);
    else conv1d_layer(m, b + fmt::unet::kResConv, X, len, in, out, 1, 1, 0, w[3]);
    res = w[3];
  }
  if (fmt::unet::mish_wide(d, 2 * r + 1))
    kernels::add_s16_s8(reinterpret_cast<const int16_t*>(w[0]), res, len * out, add_params(m, U, b + fmt::unet::kResAdd), Y);
  else kernels::add_s8(w[0], res, len * out, add_params(m, U, b + fmt::unet::kResAdd), Y);
}

// ---- the int16 U-Net (Dims::unet_s16): the same graph with every activation int16 (zero point 0)

const int64_t* bias64(const Model& m, uint32_t layer) {
  return reinterpret_cast<const int64_t*>(section(m, fmt::section_id(U, layer, fmt::kBias)));
}

void conv16(const Model& m, uint32_t layer, const int16_t* in, int32_t len, int32_t in_c, int32_t out_c, int32_t k,
            int32_t stride, int32_t pad, int16_t* out) {
  int32_t zp;
  const kernels::Requant rq = conv_requant(m, U, layer, &zp);
  const int32_t out_len = (len + 2 * pad - k) / stride + 1;
  kernels::conv1d_s16_s16(in, len, in_c, sec_i8(m, U, layer, fmt::kWeights), bias64(m, layer), out_len, out_c, k, stride,
                          pad, rq, out);
}

// GroupNorm (conv_out -> tmp) then Mish (tmp -> conv_out) of chain `chain`, int16 throughout.
void norm_mish16(const Model& m, int32_t chain, int16_t* conv_out, int32_t len, int32_t ch, int16_t* tmp) {
  const uint32_t norm = fmt::unet::norm_chain_layer(m.dims, chain);
  norm_layer_s16_s16(m, U, norm, conv_out, len, ch, m.dims.groups, tmp);
  kernels::lut_s16(tmp, len * ch, reinterpret_cast<const int16_t*>(section(m, fmt::section_id(U, norm + 1, fmt::kTable))),
                   conv_out);
}

// res_block on int16 X into Y; w = 4 work buffers.
void res_block16(const Model& m, const ArenaPlan& plan, int32_t r, int32_t step, const int16_t* X, int16_t* const* w,
                 int16_t* Y) {
  const fmt::Dims& d = m.dims;
  int32_t in, out, len;
  fmt::unet::res_channels(d, r, &in, &out, &len);
  const uint32_t b = fmt::unet::res_base(uint32_t(r));
  const int32_t k = d.kernel_size;
  conv16(m, b + fmt::unet::kB0Conv, X, len, in, out, k, 1, k / 2, w[0]);
  norm_mish16(m, 2 * r, w[0], len, out, w[1]);
  int16_t* Sc;
  int32_t* Bc;
  film_coefficients(m, plan, r, step, &Sc, &Bc);
  const int32_t* fp = sec_i32(m, U, b + fmt::unet::kFilm, fmt::kParams);
  kernels::film_s16_s16(w[0], len, out, Sc, Bc, fp[1], fp[2], w[2]);
  conv16(m, b + fmt::unet::kB1Conv, w[2], len, out, out, k, 1, k / 2, w[0]);
  norm_mish16(m, 2 * r + 1, w[0], len, out, w[1]);
  const int16_t* res = X;
  if (in != out) {
    conv16(m, b + fmt::unet::kResConv, X, len, in, out, 1, 1, 0, w[3]);
    res = w[3];
  }
  kernels::add_s16_s16(w[0], res, len * out, add_params(m, U, b + fmt::unet::kResAdd), Y);
}

void unet16(const Model& m, const ArenaPlan& plan, int32_t step) {
  const fmt::Dims& d = m.dims;
  const int32_t Lv = d.unet_levels, Ta = d.action_horizon;
  const uint32_t t = fmt::unet::tail_base(d);
  int16_t* w[6];
  for (int i = 0; i < 6; ++i) w[i] = arena_i16(m, plan.work[i]);
  int16_t* skip[fmt::kMaxUnetLevels];
  skip_buffers(m, arena_i16(m, plan.skips), skip);
  int16_t* X = w[4];
  int16_t* other = w[5];
  int32_t r = 0;
  for (int32_t i = 0; i < Lv; ++i) {
    res_block16(m, plan, r++, step, i == 0 ? arena_i16(m, plan.x) : X, w, other);
    res_block16(m, plan, r++, step, other, w, skip[i]);
    if (i < Lv - 1) conv16(m, t + fmt::unet::kDown + uint32_t(i), skip[i], Ta >> i, d.down_dims[i], d.down_dims[i], 3, 2, 1, X);
    else memcpy(X, skip[i], sizeof(int16_t) * size_t((Ta >> i) * d.down_dims[i]));
  }
  res_block16(m, plan, r++, step, X, w, other);
  res_block16(m, plan, r++, step, other, w, X);
  for (int32_t j = 0; j + 1 < Lv; ++j) {
    const int32_t lvl = Lv - 1 - j, len = Ta >> lvl, dd = d.down_dims[lvl], dn = d.down_dims[lvl - 1];
    const int32_t* cp = sec_i32(m, U, t + fmt::unet::kConcat + uint32_t(j), fmt::kParams);
    kernels::concat_s16(X, cp[1], cp[2], dd, skip[lvl], cp[4], cp[5], dd, len, other);
    res_block16(m, plan, r++, step, other, w, X);
    res_block16(m, plan, r++, step, X, w, other);
    int32_t zp;
    const uint32_t up = t + fmt::unet::kUp + uint32_t(j);
    const kernels::Requant rq = conv_requant(m, U, up, &zp);
    kernels::conv_transpose1d_s16(other, len, dn, sec_i8(m, U, up, fmt::kWeights), bias64(m, up), 2 * len, dn, 4, 2, 1,
                                  rq, X);
  }
  const int32_t d0 = d.down_dims[0], k = d.kernel_size;
  conv16(m, t + fmt::unet::kFinalConv, X, Ta, d0, d0, k, 1, k / 2, w[0]);
  norm_mish16(m, 2 * d.res_blocks(), w[0], Ta, d0, w[1]);
  conv16(m, t + fmt::unet::kEpsConv, w[0], Ta, d0, d.action_dim, 1, 1, 0, arena_i16(m, plan.eps));
}

// eps = unet(x, step) into the arena's eps.
void unet(const Model& m, const ArenaPlan& plan, int32_t step) {
  const fmt::Dims& d = m.dims;
  if (d.unet_s16) {
    unet16(m, plan, step);
    return;
  }
  const int32_t Lv = d.unet_levels, Ta = d.action_horizon;
  const uint32_t t = fmt::unet::tail_base(d);
  int8_t* w[6];
  for (int i = 0; i < 6; ++i) w[i] = arena_i8(m, plan.work[i]);
  int8_t* skip[fmt::kMaxUnetLevels];
  skip_buffers(m, arena_i8(m, plan.skips), skip);
  const int16_t* x16 = arena_i16(m, plan.x);
  int8_t* X = w[4];  // current activation; w[5] is the other half of the ping-pong
  int8_t* other = w[5];
  int32_t r = 0;
  for (int32_t i = 0; i < Lv; ++i) {
    res_block(m, plan, r, step, X, x16, w, other);
    ++r;
    res_block(m, plan, r, step, other, nullptr, w, skip[i]);
    ++r;
    if (i < Lv - 1) conv1d_layer(m, t + fmt::unet::kDown + uint32_t(i), skip[i], Ta >> i, d.down_dims[i],
                                 d.down_dims[i], 3, 2, 1, X);
    else memcpy(X, skip[i], size_t((Ta >> i) * d.down_dims[i]));
  }
  res_block(m, plan, r++, step, X, nullptr, w, other);
  res_block(m, plan, r++, step, other, nullptr, w, X);
  for (int32_t j = 0; j + 1 < Lv; ++j) {
    const int32_t lvl = Lv - 1 - j, len = Ta >> lvl, dd = d.down_dims[lvl], dn = d.down_dims[lvl - 1];
    const int32_t* cp = sec_i32(m, U, t + fmt::unet::kConcat + uint32_t(j), fmt::kParams);
    kernels::concat_s8(X, cp[0], cp[1], cp[2], dd, skip[lvl], cp[3], cp[4], cp[5], dd, len, cp[6], other);
    res_block(m, plan, r++, step, other, nullptr, w, X);
    res_block(m, plan, r++, step, X, nullptr, w, other);
    int32_t zp;
    const uint32_t up = t + fmt::unet::kUp + uint32_t(j);
    const kernels::Requant rq = conv_requant(m, U, up, &zp);
    kernels::conv_transpose1d_s8(other, zp, len, dn, sec_i8(m, U, up, fmt::kWeights), sec_i32(m, U, up, fmt::kBias),
                                 2 * len, dn, 4, 2, 1, rq, arena_i32(m, plan.scratch), X);
  }
  const int32_t d0 = d.down_dims[0], k = d.kernel_size;
  conv1d_layer(m, t + fmt::unet::kFinalConv, X, Ta, d0, d0, k, 1, k / 2, w[0]);
  const int32_t final_chain = 2 * d.res_blocks();
  norm_mish(m, final_chain, w[0], Ta, d0, w[1], w[0]);
  int32_t zp;
  const uint32_t eps_conv = t + fmt::unet::kEpsConv;
  const kernels::Requant rq = conv_requant(m, U, eps_conv, &zp);
  if (fmt::unet::mish_wide(d, final_chain))
    kernels::conv1d_s16_s16(reinterpret_cast<const int16_t*>(w[0]), Ta, d0, sec_i8(m, U, eps_conv, fmt::kWeights),
                            reinterpret_cast<const int64_t*>(section(m, fmt::section_id(U, eps_conv, fmt::kBias))), Ta,
                            d.action_dim, 1, 1, 0, rq, arena_i16(m, plan.eps));
  else
    kernels::conv1d_s8_s16(w[0], zp, Ta, d0, sec_i8(m, U, eps_conv, fmt::kWeights), sec_i32(m, U, eps_conv, fmt::kBias),
                           Ta, d.action_dim, 1, 1, 0, rq, arena_i16(m, plan.eps));
}

}  // namespace

void film_accumulate(const Model& m) {
  const fmt::Dims& d = m.dims;
  const ArenaPlan plan = plan_of(m);
  const int32_t Dg = d.cond_dim();
  const int8_t* mg = arena_i8(m, plan.cond);
  const int32_t zp = sec_i32(m, fmt::kGlobal, fmt::glob::kMishCond, fmt::kParams)[0];
  int32_t* G = arena_i32(m, plan.film);
  for (int32_t r = 0; r < d.res_blocks(); ++r) {
    int32_t in, out, len;
    fmt::unet::res_channels(d, r, &in, &out, &len);
    const int8_t* W = sec_i8(m, U, fmt::unet::res_base(uint32_t(r)) + fmt::unet::kFilm, fmt::kWeights);
    for (int32_t c = 0; c < 2 * out; ++c) *G++ = kernels::detail::dot_s8(mg, W + c * Dg, Dg, zp, 0);
  }
}

void ddim_sample(const Model& m, uint64_t seed, int16_t* eps_trace) {
  const fmt::Dims& d = m.dims;
  const ArenaPlan plan = plan_of(m);
  const int32_t n = d.action_horizon * d.action_dim;
  int16_t* x = arena_i16(m, plan.x);
  const int16_t* eps = arena_i16(m, plan.eps);
  gaussian_fill_q12(x, size_t(n), seed, fmt::kNoiseStream, 0);
  const int64_t* coef = reinterpret_cast<const int64_t*>(section(m, fmt::section_id(fmt::kGlobal, fmt::glob::kDdim, fmt::kTable)));
  for (int32_t k = 0; k < d.ddim_steps; ++k) {
    unet(m, plan, k);
    if (eps_trace != nullptr) memcpy(eps_trace + k * n, eps, sizeof(int16_t) * size_t(n));
    const int64_t* c = coef + fmt::kDdimCoeffs * k;
    if (c[4] == 0) {
      kernels::ddim_step_s16(x, eps, nullptr, n, c[0], c[1], c[2], c[3], 0, x);
      continue;
    }
    // eta > 0: the step's noise continues the initial noise's stream (model_format.h), drawn in
    // chunks so it needs no arena.
    int16_t z[32];
    for (int32_t i0 = 0; i0 < n; i0 += 32) {
      const int32_t len = n - i0 < 32 ? n - i0 : 32;
      gaussian_fill_q12(z, size_t(len), seed, fmt::kNoiseStream, uint64_t(k + 1) * uint64_t(n) + uint64_t(i0));
      kernels::ddim_step_s16(x + i0, eps + i0, z, len, c[0], c[1], c[2], c[3], c[4], x + i0);
    }
  }
}

}  // namespace detail
}  // namespace dpga
