// Naive reference for the requantized output stage and the group norm, written from
// docs/fixed-point.md ("Normalisation") and norm.cpp's header with int64 arithmetic and the fx
// primitives only: shared by test_kernels (int8 input) and test_kernels_wide (int16 input).
#ifndef DPGA_TESTS_TARGET_NAIVE_NORM_H
#define DPGA_TESTS_TARGET_NAIVE_NORM_H

#include "dpga/dpga.h"
#include "dpga_shared/fixed_point.h"

namespace naive {

// clamp(zp_out + requantize(acc, m[c], s[c]), act_min, act_max).
inline int32_t requant_out(int32_t acc, const dpga::kernels::Requant& rq, int32_t c) {
  const int32_t i = c * rq.channel_stride;
  const int64_t v = static_cast<int64_t>(dpga::fx::requantize(acc, rq.multiplier[i], rq.shift[i])) + rq.out_zero_point;
  return static_cast<int32_t>(v < rq.act_min ? rq.act_min : (v > rq.act_max ? rq.act_max : v));
}

// Number of outputs of a group norm over [len][channels] that differ from the formula.
template <typename In, typename Out>
int32_t group_norm_mismatches(const In* in, int32_t len, int32_t channels, const dpga::kernels::NormParams& p,
                              const dpga::kernels::Requant& rq, const Out* out) {
  namespace fx = dpga::fx;
  const int32_t per_group = channels / p.groups;
  const int64_t n = int64_t{len} * per_group;
  int32_t mismatches = 0;
  for (int32_t g = 0; g < p.groups; ++g) {
    int64_t s1 = 0, s2 = 0;
    for (int32_t t = 0; t < len; ++t)
      for (int32_t c = g * per_group; c < (g + 1) * per_group; ++c) {
        const int64_t v = int64_t{in[t * channels + c]} - p.in_zero_point;
        s1 += v;
        s2 += v * v;
      }
    int64_t var = n * s2 - s1 * s1 + p.epsilon_n2;
    if (var < 1) var = 1;
    int q = 0;
    while (q < 30 && (static_cast<uint64_t>(var) << (2 * q + 2)) < (uint64_t{1} << 62)) ++q;
    const uint64_t r = fx::isqrt_u64(static_cast<uint64_t>(var) << (2 * q));
    const int64_t inv = static_cast<int64_t>(((uint64_t{1} << (30 + q)) + r / 2) / r);
    for (int32_t t = 0; t < len; ++t)
      for (int32_t c = g * per_group; c < (g + 1) * per_group; ++c) {
        const int64_t centred = n * (int64_t{in[t * channels + c]} - p.in_zero_point) - s1;
        const int32_t z = fx::saturate_to_int16(fx::saturate_to_int32(fx::rounding_divide_by_pot64(centred * inv, 19)));
        const int32_t acc = fx::saturate_to_int32(int64_t{z} * p.gamma[c] + p.beta[c]);
        mismatches += out[t * channels + c] != requant_out(acc, rq, c);
      }
  }
  return mismatches;
}

}  // namespace naive

#endif
