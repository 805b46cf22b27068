// Internal to the target library: kernels for the U-Net's int16 activation tensors (the
// per-tensor int8/int16 choice of docs/quantization.md §1; arithmetic in docs/fixed-point.md §7,
// "int16 activations"). int16 activations are symmetric (zero point 0). Declared here rather
// than in the public header: only unet1d.cpp and the kernel tests call them.
#ifndef DPGA_TARGET_KERNELS_WIDE_H
#define DPGA_TARGET_KERNELS_WIDE_H

#include "dpga/dpga.h"

namespace dpga {
namespace kernels {

// Interpolated table, int16 in, int8 out: u = x + 32768, i = u >> 7, f = u & 127,
// out = sat8(t[i] + round_half_away((t[i+1] - t[i]) f / 128)); 513 int16 entries (lut_s16's rule).
void lut_s16_s8(const int16_t* in, int32_t count, const int16_t* table513, int8_t* out);
// Table, int8 in, int16 out: out = table[x + 128], 256 int16 entries.
void lut_s8_s16(const int8_t* in, int32_t count, const int16_t* table256, int16_t* out);

// FiLM of an int16 h: y[t][c] = sat8(sat32(requantize(sat32(Sc[c] h[t][c] + Bc[c]), mult, shift) + out_zp)),
// products in int64 (film_s8 with h_zp = 0 and an int16 h).
void film_s16_s8(const int16_t* h, int32_t len, int32_t channels, const int16_t* scale, const int32_t* bias,
                 int32_t multiplier, int32_t shift, int32_t out_zero_point, int8_t* out);

// add_s8 with an int16 first input (its zero point p.zero_point1, 0 from the quantizer).
void add_s16_s8(const int16_t* in1, const int8_t* in2, int32_t count, const AddParams& p, int8_t* out);

// conv1d_s16_s8 with an int16 output: clamp(requantize64(acc) + zp, act_min, act_max) as int16
// (the eps conv when the final Mish is int16).
void conv1d_s16_s16(const int16_t* in, int32_t in_len, int32_t in_c, const int8_t* weights, const int64_t* bias,
                    int32_t out_len, int32_t out_c, int32_t k, int32_t stride, int32_t pad, const Requant& rq,
                    int16_t* out);

// The forms of conv1d_s16_s8 / conv1d_s16_s16 / conv_transpose1d_s16, for the kernel tests: the
// reference loop (one exact dot per output, channel and run; what every core without the Arm DSP
// extension runs) and the output channels tiled by 4 (what the public calls run with
// DPGA_KERNELS_SIMD32 where the pairs form below does not fit; portable code with the SMLAD inner
// loop only on Arm). Same bytes.
namespace detail {
void conv1d_s16_s16_reference(const int16_t* in, int32_t in_len, int32_t in_c, const int8_t* weights,
                              const int64_t* bias, int32_t out_len, int32_t out_c, int32_t k, int32_t stride,
                              int32_t pad, const Requant& rq, int16_t* out);
void conv1d_s16_s16_tiled(const int16_t* in, int32_t in_len, int32_t in_c, const int8_t* weights, const int64_t* bias,
                          int32_t out_len, int32_t out_c, int32_t k, int32_t stride, int32_t pad, const Requant& rq,
                          int16_t* out);
void conv1d_s16_s8_reference(const int16_t* in, int32_t in_len, int32_t in_c, const int8_t* weights,
                             const int64_t* bias, int32_t out_len, int32_t out_c, int32_t k, int32_t stride,
                             int32_t pad, const Requant& rq, int8_t* out);
void conv1d_s16_s8_tiled(const int16_t* in, int32_t in_len, int32_t in_c, const int8_t* weights, const int64_t* bias,
                         int32_t out_len, int32_t out_c, int32_t k, int32_t stride, int32_t pad, const Requant& rq,
                         int8_t* out);
// The pairs form (what the public conv1d_s16_s8 / conv1d_s16_s16 run with DPGA_KERNELS_SIMD32 when
// conv1d_s16_pairs_fit: in_c % 4 == 0, k * in_c <= 1280; the tiled form otherwise): two outputs
// re-paired once, each weight word serving both (the 2x2 SMLAD loop on Arm, plain code elsewhere).
bool conv1d_s16_pairs_fit(int32_t in_c, int32_t k);
void conv1d_s16_s16_pairs(const int16_t* in, int32_t in_len, int32_t in_c, const int8_t* weights, const int64_t* bias,
                          int32_t out_len, int32_t out_c, int32_t k, int32_t stride, int32_t pad, const Requant& rq,
                          int16_t* out);
void conv1d_s16_s8_pairs(const int16_t* in, int32_t in_len, int32_t in_c, const int8_t* weights, const int64_t* bias,
                         int32_t out_len, int32_t out_c, int32_t k, int32_t stride, int32_t pad, const Requant& rq,
                         int8_t* out);
// The same two forms of conv_transpose1d_s16 (below).
void conv_transpose1d_s16_reference(const int16_t* in, int32_t in_len, int32_t in_c, const int8_t* weights,
                                    const int64_t* bias, int32_t out_len, int32_t out_c, int32_t k, int32_t stride,
                                    int32_t pad, const Requant& rq, int16_t* out);
void conv_transpose1d_s16_tiled(const int16_t* in, int32_t in_len, int32_t in_c, const int8_t* weights,
                                const int64_t* bias, int32_t out_len, int32_t out_c, int32_t k, int32_t stride,
                                int32_t pad, const Requant& rq, int16_t* out);
}  // namespace detail

// ---- the int16 U-Net (fmt::Dims::unet_s16): every activation int16, symmetric (zero point 0) --

// GroupNorm of an int16 input (group_norm_s8's recipe, docs/fixed-point.md, with x' = x): out
// int16 (clamp act_min..act_max) or int8.
void group_norm_s16(const int16_t* in, int32_t len, int32_t channels, const NormParams& p, const Requant& rq,
                    int16_t* out);

// film_s16_s8 with an int16 output: y = clamp(requantize(sat32(Sc h + Bc), mult, shift), -32768, 32767).
void film_s16_s16(const int16_t* h, int32_t len, int32_t channels, const int16_t* scale, const int32_t* bias,
                  int32_t multiplier, int32_t shift, int16_t* out);

// add_s8's recipe on two int16 inputs (zero points p.zero_point1 / 2, 0 from the quantizer) with
// an int16 output clamped to [act_min, act_max].
void add_s16_s16(const int16_t* in1, const int16_t* in2, int32_t count, const AddParams& p, int16_t* out);

// concat_s8 on int16 rows: out[t][c] = sat16(requantize(a[t][c], m_a, s_a)) for c < ca, then b.
void concat_s16(const int16_t* a, int32_t m_a, int32_t s_a, int32_t ca, const int16_t* b, int32_t m_b, int32_t s_b,
                int32_t cb, int32_t len, int16_t* out);

// conv_transpose1d_s8's definition (input i, tap j -> output t = i stride + j - pad) on int16
// input: int64 accumulators and bias, output stage requantize64 to int16; no scratch.
void conv_transpose1d_s16(const int16_t* in, int32_t in_len, int32_t in_c, const int8_t* weights, const int64_t* bias,
                          int32_t out_len, int32_t out_c, int32_t k, int32_t stride, int32_t pad, const Requant& rq,
                          int16_t* out);

}  // namespace kernels
}  // namespace dpga

#endif
