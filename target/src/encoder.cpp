// Per-camera encoder (docs/model-format.md section 3.1): ResNet backbone -> input projection ->
// DETR encoder / decoder -> features f and keypoints p (unit Q16). Buffers: the arena plan.
#include <string.h>

#include "dpga/dpga.h"
#include "kernels/norm_internal.h"
#include "model_internal.h"

namespace dpga {
namespace detail {
namespace {

struct Ctx {
  const Model& m;
  const ArenaPlan& plan;
  uint32_t comp;
  int8_t* buf(uint32_t off) const { return arena_i8(m, off); }
};

void conv2d_layer(const Ctx& c, uint32_t layer, const int8_t* in, int32_t h, int32_t w, int32_t in_c, int32_t out_c,
                  int32_t k, int32_t stride, int32_t pad, int8_t* out, int32_t* out_h, int32_t* out_w) {
  int32_t zp;
  const kernels::Requant rq = conv_requant(c.m, c.comp, layer, &zp);
  kernels::Conv2dDims d;
  d.in_h = h; d.in_w = w; d.in_c = in_c;
  d.out_h = (h + 2 * pad - k) / stride + 1;
  d.out_w = (w + 2 * pad - k) / stride + 1;
  d.out_c = out_c; d.k_h = k; d.k_w = k; d.stride_h = stride; d.stride_w = stride; d.pad_top = pad; d.pad_left = pad;
  kernels::conv2d_s8(in, zp, d, sec_i8(c.m, c.comp, layer, fmt::kWeights), sec_i32(c.m, c.comp, layer, fmt::kBias), rq,
                     out);
  *out_h = d.out_h;
  *out_w = d.out_w;
}

void linear_layer(const Ctx& c, uint32_t layer, const int8_t* in, int32_t rows, int32_t in_f, int32_t out_f,
                  int8_t* out) {
  int32_t zp;
  const kernels::Requant rq = conv_requant(c.m, c.comp, layer, &zp);
  kernels::linear_s8(in, zp, rows, in_f, sec_i8(c.m, c.comp, layer, fmt::kWeights),
                     sec_i32(c.m, c.comp, layer, fmt::kBias), out_f, rq, out);
}

void add_layer(const Ctx& c, uint32_t layer, const int8_t* a, const int8_t* b, int32_t n, int8_t* out) {
  kernels::add_s8(a, b, n, add_params(c.m, c.comp, layer), out);
}

// LN: group_norm_s8 per row (len 1, one group), all rows in one call; the parameters unpacked as
// norm_layer (model.cpp) does.
void layer_norm(const Ctx& c, uint32_t layer, const int8_t* in, int32_t rows, int32_t e, int8_t* out) {
  const int32_t* r = sec_i32(c.m, c.comp, layer, fmt::kParams);
  kernels::NormParams np;
  np.in_zero_point = r[0];
  np.groups = 1;
  np.epsilon_n2 = static_cast<int64_t>((static_cast<uint64_t>(static_cast<uint32_t>(r[2])) << 32) |
                                       static_cast<uint32_t>(r[1]));
  np.gamma = reinterpret_cast<const int16_t*>(section(c.m, fmt::section_id(c.comp, layer, fmt::kGamma)));
  np.beta = sec_i32(c.m, c.comp, layer, fmt::kBias);
  const kernels::Requant rq{sec_i32(c.m, c.comp, layer, fmt::kMult), sec_i32(c.m, c.comp, layer, fmt::kShift), 1, r[3],
                            r[4], r[5]};
  kernels::layer_norm_rows_s8(in, rows, e, np, rq, out);
}

// attention(q_in, k_in, v_in) at base A; work = 6 token buffers (Q, K, V, Qh, Kh, O).
void attention(const Ctx& c, uint32_t a, const int8_t* q_in, int32_t lq, const int8_t* k_in, const int8_t* v_in,
               int32_t lk, int8_t* const* work, int8_t* out) {
  const fmt::Dims& d = c.m.dims;
  const int32_t e = d.d_model, dh = e / d.heads;
  int8_t *q = work[0], *k = work[1], *v = work[2], *qh = work[3], *kh = work[4], *o = work[5];
  linear_layer(c, a + fmt::enc::kAttnQ, q_in, lq, e, e, q);
  linear_layer(c, a + fmt::enc::kAttnK, k_in, lk, e, e, k);
  linear_layer(c, a + fmt::enc::kAttnV, v_in, lk, e, e, v);
  const int32_t* sp = sec_i32(c.m, c.comp, a + fmt::enc::kAttnScores, fmt::kParams);
  const kernels::Requant srq{sp + 2, sp + 3, 0, sp[4], -128, 127};
  const uint16_t* table =
      reinterpret_cast<const uint16_t*>(section(c.m, fmt::section_id(c.comp, a + fmt::enc::kAttnSoftmax, fmt::kTable)));
  const int32_t* pv = sec_i32(c.m, c.comp, a + fmt::enc::kAttnPV, fmt::kParams);
  int8_t* scores = c.buf(c.plan.scores);
  int16_t* probs = arena_i16(c.m, c.plan.probs);
  for (int32_t h = 0; h < d.heads; ++h) {
    for (int32_t r = 0; r < lq; ++r) memcpy(qh + r * dh, q + r * e + h * dh, size_t(dh));
    for (int32_t r = 0; r < lk; ++r) memcpy(kh + r * dh, k + r * e + h * dh, size_t(dh));
    kernels::matmul_s8(qh, sp[0], kh, sp[1], lq, lk, dh, srq, scores);
    kernels::softmax_s8_s16(scores, lq, lk, table, probs);
    kernels::pv_s16_s8(probs, v, pv[0], lq, lk, e, h, dh, pv[1], pv[2], pv[3], o);
  }
  linear_layer(c, a + fmt::enc::kAttnOut, o, lq, e, e, out);
}

}  // namespace

int8_t* backbone_camera(const Model& m, int32_t camera, const uint8_t* rgb, int32_t* out_h, int32_t* out_w,
                        int32_t* out_c) {
  const fmt::Dims& d = m.dims;
  const ArenaPlan plan = plan_of(m);
  const Ctx c{m, plan, uint32_t(1 + camera)};
  int32_t h = d.image_height, w = d.image_width;
  // 1-3: input rgb - 128 (exact), staged where the backbone activations, tokens and scores
  // will live (contiguous and dead during the stem; init checks that it fits), stem, max pool.
  // rgb may be that staging area itself (mop markers are drawn there): the conversion is in place.
  int8_t* stem = c.buf(plan.stem);
  int8_t* a = c.buf(plan.act[0]);
  int8_t* b = c.buf(plan.act[1]);
  int8_t* y = c.buf(plan.act[2]);
  int8_t* img = c.buf(plan.act[0]);
  for (int32_t i = 0; i < h * w * 3; ++i) img[i] = static_cast<int8_t>(int32_t(rgb[i]) - 128);
  int32_t oh, ow;
  conv2d_layer(c, fmt::enc::kStem, img, h, w, 3, d.stage_widths[0], 7, 2, 3, stem, &oh, &ow);
  h = oh;
  w = ow;
  const int32_t ph = (h + 2 - 3) / 2 + 1, pw = (w + 2 - 3) / 2 + 1;
  kernels::maxpool2d_s8(stem, h, w, d.stage_widths[0], 3, 3, 2, 2, 1, 1, ph, pw, a);
  h = ph;
  w = pw;
  int32_t in = d.stage_widths[0];
  for (int32_t s = 0; s < d.stages; ++s)
    for (int32_t i = 0; i < d.blocks_per_stage; ++i) {
      const int32_t out = d.stage_widths[s];
      const int32_t stride = (s > 0 && i == 0) ? 2 : 1;
      const bool down = (s > 0 && i == 0) || in != out;
      const uint32_t base = fmt::enc::block_base(uint32_t(s * d.blocks_per_stage + i));
      int32_t nh, nw;
      conv2d_layer(c, base + fmt::enc::kBlockConv1, a, h, w, in, out, 3, stride, 1, b, &nh, &nw);
      conv2d_layer(c, base + fmt::enc::kBlockConv2, b, nh, nw, out, out, 3, 1, 1, y, &oh, &ow);
      const int8_t* skip = a;
      if (down) {
        conv2d_layer(c, base + fmt::enc::kBlockDown, a, h, w, in, out, 1, stride, 0, b, &oh, &ow);
        skip = b;
      }
      add_layer(c, base + fmt::enc::kBlockAdd, y, skip, nh * nw * out, a);
      h = nh;
      w = nw;
      in = out;
    }
  *out_h = h;
  *out_w = w;
  *out_c = in;
  return a;
}

void encode_camera(const Model& m, int32_t camera, const uint8_t* rgb, int8_t* f, int32_t* p) {
  const fmt::Dims& d = m.dims;
  const ArenaPlan plan = plan_of(m);
  const Ctx c{m, plan, uint32_t(1 + camera)};
  int32_t h, w, in;
  int8_t* a = backbone_camera(m, camera, rgb, &h, &w, &in);
  // 5: tokens.
  const uint32_t ab = fmt::enc::after_backbone(d);
  const int32_t L = h * w, E = d.d_model, F = d.ffn_dim, K = d.keypoints;
  int8_t* t[10];
  for (int i = 0; i < 10; ++i) t[i] = c.buf(plan.tok[i]);
  int8_t* ffn = c.buf(plan.ffn);
  int8_t* x = t[0];
  linear_layer(c, ab + fmt::enc::kInputProj, a, L, in, E, x);
  const int8_t* pos = sec_i8(m, c.comp, ab + fmt::enc::kPos, fmt::kConst);
  // 6: encoder layers; work buffers t[2..7].
  for (int32_t l = 0; l < d.encoder_layers; ++l) {
    const uint32_t B = fmt::enc::encoder_layer_base(d, uint32_t(l));
    add_layer(c, B + 0, x, pos, L * E, t[1]);
    attention(c, B, t[1], L, t[1], x, L, t + 2, t[8]);
    add_layer(c, B + 8, x, t[8], L * E, t[1]);
    layer_norm(c, B + 9, t[1], L, E, t[2]);
    linear_layer(c, B + 10, t[2], L, E, F, ffn);
    linear_layer(c, B + 11, ffn, L, F, E, t[3]);
    add_layer(c, B + 12, t[2], t[3], L * E, t[4]);
    layer_norm(c, B + 13, t[4], L, E, x);
  }
  int8_t* memory = x;
  int8_t* memory_pos = t[9];
  add_layer(c, ab + fmt::enc::kMemoryPos, memory, pos, L * E, memory_pos);
  // 8: decoder; its [K][E] temporaries live in the (dead) stem region.
  const int8_t* qpos = sec_i8(m, c.comp, ab + fmt::enc::kQueryPos, fmt::kConst);
  int8_t* dt[10];
  for (int i = 0; i < 10; ++i) dt[i] = c.buf(plan.dec) + i * K * E;
  int8_t* tgt = dt[0];
  memset(tgt, 0, size_t(K * E));
  for (int32_t l = 0; l < d.decoder_layers; ++l) {
    const uint32_t B = fmt::enc::decoder_layer_base(d, uint32_t(l));
    add_layer(c, B + 0, tgt, qpos, K * E, dt[1]);
    attention(c, B, dt[1], K, dt[1], tgt, K, t + 2, dt[2]);
    add_layer(c, B + 8, tgt, dt[2], K * E, dt[3]);
    layer_norm(c, B + 9, dt[3], K, E, dt[4]);
    add_layer(c, B + 10, dt[4], qpos, K * E, dt[5]);
    attention(c, B + 10, dt[5], K, memory_pos, memory, L, t + 2, dt[6]);
    add_layer(c, B + 18, dt[4], dt[6], K * E, dt[7]);
    layer_norm(c, B + 19, dt[7], K, E, dt[8]);
    linear_layer(c, B + 20, dt[8], K, E, F, ffn);
    linear_layer(c, B + 21, ffn, K, F, E, dt[9]);
    add_layer(c, B + 22, dt[8], dt[9], K * E, dt[1]);
    layer_norm(c, B + 23, dt[1], K, E, tgt);
  }
  // 9-10: features and keypoints.
  layer_norm(c, ab + fmt::enc::kDecoderNorm, tgt, K, E, f);
  const int32_t* hp = sec_i32(m, c.comp, ab + fmt::enc::kHead, fmt::kParams);
  for (int32_t k = 0; k < K; ++k)
    kernels::head_q16(f + k * E, hp[0], E, sec_i8(m, c.comp, ab + fmt::enc::kHead, fmt::kWeights),
                      sec_i32(m, c.comp, ab + fmt::enc::kHead, fmt::kBias),
                      sec_i32(m, c.comp, ab + fmt::enc::kHead, fmt::kMult),
                      sec_i32(m, c.comp, ab + fmt::enc::kHead, fmt::kShift), 2, p + 2 * k);
}

}  // namespace detail
}  // namespace dpga
