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

}  // namespace kernels
}  // namespace dpga

#endif
